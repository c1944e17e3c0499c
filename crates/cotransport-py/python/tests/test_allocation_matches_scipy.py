"""The allocators' answers against scipy's bounded least squares, on random vehicles.

The allocation QP is ``min ‖W_w(B u − w)‖² + ε‖W_u(u − u_pref)‖²`` with ``u_min ≤ u ≤ u_max``,
the least-squares problem ``min ‖A u − b‖²`` with ``A = [W_w B; √ε W_u]`` and
``b = [W_w w; √ε W_u u_pref]``. ``scipy.optimize.lsq_linear`` (BVLS, an exact active-set
method independent of ours) solves the same problem; the active set's answer must satisfy the
KKT conditions evaluated here (gradient zero on free commands, pointing out of the box on the
bounded ones) and reach scipy's objective. Random vehicles are 7–10 thrusters (one- or two-way)
and reaction wheels at random places and directions; wrenches are drawn inside, on the
boundary (``B u`` with ``u`` on a face or vertex of the box: saturated exactly) and outside the
attainable set (seeded, so every run checks the same cases).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

import cotransport as ct

SEED = 20260614
VEHICLES = 40
WRENCHES = 12


def random_vehicle(rng: np.random.Generator) -> ct.Vehicle | None:
    """A random redundant vehicle (None when it is not fully actuated)."""
    base = ct.Vehicle("space-tug").to_dict()
    actuators = []
    for _ in range(int(rng.integers(7, 11))):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        if rng.random() < 0.8:
            actuators.append(
                {
                    "kind": "thruster",
                    "position": rng.uniform(-0.5, 0.5, size=3).tolist(),
                    "direction": d.tolist(),
                    "max_thrust": float(rng.uniform(0.5, 5.0)),
                    "two_way": bool(rng.random() < 0.3),
                }
            )
        else:
            actuators.append(
                {"kind": "reaction_wheel", "axis": d.tolist(), "max_torque": float(rng.uniform(0.2, 2.0))}
            )
    base["actuators"] = actuators
    base["name"] = "random"
    try:
        return ct.Vehicle(base)
    except ValueError as e:
        assert "not fully actuated" in str(e), e
        return None


def stacked(b: np.ndarray, lo: np.ndarray, hi: np.ndarray, axis: np.ndarray, eps: float):
    """A = [W_w B; √ε W_u] and the function w ↦ b, with the default W_u and u_pref."""
    k = b.shape[1]
    wu = 1.0 / (hi - lo)
    pref = np.clip(0.0, lo, hi)
    a = np.vstack([axis[:, None] * b, np.sqrt(eps) * np.diag(wu)])

    def rhs(w: np.ndarray) -> np.ndarray:
        return np.concatenate([axis * w, np.sqrt(eps) * wu * pref])

    assert a.shape == (6 + k, k)
    return a, rhs


def wrenches(rng: np.random.Generator, b: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """Inside, on a face or vertex of the attainable set, and outside it."""
    k = b.shape[1]
    out = []
    for i in range(WRENCHES):
        t = rng.uniform(0.2, 0.8, size=k)
        kind = i % 3
        if kind == 1:  # on the boundary: some commands at a bound
            on = rng.random(k) < 0.5
            t[on] = rng.integers(0, 2, size=int(on.sum()))
        u = lo + t * (hi - lo)
        w = b @ u
        if kind == 2:  # far out
            w = w * 3.0 + rng.normal(size=6)
        out.append((kind, w))
    return out


def kkt_violation(a: np.ndarray, r: np.ndarray, u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Largest violation of the KKT conditions of min ‖A u − b‖², in units of the gradient's
    round-off scale ‖A‖(‖A‖‖u‖ + ‖b‖)."""
    g = 2.0 * a.T @ r
    span = hi - lo
    at_lo = u <= lo + 1e-7 * span
    at_hi = u >= hi - 1e-7 * span
    free = ~(at_lo | at_hi)
    v = np.zeros_like(g)
    v[free] = np.abs(g[free])
    v[at_lo] = np.maximum(-g[at_lo], 0.0)  # at the lower bound: g ≥ 0
    v[at_hi] = np.maximum(g[at_hi], 0.0)  # at the upper bound g ≤ 0
    return float(v.max())


