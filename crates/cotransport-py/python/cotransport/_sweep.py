"""Monte-Carlo sweeps from Python, here on every core or over a ``dask.distributed`` cluster.

Each run's row depends on the sweep and its index alone (crates/cotransport-sweep), so the
runs can be computed anywhere and in any order: ``sweep(spec)`` runs them in Rust on every
core; ``sweep(spec, client=client)`` maps batches of consecutive runs over a Dask cluster
(one task per batch, not per run: a 30 s mission takes tens of milliseconds, about what a task
costs the scheduler), each worker process rebuilding the sweep once from its canonical text
(``_run_batch``), and gathers the rows. Either way the rows make the same table, and with ``out`` the same folder, as
``cotransport sweep --out`` writes (``runs.parquet`` and ``runs.csv`` byte for byte).
"""

from __future__ import annotations

import functools
import os
import pathlib
import pickle
from dataclasses import dataclass, field
from typing import Any, Optional, Union

import numpy as np

from cotransport._cotransport import Sweep

STATUSES = ("held", "lost", "diverged", "refused", "uncarriable")


@functools.lru_cache(maxsize=8)
def _sweep_of(canonical: str) -> Sweep:
    """The sweep of a canonical text, built once per process (the workers' cache)."""
    return Sweep.from_canonical(canonical)


def _run_batch(
    canonical: str, start: int, stop: int, allocator: Any = None
) -> list[dict[str, Any]]:
    """Runs ``start`` to ``stop - 1`` of the sweep whose canonical text is ``canonical``: their
    row dicts, every agent allocating through ``allocator`` if given.

    Module-level, so that Dask pickles it by reference; the sweep is rebuilt once per worker
    process and kept (``_sweep_of``). The missions run without the GIL.
    """
    return _sweep_of(canonical).run_batch(start, stop, allocator=allocator)


def batches(runs: int, batch: int) -> list[tuple[int, int]]:
    """``[start, stop)`` ranges of at most ``batch`` consecutive runs covering ``range(runs)``."""
    if batch < 1:
        raise ValueError(f"batch: must be at least 1, got {batch}")
    return [(a, min(a + batch, runs)) for a in range(0, runs, batch)]


@dataclass
class SweepResult:
    """What ``sweep`` returns: the table, the rows it was made from, counts and files.

    ``table`` maps each column's name (in ``runs.csv``'s order) to its values: numbers as
    float64 arrays (NaN where a run has none), booleans and text as lists; ``columns`` is its
    data dictionary (``columns.json``); ``rows`` the row dicts in run order; ``counts`` the runs
    per status; ``files`` the entries of ``out`` (its files and the ``worst/`` folder; empty
    without it).
    """

    sweep: Sweep
    rows: list[dict[str, Any]]
    table: dict[str, Union[np.ndarray, list[Any]]]
    columns: list[dict[str, Any]]
    counts: dict[str, int]
    files: list[pathlib.Path] = field(default_factory=list)
    out: Optional[pathlib.Path] = None

    def held_rate(self) -> float:
        """Held runs over runs that flew: not refused, not uncarriable (NaN if none flew)."""
        ran = self.counts["runs"] - self.counts["refused"] - self.counts["uncarriable"]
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
    batch: Optional[int] = None,
    allocator: Any = None,
) -> SweepResult:
    """Runs a sweep and returns its table (``SweepResult``).

    ``spec``: a ``Sweep``, a built-in sweep's name (``SWEEPS``) or a sweep TOML file's path.
    With ``client=None`` the runs go on ``jobs`` threads here (default: every core), in Rust
    without the GIL; with ``out`` exactly as ``cotransport sweep SPEC --out OUT`` (journal,
    resuming). With a ``dask.distributed.Client``, batches of ``batch`` consecutive runs
    (default: the runs split into four batches per worker thread, at most 200 runs each) are
    mapped over its workers (``client.map`` of ``_run_batch``; the canonical text is scattered
    once) and the gathered rows are written into ``out`` as one folder. Both give the same
    table, row for row. Refusals raise ``ValueError`` naming the field.

    ``allocator``: a callable ``allocator(desired, problem) -> commands`` every agent of every
    run allocates through instead of its scenario's ``[allocation] method`` (``sweep.json``
    names it). For a Dask client it must pickle (a function defined at a module's top level);
    one that does not is refused before anything runs.
    """
    sw = spec if isinstance(spec, Sweep) else Sweep(spec)
    target = None if out is None else pathlib.Path(out)
    if client is None:
        if batch is not None:
            raise ValueError("batch: only used with a Dask client (runs here share one pool)")
        rows = sw.run(out=target, jobs=jobs, allocator=allocator)
        files = sorted(target.iterdir()) if target is not None else []
    else:
        if jobs is not None:
            raise ValueError("jobs: not used with a Dask client (the cluster's workers run the runs)")
        if batch is None:
            threads = max(1, sum(client.nthreads().values()))
            batch = max(1, min(200, -(-len(sw) // (4 * threads))))
        if allocator is not None:
            try:
                pickle.dumps(allocator)
            except Exception as e:
                raise ValueError(
                    f"allocator: {allocator!r} cannot be pickled for the Dask workers ({e}); "
                    "define it at a module's top level"
                ) from None
        ranges = batches(len(sw), batch)
        text = client.scatter(sw.canonical, broadcast=True)
        futures = client.map(
            _run_batch,
            [text] * len(ranges),
            [a for a, _ in ranges],
            [b for _, b in ranges],
            [allocator] * len(ranges),
            pure=False,
        )
        rows = sorted((r for rs in client.gather(futures) for r in rs), key=lambda r: r["run"])
        if target is not None:
            sw.write(target, rows, allocator=allocator)
        # The folder's entries, as without a client (`worst/` is one entry).
        files = sorted(target.iterdir()) if target is not None else []
    return SweepResult(
        sweep=sw,
        rows=rows,
        table=sw.table(rows),
        columns=sw.columns(),
        counts=_counts(rows),
        files=[pathlib.Path(f) for f in files],
        out=target,
    )
