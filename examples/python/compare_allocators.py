"""Compare the allocators on a vehicle across a sweep of wrenches, and save the plot as PNG.

A researcher's starting point: hold hover thrust (f_z = m g) and sweep the roll torque τ_x
from zero to well beyond what the rotors can give, then ask each allocator of ``ct.METHODS`` (the exact
active set, Clarabel's interior point with its polish, the clipped pseudo-inverse and the classic
baselines) for every wrench
in one ``allocate_many`` call. The plot shows, against τ_x, the unrealised wrench ‖w − B u‖,
the objective J(u) and how many actuators sit on a bound, with the vehicle's roll authority at
that thrust (from ``Vehicle.analyse``) marked: below it the exact allocators realise the wrench,
above it they trade the shortfall optimally, and the clipped pseudo-inverse does neither.

    third_party/python/venv/bin/python examples/python/compare_allocators.py \
        [--vehicle hexarotor] [--axis 3] [--points 200] [--out compare_allocators.png]
"""

from __future__ import annotations

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cotransport as ct  # noqa: E402

AXES = ["f_x [N]", "f_y [N]", "f_z [N]", "τ_x [N m]", "τ_y [N m]", "τ_z [N m]"]
STYLE = {"active-set": ("C0", "-"), "clarabel": ("C1", "--"), "pseudo-inverse": ("C3", ":")}


def sweep(vehicle: ct.Vehicle, axis: int, points: int, g: float = 9.80665):
    """Wrenches at hover thrust (f_z = m g) with component `axis` from 0 to 2.5× the vehicle's
    authority along it, and that authority: for a torque axis at hover thrust with the other
    torques zero (``analyse``'s authority curve), for a force axis its largest value with the
    others held at the hover wrench (``axis_limits``). None where not attainable."""
    analysis = vehicle.analyse(gravity=g, thrusts=[vehicle.mass * g])
    if axis >= 3:
        authority = analysis["authority"][0][["roll", "pitch", "yaw"][axis - 3]]["positive"]
    else:
        authority = analysis["axis_limits"][2 * axis]["held"]
    top = 2.5 * (authority or 1.0)
    w = np.zeros((points, 6))
    w[:, 2] = vehicle.mass * g
    w[:, axis] = np.linspace(0.0, top, points) + (w[:, axis] if axis == 2 else 0.0)
    return w, authority


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--vehicle", default="hexarotor", help="preset name or JSON vehicle file")
    p.add_argument("--axis", type=int, default=3, help="swept wrench component, 0–5 (default 3: roll torque)")
    p.add_argument("--points", type=int, default=200)
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("compare_allocators.png"))
    args = p.parse_args()

    vehicle = ct.Vehicle(args.vehicle)
    w, authority = sweep(vehicle, args.axis, args.points)
    x = w[:, args.axis]
    fig, (ax_res, ax_obj, ax_sat) = plt.subplots(3, 1, sharex=True, figsize=(7.5, 8.5), constrained_layout=True)
    unit = AXES[args.axis].split("[")[1].rstrip("]")
    print(f"{vehicle.name}: {len(vehicle)} actuators, sweep of {AXES[args.axis]} at hover thrust {w[0, 2]:.1f} N; "
          f"authority {authority if authority is not None else float('nan'):.2f} {unit}")
    for method in ct.METHODS:
        batch = ct.Allocator(vehicle, method).allocate_many(w)
        shortfall = np.linalg.norm(batch.residual, axis=1)
        on_bound = np.count_nonzero(batch.bounds, axis=1)
        colour, line = STYLE.get(method, ("k", "-"))
        ax_res.plot(x, shortfall, color=colour, linestyle=line, label=method)
        ax_obj.semilogy(x, np.maximum(batch.objective, 1e-30), color=colour, linestyle=line, label=method)
        ax_sat.step(x, on_bound, where="mid", color=colour, linestyle=line, label=method)
        first = x[np.argmax(shortfall > 1e-6)] if np.any(shortfall > 1e-6) else float("nan")
        print(f"  {method:28s} largest ‖w − Bu‖ {shortfall.max():8.3f}, first shortfall > 1e-6 at "
              f"{AXES[args.axis].split()[0]} = {first:.2f}")
    for ax in (ax_res, ax_obj, ax_sat):
        if authority is not None:
            ax.axvline(authority, color="0.4", linewidth=0.8)
        ax.grid(True, linewidth=0.3)
    if authority is not None:
        ax_res.annotate(f"authority at hover thrust: {authority:.1f} {unit}", (authority, 0), xytext=(-6, 40), ha="right",
                        textcoords="offset points", fontsize=8, color="0.3")
    ax_res.set_ylabel("unrealised ‖w − B u‖ [N, N m]")
    ax_obj.set_ylabel("objective J(u) [–]")
    ax_sat.set_ylabel("actuators on a bound")
    ax_sat.set_xlabel(f"desired {AXES[args.axis]} (other components: hover thrust f_z = m g, zero)")
    ax_res.legend(loc="upper left")
    fig.suptitle(f"{vehicle.name}: allocators across a sweep of {AXES[args.axis].split()[0]}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120, metadata={"Title": f"cotransport allocators on {vehicle.name}", "Software": f"cotransport {ct.__version__}"})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
