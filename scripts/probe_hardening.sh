#!/usr/bin/env bash
# Re-probes, as a hostile user would, every class of bad input and misuse
# that docs/reliability.md says pathfollow refuses: each probe must end with
# a non-zero exit status and exactly one line on stderr naming the problem
# (and the file, line or key where there is one), and must not change what
# it must not change. ctest runs it (probe_hardening); by hand:
#
#   scripts/probe_hardening.sh [PATH/TO/pathfollow]      (default build/pathfollow)
#
# Prints one line per probe ("ok" or "FAIL") and exits 1 if any failed.
set -uo pipefail
cd "$(dirname "$0")/.."
BIN="$(realpath "${1:-build/pathfollow}")"
PY=/usr/bin/python3
W="$(mktemp -d)"
bg_pid=""
cleanup() {
  [ -n "$bg_pid" ] && kill "$bg_pid" 2>/dev/null && wait "$bg_pid" 2>/dev/null
  rm -rf "$W"
}
trap cleanup EXIT
cd "$W"
probes=0
fails=0

report() {  # NAME OK(0/1) DETAIL
  probes=$((probes + 1))
  if [ "$2" = 0 ]; then echo "ok   $1: $3"; else echo "FAIL $1: $3"; fails=$((fails + 1)); fi
}

# expect_error NAME NEEDLE CMD...: non-zero exit, one line on stderr that
# starts with "pathfollow: " and contains NEEDLE.
expect_error() {
  local name="$1" needle="$2"
  shift 2
  local err st lines
  err="$("$@" 2>&1 >/dev/null)"
  st=$?
  lines=$(printf '%s' "$err" | grep -c '')
  if [ $st -ne 0 ] && [ "$lines" = 1 ] && [[ "$err" == "pathfollow: "* ]] && [[ "$err" == *"$needle"* ]]; then
    report "$name" 0 "exit $st: $err"
  else
    report "$name" 1 "exit $st, $lines lines, wanted '$needle': $err"
  fi
}

# A folder's files and their bytes, except the lock file.
snapshot() { (cd "$1" && find . -type f ! -name .lock -print0 | sort -z | xargs -0 sha256sum); }

# Tiny training runs: short paths, small networks, one validation track.
TINY=(--set path.length=40 --set train.epochs=1 --set train.episodes_per_epoch=3
      --set train.initial_explore_episodes=1 --set train.validate_every=1 --set train.validation_tracks=1
      --set ddpg.hidden=8 --set ddpg.batch_size=8 --set ddpg.learning_starts=16 --set ddpg.replay_capacity=200
      --set eval.tracks=1)

# ---- paths -----------------------------------------------------------------
printf 'x,y,v_ref\n0,0,5\n1e300,0,5\n' > coord.csv
expect_error "path: coordinate 1e300" "coord.csv:3" "$BIN" eval --controller stanley --path coord.csv --out e1 --quiet
printf 'x,y,v_ref\n0,0,1e-300\n10,0,1e-300\n' > slow.csv
expect_error "path: v_ref 1e-300" "slow.csv:2" "$BIN" eval --controller stanley --path slow.csv --out e2 --quiet
printf 'x,y,v_ref\n0,0,5e-324\n10,0,5e-324\n' > zero.csv
expect_error "path: v_ref 5e-324 (interpolates to 0)" "zero.csv:2" "$BIN" eval --controller stanley --path zero.csv --out e3 --quiet
printf 'x,y,v_ref\n0,0,1e6\n10,0,1e6\n' > fast.csv
expect_error "path: v_ref 1e6 m/s" "fast.csv:2" "$BIN" eval --controller stanley --path fast.csv --out e4 --quiet

