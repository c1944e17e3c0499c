"""Property tests of the refusal paths (hypothesis): whatever a caller passes — any Python
value where a wrench, a batch, a vehicle, weights, an override, a name, a count, a sweep or a
sweep's rows are expected, mutated vehicle dicts and sweep rows, arbitrary override paths — the
package either answers or raises ValueError. Never another exception, never a crash, and never
`pyo3_runtime.PanicException` (a BaseException: it would escape `except Exception`), nor the
RuntimeError a caught panic becomes."""

from __future__ import annotations

import copy
import math
import os

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import cotransport as ct

# COTRANSPORT_HYPOTHESIS_EXAMPLES raises the count for a longer search (300 in CI).
EXAMPLES = int(os.environ.get("COTRANSPORT_HYPOTHESIS_EXAMPLES", "300"))
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])

floats = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([0.0, -0.0, 1e-300, 1e154, 1e300, -1e308])
scalars = st.none() | st.booleans() | st.integers(min_value=-(2**80), max_value=2**80) | floats | st.text(max_size=8)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=8) | st.tuples(inner, inner) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=20,
)
anything = values | st.builds(object) | hnp.arrays(hnp.floating_dtypes() | hnp.integer_dtypes(), hnp.array_shapes(min_dims=0, max_dims=3, max_side=8))


def answers_or_refuses(call, *args, **kwargs):
    """Calls; returns the result, or None when refused with ValueError. Anything else fails."""
    try:
        return call(*args, **kwargs)
    except ValueError as e:
        message = str(e)
        assert message and "\n" not in message, repr(message)
        assert "internal error" not in message
        return None
    except BaseException as e:  # noqa: BLE001 - PanicException is a BaseException
        raise AssertionError(f"{type(e).__module__}.{type(e).__name__}: {e}") from e


HEX = ct.Allocator("hexarotor")
TUG = ct.Allocator("space-tug", "clarabel")
CLIP = ct.Allocator("space-tug-12", "pseudo-inverse")
BASE = ct.Vehicle("hexarotor").to_dict()
SCENARIO = ct.Scenario("paper-tug")


@SETTINGS
@given(w=anything | st.lists(floats, min_size=6, max_size=6) | hnp.arrays(np.float64, 6, elements=floats))
def test_any_wrench(w) -> None:
    for a in (HEX, TUG, CLIP):
        r = answers_or_refuses(a.allocate, w)
        if r is not None:
            assert np.all(np.isfinite(r.commands)) and math.isfinite(r.objective)


@SETTINGS
@given(w=anything | hnp.arrays(np.float64, st.tuples(st.integers(0, 5), st.integers(5, 7)), elements=floats))
def test_any_batch(w) -> None:
    for a in (HEX, TUG):
        r = answers_or_refuses(a.allocate_many, w)
        if r is not None:
            assert np.all(np.isfinite(r.commands)) and np.all(np.isfinite(r.objective))


paths = st.lists(st.sampled_from(["actuators", 0, 3, 5, "k_f", "k_m", "speed", "axis", "position", "spin", "kind", "body", "mass", "com", "inertia_com", "mounting", "gripper_offset", "name", 1, 2]), min_size=1, max_size=4)


def put(tree, path, value):
    """tree with value at path (where the path leads somewhere)."""
    here = tree
    for step in path[:-1]:
        try:
            here = here[step]
        except (KeyError, IndexError, TypeError, ValueError):
            return tree
    try:
        here[path[-1]] = value
    except (IndexError, TypeError, ValueError):  # not a container, or a numpy array refusing
        pass
    return tree


@SETTINGS
@given(edits=st.lists(st.tuples(paths, anything), min_size=1, max_size=3))
def test_any_vehicle_edit(edits) -> None:
    d = copy.deepcopy(BASE)
    for path, value in edits:
        d = put(d, path, value)
    v = answers_or_refuses(ct.Vehicle, d)
    if v is not None:
        a = answers_or_refuses(ct.Allocator, v)
        if a is not None:
            answers_or_refuses(a.allocate, [0, 0, 50, 1, 1, 1])


