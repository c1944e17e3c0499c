"""A sweep gives the same table however its runs are executed: by the CLI
(`cotransport sweep FILE --jobs 1 --out A`), by `cotransport.sweep(FILE, out=B)` on every core
here, and by `cotransport.sweep(FILE, client=Client(LocalCluster(...)), out=C)` over two Dask
worker processes — runs.parquet, runs.csv, columns.json, summary.json (and the rest of the
deterministic files) byte for byte, and the tables row for row. Rows of another sweep, runs
given twice or out of the sweep are refused by `Sweep.write`; a bad field path is refused
naming the field; a row with one value changed gives different files (the comparison can
fail). The cluster is closed and leaves no process behind."""

from __future__ import annotations

import copy
import json
import math
import pathlib
import pickle
import time

import numpy as np
import psutil
import pytest

import cotransport as ct

from conftest import run_cli

#: Files that must be byte-identical between two folders of the same sweep (all but
#: timing.csv and journal.jsonl, which hold wall times).
SAME = [
    "runs.parquet",
    "runs.csv",
    "columns.json",
    "summary.json",
    "summary.md",
    "sweep.json",
    "final-errors.svg",
]

SWEEP = """
name = "small"
description = "test sweep: the default mission cut to 2 s"
base = "base.toml"
seed = {seed}
draws = 2

[[vary]]
name = "loss_time_s"
path = "events[0].at"
kind = "uniform"
low = 0.5
high = 1.5

[[vary]]
name = "lost_agent"
kind = "cases"
cases = [
  {{ label = "none", set = {{ events = [] }} }},
  {{ label = "0", set = {{ "events[0].agent" = 0 }} }},
  {{ label = "2", set = {{ "events[0].agent" = 2 }} }},
]
"""


def small_sweep(folder: pathlib.Path, seed: int = 7) -> pathlib.Path:
    """A 2 s version of the default mission (agent 0 lost at 1 s) as base.toml beside a sweep
    of it: the loss time drawn, three lost-agent cases, two draws — 6 runs."""
    base = ct.Scenario("paper-hexarotor").with_overrides({"duration": 2.0, "events[0].at": 1.0})
    (folder / "base.toml").write_text(base.to_toml())
    path = folder / f"sweep-{seed}.toml"
    path.write_text(SWEEP.format(seed=seed))
    return path