# ---- OpenDRIVE maps (path import) -------------------------------------------
LANES='<lanes><laneSection s="0"><right><lane id="-1" type="driving"><width sOffset="0" a="3" b="0" c="0" d="0"/></lane></right></laneSection></lanes>'
printf '<OpenDRIVE>\n<road id="1"><planView>\n<geometry s="0" x="0" y="0" hdg="0" length="10"><arc/></geometry>\n</planView>%s</road></OpenDRIVE>\n' "$LANES" > arc.xodr
expect_error "xodr: arc without curvature" 'arc.xodr:3: <arc>: attribute "curvature" is missing' "$BIN" path import arc.xodr --out arc.csv
printf '<OpenDRIVE>\n<road id="1"><planView>\n<geometry s="0" x="0" y="0" hdg="0" length="100"><poly3 a="0" b="1e300" c="0" d="1e308"/></geometry>\n</planView>%s</road></OpenDRIVE>\n' "$LANES" > poly.xodr
expect_error "xodr: poly3 coefficients 1e300" 'poly.xodr:3: <poly3>' "$BIN" path import poly.xodr --out poly.csv
printf '<OpenDRIVE>\n<road id="1"><planView>\n<geometry s="0" x="0" y="0" hdg="0" length="5e-324"><line/></geometry>\n</planView>%s</road></OpenDRIVE>\n' "$LANES" > tiny.xodr
expect_error "xodr: geometry 5e-324 m long" 'tiny.xodr:3: <geometry>' "$BIN" path import tiny.xodr --out tiny.csv
printf '<OpenDRIVE>\n<road id="1"><planView>\n<geometry s="0" x="0" y="0" hdg="0" length="50"><line/></geometry>\n' > gap.xodr
printf '<geometry s="50" x="500" y="0" hdg="0" length="50"><line/></geometry>\n</planView>%s</road></OpenDRIVE>\n' "$LANES" >> gap.xodr
expect_error "xodr: a gap in the plan view" 'gap.xodr:4: <geometry>: starts 450 m' "$BIN" path import gap.xodr --out gap.csv
printf '<OpenDRIVE><road id="1">\n<planView>\n</OpenDRIVE>\n' > cut.xodr
expect_error "xodr: malformed XML" 'cut.xodr:2: malformed XML' "$BIN" path import cut.xodr --out cut.csv

# ---- settings --------------------------------------------------------------
expect_error "--set vehicle.dt=1e-300" "vehicle.dt" "$BIN" config --set vehicle.dt=1e-300
expect_error "--set path.waypoint_spacing=1e-9" "path.waypoint_spacing" "$BIN" config --set path.waypoint_spacing=1e-9
printf '[vehicle]\n\ndt = 1e-300\n' > dt.toml
expect_error "config file: dt = 1e-300 (FILE:LINE)" "dt.toml:3" "$BIN" config --config dt.toml
expect_error "--first-seed 2^64-1" "first-seed" "$BIN" eval --controller stanley --first-seed 18446744073709551615 --out e5 --quiet
expect_error "eval.first_seed wraps" "eval.first_seed" "$BIN" eval --controller stanley --set eval.tracks=2 --set eval.first_seed=18446744073709551615 --out e6 --quiet
if [ -w /dev/full ]; then
  expect_error "config > /dev/full" "" sh -c "\"$BIN\" config > /dev/full"
fi

# ---- a finished tiny run: its policy and checkpoint -------------------------
"$BIN" train --out run "${TINY[@]}" --quiet > /dev/null 2> train.log || { cat train.log; report "tiny training run" 1 "failed"; }
cp run/checkpoint.safetensors good.bin

