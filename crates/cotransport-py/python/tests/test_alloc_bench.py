"""``cotransport.alloc_bench`` runs the allocation benchmark with a Python allocator among its
methods: the numpy clipped pseudo-inverse scores exactly as the built-in one does on every row
(same exact counts and gaps), a numpy method that is off by a fraction of every range is never
exact, one that raises fails every solve; the files the CLI writes are written; bad arguments
are refused with one line naming them."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import cotransport as ct


def clipped_pinv(desired, problem):
    lo, hi = problem.bounds()
    return np.clip(problem.unconstrained(desired), lo, hi)


def nudged(desired, problem):
    lo, hi = problem.bounds()
    return np.clip(problem.unconstrained(desired) + 1e-3 * (hi - lo), lo, hi)


def broken(desired, problem):
    raise RuntimeError("no answer")


def test_a_numpy_method_is_scored_beside_the_built_in_ones(tmp_path: pathlib.Path) -> None:
    out = tmp_path / "bench"
    result = ct.alloc_bench(
        out=out,
        wrenches=20,
        presets=False,
        vehicles=["hexarotor", "space-tug"],
        methods=["active-set", "pseudo-inverse"],
        classes=["interior", "outside", "ticks"],
        allocators={"numpy-pinv": clipped_pinv, "nudged": nudged, "broken": broken},
    )
    rows = result["rows"]
    assert {r["method"] for r in rows} == {"active-set", "pseudo-inverse", "numpy-pinv", "nudged", "broken"}
    by = {(r["case"], r["class"], r["method"]): r for r in rows}
    keys = {(r["case"], r["class"]) for r in rows}
    assert len(keys) == 2 * 3 * 3
    for case, cls in keys:
        ours = by[(case, cls, "pseudo-inverse")]
        mine = by[(case, cls, "numpy-pinv")]
        assert mine["exact"] == ours["exact"], (case, cls)
        assert mine["gap_rel_max"] == pytest.approx(ours["gap_rel_max"], rel=1e-9, abs=1e-12)
        assert by[(case, cls, "active-set")]["exact"] == 20
        assert by[(case, cls, "broken")]["failed"] == 20
        assert by[(case, cls, "broken")]["exact"] == 0
        assert by[(case, cls, "nudged")]["exact"] < 20
    assert "numpy-pinv" in result["markdown"]
    assert {d["name"] for d in result["dictionary"]} == set(rows[0])
    for name in ["results.parquet", "results.csv", "columns.json", "suite.json", "summary.md", "profiles.svg"]:
        assert (out / name).is_file(), name


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        ({"wrenches": 0}, "wrenches: must be at least 1"),
        ({"methods": ["simplex"]}, "methods[0]: unknown method"),
        ({"classes": ["edge"]}, "classes[0]: unknown class"),
        ({"vehicles": ["hexarotor"]}, "already in the suite"),
        ({"allocators": {"x": 3}}, "allocators[\"x\"]"),
        ({"allocators": 3}, "allocators: expected a dict"),
    ],
)
def test_bad_arguments_are_refused_in_one_line(kwargs, needle) -> None:
    with pytest.raises(ValueError) as e:
        ct.alloc_bench(wrenches=kwargs.pop("wrenches", 5), **kwargs)
    message = str(e.value)
    assert needle in message and "\n" not in message, message
