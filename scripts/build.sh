#!/usr/bin/env bash
# Installs dependencies (Debian packages) if missing, then configures and
# builds pathfollow in ./build (Release). Used by test.sh and run_main.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
