#!/usr/bin/env bash
# The seed study and the exploration ablation (docs/training.md):
#   - the default config with train.seed = 1 (the default) .. 6 (SEEDS);
#   - the same without the initial uniform-exploration phase
#     (train.initial_explore_episodes = 0), seeds 1, 2, 3 (ABLATION_SEEDS);
# each trained on the full schedule and evaluated on the 10 test tracks, the
# selected policy (eval/) and the last weights (eval_last/), then one table
# per group (`pathfollow summarize`: per run, mean and spread).
# Runs JOBS trainings at a time (default 2, one per core of this machine).
# Interrupted runs are resumed; finished ones are kept.
#
#   scripts/reproduce_paper.sh [OUT_DIR, default runs/paper] [extra train options]
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh --main
out="${1:-runs/paper}"
shift || true
jobs="${JOBS:-2}"
seeds="${SEEDS-1 2 3 4 5 6}"  # SEEDS="" skips the group
ablation_seeds="${ABLATION_SEEDS-1 2 3}"
mkdir -p "$out"

train_one() {  # RUN_DIR [train options]
  local run=$1
  shift
  if [ -f "$run/eval/results.json" ]; then
    echo "reproduce_paper: $run done"
  elif [ -f "$run/checkpoint.safetensors" ]; then
    build/pathfollow train --resume "$run" --quiet
  else
    build/pathfollow train --out "$run" --quiet "$@"
  fi
  if [ ! -f "$run/eval_last/results.json" ]; then
    build/pathfollow eval --policy "$run/policy_last.safetensors" --config "$run/config.toml" --out "$run/eval_last" --quiet
  fi
}

pids=()
launch() {
  train_one "$@" > "$1.log" 2>&1 &
  pids+=($!)
  if [ "${#pids[@]}" -ge "$jobs" ]; then
    wait "${pids[0]}"
    pids=("${pids[@]:1}")
  fi
}
default_runs=() ablation_runs=()
for seed in $seeds; do
  launch "$out/default_s$seed" --set train.seed=$seed "$@"
  default_runs+=("$out/default_s$seed")
done
for seed in $ablation_seeds; do
  launch "$out/no_uniform_s$seed" --set train.seed=$seed --set train.initial_explore_episodes=0 "$@"
  ablation_runs+=("$out/no_uniform_s$seed")
done
for p in "${pids[@]}"; do wait "$p"; done

if [ ${#default_runs[@]} -gt 0 ]; then
  build/pathfollow summarize "${default_runs[@]}" --out "$out/seeds.md"
  build/pathfollow summarize "${default_runs[@]}" --eval eval_last --out "$out/seeds_last.md"
fi
if [ ${#ablation_runs[@]} -gt 0 ]; then
  build/pathfollow summarize "${ablation_runs[@]}" --out "$out/no_uniform.md"
fi
echo "reproduce_paper: tables in $out/seeds.md (selected policies), $out/seeds_last.md (last weights)" \
  "and $out/no_uniform.md"
