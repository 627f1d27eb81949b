#!/usr/bin/env bash
# Builds the controller tuning tool (scripts/tune_controllers.cc) and runs it
# with the given arguments, e.g.
#   scripts/tune_controllers.sh eval stanley --seeds 0 50
#   scripts/tune_controllers.sh tune stanley --free k,k_soft,preview_time
#   scripts/tune_controllers.sh test mpc
# The tool is compiled straight from the sources it needs (vehicle, path,
# env, controllers, evaluation harness), not from the whole library, so it
# builds while unrelated parts of the tree are being edited. It is rebuilt
# when any of those sources is newer than it. OUT (default: build/) is where
# the binary goes.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${OUT:-$ROOT/build}"
mkdir -p "$OUT"
TOOL="$OUT/tune_controllers"
SOURCES=("$ROOT/scripts/tune_controllers.cc" "$ROOT"/src/common/*.cc "$ROOT"/src/sim/vehicle.cc
         "$ROOT"/src/track/path.cc "$ROOT"/src/env/env.cc "$ROOT"/src/eval/evaluate.cc)
for f in "$ROOT"/src/control/*.cc; do
  case "$f" in *_test.cc) ;; *) SOURCES+=("$f") ;; esac
done
stale=0
[ -x "$TOOL" ] || stale=1
for f in "${SOURCES[@]}" "$ROOT"/src/{common,sim,track,env,eval,control}/*.h; do
  [ "$f" -nt "$TOOL" ] && stale=1
done
if [ "$stale" -eq 1 ]; then
  g++ -std=c++17 -O3 -march=native -DEIGEN_NO_DEBUG -I"$ROOT/src" -I/usr/include/eigen3 \
      "${SOURCES[@]}" -pthread -o "$TOOL"
fi
exec "$TOOL" "$@"
