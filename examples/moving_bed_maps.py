"""Gas maldistribution in a moving bed with countercurrent gas (MODELS 5;
thesis Figs 5.4-5.10).

    python examples/moving_bed_maps.py [--out results/moving_bed] [--quick]

Scene: the moving-bed solids of thesis Table 5.1 (d = 1 mm, rho_s 1000,
linear mu(I) mu_0 = 1, b_mu = 2, eps = 0.36 + 5 I), gas rho_g 1, eta_g
1e-5 Pa s, a slot of half-width b, a Coulomb wall just above mu_0
(granular.scenes.moving_bed.DEFAULT_WALL_FRICTION; the printed wall law
admits no slow bed, see there), bed length L = 1000 d.

Charts: (a) the bypass fraction over the solids Froude number and the gas
pressure gradient DP' = DP rho_g d^3/(L eta_g^2), with the boundaries where
the bed fluidises (no solution: blank) and where the gas stops rising at
the centre; (b) bypass against b/d for several DP'; (c) gas RTDs against
the wall friction (b = 20 d, Fr_s = 0.5), with the fixed bed at the same
gas flow; (d) RTDs against b/d (Fr_s = 2; (b) and (d) at Fr_s = 2 so that
the wide channels stay above the smallest flow their wall admits). Writes moving_bed_maps.png and moving_bed_maps.json (every
number) to --out. Under mpirun the map's points are shared among the ranks.
"""

import argparse
import json
from pathlib import Path

import numpy as np
from mpi4py import MPI

import granular
from granular.scenes.moving_bed_rtd import fixed_bed_rtd, residence_time_distribution

D = 1e-3
L = 1000 * D
MAP_WIDTH = 20  # b/d of the map (a): its Coulomb wall admits slow beds


def bed(b_d=100, wall=1.05, cells=200):
    return granular.MovingBed(half_width=b_d * D, wall=wall, cells=cells)


