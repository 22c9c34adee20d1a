"""Discharge of an axisymmetric flat-bottomed silo through a central orifice,
with the granular-temperature model (MODELS 2.5, 7; thesis 3.6).

    python examples/flat_bottom_silo.py [--out results/flat_bottom_silo] [--quick | --cells 5 15 100]

Scene (granular.FlatBottomSilo defaults): thesis Table 3.2 material
(theta_star 10, eta_0 = k_0 = 1 1/s, rho 1000 kg/m^3; d 3 mm, mu 0.3), a
cylinder of radius 50 d = 0.15 m and height 800 d = 2.4 m, an orifice of
radius 5 d in the middle of the bottom discharging at 5 cm/s, no-slip walls
and bottom with insulated theta, material entering the stress-free top at
theta 0.5. The steady discharge comes by continuation in the orifice
velocity (at a raised viscosity cap while the discharge is slow).

It shows: the speed field on a log scale, where the stagnant corner zone
stands out (material at least 100 times slower than the mean descent,
outlined); theta, hot in the converging flow above the orifice and cold in
the corner; the wall normal and shear stresses, saturating with depth as
Janssen's (the walls carry most of the weight), with the Janssen fit; and
the normal stress on the bottom, low under the orifice and highest under the
stagnant corner.

Writes to --out: flat_bottom_silo.h5 and flat_bottom_silo.xdmf (fields for
ParaView), flat_bottom_silo.json (diagnostics, wall and bottom profiles,
continuation steps) and flat_bottom_silo.png. Under mpirun the grid is
distributed over the ranks; rank 0 writes and reports.
"""

import argparse
import json
from pathlib import Path

from mpi4py import MPI

from granular.io import save_xdmf
from granular.scenes.flat_bottom_silo import FlatBottomSilo

REPORTED = (
    "discharge_rate",
    "mean_descent_velocity",
    "stagnant_speed_limit",
    "stagnant_volume",
    "stagnant_volume_fraction",
    "stagnant_corner_height",
    "stagnant_bottom_inner_radius",
    "stagnant_corner_angle_deg",
    "orifice_speed",
    "corner_speed",
    "orifice_theta",
    "corner_theta",
    "weight",
    "wall_load_fraction",
    "bottom_load_fraction",
    "bottom_mean_normal_stress",
    "hydrostatic_bottom_stress",
    "wall_normal_stress_max",
    "newton_iterations",
    "continuation_steps",
    "solve_time",
)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/flat_bottom_silo")
    ap.add_argument("--quick", action="store_true", help="a coarse grid, 3 6 40 (about 5 s)")
    ap.add_argument(
        "--cells",
        type=int,
        nargs=3,
        metavar=("ORIFICE", "OUTER", "VERTICAL"),
        help="cells over the orifice radius, over the solid bottom and over the height "
        "(default 5 15 100, about 30 s on one core; --quick 3 6 40)",
    )
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    cells = tuple(args.cells) if args.cells else (3, 6, 40) if args.quick else (5, 15, 100)
    silo = FlatBottomSilo(cells=cells)
    r = silo.solve(progress=not args.quick)
    out = Path(args.out)
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
    comm.Barrier()
    save_xdmf(r, out / "flat_bottom_silo", comm=comm)
    d = r.diagnostics
    keys = [k for k in REPORTED if k in d] + sorted(k for k in d if k.startswith("janssen"))
    report = {
        "cells": list(cells),
        "scene": r.meta["scene"],
        "diagnostics": {k: d[k] for k in keys},
        "wall": {k: r[k].tolist() for k in ("wall_z", "wall_normal_stress", "wall_shear_stress", "wall_theta")},
        "bottom": {
            k: r[k].tolist() for k in ("bottom_r", "bottom_normal_stress", "bottom_shear_stress", "bottom_theta")
        },
        "ramp": r.meta["solver_statistics"]["ramp"],
    }
    if comm.rank != 0:
        return
    (out / "flat_bottom_silo.json").write_text(json.dumps(report, indent=1, default=float))
    plot(silo, r, out / "flat_bottom_silo.png")
    D = silo.material.d
    print(
        f"flat-bottomed silo: R {silo.radius:.3g} m, H {silo.height:.3g} m, orifice radius "
        f"{silo.orifice_radius / D:.3g} d; {sum(cells[:2])} x {cells[2]} cells, {d['newton_iterations']} Newton "
        f"iterations over {d['continuation_steps']} continuation steps"
    )
    print(
        f"  discharge {d['discharge_rate']:.4g} kg/s (orifice velocity {silo.orifice_velocity:.3g} m/s, mean "
        f"descent {d['mean_descent_velocity']:.3g} m/s)"
    )
    print(
        f"  stagnant corner (speed < {silo.stagnant_fraction:.3g} of the mean descent): height "
        f"{d['stagnant_corner_height']:.3g} m ({d['stagnant_corner_height'] / D:.3g} d), from r = "
        f"{d['stagnant_bottom_inner_radius']:.3g} m to the wall, angle {d['stagnant_corner_angle_deg']:.3g} deg, "
        f"{100 * d['stagnant_volume_fraction']:.3g} % of the volume"
    )
    print(
        f"  speed: {d['orifice_speed']:.3g} m/s above the orifice, {d['corner_speed']:.3g} m/s in the corner; "
        f"theta {d['orifice_theta']:.3g} above the orifice, {d['corner_theta']:.3g} in the corner"
    )
    print(
        f"  weight carried by the wall {100 * d['wall_load_fraction']:.3g} %, by the bottom "
        f"{100 * d['bottom_load_fraction']:.3g} %; mean bottom stress {d['bottom_mean_normal_stress']:.4g} Pa "
        f"(hydrostatic {d['hydrostatic_bottom_stress']:.4g} Pa)"
    )
    if "janssen_wall_friction" in d:
        print(
            f"  Janssen (side wall): mu_w {d['janssen_wall_friction']:.3g} "
            f"({d['janssen_wall_friction_angle_deg']:.3g} deg), K {d['janssen_stress_ratio']:.3g}, asymptote "
            f"{d['janssen_asymptote']:.4g} Pa (wall stress at most {d['wall_normal_stress_max']:.4g} Pa)"
        )
    else:
        print(f"  Janssen fit failed: {d.get('janssen_error')}")
    print(f"  wrote {out / 'flat_bottom_silo.png'}, {out / 'flat_bottom_silo.xdmf'}, {out / 'flat_bottom_silo.json'}")


