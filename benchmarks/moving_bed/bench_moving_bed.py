"""The moving bed with countercurrent gas (MODELS 5): granular.MovingBed
against the same problem written with SciPy on the same discretisation,
measured in one run.

    python benchmarks/moving_bed/bench_moving_bed.py [--quick] [--out DIR] [--repeat N]

(--quick: small grids and a 5 x 5 map, a smoke run; it writes only where
--out is given. Without --quick it writes DIR/moving_bed.json, DIR
defaulting to benchmarks/results.)

Problem: the solids and gas of thesis Table 5.1 (granular's "moving_bed"
material, d = 1 mm, mu = 1 + 2 I, eps = 0.36 + 5 I down to phi = 0.3; gas
rho_g 1, eta_g 1e-5 Pa s), a Coulomb wall mu_w = 1.05 (MovingBed's
default), half-width b = 20 d, the grid graded towards the wall (grading 2).

Implementations (reference_moving_bed.py, next to this file, has the
equations and the shared discretisation: the same faces, 5-point
Gauss-Legendre per cell split at the plug edge for the velocity and the
flow rate, trapezoidal section means):
- granular: MovingBed(cells=n).solve(froude=..., pressure_gradient=...), the
  whole Result (fields, diagnostics, provenance).
- SciPy: the stress by solve_ivp (DOP853, rtol = tol) from the plug edge
  inside brentq on the pressure for the Coulomb wall, the profile from its
  dense output, the slip from the flow rate (linear in it), Ergun's
  quadratic root per point: what one writes without the package. Timed at
  the loosest tolerance of a ladder (1e-2 ... 1e-13) whose error is no
  larger than granular's (errors below FLOOR count as equal).
- NumPy closed form, for scale: the linear laws make the stress equation
  linear beyond the plug edge, so the stress has a closed form; brentq on p
  with it. No tolerance: it is the discretisation's own answer, the
  reference the errors are measured against.

Error of a solution against the reference: the largest of max|u - u_ref| /
max|u_ref| (solids velocity), the same for the porosity and for the
lab-frame gas flux, |p/p_ref - 1|, |u_w - u_w,ref| / max|u_ref| (slip) and
|B/B_ref - 1| (bypass fraction). granular's error is that of its native
stress table (RK4 on 4n uniform steps with cubic Hermite between them: an
O(h^2) error from the table interval holding the plug edge, where the
stress's second derivative jumps).

Runs: (a) solves per second at Fr_s = 0.5, DP/L = 2000 Pa/m, slot and pipe,
200 and 400 cells, best of --repeat trials (each of enough solves to last
~0.1 s) after a warm-up (the machine is
shared: the best is the least disturbed); (b) the bypass map of
examples/moving_bed_maps.py (a): Fr_s geomspace(0.1, 2, 40) x DP/L
linspace(0, 3200, 40) Pa/m, slot, 400 cells, every point solved in turn
(points without a solution, fluidised or out of reach, count with the time
they take to fail), best of --map-repeat maps; SciPy at the tolerance
matched in (a) for the slot at 400 cells. Ratios: time of the other over
granular's (> 1: granular is faster). Never pass/fail on time.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))
import common  # noqa: E402
import reference_moving_bed as ref  # noqa: E402

import granular  # noqa: E402

D = 1e-3
B_HALF = 20 * D
MU_W = 1.05
FROUDE, GRADIENT = 0.5, 2000.0
TOLS = [10.0**-k for k in range(2, 14)]
FLOOR = 1e-13  # errors below this are round-off of the comparison: equal


def granular_bed(geometry: str, cells: int) -> granular.MovingBed:
    return granular.MovingBed(half_width=B_HALF, wall=MU_W, geometry=geometry, cells=cells)


def reference_bed(geometry: str, cells: int) -> ref.Bed:
    return ref.Bed(geometry=geometry, half_width=B_HALF, mu_w=MU_W, cells=cells)


def as_fields(r) -> dict:
    """A granular Result in the reference's names."""
    d = r.diagnostics
    return {
        "x": r["x"],
        "u": r["solids_velocity"],
        "eps": r["porosity"],
        "q": r["gas_superficial_velocity"],
        "p": d["pressure"],
        "slip": d["slip_velocity"],
        "bypass": d["bypass_fraction"],
    }


