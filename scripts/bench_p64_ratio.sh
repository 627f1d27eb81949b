#!/usr/bin/env bash
# P64 (README, "Benchmarks") side by side: pathfollow's BM_DdpgStep, then the same
# step in PyTorch (scripts/bench_pytorch_p64.py, float32, one thread), in one
# session, and likewise BM_Td3Step and BM_SacStep with their PyTorch peers; prints both and the ratio PyTorch / pathfollow, for wall time and
# for CPU time (CPU time is the fairer figure when other work shares the
# machine's two cores). Last, two one-thread BM_DdpgStep processes at once
# against one alone: how two trainings (seeds in parallel, `pathfollow sweep
# --jobs 2`) share the two cores. The load average is printed first and
# last: on a machine busy with other work the two-process figure says little.
#   usage: scripts/bench_p64_ratio.sh [build dir, default ./build]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${1:-$ROOT/build}
BENCH="$BUILD/pathfollow_bench"
[ -x "$BENCH" ] || { echo "bench_p64_ratio: $BENCH not found; build first" >&2; exit 1; }

echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg) (on $(nproc) cores)"
json=$(mktemp)
trap 'rm -f "$json"' EXIT
# One pair per algorithm: pathfollow's benchmark and its PyTorch peer.
for pair in "BM_DdpgStep ddpg p64 P64" "BM_Td3Step td3 td3 TD3" "BM_SacStep sac sac SAC"; do
  read -r bench algo key label <<<"$pair"
  # The benchmarks' names carry a "/min_time:..." suffix.
  "$BENCH" --benchmark_filter="^${bench}(/|\$)" --benchmark_repetitions=3 \
    --benchmark_report_aggregates_only=true --benchmark_format=json > "$json"
  read -r ours_wall ours_cpu < <(/usr/bin/python3 - "$json" "$bench" <<'PY'
import json, sys
runs = json.load(open(sys.argv[1]))["benchmarks"]
med = next(r for r in runs if r.get("aggregate_name") == "median" and r["run_name"].split("/")[0] == sys.argv[2])
scale = {"ms": 1.0, "us": 1e-3, "ns": 1e-6}[med["time_unit"]]
print(med["real_time"] * scale, med["cpu_time"] * scale)
PY
  )
  # The PyTorch run only: without the OpenBLAS overrides of this environment,
  # and one thread in OpenBLAS too (torch.set_num_threads does not limit it).
  torch_out=$(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE OPENBLAS_NUM_THREADS=1 /usr/bin/python3 "$ROOT/scripts/bench_pytorch_p64.py" \
    --algorithm "$algo")
  echo "$torch_out"
  torch_wall=$(awk -v k="pytorch_${key}_ms_per_step" '$1 == k {print $2}' <<<"$torch_out")
  torch_cpu=$(awk -v k="pytorch_${key}_cpu_ms_per_step" '$1 == k {print $2}' <<<"$torch_out")
  awk -v l="$label" -v ow="$ours_wall" -v oc="$ours_cpu" -v tw="$torch_wall" -v tc="$torch_cpu" 'BEGIN {
    printf "%s pathfollow: %.4f ms/step wall, %.4f ms/step cpu\n", l, ow, oc
    printf "%s pytorch:    %.4f ms/step wall, %.4f ms/step cpu\n", l, tw, tc
    printf "%s ratio (pytorch / pathfollow): %.2fx wall, %.2fx cpu\n", l, tw / ow, tc / oc
  }'
done

# Two independent one-thread processes at once, their summed steps per
# second against one process alone (docs/algorithms.md, "Two cores"). On a
# machine whose two cores are really two, this is about 2.
pair_a="$json.a" pair_b="$json.b"
one_thread_step() {
  "$BENCH" --benchmark_filter='^BM_DdpgStep/' --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
    --benchmark_format=json > "$1"
}
one_thread_step "$json"
one_thread_step "$pair_a" &
one_thread_step "$pair_b"
wait
/usr/bin/python3 - "$json" "$pair_a" "$pair_b" <<'PY'
import json, sys
def median_ms(f):
    runs = json.load(open(f))["benchmarks"]
    return next(r for r in runs if r.get("aggregate_name") == "median")["real_time"]
alone, a, b = (median_ms(f) for f in sys.argv[1:])
print(f"P64 one process alone: {alone:.4f} ms/step; two at once: {a:.4f} and {b:.4f} ms/step wall")
print(f"P64 throughput of two independent processes / one: {(1 / a + 1 / b) * alone:.2f}x")
PY
rm -f "$pair_a" "$pair_b"
echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
