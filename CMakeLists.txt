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

# The instruction set the code is compiled for. Eigen picks its kernels (and
# so the order of a sum) at compile time from it, and the compiler fuses
# multiply-adds where the ISA has FMA: the ISA level, not the CPU a binary
# runs on, decides the bits a build computes. x86-64-v3 (AVX2 + FMA, every
# x86-64 CPU since about 2015) is the default: every machine that runs it
# computes the same numbers, the shipped ones (docs/arithmetic.md).
set(PATHFOLLOW_ISA "x86-64-v3" CACHE STRING
    "Instruction set: x86-64-v3 (default; the shipped results' arithmetic), x86-64-v2, x86-64 (any x86-64 CPU), x86-64-v4, native (this CPU's: fastest, other numbers), or none (the compiler's default)")
set_property(CACHE PATHFOLLOW_ISA PROPERTY STRINGS x86-64-v3 x86-64-v2 x86-64 x86-64-v4 native none)
option(PATHFOLLOW_NATIVE "Shorthand for PATHFOLLOW_ISA=native (-march=native): the fastest code for this CPU, whose numbers differ from the shipped ones" OFF)
if(PATHFOLLOW_NATIVE)
  set(PATHFOLLOW_ISA native CACHE STRING "" FORCE)
endif()
if(NOT PATHFOLLOW_ISA MATCHES "^(x86-64(-v[234])?|native|none)$")
  message(FATAL_ERROR "PATHFOLLOW_ISA=${PATHFOLLOW_ISA}: expected x86-64-v3, x86-64-v2, x86-64, x86-64-v4, native or none")
