#!/usr/bin/env bash
# Builds the Python package `cotransport` (crates/cotransport-py) into a virtual environment:
# third_party/python/venv (git-ignored), with the pinned maturin, numpy, scipy, pytest,
# hypothesis, matplotlib, dask and distributed (the sweeps' cluster path and its LocalCluster
# test) of crates/cotransport-py/requirements-dev.txt from PyPI, then `maturin develop` with the
# cargo profile $COTRANSPORT_PY_PROFILE (default `release`; CI passes `test`, so that only the
# bindings are compiled again after `cargo test --workspace`) into the workspace's target/ folder.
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
if [ "$PROFILE" = test ]; then
    # maturin builds through `cargo rustc`, which under the test profile compiles a test harness,
    # not the extension. The extension is a plain cdylib: cargo builds it with the test profile
    # (reusing every dependency `cargo test --workspace` built), and it is laid out as
    # `maturin develop` lays it out: the module beside python/cotransport/__init__.py, and that
    # folder on the venv's path. `cotransport-model/proptest` is the feature the workspace's
    # tests turn on (a dev-dependency's): with it the features match `cargo test --workspace`'s,
    # so the extension that build made is the one taken, and nothing compiles again.
    cargo build --quiet -p cotransport-py --profile test --features cotransport-model/proptest
    cp "${CARGO_TARGET_DIR:-target}/debug/lib_cotransport.so" \
        crates/cotransport-py/python/cotransport/_cotransport.abi3.so
    SITE=$("$VENV/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
    echo "$PWD/crates/cotransport-py/python" > "$SITE/cotransport-source.pth"
else
    # maturin finds the venv through VIRTUAL_ENV and installs the extension into it (editable:
    # the python/ folder is the package's source).
    VIRTUAL_ENV="$PWD/$VENV" PATH="$PWD/$VENV/bin:$PATH" \
        "$VENV/bin/maturin" develop --profile "$PROFILE" --quiet -m crates/cotransport-py/Cargo.toml
fi
"$VENV/bin/python" -c "import cotransport, sys; print(f'cotransport {cotransport.__version__} for Python {sys.version.split()[0]}: {cotransport.__file__}')"