# ---- policy files ----------------------------------------------------------
# edit_policy OUT PYTHON: applies PYTHON to the header h (dict) and data d (bytearray).
edit_policy() {
  "$PY" - run/policy.safetensors "$1" "$2" <<'EOF'
import json, struct, sys
b = open(sys.argv[1], "rb").read()
n = struct.unpack("<Q", b[:8])[0]
h = json.loads(b[8:8 + n]); d = bytearray(b[8 + n:])
s = json.loads(h["__metadata__"]["settings"])
raw = None
exec(sys.argv[3])
h["__metadata__"]["settings"] = json.dumps(s)
hb = (raw if raw is not None else json.dumps(h)).encode()
open(sys.argv[2], "wb").write(struct.pack("<Q", len(hb)) + hb + bytes(d))
EOF
}
edit_policy hidden_1e300.st 's["actor"]["hidden"] = 1e300'
expect_error "policy: hidden 1e300" "hidden" "$BIN" eval --policy hidden_1e300.st --out e7 --quiet
edit_policy hidden_frac.st 's["actor"]["hidden"] = 8.5'
expect_error "policy: hidden 8.5" "hidden" "$BIN" eval --policy hidden_frac.st --out e8 --quiet
edit_policy scale0.st 'k = [k for k in s["obs_scaling"] if isinstance(s["obs_scaling"][k], (int, float))][0]; s["obs_scaling"][k] = 0'
expect_error "policy: observation scaling 0" "scaling" "$BIN" eval --policy scale0.st --out e9 --quiet
edit_policy scaleneg.st 'k = [k for k in s["obs_scaling"] if isinstance(s["obs_scaling"][k], (int, float))][0]; s["obs_scaling"][k] = -1'
expect_error "policy: observation scaling -1" "scaling" "$BIN" eval --policy scaleneg.st --out e10 --quiet
edit_policy overlap.st 't = [k for k in h if k != "__metadata__"]; h[t[1]]["data_offsets"] = [h[t[0]]["data_offsets"][0], h[t[0]]["data_offsets"][0] + h[t[1]]["data_offsets"][1] - h[t[1]]["data_offsets"][0]]'
expect_error "policy: overlapping tensor offsets" "overlap" "$BIN" eval --policy overlap.st --out e11 --quiet
edit_policy dupkey.st 'j = json.dumps(h); raw = j[:-1] + ", \"__metadata__\": {}}"'
expect_error "policy: duplicate JSON key" "__metadata__" "$BIN" eval --policy dupkey.st --out e12 --quiet
edit_policy nan.st 'd[0:4] = struct.pack("<f", float("nan"))'
expect_error "policy: NaN weight" "finite" "$BIN" eval --policy nan.st --out e13 --quiet

# ---- checkpoints -----------------------------------------------------------
# Each damage must be refused and leave the run folder as it was.
expect_refused() {  # NAME NEEDLE
  local before after
  before="$(snapshot run)"
  expect_error "$1" "$2" "$BIN" train --resume run --quiet --no-eval
  after="$(snapshot run)"
  [ "$before" = "$after" ] || report "$1: folder unchanged" 1 "the run folder changed"
}
size=$(stat -c %s good.bin)
for k in 1 2 3 4 5 6 7 8 9 10; do
  "$PY" -c "import random,sys; random.seed($k); b=bytearray(open('good.bin','rb').read()); i=random.randrange(len(b)); b[i]^=1<<random.randrange(8); open('run/checkpoint.safetensors','wb').write(b)"
  expect_refused "checkpoint: bit flip $k" "checkpoint.safetensors"
