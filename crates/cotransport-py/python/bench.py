"""Benchmarks of the Python package (prints figures; not a test).

1. Per-call cost of ``Allocator.allocate`` from Python on the hexarotor (active set), all in:
   the argument's conversion, the solve, the result object; also with the commands read back
   as an array, and from a list. The solve alone is the Rust criterion figure
   ``hexarotor/interior/active_set`` (the closed form; no bound active).
2. ``allocate_many`` on the 10,000-wrench batch of ``benches/allocation.rs``
   (``hexarotor/allocate_many_10k``, same formula), per solve, against the Rust criterion
   median read from ``target/criterion`` when it is there.
3. ``Team.step`` on the default mission's four hexarotors, all in (three numpy arguments, the
   four robots' law, allocation and update without the GIL, the result object), over the
   mission's first 64 ticks as its control loop sees them, each pass by a new team (so its
   estimates are the mission's); also with every robot's commands read back, and for robot 0
   alone (a one-robot team on the same states). Beside
   the Rust criterion median ``team_step_default_64_ticks`` over 64 (``cargo bench --bench
   control``).

Each figure is the median over repeats of one run. Run from the workspace root, after
``bash scripts/setup-python.sh`` (a release build):

    third_party/python/venv/bin/python crates/cotransport-py/python/bench.py
    cargo bench --bench allocation -- 'hexarotor/(allocate_many_10k|interior/active_set)'
    cargo bench --bench control -- team_step

(the cargo commands first, for the comparison with Rust).
"""

from __future__ import annotations

import json
import os
import pathlib
import statistics
import time

import numpy as np

import cotransport as ct

ROOT = pathlib.Path(__file__).resolve().parents[3]
TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))


def batch_wrenches(n: int = 10_000) -> np.ndarray:
    """The batch of benches/allocation.rs (`batch_wrenches`), row i at t = i."""
    t = np.arange(n, dtype=np.float64)
    return np.column_stack(
        [
            20.0 * np.sin(0.37 * t),
            20.0 * np.sin(0.59 * t + 1.0),
            120.0 + 80.0 * np.sin(0.11 * t),
            45.0 * np.sin(0.23 * t),
            45.0 * np.cos(0.31 * t),
            25.0 * np.sin(0.47 * t),
        ]
    )


def per_call(fn, calls: int, repeats: int) -> float:
    """Median seconds per call over `repeats` loops of `calls` calls."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - start) / calls)
    return statistics.median(times)


def criterion_median(group: str, name: str) -> float | None:
    """Criterion's median (s) for group/name, when `cargo bench` has written it."""
    path = TARGET / "criterion" / group / name / "new" / "estimates.json"
    if not path.exists():
        return None
    return json.loads(path.read_text())["median"]["point_estimate"] * 1e-9


def main() -> None:
    alloc = ct.Allocator("hexarotor", "active-set")
    hover = np.array([0.0, 0.0, 78.5, 1.0, -0.5, 0.2])  # inside the attainable set: closed form
    as_list = hover.tolist()
    assert alloc.allocate(hover).status == "solved"
    # Warm up, then time.
    per_call(lambda: alloc.allocate(hover), 10_000, 1)
    call = per_call(lambda: alloc.allocate(hover), 50_000, 9)
    call_read = per_call(lambda: alloc.allocate(hover).commands, 50_000, 9)
    call_list = per_call(lambda: alloc.allocate(as_list), 50_000, 9)
    rust_solve = criterion_median("hexarotor_interior", "active_set")

    w = batch_wrenches()
    out_of_reach = int(np.count_nonzero(np.linalg.norm(alloc.allocate_many(w).residual, axis=1) > 1e-6))
    many = per_call(lambda: alloc.allocate_many(w), 1, 21) / len(w)
    rust_many = criterion_median("hexarotor_allocate_many_10k", "active_set")

    print(f"cotransport {ct.__version__}, hexarotor, active set; medians of one run")
    print(f"allocate(ndarray)                 {call * 1e6:7.3f} µs per call, all in (target ≤ 3 µs)")
    print(f"allocate(ndarray).commands        {call_read * 1e6:7.3f} µs per call")
    print(f"allocate(list)                    {call_list * 1e6:7.3f} µs per call")
    if rust_solve is not None:
        print(f"  Rust solve alone (criterion hexarotor/interior/active_set) {rust_solve * 1e6:.3f} µs: "
              f"Python adds {(call - rust_solve) * 1e6:.3f} µs")
    print(f"allocate_many, 10,000 wrenches    {many * 1e9:7.1f} ns per solve ({out_of_reach} rows out of reach)")
    if rust_many is not None:
        rust_per = rust_many / len(w)
        print(f"  Rust allocate_many (criterion hexarotor/allocate_many_10k/active_set) {rust_per * 1e9:.1f} ns per solve: "
              f"ratio {many / rust_per:.2f} (target ≤ 1.5)")
    else:
        print("  (no Rust figure: run `cargo bench --bench allocation -- hexarotor/allocate_many_10k` first)")

    tr = ct.run("paper-hexarotor").trajectory
    ticks = range(64)  # the mission's first 64 ticks: a new team's estimates are the mission's
    states = [
        (
            float(tr["t"][k]),
            np.array([tr[f"p_{c}"][k] for c in "xyz"]),
            np.array([tr[f"q_{c}"][k] for c in "wxyz"]),
            np.array([tr[f"v_{c}"][k] for c in "xyz"] + [tr[f"w_{c}"][k] for c in "xyz"]),
        )
        for k in ticks
    ]

    default = ct.Scenario("paper-hexarotor")
    # Robot 0 of the default team alone, on the same states (its own law's wrenches).
    alone = default.with_overrides({"agents": default.to_dict()["agents"][:1], "events": []})

    def team_per_tick(read: bool, repeats: int, scenario: ct.Scenario = default) -> float:
        """Median seconds per tick over passes of the 64 ticks, each by a new team (untimed)."""
        times = []
        for _ in range(repeats):
            team = ct.Team(scenario)
            start = time.perf_counter()
            for s in states:
                out = team.step(*s)
                if read:
                    out.commands
            times.append((time.perf_counter() - start) / len(states))
        return statistics.median(times)

    team_per_tick(False, 20)
    team_call = team_per_tick(False, 301)
    team_read = team_per_tick(True, 301)
    one_call = team_per_tick(False, 301, alone)
    rust_team = criterion_median("team_step_default_64_ticks", "")
    rust_team = None if rust_team is None else rust_team / len(states)
    print(f"Team.step, 4 hexarotors           {team_call * 1e6:7.3f} µs per call, all in (target ≤ 15 µs)")
    print(f"Team.step(...).commands           {team_read * 1e6:7.3f} µs per call")
    print(f"Team.step, robot 0 alone          {one_call * 1e6:7.3f} µs per call, all in (target ≤ 5 µs)")
    if rust_team is not None:
        print(f"  Rust Team::step (criterion team_step_default_64_ticks / 64) {rust_team * 1e6:.3f} µs: "
              f"Python adds {(team_call - rust_team) * 1e6:.3f} µs")
    else:
        print("  (no Rust figure: run `cargo bench --bench control -- team_step` first)")


if __name__ == "__main__":
    main()
