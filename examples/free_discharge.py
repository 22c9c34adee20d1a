"""Free discharge of a flat-bottomed silo through its orifice: how fast does
it empty? The rate predicted by mu(I) with inertia, and Beverloo's law
fitted to it over orifice sizes.

    python examples/free_discharge.py [--out results/free_discharge] [--quick]
        [--geometry planar|axisymmetric] [--cells 8 16 48]

Scene (granular.SiloDischarge defaults): glass beads (d 0.5 mm, mu(I) of Jop,
Forterre & Pouliquen), bulk solid fraction 0.6, a planar bin of half-width
30 d and height 90 d with rough (no-slip) walls and bottom, an orifice of
10 d, the top kept full. The orifice is opened on the silo at rest and the
flow followed in time until the rate is steady.

It shows: the speed field (the flow converging on the orifice, the slow
corners), the pressure (falling to zero across the free-fall arch), the
velocity across the orifice, the rate's transient from the opening, and
the rate against the orifice size with Beverloo's fit.

Writes to --out: free_discharge.h5 and free_discharge.xdmf (fields for
ParaView), free_discharge.json (diagnostics, orifice profile, transient,
the sweep and its fit) and free_discharge.png. Under mpirun the grid is
distributed over the ranks; rank 0 writes and reports.
"""

import argparse
import json
from pathlib import Path

import numpy as np
from mpi4py import MPI

from granular.io import save_xdmf
from granular.scenes.silo_discharge import SiloDischarge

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
    ap.add_argument("--out", default="results/free_discharge")
    ap.add_argument("--quick", action="store_true", help="a coarse grid, 4 6 20 (seconds)")
    ap.add_argument("--geometry", choices=("planar", "axisymmetric"), default="planar")
    ap.add_argument(
        "--cells",
        type=int,
        nargs=3,
        metavar=("ORIFICE", "OUTER", "VERTICAL"),
        help="cells over the orifice half-width, over the solid bottom and over the height "
        "(default 8 16 48, about a minute with the sweep on one core; --quick 4 6 20)",
    )
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    cells = tuple(args.cells) if args.cells else (4, 6, 20) if args.quick else (8, 16, 48)
    silo = SiloDischarge(geometry=args.geometry, cells=cells)
    r = silo.solve(progress=not args.quick)
    d_grain = silo.material.d
    sweep = silo.sweep_orifice([k * d_grain for k in (3, 4, 6, 8)], progress=not args.quick)
    out = Path(args.out)
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
    comm.Barrier()
    save_xdmf(r, out / "free_discharge", comm=comm)
    d = r.diagnostics
    report = {
        "cells": list(cells),
        "scene": r.meta["scene"],
        "diagnostics": {k: d[k] for k in REPORTED},
        "orifice": {k: r[k].tolist() for k in ("orifice_x", "orifice_velocity", "orifice_pressure")},
        "transient": {"t": r["discharge_history_t"].tolist(), "rate": r["discharge_history"].tolist()},
        "sweep": {
            **{k: sweep[k].tolist() for k in ("orifice_sizes", "discharge_rates", "froude_numbers")},
            "fit": dict(sweep.diagnostics),
        },
    }
    if comm.rank != 0:
        return
    (out / "free_discharge.json").write_text(json.dumps(report, indent=1, default=float))
    plot(silo, r, sweep, out / "free_discharge.png")
    unit = "kg/s" if silo.geometry == "axisymmetric" else "kg/(m s)"
    print(
        f"free discharge ({silo.geometry}): width 2R {2 * silo.radius / d_grain:.3g} d, height "
        f"{silo.height / d_grain:.3g} d, orifice {2 * silo.orifice_radius / d_grain:.3g} d; "
        f"{sum(cells[:2])} x {cells[2]} cells"
    )
    print(
        f"  discharge rate {d['discharge_rate']:.4g} {unit} (inflow {d['inflow_rate']:.4g}); Froude number "
        f"Q / (rho_b sqrt(g) D^n) {d['froude_number']:.3g}; steady after {d['time_to_steady']:.3g} s "
        f"({d['steps']} steps)"
    )
    print(
        f"  orifice: {d['axis_orifice_velocity']:.3g} m/s on the axis, mean {d['mean_orifice_velocity']:.3g} m/s; "
        f"free-fall arch {d['free_fall_arch_height'] / (2 * silo.orifice_radius):.3g} D_o"
    )
    f = sweep.diagnostics
    if "beverloo_error" in f:
        print(f"  Beverloo fit failed: {f['beverloo_error']}")
    else:
        print(
            f"  Beverloo over D_o = {', '.join(f'{x / d_grain:.3g}' for x in sweep['orifice_sizes'])} d: "
            f"C {f['beverloo_C']:.3f} +- {f['beverloo_C_err']:.3f}, k {f['beverloo_k']:.3f} +- "
            f"{f['beverloo_k_err']:.3f} at exponent {f['beverloo_exponent']:g}; free exponent "
            f"{f['fitted_exponent']:.3f} +- {f['fitted_exponent_err']:.3f}"
        )
    print(f"  wrote {out / 'free_discharge.png'}, {out / 'free_discharge.xdmf'}, {out / 'free_discharge.json'}")


def plot(silo, r, sweep, path):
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
    D, q = sweep["orifice_sizes"] / silo.material.d, sweep["discharge_rates"]
    e.loglog(D, q, "o", label="computed")
    fit = sweep.diagnostics
    if "beverloo_error" not in fit:
        n, k, C = fit["beverloo_exponent"], fit["beverloo_k"], fit["beverloo_C"]
        Df = np.linspace(D.min(), D.max(), 50)
        rate = C * silo.bulk_density * np.sqrt(silo.g) * ((Df - k) * silo.material.d) ** n
        e.loglog(Df, rate, "r-", label=f"Beverloo: C {C:.2f}, k {k:.2f}, n {n:g}")
    e.set(xlabel="orifice size D_o / d", ylabel="discharge rate", title="rate against orifice size")
    e.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