@SETTINGS
@given(spec=anything, method=anything, weights=anything | st.fixed_dictionaries({}, optional={"axis": anything, "regularization": anything, "actuator": anything, "preferred": anything}))
def test_any_allocator_arguments(spec, method, weights) -> None:
    answers_or_refuses(ct.Allocator, spec)
    answers_or_refuses(ct.Allocator, "hexarotor", method)
    answers_or_refuses(ct.Allocator, "space-tug", "active-set", weights)
    answers_or_refuses(ct.Vehicle.from_json, spec)
    answers_or_refuses(ct.Vehicle.preset, spec)


override_paths = st.sampled_from(["duration", "events[0].agent", "events[0].at", "events[0].kind", "controller.k[3]", "controller.k", "controller.beta", "controller.sharing", "agents[1].vehicle", "agents[0].grasp", "payload.mass", "control_period", "physics_step", "noise.seed", "allocation.method", "allocation.weights.regularization", "events[9]", "agents", "nope", "", "a..b", "x[", "events[-1]"]) | st.text(max_size=12)


@SETTINGS
@given(overrides=st.dictionaries(override_paths, anything, max_size=3))
def test_any_override(overrides) -> None:
    s = answers_or_refuses(SCENARIO.with_overrides, overrides)
    if s is not None:
        assert isinstance(s.to_toml(), str)


@settings(max_examples=60, deadline=None)
@given(samples=anything, bodies=anything, seed=anything, gravity=anything)
def test_any_verify_arguments(samples, bodies, seed, gravity) -> None:
    # Only the refusals run: a count that is accepted is replaced by a small one.
    def small(x):
        return 3 if isinstance(x, (int, np.integer)) and not isinstance(x, bool) and 1 <= x <= 10**7 else x

    answers_or_refuses(ct.verify, small(samples), small(bodies), seed, gravity)


@SETTINGS
@given(name=anything, plant=anything, out=anything)
def test_any_run_arguments(name, plant, out) -> None:
    # Accepted arguments would start a mission: only refusals are driven here (a scenario name
    # or path that exists, the rigid plant and no folder are swapped for a bad plant).
    if plant is None or (isinstance(plant, str) and plant == "rigid"):
        plant = "none"
    answers_or_refuses(ct.run, name, plant, out)
    answers_or_refuses(ct.Scenario, name)
    answers_or_refuses(ct.Scenario.from_toml, name)


HEXAROTOR = ct.Vehicle("hexarotor")


@settings(max_examples=max(EXAMPLES // 5, 20), deadline=None)
@given(gravity=anything | floats, thrusts=anything | st.lists(floats, max_size=4))
def test_any_analysis_arguments(gravity, thrusts) -> None:
    answers_or_refuses(HEXAROTOR.analyse, gravity, thrusts)
    answers_or_refuses(HEXAROTOR.torque_svg, gravity)


SWEEP = ct.Sweep("paper-hexarotor-losses")
ROW = SWEEP.run_one(0)
row_keys = st.sampled_from(sorted(ROW) + ["metrics.final_v_j", "metrics.ticks", "parameters.0", "other"])


@SETTINGS
@given(spec=anything, index=anything, edits=st.lists(st.tuples(row_keys, anything), max_size=3))
def test_any_sweep_arguments(spec, index, edits) -> None:
    # Sweeps from anything; runs only by index refusals (an accepted index would start a
    # mission: scenario() is asked instead); rows mutated field by field into table().
    answers_or_refuses(ct.Sweep, spec)
    answers_or_refuses(ct.Sweep.from_toml, spec)
    answers_or_refuses(ct.Sweep.from_canonical, spec)
    answers_or_refuses(SWEEP.scenario, index)
    if not (isinstance(index, (int, np.integer)) and 0 <= index < len(SWEEP)):
        answers_or_refuses(SWEEP.run_one, index)
    row = copy.deepcopy(ROW)
    for key, value in edits:
        head, _, tail = key.partition(".")
        if not tail:
            row[head] = value
        elif isinstance(row.get(head), dict):
            row[head][tail] = value
        elif isinstance(row.get(head), list) and row[head]:
            row[head][0] = value
    table = answers_or_refuses(SWEEP.table, [row])
    if table is not None:
        assert list(table) == [c["name"] for c in SWEEP.columns()]
    answers_or_refuses(SWEEP.table, spec)
