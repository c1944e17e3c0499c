"""`allocate_many` on an (N, 6) array equals `allocate` row by row (same warm starts, same
order), field for field and bit for bit, for every method and preset."""

from __future__ import annotations

import numpy as np
import pytest

import cotransport as ct

FULLY_ACTUATED = [p for p in ct.PRESETS if p != "quadrotor"]


def sweep(vehicle: ct.Vehicle, n: int, seed: int) -> np.ndarray:
    """n wrenches B u: even rows with u inside its range, odd rows from half a range below to
    half above (mostly out of reach)."""
    rng = np.random.default_rng(seed)
    lo, hi = vehicle.bounds()
    t = rng.uniform(-0.5, 1.5, size=(n, len(vehicle)))
    t[::2] = rng.uniform(0.2, 0.8, size=(len(t[::2]), len(vehicle)))
    return (lo + t * (hi - lo)) @ vehicle.effectiveness().T


@pytest.mark.parametrize("method", ct.METHODS)
@pytest.mark.parametrize("preset", FULLY_ACTUATED)
def test_batch_equals_one_by_one(preset: str, method: str) -> None:
    v = ct.Vehicle(preset)
    w = sweep(v, 200, seed=len(preset))
    batch = ct.Allocator(v, method).allocate_many(w)
    single = ct.Allocator(v, method)
    rows = [single.allocate(row) for row in w]
    k = len(v)
    assert len(batch) == len(w)
    assert batch.commands.shape == (len(w), k) and batch.speeds.shape == (len(w), k)
    assert batch.realised.shape == batch.residual.shape == (len(w), 6)
    np.testing.assert_array_equal(batch.commands, np.array([r.commands for r in rows]))
    np.testing.assert_array_equal(batch.realised, np.array([r.realised for r in rows]))
    np.testing.assert_array_equal(batch.residual, np.array([r.residual for r in rows]))
    np.testing.assert_array_equal(batch.bounds, np.array([r.bounds for r in rows]))
    np.testing.assert_array_equal(batch.objective, np.array([r.objective for r in rows]))
    np.testing.assert_array_equal(batch.iterations, np.array([r.iterations for r in rows]))
    np.testing.assert_array_equal(batch.speeds, np.array([r.speeds for r in rows]))  # NaN == NaN here
    assert [ct.STATUS_NAMES[s] for s in batch.status] == [r.status for r in rows]
    assert batch.reasons == [(i, r.reason) for i, r in enumerate(rows) if r.reason is not None]
    # Some rows are realised, some are out of reach: both paths are compared (the clipped
    # pseudo-inverse realises few of the tugs' wrenches: it clips one-way thrusters; the fixed
    # point's 100 iterations from an unrelated row stop short of most).
    short = np.linalg.norm(batch.residual, axis=1) > 1e-3 * np.maximum(np.linalg.norm(w, axis=1), 1.0)
    assert np.any(short) and (method in ("pseudo-inverse", "fixed-point") or not np.all(short))
    assert np.any(batch.bounds != 0)


def test_inputs_of_other_layouts_give_the_same_answers() -> None:
    v = ct.Vehicle("hexarotor")
    w = sweep(v, 20, seed=1)
    ref = ct.Allocator(v).allocate_many(w).commands
    strided = np.repeat(w, 2, axis=0)[::2]
    assert not strided.flags.c_contiguous
    for other in (w.tolist(), np.asfortranarray(w), strided, tuple(map(tuple, w))):
        np.testing.assert_array_equal(ct.Allocator(v).allocate_many(other).commands, ref)
    wide = np.zeros((len(w), 12))
    wide[:, ::2] = w
    np.testing.assert_array_equal(ct.Allocator(v).allocate_many(wide[:, ::2]).commands, ref)
    a = ct.Allocator(v)
    one = a.allocate(w[0]).commands
    for form in (w[0].tolist(), tuple(w[0]), list(map(np.float64, w[0]))):
        np.testing.assert_array_equal(ct.Allocator(v).allocate(form).commands, one)


def test_empty_batch() -> None:
    batch = ct.Allocator("hexarotor").allocate_many(np.zeros((0, 6)))
    assert len(batch) == 0 and batch.commands.shape == (0, 6)


def test_single_answer_matches_the_cli_json_shape() -> None:
    a = ct.Allocator("hexarotor").allocate([0, 0, 90, 10, -5, 0])
    d = a.to_dict()
    assert set(d) == {"vehicle", "solver", "commands", "realised", "residual", "bounds", "status", "iterations", "objective", "speeds"}
    assert d["vehicle"] == "hexarotor" and d["solver"] == "active-set"
    np.testing.assert_array_equal(np.array(d["speeds"]), a.speeds)
