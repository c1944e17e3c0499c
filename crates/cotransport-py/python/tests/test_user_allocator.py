"""A Python allocator (``allocator(desired, problem) -> commands``) flies a mission, a team and
a sweep in place of the scenario's method, and the reports name it. Checked against the
built-in clipped pseudo-inverse: the same method written in numpy gives the same trajectory to
the bit. Its answers are checked every call: the wrong number of commands, NaN, a command out
of bounds, something not numeric and an exception are each refused with one line naming the
agent and the tick, not clipped."""

from __future__ import annotations

import pathlib
import subprocess
import sys

import numpy as np
import pytest

import cotransport as ct


def clipped_pinv(desired, problem):
    lo, hi = problem.bounds()
    return np.clip(problem.unconstrained(desired), lo, hi)


def short(seconds: float = 2.0) -> ct.Scenario:
    return ct.Scenario("paper-hexarotor").with_overrides(
        {"duration": seconds, "events[0].at": 1.0}
    )


def test_the_numpy_pseudo_inverse_is_the_built_in_one_to_the_bit() -> None:
    calls: list[int] = []

    def counted(desired, problem):
        assert desired.shape == (6,) and problem.effectiveness().shape == (6, len(problem))
        calls.append(problem.agent)
        return clipped_pinv(desired, problem)

    mine = ct.run(short(), allocator=counted)
    theirs = ct.run(short().with_overrides({"allocation.method": "pseudo-inverse"}))
    assert mine.summary["allocator"].endswith("counted")
    assert theirs.summary["allocator"] == "pseudo_inverse"
    assert set(calls) == {0, 1, 2, 3} and len(calls) >= 3 * 200
    for name, values in theirs.trajectory.items():
        assert np.array_equal(mine.trajectory[name], values), name


def test_a_team_steps_through_the_callable() -> None:
    team = ct.Team(short(), allocator=clipped_pinv)
    r = team.reference(0.0)
    step = team.step(0.0, r["position"], r["rotation"], np.zeros(6))
    assert all(step.alive) and np.isfinite(step.commands).all()


BAD = {
    "five commands": (lambda d, p: np.zeros(len(p) - 1), "returned 5 commands for the vehicle's 6"),
    "NaN": (lambda d, p: np.full(len(p), np.nan), "returned command 0 = NaN"),
    "out of bounds": (
        lambda d, p: 2 * p.bounds()[1],
        "outside its bounds",
    ),
    "not numbers": (lambda d, p: "commands", "returned str, not 6 commands"),
    "an exception": (lambda d, p: 1 / 0, "raised ZeroDivisionError"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_answer_is_refused_naming_the_agent_and_the_tick(case: str) -> None:
    fn, reason = BAD[case]
    with pytest.raises(ValueError) as e:
        ct.run(short(), allocator=fn)
    message = str(e.value)
    assert "agents[0] at t = 0 s" in message and reason in message, message
    assert "\n" not in message, message
    with pytest.raises(ValueError, match=r"agents\[0\]"):
        team = ct.Team(short(), allocator=fn)
        r = team.reference(0.0)
        team.step(0.0, r["position"], r["rotation"], np.zeros(6))


def test_what_is_not_callable_is_refused() -> None:
    with pytest.raises(ValueError, match="^allocator: expected a callable"):
        ct.run(short(), allocator=3)


def test_a_sweep_flies_the_callable_and_its_folder_names_it(tmp_path: pathlib.Path) -> None:
    sweep = ct.Sweep("paper-hexarotor-losses")
    rows = sweep.run(shard="1/300", allocator=clipped_pinv, out=tmp_path / "mine")
    assert len(rows) == 5 and all(r["status"] in ("held", "lost") for r in rows)
    assert '"allocator": "clipped_pinv"' in (tmp_path / "mine" / "sweep.json").read_text()
    with pytest.raises(ValueError, match="holds runs flown by the caller's"):
        sweep.run(shard="1/300", out=tmp_path / "mine")


def test_a_callable_that_does_not_pickle_is_refused_for_dask() -> None:
    class Client:  # never reached: the refusal comes first
        pass

    with pytest.raises(ValueError, match="^allocator: .* cannot be pickled"):
        ct.sweep("paper-hexarotor-losses", client=Client(), batch=1, allocator=lambda d, p: d)


def test_the_example_flies_a_fifty_run_loss_sweep(root: pathlib.Path) -> None:
    script = root / "examples" / "python" / "user_allocator_sweep.py"
    assert len(script.read_text().splitlines()) <= 15
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("clipped_pinv ") and done.stdout.rstrip().endswith("of 50 held")
