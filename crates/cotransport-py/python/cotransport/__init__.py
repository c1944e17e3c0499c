"""cotransport from Python: allocators, vehicles, scenarios, missions and proof checks.

Decentralized adaptive cooperative transport of unknown payloads by fully actuated robots
(the Rust workspace ``cotransport``). Arrays in and out are numpy ``float64``; SI units
throughout (N, N m, kg, s, rad). Every refusal raises ``ValueError`` with the CLI's one-line
message naming the field by its path.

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
    Allocation,
    AllocationBatch,
    Allocator,
    Run,
    Scenario,
    Vehicle,
    __version__,
    run,
    verify,
)

__all__ = [
    "METHODS",
    "PRESETS",
    "SCENARIOS",
    "STATUS_NAMES",
    "Allocation",
    "AllocationBatch",
    "Allocator",
    "Run",
    "Scenario",
    "Vehicle",
    "__version__",
    "run",
    "verify",
]
