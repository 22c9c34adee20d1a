"""Discharge of an axisymmetric silo, a cylinder over a converging conical
hopper, with the granular-temperature model (MODELS 2.5, 7; thesis 3.5).

    python examples/silo_discharge.py [--out results/silo_discharge] [--quick]

Scene (granular.Silo defaults): thesis Table 3.1 material (mu 0.3,
theta_star 10, eta_0 = k_0 = 1 1/s, rho 1000 kg/m^3, d 3 mm), a cylinder of
radius 0.1 m and height 0.6 m over a 20 deg hopper to an outlet of radius
0.02 m, Navier slip walls (lambda = 1 d), outlet velocity 5 cm/s, material
entering the stress-free top at theta 0.5. The steady discharge comes by
continuation in the outlet velocity.

It shows: the speed on a log colour scale (fast over the outlet, slow in
the wall band), plug flow with a wall shear band in the cylinder (the
velocity across the radius at mid-height), the theta field (hot in the
band and the hopper, cold in the plug), and the wall normal stress along the wall:
Janssen-like saturation with depth in the cylinder, a peak at the
cylinder-hopper transition and decay towards the outlet, with the Janssen
fit of the cylinder and the Walker fit of the hopper (granular.analysis)
and the friction angles they imply. Before that, the onset of discharge as
a transient (backward Euler, the outlet velocity ramped from rest over
20 s): the wall stress goes from hydrostatic at rest (peak at the outlet)
through tension while the cold, stiff material is set moving (the
incompressible pseudo-fluid can pull; a granular material cannot) to the
discharging profile with its peak at the transition.

Writes to --out: silo.h5 and silo.xdmf (fields for ParaView), silo.json
(wall profile, fits, solver statistics) and silo_discharge.png. Under
mpirun the grid is distributed over the ranks; rank 0 writes and reports.
"""

import argparse
import json
from pathlib import Path

import numpy as np
from mpi4py import MPI

from granular.io import save_xdmf
from granular.scenes.silo import Silo


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/silo_discharge")
    ap.add_argument(
        "--quick",
        action="store_true",
        help="6 x 30 cells, 12 onset steps (about 10 s; the full run, "
        "16 x 80 cells and 60 steps, about 70 s on one core)",
    )
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    cells = (6, 30) if args.quick else (16, 80)
    silo = Silo(cells=cells)
    # The onset of discharge first (it starts from rest), then the steady
    # discharge by continuation.
    onset = silo.discharge_onset(
        ramp_time=20.0,
        duration=30.0,
        steps=12 if args.quick else 60,
        snapshots=4 if args.quick else 7,
        progress=not args.quick,
    )
    r = silo.solve(progress=not args.quick)
    out = Path(args.out)
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
    comm.Barrier()
    save_xdmf(r, out / "silo", comm=comm)
    d = r.diagnostics
    keys = sorted(k for k in d if k.startswith(("janssen", "walker", "peak", "discharge", "transition")))
    report = {
        "cells": list(cells),
        "diagnostics": {k: d[k] for k in keys + ["newton_iterations", "solve_time"]},
        "wall": {
            k: r[k].tolist()
            for k in ("wall_z", "wall_r", "wall_normal_stress", "wall_shear_stress", "wall_slip_velocity", "wall_theta")
        },
        "ramp": r.meta["solver_statistics"]["ramp"],
        "onset": {
            "times": onset["onset_times"].tolist(),
            "wall_z": onset["wall_z"].tolist(),
            "wall_normal_stress": onset["onset_wall_normal_stress"].tolist(),
            "peak_height_history": onset.diagnostics["peak_height_history"].tolist(),
            "least_wall_normal_stress": onset.diagnostics["least_wall_normal_stress"],
        },
    }
    if comm.rank != 0:
        return
    (out / "silo.json").write_text(json.dumps(report, indent=1, default=float))
    plot(silo, r, onset, out / "silo_discharge.png")
    # Iteration counts go to silo.json only: round-off may cost one more
    # Newton step on another number of ranks, the state is the same.
    print(f"silo: {cells[0]} x {cells[1]} cells, discharge {d['discharge_rate']:.4g} kg/s")
    print(
        f"  wall normal stress: peak {d['peak_wall_normal_stress']:.4g} Pa at z = "
        f"{d['peak_wall_normal_stress_height']:.3g} m (transition at {d['transition_height']:.3g} m)"
    )
    if "janssen_wall_friction" in d:
        print(
            f"  Janssen (cylinder): mu_w {d['janssen_wall_friction']:.3g} "
            f"({d['janssen_wall_friction_angle_deg']:.3g} deg), K {d['janssen_stress_ratio']:.3g} "
            f"(internal friction {d['janssen_internal_friction_angle_deg']:.3g} deg), asymptote "
            f"{d['janssen_asymptote']:.4g} Pa"
        )
    else:
        print(f"  Janssen fit failed: {d.get('janssen_error')}")
    if "walker_wall_friction" in d:
        print(
            f"  Walker (hopper): mu_w {d['walker_wall_friction']:.3g} ({d['walker_wall_friction_angle_deg']:.3g} "
            f"deg), D {d['walker_stress_ratio']:.3g} (internal friction "
            f"{d['walker_internal_friction_angle_deg']:.3g} deg)"
        )
    else:
        print(f"  Walker fit failed: {d.get('walker_error')}")
    od = onset.diagnostics
    print(
        f"  onset (outlet ramped over 20 s): wall stress peak from z = {od['peak_height_start']:.3g} m at rest "
        f"(hydrostatic) to {od['peak_height_end']:.3g} m; "
        f"least wall normal stress {od['least_wall_normal_stress']:.4g} "
        "Pa (negative: the pseudo-fluid pulls while the cold material is set moving)"
    )
    print(f"  wrote {out / 'silo_discharge.png'}, {out / 'silo.xdmf'}, {out / 'silo.json'}")


