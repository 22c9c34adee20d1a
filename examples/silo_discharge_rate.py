"""Free discharge of a flat-bottomed silo through its orifice: how fast does
it empty? The rate predicted by mu(I) with inertia, and Beverloo's law
fitted to it over orifice sizes, for a planar bin and for a cylinder.

    python examples/silo_discharge_rate.py [--out results/silo_discharge_rate] [--quick]
        [--cells 8 16 48]

Scene (granular.SiloDischarge defaults): glass beads (d 0.5 mm, mu(I) of Jop,
Forterre & Pouliquen), bulk solid fraction 0.6, a planar bin of half-width
30 d (a cylinder of radius 30 d) and height 90 d with rough (no-slip)
walls and bottom, an orifice of 10 d, the top kept full. The orifice is
opened on the silo at rest and the flow followed in time until the rate is
steady; then orifices of 6, 8, 12 and 16 d in both geometries.

It shows: the speed field of the planar bin (the flow converging on the
orifice, the slow corners), its pressure (falling to zero across the
free-fall arch), the velocity across the orifice, and the rates of both
geometries against the orifice size with Beverloo's fits (3/2 planar, 5/2
axisymmetric), as Q / (rho_b sqrt(g) d^n).

Writes to --out: silo_discharge_rate.h5 and silo_discharge_rate.xdmf (the
planar bin's fields for ParaView), silo_discharge_rate.json (diagnostics,
orifice profile, transient, both sweeps and their fits) and
silo_discharge_rate.png. Under mpirun the grid is distributed over the
ranks; rank 0 writes and reports.
"""

import argparse
import json
from pathlib import Path

import numpy as np
from mpi4py import MPI

from granular.io import save_xdmf
from granular.scenes.silo_discharge import GEOMETRIES, SiloDischarge

REPORTED = (
    "discharge_rate",
    "inflow_rate",
    "froude_number",
    "mean_orifice_velocity",
    "axis_orifice_velocity",
    "free_fall_arch_height",
    "time_to_steady",
    "steps",
    "newton_iterations",
    "solve_time",
)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/silo_discharge_rate")
    ap.add_argument("--quick", action="store_true", help="a coarse grid, 4 5 16 (seconds)")
    ap.add_argument(
        "--cells",
        type=int,
        nargs=3,
        metavar=("ORIFICE", "OUTER", "VERTICAL"),
        help="cells over the orifice half-width, over the solid bottom and over the height "
        "(default 8 16 48, about three minutes with the sweeps on one core; --quick 4 5 16, seconds)",
    )
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    cells = tuple(args.cells) if args.cells else (4, 5, 16) if args.quick else (8, 16, 48)
    silo = SiloDischarge(geometry="planar", cells=cells)
    r = silo.solve(progress=not args.quick)
    d_grain = silo.material.d
    radii = [k * d_grain for k in (3, 4, 6, 8)]
    sweeps = {
        g: SiloDischarge(geometry=g, cells=cells).sweep_orifice(radii, progress=not args.quick) for g in GEOMETRIES
    }
    out = Path(args.out)
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
    comm.Barrier()
    save_xdmf(r, out / "silo_discharge_rate", comm=comm)
    d = r.diagnostics
    report = {
        "cells": list(cells),
        "scene": r.meta["scene"],
        "diagnostics": {k: d[k] for k in REPORTED},
        "orifice": {k: r[k].tolist() for k in ("orifice_x", "orifice_velocity", "orifice_pressure")},
        "transient": {"t": r["discharge_history_t"].tolist(), "rate": r["discharge_history"].tolist()},
        "sweeps": {
            g: {
                **{k: sw[k].tolist() for k in ("orifice_sizes", "discharge_rates", "froude_numbers", "jammed")},
                "fit": dict(sw.diagnostics),
            }
            for g, sw in sweeps.items()
        },
    }
    if comm.rank != 0:
        return
    (out / "silo_discharge_rate.json").write_text(json.dumps(report, indent=1, default=float))
    plot(silo, r, sweeps, out / "silo_discharge_rate.png")
    print(
        f"free discharge of a planar bin: width 2R {2 * silo.radius / d_grain:.3g} d, height "
        f"{silo.height / d_grain:.3g} d, orifice {2 * silo.orifice_radius / d_grain:.3g} d; "
        f"{sum(cells[:2])} x {cells[2]} cells"
    )
    print(
        f"  discharge rate {d['discharge_rate']:.4g} kg/(m s) (inflow {d['inflow_rate']:.4g}); Froude number "
        f"Q / (rho_b sqrt(g) D^1.5) {d['froude_number']:.3g}; steady after {d['time_to_steady']:.3g} s "
        f"({d['steps']} steps)"
    )
    print(
        f"  orifice: {d['axis_orifice_velocity']:.3g} m/s on the axis, mean {d['mean_orifice_velocity']:.3g} m/s; "
        f"free-fall arch {d['free_fall_arch_height'] / (2 * silo.orifice_radius):.3g} D_o"
    )
    for g, sw in sweeps.items():
        f = sw.diagnostics
        if "beverloo_error" in f:
            print(f"  {g}: Beverloo fit failed: {f['beverloo_error']}")
            continue
        print(
            f"  {g}: Beverloo over D_o = {', '.join(f'{x / d_grain:.3g}' for x in sw['orifice_sizes'])} d: "
            f"C {f['beverloo_C']:.3f} +- {f['beverloo_C_err']:.3f}, k {f['beverloo_k']:.3f} +- "
            f"{f['beverloo_k_err']:.3f} at exponent {f['beverloo_exponent']:g}; free exponent "
            f"{f['fitted_exponent']:.3f} +- {f['fitted_exponent_err']:.3f}"
        )
    print(
        f"  wrote {out / 'silo_discharge_rate.png'}, {out / 'silo_discharge_rate.xdmf'}, "
        f"{out / 'silo_discharge_rate.json'}"
    )


