"""The robots' controllers stepped from Python reproduce a mission: a `Team` of the default
scenario, stepped tick by tick on the states `run` recorded (the scenario has no measurement
noise) with agent 0 lost by the caller at the event's tick, asks for every agent's wrench and
commands its actuators as `run`'s trajectory holds them, to round-off (the recorded attitude is a
quaternion, so the state fed back differs from the mission's in its last bits). The same team
without the loss departs from the trajectory. Bad input is refused naming the argument."""

from __future__ import annotations

import math

import numpy as np
import pytest

import cotransport as ct

WRENCH = ["f_x", "f_y", "f_z", "tau_x", "tau_y", "tau_z"]
#: Agreement asked of the replay, relative to max(1, |value|): the quaternion's round trip
#: changes the attitude by about 1e-16, which the gains carry into the wrenches.
RTOL = 1e-9


@pytest.fixture(scope="module")
def recorded() -> tuple[ct.Scenario, dict[str, np.ndarray]]:
    scenario = ct.Scenario("paper-hexarotor")
    return scenario, ct.run(scenario).trajectory


def replay(scenario: ct.Scenario, tr: dict[str, np.ndarray], lose: bool) -> float:
    """The largest relative gap between the team's wrenches and commands and the trajectory's."""
    team = ct.Team(scenario)
    period = team.period
    losses = [
        (math.ceil(e["at"] / period - 1e-9), e["agent"])
        for e in scenario.to_dict()["events"]
        if e["kind"] == "agent-loss"
    ]
    assert losses, "the default mission loses an agent"
    n = len(team)
    k_of = [sum(1 for c in tr if c.startswith(f"a{i}_u")) for i in range(n)]
    worst = 0.0
    for k, t in enumerate(tr["t"]):
        for at, agent in losses:
            if lose and k == at:
                team.lose(agent)
        step = team.step(
            t,
            [tr[f"p_{c}"][k] for c in "xyz"],
            [tr[f"q_{c}"][k] for c in "wxyz"],
            [tr[f"v_{c}"][k] for c in "xyz"] + [tr[f"w_{c}"][k] for c in "xyz"],
        )
        desired = step.desired
        commands = step.commands
        for i in range(n):
            ours = list(desired[i]) + (
                list(commands[i]) if commands[i] is not None else [0.0] * k_of[i]
            )
            theirs = [tr[f"a{i}_desired_{s}"][k] for s in WRENCH] + [
                tr[f"a{i}_u{j}"][k] for j in range(k_of[i])
            ]
            for a, b in zip(ours, theirs):
                worst = max(worst, abs(a - b) / max(1.0, abs(b)))
    return worst


def test_a_team_stepped_from_python_reproduces_run(recorded) -> None:
    scenario, tr = recorded
    gap = replay(scenario, tr, lose=True)
    assert gap <= RTOL, f"the team departs from run's trajectory by {gap:.3e}"


def test_a_team_that_never_loses_agent_0_departs(recorded) -> None:
    scenario, tr = recorded
    assert replay(scenario, tr, lose=False) > 1e-3


def test_a_step_reports_every_robot() -> None:
    team = ct.Team()
    r = team.reference(0.0)
    step = team.step(0.0, r["position"], r["rotation"], np.zeros(6))
    assert step.alive == [True] * len(team)
    assert step.desired.shape == (len(team), 6)
    assert all(c.shape == (6,) for c in step.commands)
    assert all(np.all(s >= 0) for s in step.speeds)  # rotors: √u
    assert step.status == ["solved"] * len(team)
    assert step.estimates_a.shape == (len(team), 10)
    assert step.estimates_d.shape == (len(team), 3)
    np.testing.assert_allclose(step.residual, step.vehicle_wrench - step.realised, atol=1e-9)
    team.lose(1)
    later = team.step(0.01, r["position"], r["rotation"], np.zeros(6))
    assert later.alive == [True, False, True, True]
    assert later.commands[1] is None and later.status[1] is None
    assert not later.desired[1].any()


@pytest.mark.parametrize(
    "args, message",
    [
        ((0.0, [0, 0], np.eye(3), np.zeros(6)), "position: expected 3 numbers (m), got 2"),
        ((0.0, [0, 0, math.nan], np.eye(3), np.zeros(6)), "agents[0].controller: state.position"),
        ((0.0, np.zeros(3), np.eye(2), np.zeros(6)), "rotation: expected a 3×3 rotation matrix"),
        ((0.0, np.zeros(3), 2 * np.eye(3), np.zeros(6)), "rotation: a rotation matrix must be"),
        ((0.0, np.zeros(3), [2.0, 0, 0, 0], np.zeros(6)), "rotation: a quaternion"),
        ((0.0, np.zeros(3), np.eye(3), np.zeros(5)), "twist: expected 6 numbers"),
        ((math.inf, np.zeros(3), np.eye(3), np.zeros(6)), "t: is not finite"),
    ],
)
def test_bad_input_is_refused_naming_the_argument(args, message: str) -> None:
    with pytest.raises(ValueError) as e:
        ct.Team().step(*args)
    assert str(e.value).startswith(message), str(e.value)
    assert "\n" not in str(e.value)


def test_losing_a_robot_the_team_lacks_is_refused() -> None:
    with pytest.raises(ValueError, match=r"^index: no robot 7 \(the team has 4\)$"):
        ct.Team().lose(7)
