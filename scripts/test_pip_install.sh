#!/usr/bin/env bash
# Installs the Python package the standard way, offline, into a fresh virtual
# environment that sees Debian's numpy (docs/python.md, "Install"), and checks
# that it imports, shows the build's progress, ships the policies (loaded by
# name from outside the clone) and has the `pathfollow` command. Not part of
# ctest: it builds the core once more (in build-pip/; 13 minutes here on two
# cores, 2.5 with ccache), or, with PATHFOLLOW_BUILD_DIR=build, only relinks in a
# configured build folder.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp="$(mktemp -d)"
venv="$tmp/venv"
trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 -m venv --system-site-packages "$venv"
PATHFOLLOW_BUILD_PROGRESS="$tmp/progress.log" "$venv/bin/pip" install --no-build-isolation --no-index .
grep -q '^pathfollow build: \[ *[0-9]*%\]' "$tmp/progress.log" || { echo "no build progress shown"; exit 1; }
cd /   # the installed package, not the clone's
"$venv/bin/python" - <<'PY'
import pathfollow
assert "site-packages" in pathfollow.__file__, pathfollow.__file__
assert pathfollow.shipped_models() == ["adaptive_mpc", "default", "extended", "robust"], pathfollow.shipped_models()
result = pathfollow.evaluate(pathfollow.load_policy("default"), tracks=10)
print(pathfollow.__file__, result)
assert result.completed == 10, result
PY
version="$("$venv/bin/pathfollow" --version)"
grep -q '^pathfollow ' <<<"$version"
table="$("$venv/bin/python" -m pathfollow eval --controller stanley --tracks 1 --out "$tmp/eval")"
grep -q 'Performance of `stanley`' <<<"$table"
test -f "$tmp/eval/results.json"
if "$venv/bin/pathfollow" evl 2>"$tmp/err"; then exit 1; fi
grep -q "unknown command 'evl'" "$tmp/err"
echo "test_pip_install: OK"
