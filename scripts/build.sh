#!/usr/bin/env bash
# Installs dependencies (Debian packages) if missing, then configures and
# builds pathfollow in ./build (Release). Used by test.sh and run_main.sh.
#
#   scripts/build.sh          every dependency (scripts/install_deps.sh all) and
#                             every target: the command, tests, benchmarks, Python
#   scripts/build.sh --main   only what the `pathfollow` command needs
#                             (install_deps.sh main) and only that command; a
#                             build/ configured before keeps its other targets
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in
  --main)
    ./scripts/install_deps.sh main
    if [ ! -f build/CMakeCache.txt ]; then
      cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPATHFOLLOW_BUILD_TESTS=OFF \
            -DPATHFOLLOW_BUILD_BENCH=OFF -DPATHFOLLOW_BUILD_PYTHON=OFF >/dev/null
    fi
    cmake --build build -j"$(nproc)" --target pathfollow
    ;;
  "")
    ./scripts/install_deps.sh all
    cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPATHFOLLOW_BUILD_TESTS=ON \
          -DPATHFOLLOW_BUILD_BENCH=ON -DPATHFOLLOW_BUILD_PYTHON=ON >/dev/null
    cmake --build build -j"$(nproc)"
    ;;
  *) echo "usage: scripts/build.sh [--main]" >&2; exit 2 ;;
esac
