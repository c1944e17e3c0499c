"""`Allocator.weights` is what the allocator uses: where the given weights leave the actuator
weights and the preferred commands empty, their defaults are filled in — W_u = 1/(u_max −
u_min) and u_pref the command nearest zero in range — and given ones come back as given."""

from __future__ import annotations

import numpy as np
import pytest

import cotransport as ct

FULLY_ACTUATED = [p for p in ct.PRESETS if p != "quadrotor"]


@pytest.mark.parametrize("preset", FULLY_ACTUATED)
def test_defaults_are_filled_in(preset: str) -> None:
    vehicle = ct.Vehicle(preset)
    lo, hi = vehicle.bounds()
    w = ct.Allocator(vehicle).weights
    assert w["axis"] == [1.0] * 6
    assert w["regularization"] == 1e-6
    np.testing.assert_array_equal(np.asarray(w["actuator"]), 1.0 / (hi - lo))
    np.testing.assert_array_equal(np.asarray(w["preferred"]), np.clip(0.0, lo, hi))


def test_given_weights_come_back_as_given() -> None:
    vehicle = ct.Vehicle("hexarotor")
    lo, hi = vehicle.bounds()
    given = {
        "axis": [1.0, 1.0, 2.0, 0.5, 0.5, 0.5],
        "regularization": 1e-4,
        "actuator": [float(x) for x in 2.0 / (hi - lo)],
        "preferred": [float(x) for x in 0.5 * (lo + hi)],
    }
    assert ct.Allocator(vehicle, weights=given).weights == given
