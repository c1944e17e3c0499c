"""Bad inputs are refused with ValueError naming the field by its path, with the CLI's one-line
message for the same input (without the CLI's `error: ` prefix)."""

from __future__ import annotations

import json
import pathlib
import re

import numpy as np
import pytest

import cotransport as ct

from conftest import run_cli


def refused(call, *args, **kwargs) -> str:
    with pytest.raises(ValueError) as e:
        call(*args, **kwargs)
    message = str(e.value)
    assert "\n" not in message, message
    assert "  " not in message and message == message.strip(), f"untidy spacing: {message!r}"
    return message


def hexarotor_dict() -> dict:
    return ct.Vehicle("hexarotor").to_dict()


def test_vehicle_field_paths() -> None:
    d = hexarotor_dict()
    d["actuators"][3]["k_f"] = "x"
    assert refused(ct.Vehicle, d).startswith("actuators[3].k_f: invalid type")
    d = hexarotor_dict()
    d["actuators"][3]["thrustt"] = 1.0
    assert refused(ct.Vehicle, d).startswith("actuators[3].thrustt: unknown field")
    d = hexarotor_dict()
    d["actuators"][2]["k_f"] = float("nan")
    assert refused(ct.Vehicle.from_dict, d) == "actuators[2].k_f: is not finite (NaN)"
    d = hexarotor_dict()
    d["actuators"][1]["k_f"] = -1.0
    assert refused(ct.Vehicle, d).startswith("actuators[1].k_f")
    assert refused(ct.Vehicle, "quadrotor").startswith('vehicle "quadrotor" is not fully actuated')
    assert "unknown vehicle preset" in refused(ct.Vehicle, "octocopter")
    assert refused(ct.Vehicle, 3).startswith("vehicle: expected a preset name")
    d = hexarotor_dict()
    d["name"] = object()
    assert refused(ct.Vehicle, d).startswith("name: cannot take a Python object")


def test_weight_and_method_paths() -> None:
    assert refused(ct.Allocator, "hexarotor", weights={"axis": [1, 2]}).startswith("weights.axis: invalid length 2")
    assert refused(ct.Allocator, "hexarotor", weights={"axes": 1}).startswith("weights.axes: unknown field")
    assert refused(ct.Allocator, "hexarotor", weights={"regularization": -1.0}).startswith("weights.regularization")
    assert refused(ct.Allocator, "hexarotor", weights={"axis": [1, 1, float("inf"), 1, 1, 1]}) == "weights.axis[2]: is not finite (inf)"
    assert refused(ct.Allocator, "hexarotor", weights={"actuator": [1.0] * 5})== "weights.actuator has 5 entries, the vehicle has 6 actuators"
    assert refused(ct.Allocator, "hexarotor", "simplex").startswith('method: unknown allocation method "simplex"')


def test_wrench_refusals() -> None:
    a = ct.Allocator("hexarotor")
    assert refused(a.allocate, [0, 0, float("nan"), 0, 0, 0]) == "desired wrench[2] is not finite (NaN)"
    assert refused(a.allocate, [0, 0, 1]) == "wrench: expected 6 numbers (N, N m), got 3"
    assert refused(a.allocate, np.zeros((2, 6))).startswith("wrench: expected 6 numbers (N, N m), got an array of shape (2, 6)")
    assert refused(a.allocate, "abc").startswith("wrench: expected numbers")
    assert refused(a.allocate, [0, 0, 1e300, 0, 0, 0]).startswith("desired wrench is too large")
    w = np.zeros((4, 6))
    w[1, 0] = np.inf
    assert refused(a.allocate_many, w) == "rows[1]: desired wrench[0] is not finite (inf)"
    w[1, 0] = 1e300
    assert refused(a.allocate_many, w).startswith("rows[1]: desired wrench is too large")
    assert refused(a.allocate_many, np.zeros((3, 5))) == "wrenches: expected an (N, 6) array of wrenches, got shape (3, 5)"
    assert refused(a.allocate_many, np.zeros(6)) == "wrenches: expected an (N, 6) array of wrenches, got shape (6,)"


