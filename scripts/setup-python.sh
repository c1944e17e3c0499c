#!/usr/bin/env bash
# Builds the Python package `cotransport` (crates/cotransport-py) into a virtual environment:
# third_party/python/venv (git-ignored), with the pinned maturin, numpy, scipy, pytest,
# hypothesis, matplotlib, dask and distributed (the sweeps' cluster path and its LocalCluster
# test) and MuJoCo (the MuJoCo example and cotransport.render) of
# crates/cotransport-py/requirements-dev.txt from PyPI, Debian's EGL for MuJoCo's offscreen
# rendering if it is missing, then the package itself:
#
#   bash scripts/setup-python.sh           # `maturin develop --release`: editable, for working
#                                          # on the package (python/ is the source)
#   bash scripts/setup-python.sh --wheel   # `maturin build --release` into target/wheels/, then
#                                          # that wheel installed as a user installs it
#   bash scripts/setup-python.sh --wheel --profile dev
#                                          # the same wheel in cargo's `dev` profile (CI: it
#                                          # reuses `cargo test --workspace`'s build)
#
# Idempotent: the packages are installed again only when the pins change, and cargo rebuilds
# only what changed. Afterwards:
#   third_party/python/venv/bin/python -m pytest crates/cotransport-py/python/tests
set -euo pipefail
cd "$(dirname "$0")/.."

PROFILE=(--release)
case "${1:-} ${2:-} ${3:-}" in
    "  ") MODE=develop ;;
    "--wheel  ") MODE=wheel ;;
    "--wheel --profile "?*)
        MODE=wheel
        PROFILE=(--profile "$3")
        ;;
    *)
        echo "usage: $0 [--wheel [--profile NAME]]" >&2
        exit 2
        ;;
esac

VENV=third_party/python/venv
PY=${PYTHON:-python3}
REQ=crates/cotransport-py/requirements-dev.txt
WHEELS=${CARGO_TARGET_DIR:-target}/wheels

# MuJoCo's offscreen rendering (cotransport.render and its tests) draws through EGL without a
# display: Debian's libEGL, Mesa's EGL vendor and its software (llvmpipe) driver.
MISSING=$(for p in libegl1 libegl-mesa0 libgl1-mesa-dri; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'ok installed' || echo "$p"
done)
if [ -n "$MISSING" ]; then
    SUDO=$([ "$(id -u)" = 0 ] || echo sudo)
    $SUDO apt-get update -qq
    # shellcheck disable=SC2086 # one package name per word
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $MISSING
fi
if [ ! -x "$VENV/bin/python" ]; then
    "$PY" -m venv "$VENV"
fi
if ! cmp -s "$REQ" "$VENV/.requirements-installed"; then
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$REQ"
    cp "$REQ" "$VENV/.requirements-installed"
fi
# Either install replaces the other: the editable one leaves the extension in python/cotransport/
# and a path entry in site-packages, which a wheel install must not see.
"$VENV/bin/python" -m pip uninstall --quiet --yes cotransport 2>/dev/null || true
rm -f crates/cotransport-py/python/cotransport/_cotransport*.so
if [ "$MODE" = develop ]; then
    # maturin finds the venv through VIRTUAL_ENV and installs the extension into it.
    VIRTUAL_ENV="$PWD/$VENV" PATH="$PWD/$VENV/bin:$PATH" \
        "$VENV/bin/maturin" develop --release --quiet -m crates/cotransport-py/Cargo.toml
else
    rm -rf "$WHEELS"
    "$VENV/bin/maturin" build "${PROFILE[@]}" --quiet -m crates/cotransport-py/Cargo.toml --out "$WHEELS"
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps "$WHEELS"/cotransport-*.whl
fi
(cd "$VENV" && bin/python -c "import cotransport, sys; print(f'cotransport {cotransport.__version__} for Python {sys.version.split()[0]}: {cotransport.__file__}')")
