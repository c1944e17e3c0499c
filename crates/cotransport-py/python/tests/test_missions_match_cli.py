"""The paper missions run from Python give the CLI's outcome for the same scenario: the same
summary (every number), the same saturation report, the trajectory's columns equal to the
CLI's `trajectory.csv` and described as its `trajectory.columns.json` describes them, and with `out=` the same files byte for byte (all but `timing.json`,
the one file that differs between runs)."""

from __future__ import annotations

import csv
import json
import math
import pathlib

import numpy as np
import pytest

import cotransport as ct

from conftest import run_cli

PAPER = ["paper-hexarotor", "paper-tug"]


def same(a: object, b: object, path: str = "") -> None:
    """a equals b, NaN equal to NaN or to JSON's null (serde writes NaN as null)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), (path, a, b)
        for k in a:
            same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), (path, a, b)
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and math.isnan(a):
        assert b is None or (isinstance(b, float) and math.isnan(b)), (path, a, b)
    else:
        assert a == b, (path, a, b)


@pytest.fixture(scope="module", params=PAPER)
def both(request: pytest.FixtureRequest, cli: pathlib.Path, tmp_path_factory: pytest.TempPathFactory):
    name = request.param
    cli_dir = tmp_path_factory.mktemp(f"cli-{name}")
    done = run_cli(cli, "run", name, "--out", str(cli_dir), "--quiet")
    assert done.returncode == 0, done.stderr
    py_dir = tmp_path_factory.mktemp(f"py-{name}")
    return name, cli_dir, ct.run(name, out=py_dir), py_dir


def test_summary_equals_the_clis(both) -> None:
    name, cli_dir, run, _ = both
    same(run.summary, json.loads((cli_dir / "summary.json").read_text()))
    assert run.summary["scenario"] == name
    same(run.saturation, json.loads((cli_dir / "saturation.json").read_text()))


def test_trajectory_columns_equal_the_clis_csv(both) -> None:
    _, cli_dir, run, _ = both
    with open(cli_dir / "trajectory.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    assert list(run.trajectory) == header
    for j, name in enumerate(header):
        np.testing.assert_array_equal(run.trajectory[name], data[:, j], err_msg=name)
    dictionary = json.loads((cli_dir / "trajectory.columns.json").read_text())
    same(run.columns, dictionary["columns"])
    assert [c["name"] for c in run.columns] == header
    t = run.trajectory["t"]
    assert len(t) == len(data) > 100 and np.all(np.diff(t) > 0)


def test_files_are_the_clis_byte_for_byte(both) -> None:
    _, cli_dir, run, py_dir = both
    written = sorted(pathlib.Path(p).name for p in run.files)
    assert written == sorted(p.name for p in cli_dir.iterdir())
    for name in written:
        if name != "timing.json":
            assert (py_dir / name).read_bytes() == (cli_dir / name).read_bytes(), name
    assert set(run.timing) == {"wall", "real_time_factor"}


def test_overridden_scenario_equals_the_same_file_edit(cli: pathlib.Path, tmp_path: pathlib.Path) -> None:
    """A scenario changed from Python runs as the CLI runs the edited file: agent 2 lost
    instead of agent 0, at 5 s, over 8 s."""
    s = ct.Scenario("paper-hexarotor").with_overrides({"events[0].agent": 2, "events[0].at": 5.0, "duration": 8})
    path = tmp_path / "edited.toml"
    path.write_text(s.to_toml())
    done = run_cli(cli, "run", str(path), "--out", str(tmp_path / "cli"), "--quiet")
    assert done.returncode == 0, done.stderr
    run = ct.run(s)
    same(run.summary, json.loads((tmp_path / "cli" / "summary.json").read_text()))
    assert run.summary["duration"] == 8.0
    assert any("agent 2" in p["label"] for p in run.summary["phases"])
    assert run.files == []


def test_runs_are_deterministic() -> None:
    a = ct.run("paper-tug")
    b = ct.run(ct.Scenario("paper-tug"))
    same(a.summary, b.summary)
    for k in a.trajectory:
        np.testing.assert_array_equal(a.trajectory[k], b.trajectory[k])