endif()
if(PATHFOLLOW_ISA MATCHES "^x86-64" AND NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  message(STATUS "pathfollow: ${CMAKE_SYSTEM_PROCESSOR} is not x86-64: PATHFOLLOW_ISA=none (the compiler's default)")
  set(PATHFOLLOW_ISA none CACHE STRING "" FORCE)
endif()
if(PATHFOLLOW_ISA STREQUAL "none")
  set(PF_MARCH_FLAGS "")
else()
  set(PF_MARCH_FLAGS -march=${PATHFOLLOW_ISA})
endif()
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
add_compile_options(${PF_MARCH_FLAGS})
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
# NLopt's derivative-free optimisers: the falsifier's local searches
# (study/falsify.h, `pathfollow falsify`). Required, so that no build lacks
# the command silently.
pkg_check_modules(NLOPT IMPORTED_TARGET nlopt)
if(NOT NLOPT_FOUND)
  message(FATAL_ERROR "pathfollow needs NLopt for `pathfollow falsify` (study/falsify.h): install Debian's "
                      "libnlopt-dev (scripts/install_deps.sh installs it)")
endif()
# TinyXML-2: the OpenDRIVE importer (track/opendrive.h, `pathfollow path import`).
pkg_check_modules(TINYXML2 IMPORTED_TARGET tinyxml2)
if(NOT TINYXML2_FOUND)
  message(FATAL_ERROR "pathfollow needs TinyXML-2 for `pathfollow path import` (track/opendrive.h): install Debian's "
                      "libtinyxml2-dev (scripts/install_deps.sh installs it)")
endif()

# One library holds every concern; the CLI, benchmarks, tests and Python
# bindings are thin front ends over it. Sources are globbed per folder so a
# new file in a concern needs no edit here; *_test.cc files are tests. The
# CLI's own sources (src/cli) build the pathfollow binary only.
file(GLOB_RECURSE PF_ALL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cc)
set(PF_LIB_SOURCES ${PF_ALL_SOURCES})
set(PF_TEST_SOURCES ${PF_ALL_SOURCES})
set(PF_CLI_SOURCES ${PF_ALL_SOURCES})
list(FILTER PF_LIB_SOURCES EXCLUDE REGEX "(_test\\.cc$)|(/src/cli/[^/]*$)|(/src/python/[^/]*$)")
list(FILTER PF_TEST_SOURCES INCLUDE REGEX "_test\\.cc$")
list(FILTER PF_CLI_SOURCES INCLUDE REGEX "/cli/[^/]*\\.cc$")
list(FILTER PF_CLI_SOURCES EXCLUDE REGEX "_test\\.cc$")

include(GNUInstallDirs)
set(PF_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/pathfollow)

# The policy runtime: what a deployment links to load a policy file and run
# the actor (pf::PolicyController, agent/policy.h) without the trainer or the
# simulator. Its sources are the networks, the policy file and its
# observation statistics, the observation, the path geometry and nominal
# vehicle model its dead-time compensation predicts with, and the classical
# controllers a residual policy corrects (agent/residual.h);
# pathfollow_core builds on it.
file(GLOB PF_NN_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/nn/*.cc)
list(FILTER PF_NN_SOURCES EXCLUDE REGEX "_test\\.cc$")
set(PF_POLICY_SOURCES ${PF_NN_SOURCES}
    ${CMAKE_SOURCE_DIR}/src/agent/policy.cc ${CMAKE_SOURCE_DIR}/src/agent/policy_file.cc
    ${CMAKE_SOURCE_DIR}/src/agent/residual.cc
    ${CMAKE_SOURCE_DIR}/src/control/stanley.cc ${CMAKE_SOURCE_DIR}/src/control/pure_pursuit.cc
    ${CMAKE_SOURCE_DIR}/src/control/mpc.cc ${CMAKE_SOURCE_DIR}/src/control/ilqr.cc
    ${CMAKE_SOURCE_DIR}/src/control/speed_control.cc ${CMAKE_SOURCE_DIR}/src/sim/actuators.cc
    ${CMAKE_SOURCE_DIR}/src/common/io.cc ${CMAKE_SOURCE_DIR}/src/common/json_strict.cc
    ${CMAKE_SOURCE_DIR}/src/common/safetensors.cc ${CMAKE_SOURCE_DIR}/src/common/rng.cc
    ${CMAKE_SOURCE_DIR}/src/control/obs_stats.cc ${CMAKE_SOURCE_DIR}/src/control/observation.cc
    ${CMAKE_SOURCE_DIR}/src/track/local_projection.cc ${CMAKE_SOURCE_DIR}/src/track/path.cc
    ${CMAKE_SOURCE_DIR}/src/track/speed_profile.cc
    ${CMAKE_SOURCE_DIR}/src/sim/vehicle.cc ${CMAKE_SOURCE_DIR}/src/sim/dynamic_bicycle.cc)
list(REMOVE_ITEM PF_LIB_SOURCES ${PF_POLICY_SOURCES})
add_library(pathfollow_policy STATIC ${PF_POLICY_SOURCES})
target_include_directories(pathfollow_policy PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/src>
                           $<INSTALL_INTERFACE:${PF_INSTALL_INCLUDEDIR}>)
target_link_libraries(pathfollow_policy PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
if(PATHFOLLOW_SANITIZE)
  # A sanitized static library needs the sanitizer runtimes wherever it is
  # linked, also in a project that finds the installed package.
  target_link_options(pathfollow_policy INTERFACE ${PF_SANITIZE_FLAGS})
endif()
target_compile_definitions(pathfollow_policy PUBLIC EIGEN_NO_DEBUG)
if(PF_MARCH_FLAGS)
  # Eigen's vector width and alignment follow -march: code built against the
  # installed headers must use the same flag as the library.
  target_compile_options(pathfollow_policy INTERFACE $<INSTALL_INTERFACE:${PF_MARCH_FLAGS}>)
endif()
set_target_properties(pathfollow_policy PROPERTIES EXPORT_NAME policy)

add_library(pathfollow_core STATIC ${PF_LIB_SOURCES})
# The ISA the build was configured for, as the build reports it
# (pathfollow --version, results.json's "arithmetic").
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/common/arithmetic.cc PROPERTIES
                            COMPILE_DEFINITIONS "PATHFOLLOW_ISA_NAME=\"${PATHFOLLOW_ISA}\"")
target_include_directories(pathfollow_core PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/src>
                           $<INSTALL_INTERFACE:${PF_INSTALL_INCLUDEDIR}>)
target_link_libraries(pathfollow_core PUBLIC pathfollow_policy Eigen3::Eigen nlohmann_json::nlohmann_json
                      PkgConfig::TOMLPP PkgConfig::NLOPT PkgConfig::TINYXML2 Threads::Threads ZLIB::ZLIB)
target_compile_definitions(pathfollow_core PUBLIC EIGEN_NO_DEBUG
                           $<BUILD_INTERFACE:PATHFOLLOW_SOURCE_DIR="${CMAKE_SOURCE_DIR}">)
set_target_properties(pathfollow_core PROPERTIES EXPORT_NAME core)

# The CLI's commands and its entry point pf::cli::Main (cli/entry.h) are a
# library of their own, so that the Python module runs the same command
# (`python -m pathfollow`, docs/python.md); the binary is its main() alone.
set(PF_CLI_MAIN ${CMAKE_SOURCE_DIR}/src/cli/main.cc)
list(REMOVE_ITEM PF_CLI_SOURCES ${PF_CLI_MAIN})
add_library(pathfollow_cli STATIC ${PF_CLI_SOURCES})
# CLI11 comes from an imported target, so its headers are system headers and
# their warnings (if any) do not mix with ours.
target_link_libraries(pathfollow_cli PUBLIC pathfollow_core PRIVATE CLI11::CLI11)
target_compile_definitions(pathfollow_cli PRIVATE PATHFOLLOW_VERSION="${PROJECT_VERSION}")
add_executable(pathfollow ${PF_CLI_MAIN})
target_link_libraries(pathfollow PRIVATE pathfollow_cli)
# The arithmetic the shipped results were written with (their results.json),
# for `pathfollow --version`.
set(PF_SHIPPED_RESULTS ${CMAKE_SOURCE_DIR}/models/default/eval/results.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PF_SHIPPED_RESULTS})
file(READ ${PF_SHIPPED_RESULTS} PF_SHIPPED_JSON)
string(JSON PF_SHIPPED_FINGERPRINT ERROR_VARIABLE PF_JSON_ERROR GET "${PF_SHIPPED_JSON}" arithmetic fingerprint)
string(JSON PF_SHIPPED_ISA ERROR_VARIABLE PF_JSON_ERROR GET "${PF_SHIPPED_JSON}" arithmetic isa)
if(PF_JSON_ERROR)
  set(PF_SHIPPED_FINGERPRINT "")
  set(PF_SHIPPED_ISA "")
endif()
target_compile_definitions(pathfollow_cli PRIVATE PATHFOLLOW_SHIPPED_FINGERPRINT="${PF_SHIPPED_FINGERPRINT}"
                           PATHFOLLOW_SHIPPED_ISA="${PF_SHIPPED_ISA}")

# Tuning tool of the classical controllers (docs/controllers.md); run it
# through scripts/tune_controllers.sh.
add_executable(tune_controllers tools/tune_controllers.cc)
target_link_libraries(tune_controllers PRIVATE pathfollow_core Threads::Threads)

# Diagnostic: reward a policy leaves on the table in speed tracking
# (docs/training.md).
add_executable(speed_probe tools/speed_probe.cc)
target_link_libraries(speed_probe PRIVATE pathfollow_core)

# Diagnostic: can any command sequence drive the start of a track under a
# given car (docs/controllers.md)?
add_executable(drivable tools/drivable.cc)
target_link_libraries(drivable PRIVATE pathfollow_core)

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
  target_include_directories(pathfollow_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(pathfollow_tests PRIVATE
      PATHFOLLOW_CLI="$<TARGET_FILE:pathfollow>" PATHFOLLOW_VERSION="${PROJECT_VERSION}")
  add_dependencies(pathfollow_tests pathfollow)
  include(GoogleTest)
  gtest_discover_tests(pathfollow_tests DISCOVERY_TIMEOUT 60
                       WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  # The tests whose numbers depend on the build's arithmetic (the shipped
  # models' results, the falsified tracks) in a binary of their own, so that
  # a tree built for another ISA level needs only the library and it.
  file(GLOB PF_GOLDEN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/golden/*.cc)
  add_executable(pathfollow_golden_tests ${PF_GOLDEN_TEST_SOURCES})
  target_link_libraries(pathfollow_golden_tests PRIVATE pathfollow_core GTest::gtest GTest::gtest_main)
  target_include_directories(pathfollow_golden_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  gtest_discover_tests(pathfollow_golden_tests DISCOVERY_TIMEOUT 60 WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  # The same tests in trees built for the other ISA levels a user may build
  # (x86-64-v2, and native: this CPU's own), each of which must pass
  # (tests/isa/check_isa_levels.sh; docs/arithmetic.md).
  # The include graph follows the layers of docs/architecture.md.
  add_test(NAME Layers COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/layers/check_layers.py ${CMAKE_SOURCE_DIR})
  add_test(NAME LayersCheckFailsWhereItShould COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/layers/check_layers_test.py)
  add_test(NAME InstallDepsGroups COMMAND ${CMAKE_SOURCE_DIR}/tests/deps/check_install_groups.sh ${CMAKE_SOURCE_DIR})
  add_test(NAME Drivable COMMAND ${CMAKE_SOURCE_DIR}/tests/tools/check_drivable.sh $<TARGET_FILE:drivable>)
  option(PATHFOLLOW_TEST_ISA_LEVELS "Test the golden results in trees built for x86-64-v2 and native too" ON)
  if(PATHFOLLOW_TEST_ISA_LEVELS AND PATHFOLLOW_ISA STREQUAL "x86-64-v3" AND NOT PATHFOLLOW_SANITIZE)
    add_test(NAME IsaLevels COMMAND ${CMAKE_SOURCE_DIR}/tests/isa/check_isa_levels.sh ${CMAKE_BINARY_DIR}
                                    ${CMAKE_SOURCE_DIR})
    set_tests_properties(IsaLevels PROPERTIES TIMEOUT 2400)
  endif()
  # Every class of bad input and misuse of docs/reliability.md, through the
  # binary: one-line errors, non-zero exits, run folders left as they were.
  add_test(NAME probe_hardening COMMAND ${CMAKE_SOURCE_DIR}/scripts/probe_hardening.sh $<TARGET_FILE:pathfollow>)
  set_tests_properties(probe_hardening PROPERTIES TIMEOUT 600)
endif()

# Fuzz harnesses of the loaders: replayed over their corpora by ctest, or
# libFuzzer binaries with PATHFOLLOW_FUZZ.
add_subdirectory(tests/fuzz)

# cmake --install: the pathfollow binary, both libraries with their headers
# and a CMake package, so that find_package(pathfollow) gives a downstream
# project pathfollow::policy (the runtime) and pathfollow::core (everything).
include(CMakePackageConfigHelpers)
install(TARGETS pathfollow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS pathfollow_policy pathfollow_core EXPORT pathfollowTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/src/ DESTINATION ${PF_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h"
        PATTERN "*_test*" EXCLUDE PATTERN "cli" EXCLUDE PATTERN "python" EXCLUDE)
set(PF_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/pathfollow)
install(EXPORT pathfollowTargets NAMESPACE pathfollow:: DESTINATION ${PF_CMAKE_DIR})
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/pathfollowConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/pathfollowConfig.cmake INSTALL_DESTINATION ${PF_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/pathfollowConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/pathfollowConfig.cmake ${CMAKE_BINARY_DIR}/pathfollowConfigVersion.cmake
        DESTINATION ${PF_CMAKE_DIR})

if(PATHFOLLOW_BUILD_TESTS)
  # Installs into a temporary prefix, builds tests/downstream against the
  # package and drives the shipped policy through both libraries.
  add_test(NAME InstallAndBuildDownstream
           COMMAND ${CMAKE_SOURCE_DIR}/tests/downstream/check_install.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}
                   ${CMAKE_BUILD_TYPE})
  set_tests_properties(InstallAndBuildDownstream PROPERTIES TIMEOUT 900)
endif()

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