def errors(a: dict, b: dict) -> dict:
    """Componentwise difference of solution a from b (see the module text)."""
    umax = float(np.max(np.abs(b["u"])))

    def field(k):
        return float(np.max(np.abs(a[k] - b[k])) / np.max(np.abs(b[k])))

    e = {
        "u": field("u"),
        "eps": field("eps"),
        "q": field("q"),
        "p": abs(a["p"] / b["p"] - 1.0),
        "slip": abs(a["slip"] - b["slip"]) / umax,
        "bypass": abs(a["bypass"] / b["bypass"] - 1.0) if b["bypass"] > 0 else abs(a["bypass"]),
    }
    e["max"] = max(e.values())
    return e


def timed(fn, repeat: int) -> float:
    """Best time of one call: trials of enough calls to last ~0.1 s."""
    t0 = time.perf_counter()
    fn()
    once = time.perf_counter() - t0
    return common.best_time(fn, repeat, number=max(1, int(0.1 / max(once, 1e-6))))


def solve_rates(geometry: str, cells: int, repeat: int) -> dict:
    mb, bed = granular_bed(geometry, cells), reference_bed(geometry, cells)
    exact = ref.solve(bed, FROUDE, GRADIENT, method="exact")
    pkg = as_fields(mb.solve(froude=FROUDE, pressure_gradient=GRADIENT))
    if np.max(np.abs(pkg["x"] - exact["x"])) > 1e-15 * B_HALF:
        raise RuntimeError("the reference's faces are not granular's: not the same discretisation")
    err_pkg = errors(pkg, exact)
    ladder = []
    for tol in TOLS:
        e = errors(ref.solve(bed, FROUDE, GRADIENT, method="ivp", rtol=tol), exact)
        ladder.append({"tol": tol, **e})
    ok = [row for row in ladder if row["max"] <= max(err_pkg["max"], FLOOR)]
    matched = bool(ok)
    pick = ok[0] if matched else min(ladder, key=lambda row: row["max"])
    tol = pick["tol"]
    scipy_sol = ref.solve(bed, FROUDE, GRADIENT, method="ivp", rtol=tol)
    t_pkg = timed(lambda: mb.solve(froude=FROUDE, pressure_gradient=GRADIENT), repeat)
    t_sp = timed(lambda: ref.solve(bed, FROUDE, GRADIENT, method="ivp", rtol=tol), repeat)
    t_ex = timed(lambda: ref.solve(bed, FROUDE, GRADIENT, method="exact"), repeat)
    # SciPy's time hardly depends on its tolerance (DOP853 takes few steps on
    # this smooth stress): its tightest, for the record.
    t_tight = timed(lambda: ref.solve(bed, FROUDE, GRADIENT, method="ivp", rtol=TOLS[-1]), repeat)
    return {
        "geometry": geometry,
        "cells": cells,
        "froude": FROUDE,
        "pressure_gradient": GRADIENT,
        "granular_solves_per_s": 1.0 / t_pkg,
        "scipy_solves_per_s": 1.0 / t_sp,
        "numpy_closed_form_solves_per_s": 1.0 / t_ex,
        "ratio_scipy_time_over_granular": t_sp / t_pkg,
        "ratio_closed_form_time_over_granular": t_ex / t_pkg,
        "granular_error": err_pkg,
        "scipy_error": {k: v for k, v in pick.items() if k != "tol"},
        "scipy_tolerance": tol,
        "accuracy_matched": matched,
        "scipy_solves_per_s_at_tightest_tolerance": {
            "tol": TOLS[-1],
            "solves_per_s": 1.0 / t_tight,
            "error": ladder[-1]["max"],
        },
        "disagreement_granular_scipy": errors(pkg, scipy_sol),
        "scipy_tolerance_ladder": ladder,
        "band_width_over_b": exact["band"] / B_HALF,
        "bypass_fraction": exact["bypass"],
    }


def _granular_kind(err: Exception) -> str:
    text = str(err)
    if "fluidis" in text:
        return "fluidised"
    if "negative slip" in text:
        return "out_of_reach"
    if "closure" in text or "phi_min" in text:
        return "closure"
    return "other: " + text[:80]


