#!/usr/bin/env bash
# Runs the README's command-line tour (the sh block under "## The command
# line") line by line in a clone, as a new user would type it, and stops at
# the first line that fails. Optional parts in [brackets] are left out; the
# placeholders get values: FILE -> configs/quick.toml (a one-minute training
# instead of the full schedule), my_path.csv -> a generated path. Unless
# TOUR_FULL_SWEEP=1 (six full trainings), configs/sweeps/seeds.toml is
# replaced by the same study on configs/quick.toml with two seeds, so that
# `sweep status` and `summarize` have a finished sweep to read.
#   scripts/readme_tour.sh [CLONE_DIR]      (default: this clone; needs build/pathfollow)
set -euo pipefail
clone=$(cd "${1:-$(dirname "$0")/..}" && pwd)
cd "$clone"
[ -x build/pathfollow ] || { echo "readme_tour: no build/pathfollow in $clone (build first)"; exit 1; }
block=$(awk '/^## The command line/{f=1} f&&/^```sh/{g=1; next} g&&/^```/{exit} g' README.md)
[ -n "$block" ] || { echo "readme_tour: no sh block under '## The command line' in README.md"; exit 1; }
build/pathfollow path generate --seed 7 --out my_path.csv > /dev/null
quick_sweep=$(mktemp --suffix=.toml)
trap 'rm -f "$quick_sweep" /tmp/readme_tour.$$.out' EXIT
printf 'name = "seeds"\nbase_config = "%s"\nseeds = [1, 2]\n\n[run]\neval_last = true\n' \
  "$clone/configs/quick.toml" > "$quick_sweep"
n=0
while IFS= read -r line; do
  cmd=${line%%#*}                                        # the comment
  cmd=${cmd//\[--config FILE\]/--config configs/quick.toml}
  cmd=$(sed -E 's/\[[^]]*\](\.\.\.)?//g; s/ +/ /g; s/ $//' <<< "$cmd")  # optional parts
  [ -n "${cmd// }" ] || continue
  if [[ ${TOUR_FULL_SWEEP:-0} != 1 ]]; then cmd=${cmd//configs\/sweeps\/seeds.toml/$quick_sweep}; fi
  n=$((n + 1))
  echo "readme_tour: [$n] $cmd"
  start=$(date +%s)
  if ! eval "$cmd" > /tmp/readme_tour.$$.out 2>&1; then
    echo "readme_tour: FAILED: $cmd"; tail -20 /tmp/readme_tour.$$.out; exit 1
  fi
  echo "readme_tour:     ok ($(( $(date +%s) - start )) s): $(tail -1 /tmp/readme_tour.$$.out | cut -c1-110)"
done <<< "$block"
echo "readme_tour: all $n commands of the README's tour ran"
