# Fuzz harnesses of every loader (docs/reliability.md, "Fuzzing").
#
# Each harness fuzz_<name>.cc defines LLVMFuzzerTestOneInput over a real
# loader entry point. With -DPATHFOLLOW_FUZZ=ON (clang) they link libFuzzer;
# otherwise they link replay_main.cc, which runs given files through the
# harness, and ctest replays every harness's seed corpus (written by
# fuzz_seeds) and its kept regressions (regressions/<name>/).
set(PF_FUZZ_HARNESSES path_csv opendrive config_toml config_set policy_file checkpoint result_csv)

add_library(pathfollow_fuzz_support STATIC fuzz_support.cc)
target_link_libraries(pathfollow_fuzz_support PUBLIC pathfollow_core)
target_include_directories(pathfollow_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(fuzz_seeds fuzz_seeds.cc)
target_link_libraries(fuzz_seeds PRIVATE pathfollow_fuzz_support)

set(PF_FUZZ_TARGETS fuzz_seeds)
foreach(h ${PF_FUZZ_HARNESSES})
  add_executable(fuzz_${h} fuzz_${h}.cc)
  target_link_libraries(fuzz_${h} PRIVATE pathfollow_fuzz_support)
  if(PATHFOLLOW_FUZZ)
    target_compile_definitions(fuzz_${h} PRIVATE PATHFOLLOW_LIBFUZZER=1)
    target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(fuzz_${h} PRIVATE replay_main.cc)
  endif()
  list(APPEND PF_FUZZ_TARGETS fuzz_${h})
endforeach()
add_custom_target(fuzz_all DEPENDS ${PF_FUZZ_TARGETS})

if(PATHFOLLOW_BUILD_TESTS AND NOT PATHFOLLOW_FUZZ)
  set(PF_FUZZ_SEEDS ${CMAKE_BINARY_DIR}/fuzz/seeds)
  add_test(NAME fuzz_seeds COMMAND fuzz_seeds ${PF_FUZZ_SEEDS})
  set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP fuzz_seeds TIMEOUT 300)
  foreach(h ${PF_FUZZ_HARNESSES})
    add_test(NAME fuzz_replay_${h}
             COMMAND fuzz_${h} ${PF_FUZZ_SEEDS}/${h} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${h})
    set_tests_properties(fuzz_replay_${h} PROPERTIES FIXTURES_REQUIRED fuzz_seeds TIMEOUT 300)
  endforeach()

  # A short libFuzzer session per harness, when clang's libFuzzer is there:
  # scripts/fuzz.sh builds a clang tree (ASan + UBSan + libFuzzer) in
  # build/fuzz-tree, then each test fuzzes one harness from its seeds and
  # regressions for PF_FUZZ_RUNS inputs or PF_FUZZ_SECONDS, whichever ends
  # first. -DPATHFOLLOW_FUZZ_CTEST=OFF
  # leaves these tests out (the replays above always run).
  option(PATHFOLLOW_FUZZ_CTEST "ctest also runs each fuzz harness briefly under libFuzzer (needs clang)" ON)
  set(PF_FUZZ_RUNS 3000 CACHE STRING "libFuzzer runs per harness in ctest (at most)")
  set(PF_FUZZ_SECONDS 20 CACHE STRING "libFuzzer seconds per harness in ctest (at most)")
  # Not in the sanitizer build: the clang tree is sanitized itself, and the
  # sanitized suite is long enough.
  if(PATHFOLLOW_FUZZ_CTEST AND NOT PATHFOLLOW_SANITIZE)
    find_program(PF_CLANGXX NAMES clang++ clang++-14)
    set(PF_LIBFUZZER_FOUND OFF)
    if(PF_CLANGXX)
      set(probe ${CMAKE_BINARY_DIR}/fuzz/libfuzzer_probe)
      file(WRITE ${probe}.cc
           "#include <cstddef>\nextern \"C\" int LLVMFuzzerTestOneInput(const unsigned char*, std::size_t) { return 0; }\n")
      execute_process(COMMAND ${PF_CLANGXX} -fsanitize=fuzzer,address,undefined ${probe}.cc -o ${probe}
                      RESULT_VARIABLE probe_status OUTPUT_QUIET ERROR_QUIET)
      if(probe_status EQUAL 0)
        set(PF_LIBFUZZER_FOUND ON)
      endif()
    endif()
    if(PF_LIBFUZZER_FOUND)
      message(STATUS "fuzz: libFuzzer found (${PF_CLANGXX}); ctest fuzzes each harness ${PF_FUZZ_RUNS} runs or ${PF_FUZZ_SECONDS} s")
      set(PF_FUZZ_ENV FUZZ_BUILD=${CMAKE_BINARY_DIR}/fuzz-tree CXX_FOR_FUZZ=${PF_CLANGXX})
      if(CMAKE_CXX_COMPILER_LAUNCHER)
        list(APPEND PF_FUZZ_ENV FUZZ_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})
      endif()
      add_test(NAME fuzz_libfuzzer_build COMMAND ${CMAKE_SOURCE_DIR}/scripts/fuzz.sh --build-only)
      set_tests_properties(fuzz_libfuzzer_build PROPERTIES FIXTURES_SETUP libfuzzer_tree TIMEOUT 1800
                           ENVIRONMENT "${PF_FUZZ_ENV}")
      foreach(h ${PF_FUZZ_HARNESSES})
        add_test(NAME fuzz_libfuzzer_${h}
                 COMMAND ${CMAKE_SOURCE_DIR}/scripts/fuzz.sh --no-build --fresh --runs ${PF_FUZZ_RUNS}
                         --time ${PF_FUZZ_SECONDS} ${h})
        set_tests_properties(fuzz_libfuzzer_${h} PROPERTIES FIXTURES_REQUIRED libfuzzer_tree TIMEOUT 600
                             ENVIRONMENT "${PF_FUZZ_ENV}")
      endforeach()
    else()
      message(STATUS "fuzz: no clang libFuzzer; ctest replays the fuzz corpora only")
    endif()
  endif()
endif()
