"""Fly a cotransport mission in MuJoCo, with cotransport's controllers in MuJoCo's loop.

MuJoCo's own Python package steps the scene cotransport exports (`Scenario.to_mjcf()`, the same
text as `cotransport export-mjcf`). Every control period the loop reads the payload's state from
MuJoCo, steps the team of controllers on it (`cotransport.Team`: each robot's adaptive law and
allocator; no GIL) and writes each robot's actuator commands into `data.ctrl`; MuJoCo's actuators
(`agent<i>_u<j>`, one per rotor, thruster or wheel, control in the allocator's units) turn them
into forces. The loop loses agent 0 at the scenario's event (10 s in the default mission), as a
caller's simulator would: its actuators are commanded 0 from then on.

At the end it flies the same scenario with `cotransport.run` (cotransport's own rigid plant) and
prints the largest differences of the payload's path, in metres and radians.

    python examples/python/fly_in_mujoco.py [SCENARIO] [--no-loss] [--out PATH.npz]

`--out` writes the path flown (t in s; p in m, world frame, of the payload's reference point P_s;
q as MuJoCo's [w, x, y, z] quaternion of the payload frame in the world) as a NumPy archive.
Needs `pip install cotransport mujoco==3.17.0 numpy`.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import mujoco
import numpy as np

import cotransport as ct


def actuators_by_agent(model: mujoco.MjModel, agents: int) -> list[np.ndarray]:
    """Each agent's actuator ids (`ctrl` indices) in its allocator's order, by the scene's names."""
    ids: list[list[int]] = [[] for _ in range(agents)]
    for a in range(model.nu):
        name = model.actuator(a).name  # agent<i>_u<j>
        i, j = (int(x) for x in name.removeprefix("agent").split("_u"))
        assert j == len(ids[i]), f"actuator {name} out of order"
        ids[i].append(a)
    return [np.array(x, dtype=int) for x in ids]


def losses(scenario: ct.Scenario, period: float) -> dict[int, int]:
    """The control tick of each agent-loss event: the agent lost at that tick."""
    return {
        math.ceil(e["at"] / period - 1e-9): e["agent"]
        for e in scenario.to_dict()["events"]
        if e["kind"] == "agent-loss"
    }


def fly(scenario: ct.Scenario, lose: bool = True) -> dict[str, np.ndarray]:
    """Flies `scenario` in MuJoCo with its team in the loop; the payload's state at each tick."""
    model = mujoco.MjModel.from_xml_string(scenario.to_mjcf())
    # A lost robot's commands are 0, below a rotor's idle speed: MuJoCo's clamp to ctrlrange would
    # turn them into idle thrust. The allocator's own commands are within the range.
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CLAMPCTRL
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    team = ct.Team(scenario)
    ids = actuators_by_agent(model, len(team))
    substeps = round(team.period / model.opt.timestep)
    ticks = round(scenario.duration / team.period)
    lost_at = losses(scenario, team.period) if lose else {}
    rotation = np.zeros(9)
    t_out, p_out, q_out = np.zeros(ticks), np.zeros((ticks, 3)), np.zeros((ticks, 4))
    for k in range(ticks):
        t = k * team.period
        if k in lost_at:
            team.lose(lost_at[k])
        position, quaternion = data.qpos[0:3].copy(), data.qpos[3:7].copy()
        mujoco.mju_quat2Mat(rotation, quaternion)
        # MuJoCo's free joint: linear velocity in the world frame, angular in the body frame.
        omega = rotation.reshape(3, 3) @ data.qvel[3:6]
        twist = np.concatenate([data.qvel[0:3], omega])
        t_out[k], p_out[k], q_out[k] = t, position, quaternion
        step = team.step(t, position, quaternion, twist)
        for i, commands in enumerate(step.commands):
            data.ctrl[ids[i]] = 0.0 if commands is None else commands
        if k == 0 and model.na:
            # Lagging actuators start at their first commands, as in cotransport's missions.
            data.act[model.actuator_actadr[np.concatenate(ids)]] = data.ctrl[np.concatenate(ids)]
        for _ in range(substeps):
            mujoco.mj_step(model, data)
    return {"t": t_out, "p": p_out, "q": q_out}


def gaps(flown: dict[str, np.ndarray], trajectory: dict[str, np.ndarray]) -> tuple[float, float]:
    """The largest position (m) and attitude (rad) difference from a `run` trajectory."""
    p = np.stack([trajectory[f"p_{c}"] for c in "xyz"], axis=1)
    q = np.stack([trajectory[f"q_{c}"] for c in "wxyz"], axis=1)
    n = len(flown["t"])
    assert len(trajectory["t"]) == n and np.array_equal(trajectory["t"], flown["t"])
    dp = float(np.max(np.linalg.norm(flown["p"] - p, axis=1)))
    # The angle θ of the relative rotation: with the signs aligned, |q₁ − q₂| = 2 sin(θ/4)
    # (accurate for small angles, where acos of the dot product is not).
    sign = np.sign(np.sum(flown["q"] * q, axis=1))[:, None]
    chord = np.linalg.norm(flown["q"] - sign * q, axis=1)
    dr = float(np.max(4.0 * np.arcsin(np.minimum(1.0, chord / 2.0))))
    return dp, dr


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", default="paper-hexarotor", help="a built-in or a scenario TOML file")
    parser.add_argument("--no-loss", action="store_true", help="keep every agent (the loop ignores the loss event)")
    parser.add_argument("--out", type=pathlib.Path, help="write the path flown as a NumPy archive (.npz)")
    args = parser.parse_args()
    scenario = ct.Scenario(args.scenario)
    start = time.perf_counter()
    flown = fly(scenario, lose=not args.no_loss)
    wall = time.perf_counter() - start
    dp, dr = gaps(flown, ct.run(scenario).trajectory)
    ticks = len(flown["t"])
    print(f"{scenario.name}: {scenario.duration:g} s flown in MuJoCo {mujoco.__version__} in {wall:.2f} s wall "
          f"({wall / ticks * 1e6:.0f} µs per control tick, MuJoCo's steps included)")
    print(f"largest difference from cotransport.run: {dp:.3e} m, {dr:.3e} rad")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        np.savez(args.out, **flown)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
