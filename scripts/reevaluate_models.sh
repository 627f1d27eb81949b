#!/usr/bin/env bash
# Re-evaluates the shipped models' committed results with this build
# (build/pathfollow), by the commands in each folder's command.txt: after a
# change that alters numbers on purpose (e.g. a new default ISA level,
# docs/arithmetic.md). models/default's eval/ is what its training writes and
# scripts/run_main.sh reproduces it whole; here it is re-evaluated only if
# asked (--default). Each evaluation runs in runs/reevaluate/ and only its
# results files (results.json/.md/.csv, config.toml) are copied.
#   usage: scripts/reevaluate_models.sh [--default] [--no-robustness]
set -euo pipefail
cd "$(dirname "$0")/.."
pf=build/pathfollow
with_default=0 robustness=1
for a in "$@"; do
  case $a in
    --default) with_default=1 ;;
    --no-robustness) robustness=0 ;;
    *) echo "reevaluate_models: unknown argument $a" >&2; exit 2 ;;
  esac
done
work=runs/reevaluate
rm -rf "$work"
mkdir -p "$work"

# eval MODEL FOLDER [--set ...]: models/MODEL/FOLDER from a fresh evaluation.
evaluate() {
  local model=$1 folder=$2
  shift 2
  local out="$work/$model-$folder"
  "$pf" eval --policy "models/$model/policy.safetensors" --config "models/$model/config.toml" --quiet \
    --out "$out" "$@"
  for f in results.json results.md results.csv config.toml; do cp "$out/$f" "models/$model/$folder/$f"; done
  echo "reevaluate_models: models/$model/$folder"
}
# compare MODEL: models/MODEL/comparison.{md,json}, every controller and the
# policy (the report builds its table from the json).
compare() {
  local model=$1
  local out="$work/$model-compare"
  "$pf" compare --policy "models/$model/policy.safetensors" --config "models/$model/config.toml" --out "$out" \
    > "$out.txt"
  cp "$out/comparison.md" "$out/comparison.json" "models/$model/"
  echo "reevaluate_models: models/$model/comparison.{md,json}"
}

[ $with_default -eq 0 ] || evaluate default eval
compare default
evaluate extended eval
compare extended
evaluate robust eval
evaluate robust eval_delay --set perturb.action_delay=0.1
evaluate robust eval_realistic --set perturb.action_delay=0.1 --set perturb.pose_noise=0.1 \
  --set perturb.heading_noise=0.01 --set perturb.steer_lag=0.1 --set perturb.wheelbase_scale=1.1
if [ $robustness -eq 1 ]; then
  "$pf" robustness --policy models/default/policy.safetensors --policy models/robust/policy.safetensors \
    --out models/robust/robustness
  echo "reevaluate_models: models/robust/robustness"
fi
