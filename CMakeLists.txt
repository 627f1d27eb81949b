cmake_minimum_required(VERSION 3.20)
project(pathfollow LANGUAGES CXX VERSION 0.1.0)

# Release by default: the benchmarks and the training wall times in the docs
# assume an optimised build.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)   # the core is also linked into the Python module

option(PATHFOLLOW_NATIVE "Optimise for this machine's CPU (-march=native)" ON)
option(PATHFOLLOW_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PATHFOLLOW_BUILD_BENCH "Build the Google Benchmark binary" ON)
option(PATHFOLLOW_BUILD_PYTHON "Build the Python module (needs pybind11-dev)" ON)
option(PATHFOLLOW_SANITIZE "AddressSanitizer + UndefinedBehaviorSanitizer build (docs/reliability.md)" OFF)
option(PATHFOLLOW_FUZZ "Build the fuzz harnesses with libFuzzer (clang; scripts/fuzz.sh, docs/reliability.md)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
# GCC 12 reports its own AVX-512 intrinsics, inlined through Eigen into our
# code, as -Wmaybe-uninitialized (false positives, gone in GCC 13): a header
# included first silences that one warning over Eigen's headers only
# (cmake/eigen_gcc12_avx512.h explains). The code generated is the same.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options("SHELL:-include ${CMAKE_SOURCE_DIR}/cmake/eigen_gcc12_avx512.h")
endif()
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3)
endif()
if(PATHFOLLOW_NATIVE)
  add_compile_options(-march=native)
endif()
if(PATHFOLLOW_SANITIZE)
  # Every error aborts (no recovery), so ctest fails on the first finding.
  set(PF_SANITIZE_FLAGS -fsanitize=address,undefined,float-cast-overflow,float-divide-by-zero
                        -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_compile_options(${PF_SANITIZE_FLAGS})
  add_link_options(${PF_SANITIZE_FLAGS})
  # The allocation counter of the tests counts through the sanitizer's hooks
  # instead of replacing malloc (src/nn/alloc_counter_test.cc).
  add_compile_definitions(PATHFOLLOW_SANITIZE=1)
endif()
if(PATHFOLLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PATHFOLLOW_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage for libFuzzer everywhere; ASan + UBSan as in PATHFOLLOW_SANITIZE.
  # The harnesses alone link -fsanitize=fuzzer (tests/fuzz).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined,float-cast-overflow,float-divide-by-zero
                      -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow,float-divide-by-zero -fno-sanitize-recover=all)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)   # CRC-32 of the checkpoints
find_package(CLI11 2 CONFIG REQUIRED)   # command-line parsing of the pathfollow binary only

# One library holds every concern; the CLI, benchmarks, tests and Python
# bindings are thin front ends over it. Sources are globbed per folder so a
# new file in a concern needs no edit here; *_test.cc files are tests. The
# CLI's own sources (src/cli) build the pathfollow binary only.
file(GLOB_RECURSE PF_ALL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cc)
set(PF_LIB_SOURCES ${PF_ALL_SOURCES})
set(PF_TEST_SOURCES ${PF_ALL_SOURCES})
set(PF_CLI_SOURCES ${PF_ALL_SOURCES})
list(FILTER PF_LIB_SOURCES EXCLUDE REGEX "(_test\\.cc$)|(/cli/)|(/python/)")
list(FILTER PF_TEST_SOURCES INCLUDE REGEX "_test\\.cc$")
list(FILTER PF_CLI_SOURCES INCLUDE REGEX "/cli/[^/]*\\.cc$")
list(FILTER PF_CLI_SOURCES EXCLUDE REGEX "_test\\.cc$")

add_library(pathfollow_core STATIC ${PF_LIB_SOURCES})
target_include_directories(pathfollow_core PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(pathfollow_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      PkgConfig::TOMLPP Threads::Threads ZLIB::ZLIB)
target_compile_definitions(pathfollow_core PUBLIC EIGEN_NO_DEBUG PATHFOLLOW_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(pathfollow ${PF_CLI_SOURCES})
# CLI11 comes from an imported target, so its headers are system headers and
# their warnings (if any) do not mix with ours.
target_link_libraries(pathfollow PRIVATE pathfollow_core CLI11::CLI11)
target_compile_definitions(pathfollow PRIVATE PATHFOLLOW_VERSION="${PROJECT_VERSION}")

# Tuning tool of the classical controllers (docs/controllers.md); run it
# through scripts/tune_controllers.sh.
add_executable(tune_controllers scripts/tune_controllers.cc)
target_link_libraries(tune_controllers PRIVATE pathfollow_core Threads::Threads)

# Diagnostic: reward a policy leaves on the table in speed tracking
# (docs/training.md).
add_executable(speed_probe scripts/speed_probe.cc)
target_link_libraries(speed_probe PRIVATE pathfollow_core)

if(PATHFOLLOW_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB PF_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cc)
  add_executable(pathfollow_bench ${PF_BENCH_SOURCES})
  target_link_libraries(pathfollow_bench PRIVATE pathfollow_core benchmark::benchmark)
endif()

if(PATHFOLLOW_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(pathfollow_tests ${PF_TEST_SOURCES})
  target_link_libraries(pathfollow_tests PRIVATE pathfollow_core GTest::gtest GTest::gtest_main)
  target_compile_definitions(pathfollow_tests PRIVATE
      PATHFOLLOW_CLI="$<TARGET_FILE:pathfollow>" PATHFOLLOW_VERSION="${PROJECT_VERSION}")
  # The shipped models' results were written by this build configuration;
  # only it reproduces them to the last digit (README, "byte-identical").
  if(CMAKE_BUILD_TYPE STREQUAL "Release" AND PATHFOLLOW_NATIVE AND NOT PATHFOLLOW_SANITIZE)
    target_compile_definitions(pathfollow_tests PRIVATE PATHFOLLOW_REFERENCE_BUILD=1)
  endif()
  add_dependencies(pathfollow_tests pathfollow)
  include(GoogleTest)
  gtest_discover_tests(pathfollow_tests DISCOVERY_TIMEOUT 60
                       WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  # Every class of bad input and misuse of docs/reliability.md, through the
  # binary: one-line errors, non-zero exits, run folders left as they were.
  add_test(NAME probe_hardening COMMAND ${CMAKE_SOURCE_DIR}/scripts/probe_hardening.sh $<TARGET_FILE:pathfollow>)
  set_tests_properties(probe_hardening PROPERTIES TIMEOUT 600)
endif()

# Fuzz harnesses of the loaders: replayed over their corpora by ctest, or
# libFuzzer binaries with PATHFOLLOW_FUZZ.
add_subdirectory(tests/fuzz)

if(PATHFOLLOW_BUILD_PYTHON AND EXISTS ${CMAKE_SOURCE_DIR}/src/python)
  # Debian's interpreter, whose numpy, torch and pytest the module and its
  # tests use (another python3 may come first on PATH).
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development)
  find_package(pybind11 CONFIG QUIET)
  if(pybind11_FOUND)
    add_subdirectory(src/python)
  endif()
endif()
