"""The MuJoCo example (examples/python/fly_in_mujoco.py) flies the default mission in MuJoCo's
own Python package with `cotransport.Team` commanding `data.ctrl`, agent 0 lost at 10 s, and
lands on `cotransport.run`'s path: the scene's actuators are the allocator's effectiveness
matrices and both plants integrate the same rigid body (the Rust cross-validation measures
3e-11 m, 8e-10 rad between them), so 1e-6 m and 1e-6 rad are asked. The same loop without the
loss departs from the path by more than a centimetre: the comparison can fail."""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys

import numpy as np

#: Asked of the MuJoCo loop against `run` over the whole mission, m and rad.
TOLERANCE = 1e-6


def fly(root: pathlib.Path, *args: str) -> tuple[float, float, str]:
    script = root / "examples" / "python" / "fly_in_mujoco.py"
    done = subprocess.run(
        [sys.executable, str(script), *args], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr
    found = re.search(r"largest difference from cotransport.run: (\S+) m, (\S+) rad", done.stdout)
    assert found, done.stdout
    return float(found.group(1)), float(found.group(2)), done.stdout


def test_the_mujoco_loop_flies_runs_mission(root: pathlib.Path, tmp_path: pathlib.Path) -> None:
    out = tmp_path / "flown.npz"
    dp, dr, stdout = fly(root, "--out", str(out))
    assert dp <= TOLERANCE and dr <= TOLERANCE, stdout
    flown = np.load(out)
    assert flown["t"][-1] >= 29.9 and flown["p"].shape == (len(flown["t"]), 3)
    # The payload went somewhere: the mission is not a hover.
    assert np.ptp(flown["p"], axis=0).max() > 0.5


def test_without_the_loss_the_loop_departs_from_run(root: pathlib.Path) -> None:
    dp, _, stdout = fly(root, "--no-loss")
    assert dp > 1e-2, stdout

