#!/usr/bin/env bash
# The speed price of the default build (x86-64-v3) against a native build of
# the same code (-march=native), side by side in one run on this machine
# (README, "Benchmarks"; docs/arithmetic.md): P64 (one DDPG step), ACT (one
# actor forward), ENV (one environment step), the MPC's control step, and
# the wall time of a short training (configs/quick.toml) in each build.
# Then P64 against PyTorch with one thread (torch.set_num_threads(1) and
# OPENBLAS_NUM_THREADS=1), both with its AVX-512 kernels and restricted to
# AVX2 (ATEN_CPU_CAPABILITY=avx2, OPENBLAS_CORETYPE=Haswell) — what
# PyTorch runs on an AVX2-only CPU, next to the default build, which
# computes there exactly what it computes here.
#   usage: scripts/bench_isa_price.sh [default build dir, default ./build] [native build dir, default ./build-native]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DEF=${1:-$ROOT/build}
NAT=${2:-$ROOT/build-native}
if [ ! -x "$NAT/pathfollow_bench" ]; then
  cmake -S "$ROOT" -B "$NAT" -DCMAKE_BUILD_TYPE=Release -DPATHFOLLOW_ISA=native -DPATHFOLLOW_BUILD_PYTHON=OFF \
    -DPATHFOLLOW_BUILD_TESTS=OFF >/dev/null
  cmake --build "$NAT" --target pathfollow_bench pathfollow -j"$(nproc)" >/dev/null
fi
echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg) (on $(nproc) cores)"
for b in "$DEF" "$NAT"; do echo "$b: $("$b/pathfollow" --version | sed -n 2p)"; done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
filter='^BM_(DdpgStep|PolicyAct|EnvStep|MpcStep)(/|$)'
# Alternating repetitions of the two builds, medians of 3 each.
for rep in 1 2 3; do
  for b in def nat; do
    dir=$DEF
    [ $b = nat ] && dir=$NAT
    "$dir/pathfollow_bench" --benchmark_filter="$filter" --benchmark_format=json > "$tmp/$b.$rep.json" 2>/dev/null
  done
done
/usr/bin/python3 - "$tmp" <<'PY'
import glob, json, statistics, sys
def load(build):
    out = {}
    for f in sorted(glob.glob(f"{sys.argv[1]}/{build}.*.json")):
        for r in json.load(open(f))["benchmarks"]:
            scale = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9}[r["time_unit"]]
            out.setdefault(r["run_name"].split("/")[0], []).append(r["real_time"] * scale)
    return {k: statistics.median(v) for k, v in out.items()}
d, n = load("def"), load("nat")
units = {"BM_DdpgStep": ("ms", 1e3), "BM_PolicyAct": ("us", 1e6), "BM_EnvStep": ("ns", 1e9), "BM_MpcStep": ("us", 1e6)}
print(f"{'benchmark':<14} {'x86-64-v3':>12} {'native':>12}  default / native")
for k, (u, s) in units.items():
    print(f"{k:<14} {d[k]*s:>9.3f} {u:<2} {n[k]*s:>9.3f} {u:<2}  {d[k]/n[k]:.2f}x")
with open(f"{sys.argv[1]}/p64_ms", "w") as f:
    f.write(f"{d['BM_DdpgStep']*1e3} {n['BM_DdpgStep']*1e3}\n")
PY
# Training wall time: the quick config, one after the other.
for b in "$DEF" "$NAT"; do
  start=$(date +%s.%N)
  "$b/pathfollow" train --config "$ROOT/configs/quick.toml" --out "$tmp/train-$(basename "$b")" --quiet >/dev/null 2>&1
  end=$(date +%s.%N)
  echo "training configs/quick.toml with $(basename "$b"): $(awk -v s="$start" -v e="$end" 'BEGIN {printf "%.1f", e - s}') s wall"
done
read -r def_ms nat_ms < "$tmp/p64_ms"
for mode in avx512 avx2; do
  if [ $mode = avx2 ]; then
    extra=(ATEN_CPU_CAPABILITY=avx2 OPENBLAS_CORETYPE=Haswell)
  else
    extra=()
  fi
  ms=$(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE OPENBLAS_NUM_THREADS=1 "${extra[@]}" \
    /usr/bin/python3 "$ROOT/scripts/bench_pytorch_p64.py" --algorithm ddpg | awk '$1 == "pytorch_p64_ms_per_step" {print $2}')
  awk -v m="$mode" -v t="$ms" -v d="$def_ms" -v n="$nat_ms" 'BEGIN {
    printf "P64 PyTorch one thread (%s kernels): %.3f ms; x86-64-v3 %.3f ms: %.2fx; native %.3f ms: %.2fx\n", m, t, d, t / d, n, t / n }'
done
echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