def plot(silo, r, onset, path):
    # A Figure with its own canvas (no pyplot): PNG whatever the backend.
    from matplotlib.figure import Figure

    from granular.io.plot import save_figure, speed_map

    fig = Figure(figsize=(21, 6), layout="constrained")
    a, b, c, e, o = fig.subplots(1, 5, gridspec_kw={"width_ratios": [1, 1, 1.3, 1.3, 1.3]})
    V = r.grid["vertices"]
    # The speed spans decades (the core over the outlet, the slow wall
    # band): a log colour scale.
    speed_map(a, V, r["speed"], label="speed [m/s]")
    a.set_title("speed")
    m = b.pcolormesh(V[..., 0], V[..., 1], r["theta"], shading="flat", cmap="inferno")
    b.pcolormesh(-V[..., 0], V[..., 1], r["theta"], shading="flat", cmap="inferno")
    fig.colorbar(m, ax=b, label="theta [m^2/s^2]")
    b.set(aspect="equal", xlabel="r [m]", ylabel="z [m]", title="theta")
    # Velocity across the radius at mid-cylinder: plug and wall band.
    zc = silo.hopper_height + 0.5 * silo.cylinder_height
    j = int(np.argmin(np.abs(r["y"][:, 0] - zc)))
    c.plot(r["x"][j], -r["v"][j], "o-")
    c.set(xlabel="r [m]", ylabel="-v [m/s]", title=f"descent velocity at z = {r['y'][j, 0]:.3g} m\nplug + wall band")
    d = r.diagnostics
    z, s = r["wall_z"], r["wall_normal_stress"]
    e.plot(s, z, "k.-", label="wall normal stress")
    e.plot(r["wall_shear_stress"], z, "c.-", label="wall shear stress")
    if "janssen_wall_friction" in d:
        from granular.analysis import fit_janssen

        cyl = z > silo.hopper_height
        jf = fit_janssen(
            z[(z > silo.hopper_height + 0.1 * silo.cylinder_height) & (z < 0.98 * silo.height)],
            s[(z > silo.hopper_height + 0.1 * silo.cylinder_height) & (z < 0.98 * silo.height)],
            silo.radius,
            silo.model._params["rho"],
            silo.g,
            z_top=silo.height,
        )
        e.plot(
            jf.wall_stress(z[cyl]),
            z[cyl],
            "r--",
            label=f"Janssen fit, phi_w {d['janssen_wall_friction_angle_deg']:.3g} deg",
        )
    e.axhline(silo.hopper_height, color="grey", lw=0.8, ls=":")
    e.set(xlabel="stress [Pa]", ylabel="z [m]", title="wall stresses\n(transition dotted)")
    e.legend(fontsize=8)
    for t, sn in zip(onset["onset_times"], onset["onset_wall_normal_stress"]):
        o.plot(sn, onset["wall_z"], label=f"t = {t:.3g} s")
    o.axhline(silo.hopper_height, color="grey", lw=0.8, ls=":")
    o.set(xlabel="wall normal stress [Pa]", ylabel="z [m]", title="onset of discharge\n(outlet ramped over 20 s)")
    o.legend(fontsize=7)
    save_figure(fig, path, dpi=110)


if __name__ == "__main__":
    main()
