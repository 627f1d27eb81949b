#!/usr/bin/env bash
# Builds the controller tuning tool (tools/tune_controllers.cc, target
# tune_controllers of the CMake project) and runs it with the given
# arguments, e.g.
#   scripts/tune_controllers.sh eval stanley --seeds 0 50
#   scripts/tune_controllers.sh tune stanley --free k,k_soft,preview_time
#   scripts/tune_controllers.sh test mpc
# BUILD (default: build/) is the CMake build folder.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${BUILD:-$ROOT/build}"
[ -f "$BUILD/CMakeCache.txt" ] || cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$BUILD" --target tune_controllers -j2 > /dev/null
exec "$BUILD/tune_controllers" "$@"