def run_map(solve_point, froudes, gradients) -> tuple[float, dict]:
    """Every point in turn; the outcome (a solution's scalars, or why none)
    of each, and the wall time of the whole map."""
    out = {}
    t0 = time.perf_counter()
    for i, f in enumerate(froudes):
        for j, G in enumerate(gradients):
            t = time.perf_counter()
            out[i, j] = solve_point(float(f), float(G))
            out[i, j]["t"] = time.perf_counter() - t
    return time.perf_counter() - t0, out


def granular_point(mb):
    def point(f, G):
        try:
            r = mb.solve(froude=f, pressure_gradient=G)
        except (granular.SolverError, ValueError) as err:
            return {"fail": _granular_kind(err)}
        d = r.diagnostics
        return {
            "bypass": d["bypass_fraction"],
            "p": d["pressure"],
            "slip": d["slip_velocity"],
            "umax": float(np.max(r["solids_velocity"])),
            "reverses": d["gas_reverses_at_centre"],
        }

    return point


def reference_point(bed, method, tol):
    def point(f, G):
        try:
            r = ref.solve(bed, f, G, method=method, rtol=tol)
        except ref.NoSolution as err:
            return {"fail": err.kind}
        return {
            "bypass": r["bypass"],
            "p": r["p"],
            "slip": r["slip"],
            "umax": float(np.max(r["u"])),
            "reverses": r["gas_reverses_at_centre"],
            "margin": r["margin"],
        }

    return point


def best_map(solve_point, froudes, gradients, repeat):
    solve_point(float(froudes[0]), float(gradients[0]))  # warm up
    times, best = [], None
    for _ in range(repeat):
        t, outcome = run_map(solve_point, froudes, gradients)
        times.append(t)
        if t <= min(times):
            best = outcome  # the per-point times of the least disturbed map
    return min(times), times, best


def compare_maps(a: dict, b: dict) -> dict:
    """Where both solve: the largest differences of the bypass (where the gas
    rises at the centre; where it runs down there the mean gas flux nears
    0 and the bypass is ill-conditioned: reported apart), of p and of the
    slip; and where only one of them solves."""
    both = [k for k in a if "fail" not in a[k] and "fail" not in b[k]]
    rising = [k for k in both if not a[k]["reverses"] and not b[k]["reverses"]]

    def worst(keys, fn):
        return max((fn(k) for k in keys), default=0.0)

    only_first = [k for k in a if "fail" in a[k] and "fail" not in b[k]]
    return {
        "solved_by_both": len(both),
        "gas_rises_at_centre_in_both": len(rising),
        "time_on_points_both_solve_s": [sum(a[k]["t"] for k in both), sum(b[k]["t"] for k in both)],
        "smallest_fluidisation_margin_of_the_second_where_only_the_first_fails": min(
            (b[k].get("margin", math.nan) for k in only_first), default=None
        ),
        "reversal_flag_differs": sum(a[k]["reverses"] != b[k]["reverses"] for k in both),
        "max_bypass_difference": worst(rising, lambda k: abs(a[k]["bypass"] - b[k]["bypass"])),
        "max_bypass_relative_difference": worst(rising, lambda k: abs(a[k]["bypass"] / b[k]["bypass"] - 1)),
        "max_bypass_relative_difference_gas_reversing": worst(
            [k for k in both if k not in rising], lambda k: abs(a[k]["bypass"] / b[k]["bypass"] - 1)
        ),
        "max_pressure_relative_difference": worst(both, lambda k: abs(a[k]["p"] / b[k]["p"] - 1)),
        "max_slip_difference_over_max_velocity": worst(both, lambda k: abs(a[k]["slip"] - b[k]["slip"]) / b[k]["umax"]),
        "failed_only_in_first": sorted([list(k) for k in only_first]),
        "failed_only_in_second": sorted([list(k) for k in a if "fail" not in a[k] and "fail" in b[k]]),
    }


def failures(outcome: dict) -> dict:
    kinds = Counter(v["fail"] for v in outcome.values() if "fail" in v)
    return {"failed": sum(kinds.values()), "failed_by_kind": dict(kinds)}


