"""Monte-Carlo sweeps from Python, here on every core or over a ``dask.distributed`` cluster.

Each run's row depends on the sweep and its index alone (crates/cotransport-sweep), so the
runs can be computed anywhere and in any order: ``sweep(spec)`` runs them in Rust on every
core; ``sweep(spec, client=client)`` maps the run indices over a Dask cluster, each worker
process rebuilding the sweep once from its canonical text (``_run_one``), and gathers the
rows. Either way the rows make the same table, and with ``out`` the same folder, as
``cotransport sweep --out`` writes (``runs.parquet`` and ``runs.csv`` byte for byte).
"""

from __future__ import annotations

import functools
import os
import pathlib
from dataclasses import dataclass, field
from typing import Any, Optional, Union

import numpy as np

from cotransport._cotransport import Sweep

STATUSES = ("held", "lost", "diverged", "refused")


@functools.lru_cache(maxsize=8)
def _sweep_of(canonical: str) -> Sweep:
    """The sweep of a canonical text, built once per process (the workers' cache)."""
    return Sweep.from_canonical(canonical)


def _run_one(canonical: str, index: int) -> dict[str, Any]:
    """Run ``index`` of the sweep whose canonical text is ``canonical``: its row dict.

    Module-level, so that Dask pickles it by reference; the sweep is rebuilt once per worker
    process and kept (``_sweep_of``). The mission runs without the GIL.
    """
    return _sweep_of(canonical).run_one(index)


@dataclass
class SweepResult:
    """What ``sweep`` returns: the table, the rows it was made from, counts and files.

    ``table`` maps each column's name (in ``runs.csv``'s order) to its values: numbers as
    float64 arrays (NaN where a run has none), booleans and text as lists; ``columns`` is its
    data dictionary (``columns.json``); ``rows`` the row dicts in run order; ``counts`` the runs
    per status; ``files`` what was written into ``out`` (empty without it).
    """

    sweep: Sweep
    rows: list[dict[str, Any]]
    table: dict[str, Union[np.ndarray, list[Any]]]
    columns: list[dict[str, Any]]
    counts: dict[str, int]
    files: list[pathlib.Path] = field(default_factory=list)
    out: Optional[pathlib.Path] = None

    def held_rate(self) -> float:
        """Held runs over runs that were not refused (NaN if every run was refused)."""
        ran = self.counts["runs"] - self.counts["refused"]
        return self.counts["held"] / ran if ran else float("nan")

    def __len__(self) -> int:
        return len(self.rows)


def _counts(rows: list[dict[str, Any]]) -> dict[str, int]:
    counts = {"runs": len(rows), **{s: 0 for s in STATUSES}}
    for r in rows:
        counts[r["status"]] += 1
    return counts


def sweep(
    spec: Union[str, os.PathLike[str], Sweep],
    out: Union[str, os.PathLike[str], None] = None,
    client: Any = None,
    jobs: Optional[int] = None,
) -> SweepResult:
    """Runs a sweep and returns its table (``SweepResult``).

    ``spec``: a ``Sweep``, a built-in sweep's name (``SWEEPS``) or a sweep TOML file's path.
    With ``client=None`` the runs go on ``jobs`` threads here (default: every core), in Rust
    without the GIL; with ``out`` exactly as ``cotransport sweep SPEC --out OUT`` (journal,
    resuming). With a ``dask.distributed.Client``, the run indices are mapped over its
    workers (``client.map`` of ``_run_one``; the canonical text is scattered once) and the
    gathered rows are written into ``out`` as one folder. Both give the same table, row for
    row. Refusals raise ``ValueError`` naming the field.
    """
    sw = spec if isinstance(spec, Sweep) else Sweep(spec)
    target = None if out is None else pathlib.Path(out)
    if client is None:
        rows = sw.run(out=target, jobs=jobs)
        files = sorted(target.iterdir()) if target is not None else []
    else:
        if jobs is not None:
            raise ValueError("jobs: not used with a Dask client (the cluster's workers run the runs)")
        text = client.scatter(sw.canonical, broadcast=True)
        futures = client.map(_run_one, [text] * len(sw), range(len(sw)), pure=False)
        rows = sorted(client.gather(futures), key=lambda r: r["run"])
        files = sw.write(target, rows) if target is not None else []
    return SweepResult(
        sweep=sw,
        rows=rows,
        table=sw.table(rows),
        columns=sw.columns(),
        counts=_counts(rows),
        files=[pathlib.Path(f) for f in files],
        out=target,
    )