def test_allocation_messages_are_the_clis(cli: pathlib.Path) -> None:
    """The same bad request through `allocate --stdin` and from Python: the same line (the CLI
    adds `request: ` before a request's field, `error: ` before everything, and the line and
    column in its text)."""
    cases = [
        ({"weights": {"axis": [1, 2]}}, lambda: ct.Allocator("hexarotor", weights={"axis": [1, 2]})),
        ({"weights": {"regularization": 0}}, lambda: ct.Allocator("hexarotor", weights={"regularization": 0})),
        ({"vehicle": "quadrotor"}, lambda: ct.Allocator("quadrotor")),
        ({"wrench": [0, 0, 1e300, 0, 0, 0]}, lambda: ct.Allocator("hexarotor").allocate([0, 0, 1e300, 0, 0, 0])),
    ]
    d = hexarotor_dict()
    d["actuators"][4]["speed"] = [500, 100]
    cases.append(({"vehicle": d}, lambda: ct.Allocator(d)))
    for edit, call in cases:
        request = {"vehicle": "hexarotor", "wrench": [0, 0, 90, 0, 0, 0], **edit}
        done = run_cli(cli, "allocate", "--stdin", stdin=json.dumps(request))
        assert done.returncode == 2, (edit, done)
        # The CLI's text has a position; a dict has none.
        line = re.sub(r" at line \d+ column \d+$", "", done.stderr.strip().removeprefix("error: "))
        message = refused(call)
        assert line in (message, f"request: {message}", f"request: vehicle: {message}", f"request: vehicle.{message}"), (line, message)
    # A name that is neither a preset nor a file, as `--vehicle` takes it.
    done = run_cli(cli, "allocate", "--vehicle", "octocopter", "--wrench", "0,0,90,0,0,0")
    assert done.returncode == 2
    assert done.stderr.strip() == "error: " + refused(ct.Allocator, "octocopter")


def test_scenario_override_paths() -> None:
    s = ct.Scenario("paper-hexarotor")
    assert refused(s.with_overrides, {"events[0].agent": 7}).startswith("events[0].agent: no agent 7")
    assert refused(s.with_overrides, {"events[5].agent": 1}).startswith("events[5]: events has 1 entry, no [5]")
    assert "durration" in refused(s.with_overrides, {"durration": 1.0})
    assert refused(s.with_overrides, {"duration": "long"}).startswith("duration:")
    assert refused(s.with_overrides, {"controller.k[1]": float("nan")}).startswith("controller.k[1]:")
    assert refused(s.with_overrides, {"duration": None}) == "duration: None has no TOML value"
    assert refused(s.with_overrides, {"controller.k": [1.0, object()]}).startswith("controller.k[1]: cannot take a Python object")
    assert refused(s.with_overrides, {"duration": 2**70}) == f"duration: integer {2**70} does not fit in 64 bits"
    assert refused(s.with_overrides, {3: 1}).startswith("overrides: field paths must be strings")
    assert refused(s.with_overrides, [("duration", 1)]).startswith("overrides: expected a dict")
    assert refused(s.with_overrides, {"a..b": 1}).startswith("a..b: not a field path")
    # numpy values are their Python equivalents.
    t = s.with_overrides({"controller.k": np.full(6, 200.0), "events[0].agent": np.int64(1)})
    assert t.to_dict()["controller"]["k"] == [200.0] * 6


def test_override_messages_are_the_same_file_edits() -> None:
    """An override is refused with the message the same edit to the TOML file gets, but for
    the file's line number."""
    s = ct.Scenario("paper-hexarotor")
    text = s.to_toml()
    edited = re.sub(r"(?m)^agent = 0$", "agent = 7", text, count=1)
    assert edited != text
    from_file = refused(ct.Scenario.from_toml, edited)
    from_override = refused(s.with_overrides, {"events[0].agent": 7})
    assert re.sub(r" \(line \d+\)", "", from_file) == from_override


def test_scenario_and_run_refusals(tmp_path: pathlib.Path) -> None:
    assert "neither a built-in" in refused(ct.Scenario, "paper-blimp")
    assert refused(ct.Scenario.from_toml, "duration = ").startswith("line 1")
    assert refused(ct.run, "paper-tug", plant="mujoco").startswith("plant: mujoco is not available from Python")
    assert refused(ct.run, "paper-tug", plant="bullet").startswith('plant: unknown plant "bullet"')
    assert refused(ct.run, 3.5).startswith("scenario: expected a Scenario")
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert refused(ct.run, "paper-tug", out=blocked / "sub").startswith("--out:")


def test_verify_refusals() -> None:
    assert refused(ct.verify, samples=0) == "samples: must be in 1..=10000000, got 0"
    assert refused(ct.verify, bodies=-3) == "bodies: must be in 1..=10000000, got -3"
    assert refused(ct.verify, seed=-1).startswith("seed: must be in 0..2^64")
    assert refused(ct.verify, samples=1.5).startswith("samples: expected an integer")
    assert refused(ct.verify, gravity="jupiter").startswith("gravity must be earth, moon, mars, zero")
    assert refused(ct.verify, gravity=-9.8).startswith("gravity must be")