def plot(silo, r, sweeps, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    V = r.grid["vertices"]
    fig, axes = plt.subplots(1, 4, figsize=(18, 5), gridspec_kw={"width_ratios": [1.2, 1.2, 1, 1]})
    a, b, c, e = axes
    zoom = min(silo.height, 2.5 * silo.radius)
    for ax, name, label, cmap in ((a, "speed", "speed [m/s]", "viridis"), (b, "p", "pressure [Pa]", "magma")):
        f = r[name]
        m = ax.pcolormesh(V[..., 0], V[..., 1], f, shading="flat", cmap=cmap)
        ax.pcolormesh(-V[..., 0], V[..., 1], f, shading="flat", cmap=cmap, norm=m.norm)
        fig.colorbar(m, ax=ax, label=label)
        ax.plot([-silo.orifice_radius, silo.orifice_radius], [0, 0], "r-", lw=3, label="orifice")
        ax.set(xlim=(-silo.radius, silo.radius), ylim=(0, zoom), aspect="equal", xlabel="x [m]", ylabel="z [m]")
        ax.set_title(f"{name} near the orifice")
        ax.legend(fontsize=8, loc="upper right")
    x, v = r["orifice_x"], r["orifice_velocity"]
    c.plot(np.concatenate([-x[::-1], x]), np.concatenate([v[::-1], v]), "k.-", label="computed")
    c.axhline(np.sqrt(silo.g * 2 * silo.orifice_radius), color="grey", ls=":", label="sqrt(g D_o)")
    c.set(xlabel="x [m]", ylabel="downward velocity [m/s]", title="velocity across the orifice")
    c.legend(fontsize=8)
    d = silo.material.d
    for (g, sw), marker in zip(sweeps.items(), ("o", "s")):
        n = 1.5 if g == "planar" else 2.5
        scale = silo.bulk_density * np.sqrt(silo.g) * d**n
        D, q = sw["orifice_sizes"] / d, sw["discharge_rates"] / scale
        pts = e.loglog(D, q, marker, label=f"{g} (computed)")
        fit = sw.diagnostics
        if "beverloo_error" not in fit:
            k, C = fit["beverloo_k"], fit["beverloo_C"]
            Df = np.linspace(D.min(), D.max(), 50)
            e.loglog(
                Df, C * (Df - k) ** n, "-", color=pts[0].get_color(), label=f"Beverloo: C {C:.2f}, k {k:.2f}, n {n:g}"
            )
    e.set(
        xlabel="orifice size D_o / d",
        ylabel="Q / (rho_b sqrt(g) d^n)",
        title="rate against orifice size",
    )
    e.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
