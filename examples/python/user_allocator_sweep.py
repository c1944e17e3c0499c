"""Your allocation method flown in a mission and a 50-run loss sweep: a clipped pseudo-inverse."""
import numpy as np

import cotransport as ct


def clipped_pinv(desired, problem):
    lo, hi = problem.bounds()
    return np.clip(problem.unconstrained(desired), lo, hi)


run = ct.run("paper-hexarotor", allocator=clipped_pinv)
rows = ct.Sweep("paper-hexarotor-losses").run(shard="1/30", allocator=clipped_pinv)
print(run.summary["allocator"], sum(r["status"] == "held" for r in rows), "of", len(rows), "held")
