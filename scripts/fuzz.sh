#!/usr/bin/env bash
# Fuzzes the loaders with libFuzzer (docs/reliability.md, "Fuzzing").
#
#   scripts/fuzz.sh                      build, then fuzz every harness 60 s
#   scripts/fuzz.sh --time 600 checkpoint    one harness, 10 minutes
#   scripts/fuzz.sh --runs 3000          every harness, 3000 inputs each
#   scripts/fuzz.sh --runs 2000 --time 20    whichever ends first (what ctest runs)
#   scripts/fuzz.sh --build-only         configure and build the tree, write the seeds
#
# Options: --time SECONDS and/or --runs N per harness (a harness stops at the
# first limit it reaches); --no-build (use the tree
# as it is); --fresh (start from the seeds and regressions alone, not from
# the inputs earlier sessions kept); harness names (default: all):
# path_csv opendrive config_toml config_set policy_file checkpoint result_csv.
#
# The tree is a clang build with ASan + UBSan + libFuzzer coverage
# (cmake -DPATHFOLLOW_FUZZ=ON) in $FUZZ_BUILD (default build-fuzz). Inputs
# that add coverage are kept in $FUZZ_BUILD/corpus/<harness>/; a crash, a
# sanitizer report, a leak, an allocation over 1 GB or an input slower than
# 10 s stops the harness and is written to $FUZZ_BUILD/artifacts/<harness>/.
# Keep each such input, once fixed, in tests/fuzz/regressions/<harness>/:
# ctest replays those in every build.
#
# Environment: FUZZ_BUILD, JOBS (build, default nproc), NICE (default 10),
# CXX_FOR_FUZZ (default clang++), FUZZ_LAUNCHER (e.g. ccache).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT="$(pwd)"
BUILD="${FUZZ_BUILD:-$ROOT/build-fuzz}"
JOBS="${JOBS:-$(nproc)}"
NICE="${NICE:-10}"
CXX_FOR_FUZZ="${CXX_FOR_FUZZ:-clang++}"
ALL=(path_csv opendrive config_toml config_set policy_file checkpoint result_csv)

time_limit=(-max_total_time=60)
runs_limit=()
build=1
run=1
fresh=0
harnesses=()
while [ $# -gt 0 ]; do
  case "$1" in
    --time) time_limit=(-max_total_time="$2"); time_set=1; shift 2 ;;
    --runs) runs_limit=(-runs="$2"); [ "${time_set:-0}" = 1 ] || time_limit=(); shift 2 ;;
    --no-build) build=0; shift ;;
    --build-only) run=0; shift ;;
    --fresh) fresh=1; shift ;;
    -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) harnesses+=("$1"); shift ;;
  esac
done
[ ${#harnesses[@]} -gt 0 ] || harnesses=("${ALL[@]}")
limit=("${time_limit[@]}" "${runs_limit[@]}")

if [ "$build" = 1 ]; then
  launcher=()
  [ -n "${FUZZ_LAUNCHER:-}" ] && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER="$FUZZ_LAUNCHER")
  # RelWithDebInfo: fast enough to fuzz, with line numbers in the reports.
  cmake -S "$ROOT" -B "$BUILD" -DCMAKE_CXX_COMPILER="$CXX_FOR_FUZZ" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        -DPATHFOLLOW_FUZZ=ON -DPATHFOLLOW_NATIVE=OFF -DPATHFOLLOW_BUILD_TESTS=OFF \
        -DPATHFOLLOW_BUILD_BENCH=OFF -DPATHFOLLOW_BUILD_PYTHON=OFF "${launcher[@]}" >/dev/null
  nice -n "$NICE" cmake --build "$BUILD" -j"$JOBS" --target fuzz_all
  ASAN_OPTIONS=detect_leaks=1 "$BUILD/tests/fuzz/fuzz_seeds" "$BUILD/seeds"
fi
[ "$run" = 1 ] || exit 0
[ -d "$BUILD/seeds" ] || { echo "fuzz.sh: no seeds in $BUILD; run without --no-build first" >&2; exit 2; }

# The longest input worth mutating: policies and checkpoints are fuzzed
# whole; text files are cut to their first 16 KB (plenty of rows).
max_len() {
  case "$1" in
    policy_file) echo 300000 ;;
    checkpoint) echo 200000 ;;
    *) echo 16384 ;;
  esac
}

status=0
for h in "${harnesses[@]}"; do
  corpus="$BUILD/corpus/$h"
  [ "$fresh" = 1 ] && rm -rf "$corpus"
  mkdir -p "$corpus" "$BUILD/artifacts/$h"
  regressions="$ROOT/tests/fuzz/regressions/$h"
  echo "fuzz.sh: $h (${limit[*]})"
  # The first folder receives the new inputs; seeds and regressions are only read.
  if ! ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=0" UBSAN_OPTIONS=print_stacktrace=1 \
       nice -n "$NICE" "$BUILD/tests/fuzz/fuzz_$h" "${limit[@]}" -max_len="$(max_len "$h")" -timeout=10 \
       -rss_limit_mb=2048 -malloc_limit_mb=1024 -print_final_stats=1 \
       -artifact_prefix="$BUILD/artifacts/$h/" "$corpus" "$BUILD/seeds/$h" "$regressions" \
       2> "$BUILD/artifacts/$h/log.txt"; then
    status=1
    echo "fuzz.sh: $h: FINDING; the input is in $BUILD/artifacts/$h/, the log:" >&2
    tail -n 60 "$BUILD/artifacts/$h/log.txt" >&2
  else
    grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|^#[0-9]+.*DONE" "$BUILD/artifacts/$h/log.txt" || true
  fi
done
exit $status
