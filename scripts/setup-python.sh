#!/usr/bin/env bash
# Builds the Python package `cotransport` (crates/cotransport-py) into a virtual environment:
# third_party/python/venv (git-ignored), with the pinned maturin, numpy, scipy, pytest,
# hypothesis, matplotlib, dask and distributed (the sweeps' cluster path and its LocalCluster
# test) of crates/cotransport-py/requirements-dev.txt from PyPI, then `maturin develop` with the
# cargo profile $COTRANSPORT_PY_PROFILE (default `release`; CI passes `test`, whose dependencies
# `cargo test --workspace` has just built, so only the bindings are compiled again) into the
# workspace's target/ folder.
# Idempotent: the packages are installed again only when the pins change, and cargo rebuilds
# only what changed. Afterwards:
#   third_party/python/venv/bin/python -m pytest crates/cotransport-py/python/tests
set -euo pipefail
cd "$(dirname "$0")/.."

VENV=third_party/python/venv
PY=${PYTHON:-python3}
PROFILE=${COTRANSPORT_PY_PROFILE:-release}
REQ=crates/cotransport-py/requirements-dev.txt

if [ ! -x "$VENV/bin/python" ]; then
    "$PY" -m venv "$VENV"
fi
if ! cmp -s "$REQ" "$VENV/.requirements-installed"; then
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$REQ"
    cp "$REQ" "$VENV/.requirements-installed"
fi
# maturin finds the venv through VIRTUAL_ENV and installs the extension into it (editable: the
# python/ folder is the package's source).
VIRTUAL_ENV="$PWD/$VENV" PATH="$PWD/$VENV/bin:$PATH" \
    "$VENV/bin/maturin" develop --profile "$PROFILE" --quiet -m crates/cotransport-py/Cargo.toml
"$VENV/bin/python" -c "import cotransport, sys; print(f'cotransport {cotransport.__version__} for Python {sys.version.split()[0]}: {cotransport.__file__}')"