done
head -c $((size / 2)) good.bin > run/checkpoint.safetensors
expect_refused "checkpoint: truncated to half" "checkpoint.safetensors"
: > run/checkpoint.safetensors
expect_refused "checkpoint: empty" "checkpoint.safetensors"
# Damage behind a valid checksum (the layout of docs/reliability.md):
# PYTHON edits the header text t (str) or the data d (bytearray; at(NAME)
# and end(NAME) are a tensor's byte range in d), then the checksum is
# written again.
recrc() {
  "$PY" - "$1" <<'EOF'
import json, re, struct, sys, zlib
b = open("good.bin", "rb").read()
n = struct.unpack("<Q", b[:8])[0]
t = b[8:8 + n].decode(); d = bytearray(b[8 + n:]); h = json.loads(t)
meta = h["__metadata__"]
assert (meta["format"], meta["version"]) == ("pathfollow-checkpoint", "4"), "checkpoint format changed: update probe_hardening.sh"
at = lambda name: h[name]["data_offsets"][0]
end = lambda name: h[name]["data_offsets"][1]
exec(sys.argv[1])
hb = t.encode(); b = bytearray(struct.pack("<Q", len(hb)) + hb + d)
m = re.search(rb'"checksum":"([0-9a-f]{8})"', b)
b[m.start(1):m.end(1)] = b"%08x" % zlib.crc32(bytes(b[:m.start(1)]) + b"00000000" + bytes(b[m.end(1):]))
open("run/checkpoint.safetensors", "wb").write(b)
EOF
}
recrc 'd[at("run/next_episode"):end("run/next_episode")] = struct.pack("<q", 1000)'
expect_refused "checkpoint: next_episode past the schedule" "schedule"
# progress_rows declared 2^32 bytes long.
recrc 't = re.sub(r"(\"run/progress_rows\":\{\"dtype\":\"U8\",\"shape\":\[)[0-9]+", r"\g<1>4294967296", t)'
expect_refused "checkpoint: string length 2^32" "progress_rows"
# The last weight of the best policy (a policy file inside the checkpoint)
# made NaN: the checkpoint is intact, but that is not a policy.
recrc 'd[end("run/best_policy") - 4:end("run/best_policy")] = struct.pack("<f", float("nan"))'
rm -f run/policy*.safetensors
expect_refused "checkpoint: damaged best policy" "best_policy"
[ ! -e run/policy.safetensors ] && report "checkpoint: damaged best policy is not written out" 0 "no policy.safetensors" \
  || report "checkpoint: damaged best policy is not written out" 1 "policy.safetensors written"
cp good.bin run/checkpoint.safetensors
cp run/config.toml config.bak
: > run/config.toml
expect_refused "run: 0-byte config.toml" "config.toml"
cp config.bak run/config.toml

# ---- stale temporary files -------------------------------------------------
"$BIN" train --out stale "${TINY[@]}" --set train.episodes_per_epoch=4 --stop-after 1 --quiet >/dev/null 2>&1
echo junk > stale/progress.csv.tmp.999999999
"$BIN" train --resume stale --quiet --no-eval >/dev/null 2>&1
[ ! -e stale/progress.csv.tmp.999999999 ] && report "stale *.tmp.PID removed on resume" 0 "removed" \
  || report "stale *.tmp.PID removed on resume" 1 "still there"

# ---- one writer per run folder ---------------------------------------------
# wait_for FILE: up to 60 s.
wait_for() { for _ in $(seq 600); do [ -s "$1" ] && return 0; sleep 0.1; done; return 1; }
"$BIN" train --out busy --set train.epochs=1 --set train.episodes_per_epoch=100000 --quiet >/dev/null 2>&1 &
bg_pid=$!
wait_for busy/.lock
expect_error "second train --out on a training run" "in use by process $bg_pid" "$BIN" train --out busy --quiet
expect_error "train --resume on a training run" "in use by process $bg_pid" "$BIN" train --resume busy --quiet
kill "$bg_pid"; wait "$bg_pid" 2>/dev/null; bg_pid=""
# The final evaluation writes RUN/eval: it too holds the lock. Many test
# tracks make it last long enough to probe.
"$BIN" train --out evalrun "${TINY[@]}" --set eval.tracks=3000 --quiet >/dev/null 2>&1 &
bg_pid=$!
if wait_for evalrun/policy.safetensors && kill -0 "$bg_pid" 2>/dev/null; then
  expect_error "train --resume during the final evaluation" "in use by process $bg_pid" \
    "$BIN" train --resume evalrun --quiet --no-eval
else
  report "train --resume during the final evaluation" 1 "the run ended before it could be probed"
fi
kill "$bg_pid" 2>/dev/null; wait "$bg_pid" 2>/dev/null; bg_pid=""

echo "probe_hardening: $((probes - fails)) of $probes probes passed"
[ "$fails" = 0 ]
