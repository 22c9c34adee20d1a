"""Where a layer of the yield-stress model starts, stops and runs away on an
incline, against depth, for each energy boundary condition (MODELS 2.6, 7).

    python examples/inclined_chute_hysteresis.py [--out results/hysteresis] [--quick]

Scene: the DEM-fitted yield-stress model (mu_y = 0.37, mu = 0.45,
f = 10 (T/(g d))^-1.75; d = 1 mm), surface shift z0 = 1 d, no-slip base.
For each depth H and each energy boundary condition, transients from rest
(T = 1e-6 g d) and from a flowing state locate the start and the stop
angles, and the angle above which the layer accelerates without bound;
natural continuation traces the steady flowing branch. They are compared
with the model's thresholds theta_stop(H) = atan(mu_y (z0 + H)/H) (below it
tau < mu_y p everywhere) and theta_start(H) = atan(mu (z0 + H)/H) (above it
tau > mu p at the base, where the jammed state heats up). Boundary
conditions: both insulated; a cold surface (T = 1e-6 g d) over an insulated
base; a warm base (T = 0.01 g d) under an insulated surface.

Writes to --out: hysteresis.json (every number, the branches included) and
hysteresis.csv (one row per depth and boundary condition), and
hysteresis.png (angles against H with the two threshold curves; the steady
branches' surface velocity against angle). Under mpirun the cases are
shared among the ranks; rank 0 writes and reports.
"""

import argparse
import csv
import json
from pathlib import Path

import numpy as np
from mpi4py import MPI

import granular
from granular.scenes.hysteresis import flow_thresholds

MATERIAL = granular.materials.get("dem_yield_stress")
D, G = MATERIAL.d, 9.81
Z0 = 1.0 * D
BOUNDARIES = {
    "insulated": dict(base_energy="insulated", surface_energy="insulated"),
    "cold surface": dict(base_energy="insulated", surface_energy="fixed", surface_temperature=1e-6 * G * D),
    "warm base": dict(base_energy="fixed", base_temperature=1e-2 * G * D, surface_energy="insulated"),
}


def case(depth_d, boundary, cells, tolerance):
    chute = granular.InclinedChute(
        MATERIAL, depth=depth_d * D, angle=25.0, z0=Z0, model="yield_stress", cells=cells, **BOUNDARIES[boundary]
    )
    r = flow_thresholds(chute, tolerance=tolerance)
    r["depth_d"] = depth_d
    r["boundary"] = boundary
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/hysteresis")
    ap.add_argument(
        "--quick",
        action="store_true",
        help="2 depths, 40 cells, 0.05 deg (about 7 s; the full run, 7 depths, 100 cells, "
        "0.01 deg, about 2 minutes on one core)",
    )
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    depths = [10, 40] if args.quick else [5, 10, 15, 20, 30, 40, 60]
    cells, tolerance = (40, 0.05) if args.quick else (100, 0.01)
    cases = [(h, b) for b in BOUNDARIES for h in depths]
    mine = [case(h, b, cells, tolerance) for k, (h, b) in enumerate(cases) if k % comm.size == comm.rank]
    results = [r for part in comm.allgather(mine) for r in part]
    results.sort(key=lambda r: (list(BOUNDARIES).index(r["boundary"]), r["depth_d"]))
    if comm.rank != 0:
        return
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    keys = (
        "boundary",
        "depth_d",
        "theta_stop",
        "theta_start",
        "start_angle",
        "stop_angle",
        "acceleration_angle",
        "hysteresis",
        "hysteresis_width",
        "branch_low_end",
        "branch_high_end",
        "runs",
    )
    with open(out / "hysteresis.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for r in results:
            w.writerow([r[k] for k in keys])
    plain = [{k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in r.items()} for r in results]
    (out / "hysteresis.json").write_text(
        json.dumps({"cells": cells, "tolerance": tolerance, "z0_d": Z0 / D, "cases": plain}, indent=1)
    )
    print(
        f"{'boundary':13s} {'H/d':>5s} {'th_stop':>8s} {'th_start':>8s} {'start':>8s} {'stop':>8s} "
        f"{'accel':>8s}  hysteresis"
    )
    for r in results:
        acc = "-" if r["acceleration_angle"] is None else f"{r['acceleration_angle']:.3f}"
        print(
            f"{r['boundary']:13s} {r['depth_d']:5.0f} {r['theta_stop']:8.3f} {r['theta_start']:8.3f} "
            f"{r['start_angle']:8.3f} {r['stop_angle']:8.3f} {acc:>8s}  "
            f"{'yes' if r['hysteresis'] else 'no'} ({r['hysteresis_width']:+.3f} deg)"
        )
    plot(results, depths, out / "hysteresis.png")
    print(f"wrote {out / 'hysteresis.png'}, {out / 'hysteresis.json'}, {out / 'hysteresis.csv'}")


def plot(results, depths, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.8))
    H = np.linspace(min(depths), max(depths), 200)
    r0 = (Z0 / D + H) / H
    a.plot(H, np.degrees(np.arctan(MATERIAL.yield_stress["mu_y"] * r0)), "k--", label=r"$\theta_{stop}(H)$ theory")
    a.plot(H, np.degrees(np.arctan(MATERIAL.yield_stress["mu"] * r0)), "k-", label=r"$\theta_{start}(H)$ theory")
    markers = {"insulated": "o", "cold surface": "s", "warm base": "^"}
    for k, (boundary, m) in enumerate(markers.items()):
        rs = [r for r in results if r["boundary"] == boundary]
        h = [r["depth_d"] for r in rs]
        color = f"C{k}"
        a.plot(
            h, [r["start_angle"] for r in rs], m, color=color, mfc="none", ms=9, label=f"start from rest, {boundary}"
        )
        a.plot(h, [r["stop_angle"] for r in rs], m, color=color, ms=4, label=f"stop from flow, {boundary}")
        acc = [(r["depth_d"], r["acceleration_angle"]) for r in rs if r["acceleration_angle"] is not None]
        if acc:
            a.plot(*zip(*acc), "x", color=color, label=f"runaway, {boundary}")
        mid = rs[len(rs) // 2]
        b.semilogy(
            mid["branch_angles"],
            mid["branch_surface_velocity"],
            "-" + m,
            color=color,
            ms=3,
            label=f"{boundary}, H = {mid['depth_d']:.0f} d",
        )
    a.set_xlabel("H / d")
    a.set_ylabel("angle [deg]")
    a.set_title("start, stop and runaway angles")
    a.legend(fontsize=7)
    b.set_xlabel("angle [deg]")
    b.set_ylabel("surface velocity [m/s]")
    b.set_title("steady flowing branches (continuation)")
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
