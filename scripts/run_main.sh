#!/usr/bin/env bash
# The README's main job: set-up and build, train the full schedule with the
# default config (10 epochs x 500 episodes), evaluate the policy on the 10
# test tracks, compare it with the classical controllers on the same tracks,
# and write the report.
#
#   scripts/run_main.sh [RUN_DIR] [extra `pathfollow train` options]
#   RUN_DIR defaults to runs/default. An interrupted run is resumed.
#   e.g. scripts/run_main.sh runs/quick --config configs/quick.toml
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh --main
run="${1:-runs/default}"
shift || true
if [ -f "$run/policy.safetensors" ]; then
  echo "run_main: $run is already trained; re-evaluating"
  build/pathfollow eval --policy "$run/policy.safetensors" --config "$run/config.toml" --out "$run/eval" --quiet
elif [ -f "$run/checkpoint.safetensors" ]; then
  echo "run_main: resuming $run"
  build/pathfollow train --resume "$run"
else
  start=$SECONDS
  build/pathfollow train --out "$run" "$@"
  echo "run_main: training and evaluation took $((SECONDS - start)) s"
fi
build/pathfollow compare --policy "$run/policy.safetensors" --config "$run/config.toml" --out "$run/compare"
build/pathfollow report "$run"
echo "run_main: open $run/report.html"
