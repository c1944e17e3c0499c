#!/usr/bin/env bash
# Installs the Python package the way a user would, into a new virtual environment outside the
# source tree, and runs scripts/python_smoke.py there from a temporary folder (so nothing of the
# source tree is on sys.path). The argument is what `pip install` takes: a built wheel
# (target/wheels/cotransport-*.whl, from `bash scripts/setup-python.sh --wheel`) or the package's
# source folder (crates/cotransport-py: pip builds it with maturin, reusing target/). numpy comes
# from PyPI. The environment is removed afterwards.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ $# -ne 1 ]; then
    echo "usage: $0 WHEEL|SOURCE_FOLDER" >&2
    exit 2
fi
WHAT=$(realpath "$1")
SMOKE=$PWD/scripts/python_smoke.py
PY=${PYTHON:-python3}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

"$PY" -m venv "$TMP/venv"
"$TMP/venv/bin/python" -m pip install --quiet --disable-pip-version-check "$WHAT"
(cd "$TMP" && "$TMP/venv/bin/python" "$SMOKE")