def bypass_point(froude, G, b_d, cells):
    try:
        d = bed(b_d, cells=cells).solve(froude=float(froude), pressure_gradient=float(G)).diagnostics
        # Where the gas runs down at the centre "excess over uniform" has no
        # meaning: the point is marked instead.
        return {"bypass": None if d["gas_reverses_at_centre"] else d["bypass_fraction"],
                "reverses": d["gas_reverses_at_centre"],
                "Re_max": d["Re_p_max"], "regime": d["ergun_regime"]}
    except (granular.SolverError, ValueError) as err:
        # Fluidised, or below the smallest solids flow the Coulomb wall
        # admits (the shear band alone carries more): recorded, left blank.
        return {"bypass": None, "reverses": None, "error": str(err)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/moving_bed")
    ap.add_argument("--quick", action="store_true", help="coarse maps, 100 cells (seconds)")
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    cells = 100 if args.quick else 400
    froudes = np.geomspace(0.1, 2.0, 4 if args.quick else 12)
    gradients = np.linspace(0.0, 3200.0, 5 if args.quick else 17)
    tasks = [(i, j) for i in range(len(froudes)) for j in range(len(gradients))]
    mine = {(i, j): bypass_point(froudes[i], gradients[j], MAP_WIDTH, cells)
            for k, (i, j) in enumerate(tasks) if k % comm.size == comm.rank}
    found = {key: v for part in comm.allgather(mine) for key, v in part.items()}
    if comm.rank != 0:
        return
    gas = bed().gas
    scale = gas.rho_g * D**3 / gas.eta_g**2  # DP' per Pa/m
    bmap = np.array([[np.nan if found[i, j]["bypass"] is None else found[i, j]["bypass"]
                      for j in range(len(gradients))] for i in range(len(froudes))])
    rev = np.array([[bool(found[i, j]["reverses"]) for j in range(len(gradients))] for i in range(len(froudes))])
    widths = [20, 50, 100] if args.quick else [10, 20, 35, 50, 75, 100, 150]
    sweep_G = [1000.0, 2000.0, 2700.0]
    by_width = {G: [bypass_point(2.0, G, w, cells)["bypass"] for w in widths] for G in sweep_G}
    rtds = {}
    t = None
    for label, b in (("mu_w 1.02", bed(b_d=20, wall=1.02, cells=cells)),
                     ("mu_w 1.05", bed(b_d=20, wall=1.05, cells=cells)),
                     ("mu_w 1.10", bed(b_d=20, wall=1.10, cells=cells))):
        r = b.solve(froude=0.5, pressure_gradient=2000.0)
        rtd = residence_time_distribution(r, L, t=t, points=600)
        t = rtd["t"] if t is None else t
        rtds[label] = {"E": rtd["E"].tolist(), "mean": rtd["mean"], "void_time": rtd["void_time"],
                       "bypass": r.diagnostics["bypass_fraction"], "gas_flow_rate": r.diagnostics["gas_flow_rate"]}
    fixed = fixed_bed_rtd(bed(b_d=20, cells=cells), rtds["mu_w 1.05"]["gas_flow_rate"], L, t)
    rtd_width = {}
    for w in widths:
        try:
            r = bed(w, cells=cells).solve(froude=2.0, pressure_gradient=2000.0)
        except (granular.SolverError, ValueError):
            continue
        rtd_width[w] = residence_time_distribution(r, L, t=t)["E"].tolist()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    data = {"froude": froudes.tolist(), "pressure_gradient": gradients.tolist(), "dp_prime_per_pa_m": scale,
            "bypass": [[None if np.isnan(v) else float(v) for v in row] for row in bmap],
            "gas_reverses_at_centre": rev.tolist(), "widths_d": widths,
            "bypass_against_width": {str(G): v for G, v in by_width.items()}, "t": t.tolist(),
            "rtd_wall_friction": rtds, "rtd_fixed_bed": fixed["E"].tolist(),
            "rtd_width": {str(w): v for w, v in rtd_width.items()}, "length": L, "cells": cells}
    (out / "moving_bed_maps.json").write_text(json.dumps(data))
    plot(data, out / "moving_bed_maps.png")
    ok = np.isfinite(bmap)
    print(f"moving bed: b = {MAP_WIDTH} d, L = {L / D:g} d, {cells} cells; bypass from {np.nanmin(bmap):.3g} to "
          f"{np.nanmax(bmap):.3g} over {ok.sum()} of {ok.size} points ({int(rev.sum())} with the gas running "
          f"down at the centre, {int((~ok).sum() - rev.sum())} fluidised or out of reach)")
    for G, v in by_width.items():
        print(f"  bypass against b/d at DP' = {G * scale:.4g}: " + ", ".join(
            f"{w}: {'-' if x is None else f'{x:.3g}'}" for w, x in zip(widths, v)))
    print(f"  wrote {out / 'moving_bed_maps.png'}, {out / 'moving_bed_maps.json'}")


def plot(data, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ((a, b), (c, e)) = plt.subplots(2, 2, figsize=(13, 9))
    F = np.array(data["froude"])
    P = np.array(data["pressure_gradient"]) * data["dp_prime_per_pa_m"]
    B = np.array([[np.nan if v is None else v for v in row] for row in data["bypass"]])
    m = a.pcolormesh(F, P, B.T, shading="nearest", cmap="viridis")
    fig.colorbar(m, ax=a, label="bypass fraction")
    R = np.array(data["gas_reverses_at_centre"], dtype=float)
    if 0 < R.sum() < R.size:
        a.contour(F, P, R.T, levels=[0.5], colors="w", linestyles="--")
    a.set(xscale="log", xlabel="solids Froude number Fr_s", ylabel="DP' = DP rho_g d^3 / (L eta_g^2)",
          title=f"(a) bypass, b = {MAP_WIDTH} d (blank: fluidised, out of reach or gas down the centre; "
                "dashed: gas stops rising at the centre)")
    for G, v in data["bypass_against_width"].items():
        b.plot(data["widths_d"], [np.nan if x is None else x for x in v], "o-",
               label=f"DP' = {float(G) * data['dp_prime_per_pa_m']:.3g}")
    b.set(xlabel="b / d", ylabel="bypass fraction", title="(b) bypass against the channel width (Fr_s = 2)")
    b.legend()
    t = np.array(data["t"])
    for label, r in data["rtd_wall_friction"].items():
        c.plot(t, r["E"], label=f"{label} (bypass {r['bypass']:.3f})")
    c.plot(t, data["rtd_fixed_bed"], "k--", label="fixed bed, same gas flow")
    c.set(xlabel="t [s]", ylabel="E(t) [1/s]", title="(c) gas RTD against the wall friction")
    c.legend(fontsize=8)
    for w, E in data["rtd_width"].items():
        e.plot(t, E, label=f"b = {w} d")
    e.set(xlabel="t [s]", ylabel="E(t) [1/s]", title="(d) gas RTD against the channel width (Fr_s = 2)")
    e.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
