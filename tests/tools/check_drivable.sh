#!/usr/bin/env bash
# tools/drivable on test track 8 (seed 1e12 + 7): under the "autoware"
# actuator no command sequence of its grid gets past 5 % of the path (the
# MPC told that actuator leaves the road there too, docs/controllers.md);
# in the paper's world the same search drives on past 10 %. Bad input is
# one line on stderr and exit status 1.
#   check_drivable.sh PATH/TO/drivable
set -euo pipefail
drivable=$1
fail() { echo "check_drivable: $*" >&2; exit 1; }
farthest() { awk -F'|' '$2 ~ /^ *1000000000007 *$/ {gsub(/ /, "", $4); print $4}'; }

aw=$("$drivable" --depth 6 --set perturb.action_delay=0.2 --set perturb.steer_lag=0.27 --set perturb.accel_lag=0.1 \
  1000000000007 | farthest)
[ -n "$aw" ] || fail "no row for the track under autoware"
awk -v p="$aw" 'BEGIN { exit !(p < 5) }' || fail "under autoware the search got to $aw % (expected < 5)"

paper=$("$drivable" --depth 6 1000000000007 | farthest)
[ -n "$paper" ] || fail "no row for the track in the paper's world"
awk -v p="$paper" 'BEGIN { exit !(p > 10) }' || fail "in the paper's world the search got to $paper % (expected > 10)"

for bad in "--depth 0 1" "--set nope 1" "x"; do
  # shellcheck disable=SC2086
  if err=$("$drivable" $bad 2>&1 >/dev/null); then fail "'$bad' was accepted"; fi
  [ "$(printf '%s\n' "$err" | wc -l)" -eq 1 ] || fail "'$bad': expected one line, got: $err"
  case $err in drivable:*) ;; *) fail "'$bad': $err" ;; esac
done
echo "check_drivable: autoware $aw %, paper's world $paper %"
