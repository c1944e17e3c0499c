"""cotransport from Python: allocators, vehicles, scenarios, missions, the robots' controllers
to step in a loop of one's own (``Team``), sweeps and proof checks.

Decentralized adaptive cooperative transport of unknown payloads by fully actuated robots
(the Rust workspace ``cotransport``). Arrays in and out are numpy ``float64``; SI units
throughout (N, N m, kg, s, rad). Every refusal raises ``ValueError`` with the CLI's one-line
message naming the field by its path.

Monte-Carlo sweeps run here on every core or over a ``dask.distributed`` cluster
(``sweep(spec, client=client)``), giving the same table either way.

>>> import cotransport as ct
>>> alloc = ct.Allocator("hexarotor")
>>> a = alloc.allocate([0, 0, 90, 10, -5, 0])
>>> a.status
'solved'
"""

from cotransport._cotransport import (
    METHODS,
    PRESETS,
    SCENARIOS,
    STATUS_NAMES,
    SWEEPS,
    Allocation,
    AllocationBatch,
    AllocationProblem,
    Allocator,
    Run,
    Scenario,
    Sweep,
    Team,
    TeamStep,
    Vehicle,
    __version__,
    alloc_bench,
    run,
    verify,
)
from cotransport._sweep import SweepResult, sweep

#: Names defined in Python around the extension module (the rest are the module's).
_PYTHON_NAMES = ("SweepResult", "sweep")

__all__ = [
    "METHODS",
    "PRESETS",
    "SCENARIOS",
    "STATUS_NAMES",
    "SWEEPS",
    "Allocation",
    "AllocationBatch",
    "AllocationProblem",
    "Allocator",
    "Run",
    "Scenario",
    "Sweep",
    "SweepResult",
    "Team",
    "TeamStep",
    "Vehicle",
    "__version__",
    "alloc_bench",
    "run",
    "sweep",
    "verify",
]
