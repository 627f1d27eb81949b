# The Python package (docs/python.md): the extension pathfollow._core and the
# pure-Python files of src/python/pathfollow, assembled in
# <build>/python/pathfollow so that PYTHONPATH=<build>/python imports it.
set(PF_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
file(GLOB PF_PYTHON_BINDINGS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
# No link-time optimisation of the bindings (pybind11's default when this is
# undefined): the core they call is an ordinary static library, and GCC's
# serial LTRANS step would print a warning in every build.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
pybind11_add_module(_core ${PF_PYTHON_BINDINGS})
target_link_libraries(_core PRIVATE pathfollow_cli pathfollow_core)
target_compile_definitions(_core PRIVATE PATHFOLLOW_VERSION="${PROJECT_VERSION}")
set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PF_PYTHON_DIR}/pathfollow)

# Copied on every build (cheap), so an edited .py file is never stale. The
# shipped policies (models/*/policy.safetensors) are package data, which
# load_policy("default") and the other names find (setup.py ships the same).
file(GLOB PF_SHIPPED_POLICIES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/models/*/policy.safetensors)
set(PF_COPY_POLICIES)
foreach(policy ${PF_SHIPPED_POLICIES})
  get_filename_component(model_dir ${policy} DIRECTORY)
  get_filename_component(model ${model_dir} NAME)
  list(APPEND PF_COPY_POLICIES COMMAND ${CMAKE_COMMAND} -E make_directory ${PF_PYTHON_DIR}/pathfollow/models/${model}
       COMMAND ${CMAKE_COMMAND} -E copy_if_different ${policy}
       ${PF_PYTHON_DIR}/pathfollow/models/${model}/policy.safetensors)
endforeach()
add_custom_target(pathfollow_python_files ALL
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/pathfollow ${PF_PYTHON_DIR}/pathfollow
  ${PF_COPY_POLICIES}
  COMMENT "Python package files -> ${PF_PYTHON_DIR}/pathfollow")
add_dependencies(_core pathfollow_python_files)

# The pytest suite (src/python/tests), one ctest entry per file so ctest -j
# runs them side by side. PATHFOLLOW_CLI lets the parity tests run the binary.
# --confcutdir keeps pytest from loading a conftest.py of a folder above the
# clone (pytest looks for them up to the file system's root).
if(PATHFOLLOW_BUILD_TESTS)
  file(GLOB PF_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  set(PF_PYTHON_TEST_ENV "PYTHONPATH=${PF_PYTHON_DIR};PATHFOLLOW_CLI=$<TARGET_FILE:pathfollow>;PYTHONDONTWRITEBYTECODE=1")
  if(PATHFOLLOW_SANITIZE)
    # The sanitizer build (docs/reliability.md) runs the tests of misuse,
    # threads and random calls on the sanitized module: the interpreter is
    # not instrumented, so the sanitizer runtimes are preloaded (ASan's
    # first), and CPython's own allocations at exit are not leaks of ours.
    # The subprocesses of the fuzz test inherit this environment.
    set(PF_PYTHON_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_fuzz_stress.py
                        ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_threads_and_bad_calls.py)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE PF_LIBASAN
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so OUTPUT_VARIABLE PF_LIBUBSAN
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND PF_PYTHON_TEST_ENV "LD_PRELOAD=${PF_LIBASAN}:${PF_LIBUBSAN}"
         "ASAN_OPTIONS=detect_leaks=0:abort_on_error=0" "UBSAN_OPTIONS=print_stacktrace=1")
  endif()
  foreach(test_file ${PF_PYTHON_TESTS})
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME python.${test_name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     --confcutdir=${CMAKE_CURRENT_SOURCE_DIR}/tests ${test_file}
             WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
    set_tests_properties(python.${test_name} PROPERTIES ENVIRONMENT "${PF_PYTHON_TEST_ENV}" TIMEOUT 600)
  endforeach()
endif()
