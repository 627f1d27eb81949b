#!/usr/bin/env bash
# Builds pathfollow with AddressSanitizer + UndefinedBehaviorSanitizer in
# ./build-asan (cmake -DPATHFOLLOW_SANITIZE=ON) and runs the whole GoogleTest
# suite there. Any sanitizer finding aborts its test (no recovery), so a
# green run means no finding on the paths the tests exercise.
# docs/reliability.md describes the build.
#
#   scripts/test_sanitized.sh            build with all cores, run ctest
#   JOBS=2 NICE=15 scripts/test_sanitized.sh   on a shared machine
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="${JOBS:-$(nproc)}"
NICE="${NICE:-0}"
./scripts/install_deps.sh
# RelWithDebInfo: optimised enough for the training tests, with line numbers
# in the sanitizer reports. The benchmarks are not built (they are not part
# of the suite); the Python module is, for its misuse, thread and fuzz tests
# (src/python/CMakeLists.txt).
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPATHFOLLOW_SANITIZE=ON \
      -DPATHFOLLOW_BUILD_BENCH=OFF >/dev/null
nice -n "$NICE" cmake --build build-asan -j"$JOBS"
cd build-asan
# detect_leaks: the suite must also be free of leaks. halt_on_error is the
# default for ASan; UBSan aborts because of -fno-sanitize-recover=all.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}"
nice -n "$NICE" ctest --output-on-failure -j"$JOBS" --timeout 1800