@pytest.fixture(scope="module")
def spec(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    return small_sweep(tmp_path_factory.mktemp("spec"))


@pytest.fixture(scope="module")
def by_cli(spec: pathlib.Path, cli: pathlib.Path, tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    out = tmp_path_factory.mktemp("A")
    done = run_cli(cli, "sweep", str(spec), "--jobs", "1", "--out", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    return out


@pytest.fixture(scope="module")
def local(spec: pathlib.Path, tmp_path_factory: pytest.TempPathFactory) -> ct.SweepResult:
    return ct.sweep(spec, out=tmp_path_factory.mktemp("B"))


@pytest.fixture(scope="module")
def on_dask(spec: pathlib.Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[ct.SweepResult, float]:
    from distributed import Client, LocalCluster

    out = tmp_path_factory.mktemp("C")
    start = time.perf_counter()
    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=40,
    ) as cluster, Client(cluster) as client:
        result = ct.sweep(spec, client=client, out=out)
        workers = {w["id"] for w in client.scheduler_info()["workers"].values()}
        assert len(workers) == 2
    return result, time.perf_counter() - start


def same_values(a: object, b: object, name: str) -> None:
    if isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype == np.float64, name
        np.testing.assert_array_equal(a, b, err_msg=name)
    else:
        assert a == b, name


def test_the_folders_are_byte_identical(by_cli: pathlib.Path, local: ct.SweepResult, on_dask) -> None:
    dask_result, _ = on_dask
    assert local.out is not None and dask_result.out is not None
    for name in SAME:
        a = (by_cli / name).read_bytes()
        assert (local.out / name).read_bytes() == a, f"local {name}"
        assert (dask_result.out / name).read_bytes() == a, f"dask {name}"
    figures = sorted(p.name for p in by_cli.glob("success-*.svg"))
    assert figures == ["success-loss-time-s.svg", "success-lost-agent.svg"]
    for name in figures:
        assert (dask_result.out / name).read_bytes() == (by_cli / name).read_bytes(), name
    # Every file the CLI writes is in both (journal and timing too, their content aside).
    cli_files = sorted(p.name for p in by_cli.iterdir())
    assert sorted(p.name for p in dask_result.out.iterdir()) == cli_files
    assert sorted(p.name for p in local.files) == cli_files
    assert sorted(p.name for p in dask_result.files) == cli_files


def test_the_tables_are_equal_row_for_row(local: ct.SweepResult, on_dask) -> None:
    dask_result, _ = on_dask
    assert list(local.table) == list(dask_result.table) == [c["name"] for c in local.columns]
    for name, values in local.table.items():
        same_values(values, dask_result.table[name], name)
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]  # noqa: E731
    assert strip(local.rows) == strip(dask_result.rows)
    assert local.counts == dask_result.counts
    assert local.counts["runs"] == 6 == sum(local.counts[s] for s in ("held", "lost", "diverged", "refused", "uncarriable"))
    assert local.columns == dask_result.columns


def test_the_table_holds_what_runs_csv_holds(by_cli: pathlib.Path, local: ct.SweepResult) -> None:
    lines = (by_cli / "runs.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert header == list(local.table)
    np.testing.assert_array_equal(local.table["run"], np.arange(6, dtype=float))
    assert local.table["lost_agent"] == ["none", "none", "0", "0", "2", "2"]
    assert local.table["status"] == [r["status"] for r in local.rows]
    draws = local.table["loss_time_s"]
    assert draws.dtype == np.float64 and np.all((draws >= 0.5) & (draws < 1.5))
    # Common random numbers: every case sees the same two draws.
    np.testing.assert_array_equal(draws[0::2], np.full(3, draws[0]))
    columns = json.loads((by_cli / "columns.json").read_text())
    assert local.columns == columns == local.sweep.columns()


def test_the_sweep_object(spec: pathlib.Path, by_cli: pathlib.Path, local: ct.SweepResult) -> None:
    sw = ct.Sweep(spec)
    assert len(sw) == 6 and sw.name == "small" and sw == local.sweep
    assert sw.parameters == ["loss_time_s", "lost_agent"]
    saved = json.loads((by_cli / "sweep.json").read_text())
    assert sw.hash == saved["hash"] and sw.canonical == saved["canonical"]
    again = ct.Sweep.from_canonical(sw.canonical)
    assert again.hash == sw.hash and pickle.loads(pickle.dumps(sw)).hash == sw.hash
    assert ct.Sweep.from_toml(spec.read_text(), dir=spec.parent).hash == sw.hash
    assert ct.Sweep.from_file(spec).hash == sw.hash
    s = sw.scenario(2)
    assert isinstance(s, ct.Scenario) and s.name == "small#2" and s.duration == 2.0
    row = sw.run_one(3)
    assert row["run"] == 3 and row["sweep"] == sw.hash and row["parameters"][1] == "0"
    assert {k: v for k, v in row.items() if k != "wall_s"} == {
        k: v for k, v in local.rows[3].items() if k != "wall_s"
    }
    assert "paper-hexarotor-losses" in ct.SWEEPS
    assert len(ct.Sweep("paper-hexarotor-losses")) == len(ct.Sweep.builtin("paper-hexarotor-losses"))


def test_refusals_name_the_field(tmp_path: pathlib.Path) -> None:
    with pytest.raises(ValueError, match=r"^sweep: .*missing\.toml.* is neither a built-in sweep \(paper-hexarotor-losses, random-missions\) nor a file"):
        ct.sweep(str(tmp_path / "missing.toml"))
    with pytest.raises(ValueError, match=r"missing\.toml: cannot be read: "):
        ct.sweep(tmp_path / "missing.toml")
    spec = small_sweep(tmp_path)
    bad = spec.read_text().replace('path = "events[0].at"', 'path = "payload.colour"')
    spec.write_text(bad)
    with pytest.raises(ValueError, match=r"sweep-7\.toml: vary\[0\]: payload\.colour: unknown field `colour`"):
        ct.sweep(spec)
    with pytest.raises(ValueError, match=r"^index: no run 6 \(the sweep has 6\)"):
        ct.Sweep(small_sweep(tmp_path)).run_one(6)
    with pytest.raises(ValueError, match=r"^jobs: must be at least 1"):
        ct.Sweep(small_sweep(tmp_path)).run(jobs=0)


def test_write_refuses_rows_of_another_sweep(tmp_path: pathlib.Path, local: ct.SweepResult) -> None:
    sw = local.sweep
    other = ct.Sweep(small_sweep(tmp_path, seed=8))
    assert other.hash != sw.hash and len(other) == len(sw)
    stranger = other.run_one(0)
    with pytest.raises(ValueError, match=r"^rows\[6\]\.sweep: the row is of another sweep"):
        sw.write(tmp_path / "x", local.rows + [stranger])
    # Without its hash, its parameters (other draws) give it away.
    del stranger["sweep"]
    with pytest.raises(ValueError, match=r"^rows\[0\]\.parameters: run 0 of this sweep .* a row of another sweep"):
        sw.write(tmp_path / "x", [stranger] + local.rows[1:])
    with pytest.raises(ValueError, match=r"^rows\[6\]\.run: run 2 is given twice"):
        sw.write(tmp_path / "x", local.rows + [local.rows[2]])
    far = dict(local.rows[0], run=6)
    with pytest.raises(ValueError, match=r"^rows\[0\]\.run: no run 6 in this sweep"):
        sw.table([far])
    with pytest.raises(ValueError, match=r"^rows\[1\]: expected a row dict"):
        sw.table([local.rows[0], 3])
    assert not (tmp_path / "x").exists()


def test_a_changed_value_changes_the_files(tmp_path: pathlib.Path, by_cli: pathlib.Path, local: ct.SweepResult) -> None:
    """The byte comparison above can fail: one metric of one row moved by one ulp."""
    rows = copy.deepcopy(local.rows)
    m = next(r for r in rows if r["metrics"] is not None)["metrics"]
    m["end_position_final_m"] = math.nextafter(m["end_position_final_m"], math.inf)
    local.sweep.write(tmp_path, rows)
    assert (tmp_path / "runs.csv").read_bytes() != (by_cli / "runs.csv").read_bytes()
    assert (tmp_path / "runs.parquet").read_bytes() != (by_cli / "runs.parquet").read_bytes()
    # Unchanged rows, written the same way, give the CLI's bytes.
    local.sweep.write(tmp_path / "same", list(reversed(local.rows)))
    for name in SAME:
        assert (tmp_path / "same" / name).read_bytes() == (by_cli / name).read_bytes(), name


def left_behind() -> list[psutil.Process]:
    """This process's children but multiprocessing's resource tracker (started with the first
    spawned process, it lives as long as the interpreter and exits with it)."""
    return [
        p
        for p in psutil.Process().children(recursive=True)
        if "multiprocessing.resource_tracker" not in " ".join(p.cmdline())
    ]


def test_the_cluster_leaves_no_process(on_dask) -> None:
    _, seconds = on_dask
    deadline = time.monotonic() + 10
    while left_behind() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert left_behind() == []
    print(f"dask sweep (cluster start, 6 runs, close): {seconds:.1f} s")


RANDOM = """
name = "random-small"
base = "base.toml"
seed = 3
draws = 7

[random]
team_sizes = [3, 4]
"""


def test_random_missions_over_dask_in_batches(tmp_path: pathlib.Path) -> None:
    """Random missions spread over two worker processes in batches of 3 runs (3 tasks for 7
    runs) give the folder a local run gives, byte for byte; batches cover every run once."""
    from distributed import Client, LocalCluster

    from cotransport._sweep import batches

    assert batches(7, 3) == [(0, 3), (3, 6), (6, 7)]
    assert batches(6, 6) == [(0, 6)]
    with pytest.raises(ValueError, match=r"^batch: must be at least 1"):
        batches(6, 0)
    base = ct.Scenario("paper-hexarotor").with_overrides({"duration": 2.0, "events": []})
    (tmp_path / "base.toml").write_text(base.to_toml())
    spec = tmp_path / "random.toml"
    spec.write_text(RANDOM)
    local = ct.sweep(spec, out=tmp_path / "local")
    assert set(local.table["team_size"].tolist()) <= {3.0, 4.0}
    assert local.table["gravity"] and set(local.table["gravity"]) <= {"earth", "zero"}
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    ) as cluster, Client(cluster) as client:
        dask = ct.sweep(spec, client=client, out=tmp_path / "dask", batch=3)
        with pytest.raises(ValueError, match=r"^jobs: not used with a Dask client"):
            ct.sweep(spec, client=client, jobs=2)
    for name in SAME:
        assert (tmp_path / "dask" / name).read_bytes() == (tmp_path / "local" / name).read_bytes(), name
    assert [r["run"] for r in dask.rows] == list(range(7))
    assert local.counts == dask.counts
    with pytest.raises(ValueError, match=r"^batch: only used with a Dask client"):
        ct.sweep(spec, batch=2)
    with pytest.raises(ValueError, match=r"^stop: must be in"):
        local.sweep.run_batch(5, 9)
    rows = local.sweep.run_batch(2, 4)
    assert [r["run"] for r in rows] == [2, 3]
