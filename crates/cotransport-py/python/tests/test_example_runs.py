"""The researcher's example (examples/python/compare_allocators.py) runs and writes a PNG, so
it cannot rot: the file is a PNG of the size asked for, and the script's figures say that the
exact allocators realise the sweep up to the vehicle's authority and the clipped
pseudo-inverse and direct allocation leave more unrealised beyond it."""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys

import matplotlib.image


def test_compare_allocators_writes_its_plot(root: pathlib.Path, tmp_path: pathlib.Path) -> None:
    out = tmp_path / "plots" / "compare.png"
    script = root / "examples" / "python" / "compare_allocators.py"
    done = subprocess.run(
        [sys.executable, str(script), "--points", "120", "--out", str(out)],
        capture_output=True, text=True, check=False,
    )
    assert done.returncode == 0, done.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(out)
    assert image.shape[0] > 800 and image.shape[1] > 700, image.shape
    assert image.std() > 0.05  # not blank
    found = re.findall(r"^\s+(\S+)\s+largest ‖w − Bu‖\s+(\S+), first shortfall > 1e-6 at τ_x = (\S+)$", done.stdout, re.M)
    largest = {m: float(x) for m, x, _ in found}
    first = {m: float(t) for m, _, t in found}
    import cotransport as ct

    assert set(first) == set(ct.METHODS), done.stdout
    authority = float(re.search(r"authority (\S+) N m", done.stdout).group(1))
    # Every allocator realises the sweep up to the authority (one sweep step of slack)…
    step = 2.5 * authority / 119
    for m in first:
        assert authority - step <= first[m] <= authority + step, (m, first[m], authority)
    # …beyond it the exact ones fall shortest, the clipped pseudo-inverse and direct allocation
    # (which keeps the demand's direction) further.
    assert abs(largest["active-set"] - largest["clarabel"]) < 1e-6
    for m in ("pseudo-inverse", "direct"):
        assert largest[m] > 1.05 * largest["active-set"], largest
