#!/usr/bin/env bash
# Installs the Python package the standard way, offline, into a fresh virtual
# environment that sees Debian's numpy (docs/python.md, "Install"), and checks
# that it imports and evaluates the shipped policy. Not part of ctest: it
# builds the core once more (in build-pip/; about 2.5 minutes here with ccache).
set -euo pipefail
cd "$(dirname "$0")/.."
venv="$(mktemp -d)/venv"
trap 'rm -rf "$(dirname "$venv")"' EXIT
/usr/bin/python3 -m venv --system-site-packages "$venv"
"$venv/bin/pip" install --no-build-isolation --no-index .
cd /   # the installed package, not the clone's
"$venv/bin/python" - "$OLDPWD/models/default/policy.safetensors" <<'PY'
import sys
import pathfollow
result = pathfollow.evaluate(pathfollow.load_policy(sys.argv[1]), tracks=10)
print(pathfollow.__file__, result)
assert result.completed == 10, result
PY
echo "test_pip_install: OK"
