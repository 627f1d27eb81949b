#!/usr/bin/env bash
# ctest InstallAndBuildDownstream: installs the build into a temporary
# prefix, builds tests/downstream against the installed package with
# find_package(pathfollow), and runs the shipped policy through it: the
# policy-only `deploy` and the full-library `drive` give the same action, and
# `drive` completes test track 1 with the committed average cte.
#   check_install.sh BUILD_DIR SOURCE_DIR [BUILD_TYPE]
set -euo pipefail
build=$1 src=$2 type=${3:-Release}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
[ -x "$work/prefix/bin/pathfollow" ] || { echo "no bin/pathfollow installed"; exit 1; }
"$work/prefix/bin/pathfollow" --version
cmake -S "$src/tests/downstream" -B "$work/build" -DCMAKE_BUILD_TYPE="$type" \
  -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log" || { cat "$work/configure.log"; exit 1; }
nice cmake --build "$work/build" -j2 > "$work/build.log" 2>&1 || { cat "$work/build.log"; exit 1; }
policy="$src/models/default/policy.safetensors"
deploy=$("$work/build/deploy" "$policy")
drive=$("$work/build/drive" "$policy")
echo "deploy: $deploy"
echo "drive:  $(echo "$drive" | tr '\n' ' ')"
[ "$deploy" = "$(echo "$drive" | head -1)" ] || { echo "deploy and drive disagree"; exit 1; }
read -r completed avg_cte < <(echo "$drive" | sed -n 2p)
want=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['tracks'][0]['avg_cte'])" \
       "$src/models/default/eval/results.json")
[ "$completed" = 1 ] || { echo "track 1 not completed"; exit 1; }
# Exact in the build that wrote the shipped results, within 25 % in others
# (the shipped-model test's rule, src/eval/shipped_model_test.cc).
/usr/bin/python3 -c "import sys; g, w = float(sys.argv[1]), float(sys.argv[2]); sys.exit(0 if abs(g - w) <= 0.25 * w else 1)" \
  "$avg_cte" "$want" || { echo "avg cte $avg_cte, committed $want"; exit 1; }
echo "check_install: ok (avg cte $avg_cte m, committed $want m)"