def write(out: Path, payload: dict) -> Path:
    return common.write("moving_bed", payload, out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small grids and map; writes only with --out")
    ap.add_argument("--out", default=None, help="directory of moving_bed.json (default benchmarks/results)")
    ap.add_argument("--repeat", type=int, default=None, help="trials per solve timing (default 9; quick 3)")
    ap.add_argument("--map-repeat", type=int, default=None, help="maps per implementation (default 5; quick 1)")
    args = ap.parse_args()
    quick = args.quick
    repeat = args.repeat or (3 if quick else 9)
    map_repeat = args.map_repeat or (1 if quick else 5)
    cells_list = [50, 100] if quick else [200, 400]
    map_cells = 100 if quick else 400
    n_map = 5 if quick else 40
    froudes = np.geomspace(0.1, 2.0, n_map)
    gradients = np.linspace(0.0, 3200.0, n_map)

    # The machine is shared: the 1-minute load average at the start, before
    # the map and at the end say how disturbed the run was.
    load = {"start": os.getloadavg()[0]}
    rows = {}
    print(
        f"moving bed, b = {B_HALF / D:g} d, mu_w = {MU_W}, Fr_s = {FROUDE}, DP/L = {GRADIENT:g} Pa/m; best of {repeat}"
    )
    print(
        f"{'case':18s} {'granular [1/s]':>14s} {'error':>8s} {'SciPy [1/s]':>12s} {'error':>8s} {'tol':>6s} "
        f"{'ratio':>6s} {'closed form [1/s]':>18s} {'ratio':>6s} {'|granular - SciPy|':>18s}"
    )
    for geometry in ("slot", "pipe"):
        for cells in cells_list:
            r = solve_rates(geometry, cells, repeat)
            rows[f"{geometry}, {cells} cells"] = r
            flag = "" if r["accuracy_matched"] else "  (SciPy less accurate: its best)"
            print(
                f"{geometry + ', ' + str(cells) + ' cells':18s} {r['granular_solves_per_s']:14.0f} "
                f"{r['granular_error']['max']:8.1e} {r['scipy_solves_per_s']:12.0f} {r['scipy_error']['max']:8.1e} "
                f"{r['scipy_tolerance']:6.0e} {r['ratio_scipy_time_over_granular']:6.2f} "
                f"{r['numpy_closed_form_solves_per_s']:18.0f} {r['ratio_closed_form_time_over_granular']:6.2f} "
                f"{r['disagreement_granular_scipy']['max']:18.1e}{flag}"
            )

    load["before_map"] = os.getloadavg()[0]
    map_tol = rows[f"slot, {cells_list[-1]} cells"]["scipy_tolerance"]
    mb, bed = granular_bed("slot", map_cells), reference_bed("slot", map_cells)
    t_g, times_g, out_g = best_map(granular_point(mb), froudes, gradients, map_repeat)
    t_s, times_s, out_s = best_map(reference_point(bed, "ivp", map_tol), froudes, gradients, map_repeat)
    t_e, times_e, out_e = best_map(reference_point(bed, "exact", 0.0), froudes, gradients, map_repeat)
    cmp_gs, cmp_ge, cmp_se = compare_maps(out_g, out_s), compare_maps(out_g, out_e), compare_maps(out_s, out_e)
    # Points granular refuses and the equations solve: at which DP/L.
    only_g = sorted({float(gradients[j]) for i, j in cmp_gs["failed_only_in_first"]})
    bmap = {
        "shape": [n_map, n_map],
        "points": n_map * n_map,
        "cells": map_cells,
        "geometry": "slot",
        "half_width_d": B_HALF / D,
        "wall_friction": MU_W,
        "froude": froudes.tolist(),
        "pressure_gradient": gradients.tolist(),
        "scipy_tolerance": map_tol,
        "repeat": map_repeat,
        "extrapolated_from": None,
        "granular": {"time_s": t_g, "times_s": times_g, **failures(out_g)},
        "scipy": {"time_s": t_s, "times_s": times_s, **failures(out_s)},
        "numpy_closed_form": {"time_s": t_e, "times_s": times_e, **failures(out_e)},
        "ratio_scipy_time_over_granular": t_s / t_g,
        "ratio_closed_form_time_over_granular": t_e / t_g,
        "granular_vs_scipy": cmp_gs,
        "granular_vs_closed_form": cmp_ge,
        "scipy_vs_closed_form": cmp_se,
        "ratio_scipy_time_over_granular_on_points_both_solve": cmp_gs["time_on_points_both_solve_s"][1]
        / cmp_gs["time_on_points_both_solve_s"][0],
        "pressure_gradients_refused_only_by_granular": only_g,
    }
    print(
        f"bypass map {n_map} x {n_map} (slot, {map_cells} cells, best of {map_repeat}): granular {t_g:.2f} s "
        f"({bmap['granular']['failed']} without solution {bmap['granular']['failed_by_kind']}), SciPy "
        f"(tol {map_tol:.0e}) {t_s:.2f} s ({bmap['scipy']['failed']} {bmap['scipy']['failed_by_kind']}), ratio "
        f"{t_s / t_g:.2f}; closed form {t_e:.2f} s, ratio {t_e / t_g:.2f}"
    )
    tg, ts = cmp_gs["time_on_points_both_solve_s"]
    print(
        f"  on the {cmp_gs['solved_by_both']} points both solve: granular {tg:.2f} s, SciPy {ts:.2f} s, "
        f"ratio {ts / tg:.2f}"
    )
    print(
        f"  where both solve ({cmp_gs['solved_by_both']}): bypass differs by at most "
        f"{cmp_gs['max_bypass_difference']:.1e} ({cmp_gs['max_bypass_relative_difference']:.1e} relative; "
        f"gas rising at the centre), p by {cmp_gs['max_pressure_relative_difference']:.1e}"
    )
    if only_g:
        print(
            f"  refused by granular only: {len(cmp_gs['failed_only_in_first'])} points, at DP/L = "
            + ", ".join(f"{g:.0f}" for g in only_g)
            + " Pa/m (reported as fluidised; the smallest "
            f"(rho_s - rho_g)(1 - eps) g / (DP/L) of the equations' solutions there is "
            f"{cmp_gs['smallest_fluidisation_margin_of_the_second_where_only_the_first_fails']:.3g})"
        )
    if cmp_gs["failed_only_in_second"]:
        print(f"  refused by SciPy only: {len(cmp_gs['failed_only_in_second'])} points")

    load["end"] = os.getloadavg()[0]
    print(
        f"  load average (1 min, {os.cpu_count()} cores): start {load['start']:.2f}, before the map "
        f"{load['before_map']:.2f}, end {load['end']:.2f}"
    )
    solve_max = max(r["disagreement_granular_scipy"]["max"] for r in rows.values())
    payload = {
        "quick": quick,
        "repeat": repeat,
        "threads": 1,
        "load_average_1min": load,
        "problem": {
            "material": "moving_bed (thesis Table 5.1)",
            "half_width_d": B_HALF / D,
            "wall_friction": MU_W,
            "grading": 2.0,
            "loosest_solid_fraction": ref.Bed().phi_loosest,
            "gas": {"rho_g": 1.0, "eta_g": 1e-5},
        },
        "note": (
            "solves per second on one core, best of `repeat` trials of ~0.1 s each after a warm-up "
            "(2 shared cores: the "
            "best is the least disturbed); ratio = the other's time over granular's (> 1: granular faster); "
            "error = largest componentwise difference from the closed-form stress on the same faces and "
            "quadrature (velocity, porosity, gas flux over their maxima; p and bypass relative; slip over "
            "the largest velocity); SciPy (solve_ivp DOP853 + brentq) timed at the loosest rtol whose "
            "error <= max(granular's, 1e-13). granular's error is its native stress table's, O(h^2) at the "
            "plug edge (h = b/(4 cells)). Map: examples/moving_bed_maps.py (a) at 40 x 40, every point "
            "in turn, failures timed as they happen; its '*_vs_*' entries compare where both solve (time_on_points_"
            "both_solve_s: [first, second]). granular refuses every DP/L above rho_s g phi_loosest = 2943 "
            "Pa/m as 'fluidised' (the native solver's bracket of p needs the loosest column to outweigh "
            "the gas); the equations have solutions there below fluidisation of the actual wall layer "
            "(smallest_fluidisation_margin_...), which the SciPy and closed-form maps solve."
        ),
        "solves": rows,
        "map": bmap,
        "max_disagreement": {
            "solves_granular_vs_scipy": solve_max,
            "map_bypass_granular_vs_scipy": cmp_gs["max_bypass_difference"],
            "map_bypass_relative_granular_vs_scipy": cmp_gs["max_bypass_relative_difference"],
            "map_pressure_relative_granular_vs_scipy": cmp_gs["max_pressure_relative_difference"],
        },
    }
    if quick and args.out is None:
        return
    path = write(Path(args.out) if args.out else common.RESULTS, payload)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
