#!/usr/bin/env bash
# P64 (README, "Benchmarks") side by side: pathfollow's BM_DdpgStep, then the same
# step in PyTorch (scripts/bench_pytorch_p64.py, float32, one thread), in one
# session; prints both and the ratio PyTorch / pathfollow, for wall time and
# for CPU time (CPU time is the fairer figure when other work shares the
# machine's two cores).
#   usage: scripts/bench_p64_ratio.sh [build dir, default ./build]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${1:-$ROOT/build}
BENCH="$BUILD/pathfollow_bench"
[ -x "$BENCH" ] || { echo "bench_p64_ratio: $BENCH not found; build first" >&2; exit 1; }

json=$(mktemp)
trap 'rm -f "$json"' EXIT
"$BENCH" --benchmark_filter='^BM_DdpgStep' --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true --benchmark_format=json > "$json"
read -r ours_wall ours_cpu < <(/usr/bin/python3 - "$json" <<'PY'
import json, sys
runs = json.load(open(sys.argv[1]))["benchmarks"]
med = next(r for r in runs if r.get("aggregate_name") == "median")
scale = {"ms": 1.0, "us": 1e-3, "ns": 1e-6}[med["time_unit"]]
print(med["real_time"] * scale, med["cpu_time"] * scale)
PY
)
# The PyTorch run only: without the OpenBLAS overrides of this environment.
torch_out=$(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /usr/bin/python3 "$ROOT/scripts/bench_pytorch_p64.py")
echo "$torch_out"
torch_wall=$(awk '/^pytorch_p64_ms_per_step/ {print $2}' <<<"$torch_out")
torch_cpu=$(awk '/^pytorch_p64_cpu_ms_per_step/ {print $2}' <<<"$torch_out")
awk -v ow="$ours_wall" -v oc="$ours_cpu" -v tw="$torch_wall" -v tc="$torch_cpu" 'BEGIN {
  printf "P64 pathfollow: %.4f ms/step wall, %.4f ms/step cpu\n", ow, oc
  printf "P64 pytorch:    %.4f ms/step wall, %.4f ms/step cpu\n", tw, tc
  printf "P64 ratio (pytorch / pathfollow): %.2fx wall, %.2fx cpu\n", tw / ow, tc / oc
}'
