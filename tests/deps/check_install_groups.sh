#!/usr/bin/env bash
# The main job's dependencies stay small: `install_deps.sh main` (what
# scripts/run_main.sh installs) lists none of the test suite's heavy packages,
# and `all` (what scripts/test.sh installs) holds every group.
set -euo pipefail
deps="$1/scripts/install_deps.sh"
main=$("$deps" --list main)
all=$("$deps" --list all)
fail=0
for heavy in chromium slurm-wlm munge clang python3-torch googletest libbenchmark-dev ffmpeg; do
  if grep -qx "$heavy" <<<"$main"; then echo "main lists $heavy"; fail=1; fi
  grep -qx "$heavy" <<<"$all" || { echo "all lacks $heavy"; fail=1; }
done
for g in main python render test; do
  while read -r p; do
    grep -qx "$p" <<<"$all" || { echo "all lacks $p of $g"; fail=1; }
  done < <("$deps" --list "$g")
done
# Every package is explained in the script's header.
while read -r p; do
  grep -q "^#.*\b$p\b" "$deps" || { echo "$p is not explained in install_deps.sh's header"; fail=1; }
done <<<"$all"
if "$deps" --list nonsense 2>/dev/null; then echo "an unknown group was accepted"; fail=1; fi
for s in run_main.sh reproduce_paper.sh; do
  grep -q 'scripts/build.sh --main' "$1/scripts/$s" || { echo "$s does not build with --main"; fail=1; }
done
[ $fail -eq 0 ] && echo "install groups: ok"
exit $fail