def plot(silo, r, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    d = r.diagnostics
    U = d["mean_descent_velocity"]
    V = r.grid["vertices"]
    fig, axes = plt.subplots(1, 5, figsize=(20, 7), gridspec_kw={"width_ratios": [0.5, 1.2, 1.2, 1.3, 1.3]})
    a, b, c, e, h = axes
    speed = r["speed"] / U
    norm = LogNorm(vmin=max(speed.min(), 1e-4), vmax=speed.max())
    # The whole silo (tall and thin), then the bottom where the flow converges.
    m = a.pcolormesh(V[..., 0], V[..., 1], speed, shading="flat", cmap="viridis", norm=norm)
    a.set(xlabel="r [m]", ylabel="z [m]", title="speed / U")
    zoom = min(silo.height, 3 * silo.radius)
    for ax, name, label, kw in (
        (b, "speed", "speed / mean descent U", {"norm": norm}),
        (c, "theta", "theta [m^2/s^2]", {}),
    ):
        f = speed if name == "speed" else r[name]
        m = ax.pcolormesh(
            V[..., 0], V[..., 1], f, shading="flat", cmap="viridis" if name == "speed" else "inferno", **kw
        )
        ax.pcolormesh(-V[..., 0], V[..., 1], f, shading="flat", cmap="viridis" if name == "speed" else "inferno", **kw)
        fig.colorbar(m, ax=ax, label=label)
        ax.contour(r["x"], r["y"], speed, levels=[silo.stagnant_fraction], colors="w", linewidths=1.2)
        ax.contour(-r["x"], r["y"], speed, levels=[silo.stagnant_fraction], colors="w", linewidths=1.2)
        ax.set(
            xlim=(-silo.radius, silo.radius),
            ylim=(0, zoom),
            aspect="equal",
            xlabel="r [m]",
            ylabel="z [m]",
            title=f"{name} (white: stagnant edge)",
        )
    z, s = r["wall_z"], r["wall_normal_stress"]
    e.plot(s, z, "k.-", ms=3, label="wall normal stress")
    e.plot(r["wall_shear_stress"], z, "c.-", ms=3, label="wall shear stress")
    if "janssen_wall_friction" in d:
        from granular.analysis import fit_janssen

        part = (z > 0.1 * silo.height) & (z < 0.98 * silo.height)
        jf = fit_janssen(z[part], s[part], silo.radius, silo.model._params["rho"], silo.g, z_top=silo.height)
        e.plot(
            jf.wall_stress(z),
            z,
            "r--",
            label=f"Janssen fit, mu_w {d['janssen_wall_friction']:.3g}, K {d['janssen_stress_ratio']:.3g}",
        )
        e.axvline(d["janssen_asymptote"], color="r", lw=0.8, ls=":")
    e.set(xlabel="stress [Pa]", ylabel="z [m]", title="side wall stresses")
    e.legend(fontsize=8)
    h.plot(r["bottom_r"], r["bottom_normal_stress"], "k.-", label="bottom normal stress")
    h.axvline(silo.orifice_radius, color="grey", ls=":", label="orifice edge")
    h.axvspan(d["stagnant_bottom_inner_radius"], silo.radius, color="b", alpha=0.1, label="stagnant zone")
    h.axhline(0.0, color="grey", lw=0.5)
    h.set(xlabel="r [m]", ylabel="stress [Pa]", title=f"bottom (rho g H = {d['hydrostatic_bottom_stress']:.3g} Pa)")
    h.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
