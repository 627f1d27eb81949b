#!/usr/bin/env bash
# The golden tests (pathfollow_golden_tests: the shipped models' results, the
# falsified tracks) in trees built for the ISA levels a user may build besides
# the default x86-64-v3: x86-64-v2 (CPUs without AVX2) and native (this CPU's
# own, e.g. AVX-512). Each tree's goldens must pass: exactly where its
# arithmetic equals the shipped results' (the fingerprint, common/arithmetic.h),
# with the stated tolerances elsewhere (docs/arithmetic.md). The trees build
# only the library and that test binary, in BUILD/isa/LEVEL.
#   usage: tests/isa/check_isa_levels.sh BUILD_DIR SOURCE_DIR [LEVEL...]
set -euo pipefail
build=$1 src=$2
shift 2
levels=("$@")
[ ${#levels[@]} -gt 0 ] || levels=(x86-64-v2 native)
jobs=$(nproc)
mkdir -p "$build/isa"
status=0
for level in "${levels[@]}"; do
  tree="$build/isa/$level"
  echo "== $level: configuring and building $tree"
  cmake -S "$src" -B "$tree" -DCMAKE_BUILD_TYPE=Release -DPATHFOLLOW_ISA="$level" \
    -DPATHFOLLOW_BUILD_PYTHON=OFF -DPATHFOLLOW_BUILD_BENCH=OFF -DPATHFOLLOW_TEST_ISA_LEVELS=OFF >"$tree.configure.log" 2>&1 \
    || { cat "$tree.configure.log"; exit 1; }
  cmake --build "$tree" --target pathfollow_golden_tests pathfollow -j"$jobs" >"$tree.build.log" 2>&1 \
    || { tail -50 "$tree.build.log"; exit 1; }
  "$tree/pathfollow" --version | sed "s/^/== $level: /"
  echo "== $level: $("$tree/pathfollow_golden_tests" --gtest_list_tests | grep -c '^  ') golden tests"
  if ! (cd "$tree" && ./pathfollow_golden_tests --gtest_brief=1); then
    echo "== $level: golden tests FAILED"
    status=1
  fi
  # The shipped policy as a user runs it: the same numbers as committed where
  # the fingerprint is the same, a note on stderr where it is not.
  out="$tree/shipped_eval"
  rm -rf "$out"
  "$tree/pathfollow" eval --policy "$src/models/default/policy.safetensors" --out "$out" --quiet 2>"$out.stderr" \
    || { cat "$out.stderr"; status=1; continue; }
  if ! /usr/bin/python3 - "$out/results.json" "$src/models/default/eval/results.json" "$out.stderr" "$level" <<'PY'
import json, sys
got, want = (json.load(open(f)) for f in sys.argv[1:3])
note = "other arithmetic" in open(sys.argv[3]).read()
same = got["arithmetic"]["fingerprint"] == want.get("arithmetic", {}).get("fingerprint")
keys = ["avg_cte", "max_cte", "avg_abs_dv", "max_abs_dv", "completion_pct"]
diff = max(abs(g[k] - w[k]) for g, w in zip(got["tracks"], want["tracks"]) for k in keys)
ends = sum(g["end_reason"] != w["end_reason"] for g, w in zip(got["tracks"], want["tracks"]))
a = got["average"]
print(f"== {sys.argv[4]}: eval of models/default: avg cte {a['avg_cte']:.4f}, max cte {a['max_cte']:.4f}, "
      f"avg |dv| {a['avg_abs_dv']:.4f}; largest per-track difference from the committed results {diff:.3g}, "
      f"{ends} tracks ended otherwise; fingerprint {'the same' if same else 'another'}")
if same and diff > 1e-6:
    sys.exit(f"== {sys.argv[4]}: FAILED: same fingerprint, other numbers")
if not same and not note:
    sys.exit(f"== {sys.argv[4]}: FAILED: other fingerprint, but eval gave no note")
PY
  then
    status=1
  fi
done
exit $status
