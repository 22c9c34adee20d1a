"""Grid convergence of the yield-stress incline (MODELS 2.6): the steady
surface velocity, flow rate and velocity profile against the number of
cells, and what the solves cost.

    python benchmarks/oned/bench_yield_stress_grid.py [--quick] [--out DIR]

Scene: InclinedChute(model="yield_stress"), the DEM-fitted material
(mu_y 0.37, mu 0.45, f = 10 (T/(g d))^-1.75, d = 1 mm), z0 = 1 d, grading
1.5, steady states by ``solve()`` from its default seed. Depths H = 10, 20,
40, 60 d with insulated base and surface, and H = 20 d with a warm base
(T = 0.01 g d fixed, insulated surface). Angles: theta_start(H) + q w(H),
q = 0.1, 0.25, 0.5, 0.75 of the width w(H) of the steady branch above
theta_start (0.82, 0.50, 0.31, 0.22 deg for H = 10, 20, 40, 60 d, from
flow_thresholds at 40 cells; the branch ends a little differently on each
grid). Grids: 20, 40, 80, 160, 400, 800, 1600 and 3200 cells (--quick: H =
20 d insulated only, q = 0.25 and 0.5, up to 1600). Errors: u_s/u_s,ref - 1
and Q/Q_ref - 1 against the Richardson extrapolation (second order) of the
two finest grids, and max_z |u(z) - u_ref(z)| / u_s,ref against the finest
(interpolated linearly onto the coarse faces); observed orders
log(e_1/e_2)/log(N_2/N_1) of |u_s error| between successive grids.
Cost: the wall time of every solve(), and, for H = 20 d insulated, of
solve() at each angle (best of 2) and of a transient from rest over 2e5
sqrt(d/g) at q = 0.5 (one run), against the cells. The default grid
(granular.scenes.yield_stress_incline.default_cells: 400 cells up to H =
20 d, 400 sqrt(H/(20 d)) beyond) is measured too.

Writes benchmarks/results/yield_stress_grid.json (or --out DIR).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402

import granular  # noqa: E402
from granular.scenes.yield_stress_incline import default_cells  # noqa: E402

D, G, Z0 = 1e-3, 9.81, 1e-3
WIDTH = {10: 0.82, 20: 0.50, 40: 0.31, 60: 0.22}
BOUNDARIES = {
    "insulated": {},
    "warm base": dict(base_energy="fixed", base_temperature=1e-2 * G * D),
}


def chute(depth_d, angle, cells, boundary):
    return granular.InclinedChute(
        "dem_yield_stress",
        depth=depth_d * D,
        angle=angle,
        z0=Z0,
        model="yield_stress",
        cells=cells,
        **BOUNDARIES[boundary],
    )


def steady(depth_d, angle, cells, boundary):
    try:
        r = chute(depth_d, angle, cells, boundary).solve()
    except granular.SolverError:
        return None
    return r if r.diagnostics["state"] == "flowing" else None


def timed_steady(depth_d, angle, cells, boundary):
    t0 = time.perf_counter()
    r = steady(depth_d, angle, cells, boundary)
    return r, time.perf_counter() - t0


def errors(r, ref, extrapolated):
    """Signed relative errors of u_s and Q against the extrapolated
    reference values, and the profile's largest error against the
    reference grid."""
    us, q = r.diagnostics["surface_velocity"], r.diagnostics["flow_rate"]
    u_ref_here = np.interp(r["z"], ref["z"], ref["u"])
    return {
        "surface_velocity": us / extrapolated["surface_velocity"] - 1.0,
        "flow_rate": q / extrapolated["flow_rate"] - 1.0,
        "profile": float(np.max(np.abs(r["u"] - u_ref_here)) / ref.diagnostics["surface_velocity"]),
    }


def orders(cells, errs):
    out = []
    for (n1, e1), (n2, e2) in zip(zip(cells, errs), zip(cells[1:], errs[1:])):
        ok = e1 is not None and e2 is not None and e1 > 0 and e2 > 0
        out.append(math.log(e1 / e2) / math.log(n2 / n1) if ok else None)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    if args.quick:
        cases = [(20, "insulated")]
        fractions, grids, reference = (0.25, 0.5), [20, 40, 80, 160, 400, 800], 1600
    else:
        cases = [(10, "insulated"), (20, "insulated"), (40, "insulated"), (60, "insulated"), (20, "warm base")]
        fractions, grids, reference = (0.1, 0.25, 0.5, 0.75), [20, 40, 80, 160, 400, 800, 1600], 3200
    rows = []
    for depth_d, boundary in cases:
        _, start = chute(depth_d, 25.0, 40, boundary).thresholds()
        for q in fractions:
            angle = start + q * WIDTH[depth_d]
            ref = steady(depth_d, angle, reference, boundary)
            half = steady(depth_d, angle, reference // 2, boundary)
            if ref is None or half is None:
                print(f"H = {depth_d} d {boundary} q = {q}: no flowing reference at {reference} cells", flush=True)
                continue
            # Richardson extrapolation (second order) from the reference
            # grid and its half.
            extrapolated = {
                k: ref.diagnostics[k] + (ref.diagnostics[k] - half.diagnostics[k]) / 3.0
                for k in ("surface_velocity", "flow_rate")
            }
            default = default_cells(depth_d * D, D)
            errs, times = {}, {}
            for n in sorted(set(grids + [default, reference])):
                r, times[n] = (ref, None) if n == reference else timed_steady(depth_d, angle, n, boundary)
                errs[n] = None if r is None else errors(r, ref, extrapolated)
                if r is not None:
                    errs[n]["method"] = r.meta["solver_statistics"].get("method", "newton")
            su = [abs(errs[n]["surface_velocity"]) if errs[n] else None for n in grids + [reference]]
            row = {
                "depth_d": depth_d,
                "boundary": boundary,
                "q": q,
                "angle": angle,
                "reference_cells": reference,
                "reference_surface_velocity": ref.diagnostics["surface_velocity"],
                "extrapolated": extrapolated,
                "cells": grids + [reference],
                "errors": {str(n): e for n, e in errs.items()},
                "solve_s": {str(n): t for n, t in times.items() if t is not None},
                "order_surface_velocity": orders(grids + [reference], su),
                "default_cells": default,
            }
            rows.append(row)
            shown = " ".join(f"{n}:{'-' if e is None else f'{100 * e:.3g}%'}" for n, e in zip(grids + [reference], su))
            dflt = errs[default]
            print(
                f"H = {depth_d:2d} d {boundary:9s} angle {angle:.3f} (q {q}) "
                f"u_ref {row['reference_surface_velocity']:.4g} m/s | {shown} | orders "
                + " ".join("-" if o is None else f"{o:.2f}" for o in row["order_surface_velocity"])
                + f" | default {default}: "
                + (
                    "-"
                    if dflt is None
                    else f"{100 * dflt['surface_velocity']:+.3g}% (profile {100 * dflt['profile']:.3g}%)"
                )
                + f", solve {times[default]:.2f} s",
                flush=True,
            )
    # Cost against the cells, H = 20 d insulated: solve() at each angle of
    # the branch (Newton from the default seed; where it fails, the
    # transient, then Newton) and a transient from rest at q = 0.5.
    _, start = chute(20, 25.0, 40, "insulated").thresholds()
    angles = [start + q * WIDTH[20] for q in fractions]
    cost = []
    for n in [40, 100, 200, 400, 800] + ([] if args.quick else [1600]):
        t_solve = [common.best_time(chute(20, a, n, "insulated").solve, repeat=2) for a in angles]
        c = chute(20, start + 0.5 * WIDTH[20], n, "insulated")
        t0 = time.perf_counter()
        outcome = c.transient(2e5 * math.sqrt(D / G)).diagnostics["outcome"]
        t_transient = time.perf_counter() - t0
        cost.append(
            {
                "cells": n,
                "angles": angles,
                "solve_s": t_solve,
                "transient_s": t_transient,
                "transient_outcome": outcome,
            }
        )
        print(
            f"cost {n:5d} cells: solve "
            + ", ".join(f"{1e3 * t:.0f}" for t in t_solve)
            + " ms (q = "
            + ", ".join(str(q) for q in fractions)
            + f"); transient from rest {t_transient:.2f} s ({outcome})",
            flush=True,
        )
    payload = {"quick": args.quick, "rows": rows, "cost": cost}
    if not args.quick or args.out:
        print("wrote", common.write("yield_stress_grid", payload, args.out))


if __name__ == "__main__":
    main()
