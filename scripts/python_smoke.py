"""Smoke test of an installed `cotransport` package, run by scripts/check-python-install.sh from
outside the source tree: the package must come from the interpreter's own environment, allocate
one wrench exactly, fly the default mission to its target and run a two-run sweep into a folder.
Prints one line per check; exits non-zero with the reason on the first failure."""

from __future__ import annotations

import pathlib
import sys
import tempfile

import numpy as np

import cotransport as ct


def fail(reason: str) -> None:
    print(f"python_smoke: {reason}", file=sys.stderr)
    sys.exit(1)


def main() -> None:
    module = pathlib.Path(ct.__file__).resolve()
    prefix = pathlib.Path(sys.prefix).resolve()
    if prefix not in module.parents:
        fail(f"cotransport imported from {module}, not from the environment {prefix}")
    print(f"import: cotransport {ct.__version__} from {module.parent}")

    wrench = np.array([0.0, 0.0, 90.0, 10.0, -5.0, 0.0])
    a = ct.Allocator("hexarotor", method="active-set").allocate(wrench)
    if a.status != "solved" or not np.allclose(a.realised, wrench, atol=1e-9):
        fail(f"allocate: status {a.status}, realised {a.realised} for {wrench}")
    print(f"allocate: {a.status}, |residual| {np.linalg.norm(a.residual):.1e} N")

    run = ct.run()
    last = run.summary["phases"][-1]
    if run.summary["scenario"] != "paper-hexarotor" or not last["position_final"] <= 0.01:
        fail(f"run: {run.summary['scenario']} ended {last['position_final']} m from its reference")
    print(f"run: {run.summary['scenario']}, final |p - p_d| {last['position_final']:.1e} m")

    spec = """
name = "smoke"
description = "two runs of the default mission: agent 0 or agent 2 lost"
base = "paper-hexarotor"

[[vary]]
path = "events[0].agent"
kind = "grid"
values = [0, 2]
"""
    with tempfile.TemporaryDirectory() as out:
        result = ct.sweep(ct.Sweep.from_toml(spec), out=out)
        names = {f.name for f in result.files}
        if result.counts["runs"] != 2 or result.counts["held"] != 2 or "runs.parquet" not in names:
            fail(f"sweep: counts {result.counts}, files {sorted(names)}")
    print(f"sweep: {result.counts['held']} of {result.counts['runs']} runs held")


if __name__ == "__main__":
    main()