@pytest.mark.parametrize("weights", ["default", "random"])
def test_active_set_meets_kkt_and_scipys_objective(weights: str) -> None:
    rng = np.random.default_rng(SEED if weights == "default" else SEED + 1)
    checked = boundary = 0
    worst_kkt = worst_obj = 0.0
    for _ in range(VEHICLES):
        v = random_vehicle(rng)
        if v is None:
            continue
        b = v.effectiveness()
        lo, hi = v.bounds()
        axis = np.ones(6) if weights == "default" else 10.0 ** rng.uniform(-1, 2, size=6)
        eps = 1e-6 if weights == "default" else float(10.0 ** rng.uniform(-9, -3))
        alloc = ct.Allocator(v, "active-set", {"axis": axis.tolist(), "regularization": eps})
        a_mat, rhs = stacked(b, lo, hi, axis, eps)
        norm_a = np.linalg.norm(a_mat, 2)
        for kind, w in wrenches(rng, b, lo, hi):
            ours = alloc.allocate(w)
            u = ours.commands
            assert np.all(u >= lo) and np.all(u <= hi)
            bvec = rhs(w)
            r = a_mat @ u - bvec
            # Our objective is the least-squares one.
            assert ours.objective == pytest.approx(r @ r, rel=1e-10, abs=1e-14 * (bvec @ bvec))
            np.testing.assert_allclose(ours.realised, b @ u, rtol=1e-12, atol=1e-12 * np.abs(w).max())
            np.testing.assert_allclose(ours.residual, w - ours.realised, rtol=0, atol=1e-12 * np.abs(w).max())
            scale = norm_a * (norm_a * np.linalg.norm(u) + np.linalg.norm(bvec))
            kkt = kkt_violation(a_mat, r, u, lo, hi) / scale
            ref = lsq_linear(a_mat, bvec, bounds=(lo, hi), method="bvls", tol=1e-14)
            jr = float(np.sum((a_mat @ ref.x - bvec) ** 2))
            # Never worse than scipy's, and equal to it to round-off.
            obj = (ours.objective - jr) / max(bvec @ bvec, 1e-300)
            assert kkt <= 1e-9, (kind, kkt, ours, w)
            assert obj <= 1e-10, (kind, ours.objective, jr)
            worst_kkt, worst_obj = max(worst_kkt, kkt), max(worst_obj, abs(obj))
            checked += 1
            boundary += int(kind == 1 and np.any(ours.bounds != 0))
    assert checked >= 300, checked
    assert boundary >= 50, boundary  # wrenches exactly on the attainable set's boundary
    print(f"{checked} cases ({boundary} on the boundary): worst KKT {worst_kkt:.1e}, objective {worst_obj:.1e}")


def test_polished_clarabel_and_pseudo_inverse_are_feasible_and_ordered() -> None:
    """Clarabel (polished) reaches the active set's objective; the clipped pseudo-inverse is
    never better than the optimum."""
    rng = np.random.default_rng(SEED + 2)
    n = 0
    for _ in range(10):
        v = random_vehicle(rng)
        if v is None:
            continue
        lo, hi = v.bounds()
        exact = ct.Allocator(v, "active-set")
        qp = ct.Allocator(v, "clarabel")
        clip = ct.Allocator(v, "pseudo-inverse")
        for _, w in wrenches(rng, v.effectiveness(), lo, hi):
            e, q, c = exact.allocate(w), qp.allocate(w), clip.allocate(w)
            scale = max(float(w @ w), 1.0)
            assert q.objective == pytest.approx(e.objective, abs=1e-9 * scale)
            assert c.objective >= e.objective - 1e-12 * scale
            for r in (q, c):
                assert np.all(r.commands >= lo) and np.all(r.commands <= hi)
            n += 1
    assert n >= 60
