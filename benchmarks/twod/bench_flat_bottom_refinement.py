"""The flat-bottomed silo (MODELS Table 3.2, granular.FlatBottomSilo's
defaults) under grid refinement, by grid sequencing: the quantities a
designer reads and how much each changes between the last two grids.

    python benchmarks/twod/bench_flat_bottom_refinement.py [--quick] [--out DIR]

Grids (orifice, outer radial, vertical cells) in the default's proportions
1 : 3 : 20 (5, 15, 100): 4 x 12 x 80, 8 x 24 x 160 and 16 x 48 x 320
(16 x 80 to 64 x 320 cells; --quick stops at 8 x 24 x 160), each solved by
the continuation on the coarsest nested grid (2 x 6 x 40) and Newton on the
finer ones. Per grid: the stagnant corner's height at the wall and its
angle (which grow under refinement: the zone climbs the no-slip wall's
boundary layer), its height 5 grains from the wall, the stagnant
volume fraction, the wall's share of the weight, the
mean bottom stress, the Janssen fit with K = 1 against the wall's own mean
friction, theta above the orifice, the wall's shear band (95 %) at three
quarters of the height, the levels' Newton iterations and the wall time;
then the relative change of each between the last two grids.

Writes DIR/twod_flat_bottom_refinement.json (DIR defaulting to
benchmarks/results; with --quick only where --out is given). Never
pass/fail on time.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402

from granular.scenes.flat_bottom_silo import FlatBottomSilo  # noqa: E402

KEYS = (
    "stagnant_corner_height_d",
    "stagnant_corner_angle_deg",
    "stagnant_height_off_wall_d",
    "stagnant_volume_fraction",
    "wall_load_fraction",
    "bottom_mean_normal_stress",
    "janssen_k1_wall_friction",
    "janssen_wall_mean_friction",
    "orifice_theta",
    "band_width_95_at_three_quarters_d",
)


def solve(cells) -> dict:
    silo = FlatBottomSilo(cells=cells, options_prefix=f"bfr_{'_'.join(map(str, cells))}_")
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the imposed orifice's tension, reported below
        r = silo.solve()
    elapsed = time.perf_counter() - t0
    d = r.diagnostics
    grain = silo.material.d
    j = int(np.argmin(np.abs(r["band_z"] - 0.75 * silo.height)))
    out = {
        "cells": list(cells),
        "grid": [silo.grid.nx, silo.grid.ny],
        "time_s": elapsed,
        "levels": r.meta["solver_statistics"]["levels"],
        "stagnant_corner_height_d": d["stagnant_corner_height"] / grain,
        "stagnant_corner_angle_deg": d["stagnant_corner_angle_deg"],
        "stagnant_height_off_wall_d": d["stagnant_height_off_wall"] / grain,
        "stagnant_volume_fraction": d["stagnant_volume_fraction"],
        "wall_load_fraction": d["wall_load_fraction"],
        "bottom_mean_normal_stress": d["bottom_mean_normal_stress"],
        "janssen_k1_wall_friction": d.get("janssen_k1_wall_friction", float("nan")),
        "janssen_wall_mean_friction": d["janssen_wall_mean_friction"],
        "orifice_theta": d["orifice_theta"],
        "band_width_95_at_three_quarters_d": float(r["shear_band_width_95"][j]),
        "min_boundary_normal_stress_south": d["min_boundary_normal_stress_south"],
    }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    grids = [(4, 12, 80), (8, 24, 160)] + ([] if args.quick else [(16, 48, 320)])
    runs = []
    for cells in grids:
        run = solve(cells)
        runs.append(run)
        print(
            f"flat-bottomed silo {run['grid'][0]} x {run['grid'][1]}: {run['time_s']:.1f} s, levels "
            + ", ".join(f"{lv['cells'][0]}x{lv['cells'][1]} {lv['newton_iterations']} Newton" for lv in run["levels"])
            + "; "
            + ", ".join(f"{k} {run[k]:.4g}" for k in KEYS),
            flush=True,
        )
    a, b = runs[-2], runs[-1]
    change = {k: abs(b[k] - a[k]) / abs(b[k]) if b[k] != 0 else float("nan") for k in KEYS}
    print("relative change between the last two grids: " + ", ".join(f"{k} {v:.2%}" for k, v in change.items()))
    if args.quick and args.out is None:
        return
    payload = {"load_average_1min": os.getloadavg()[0], "runs": runs, "relative_change_last_two": change}
    print("wrote", common.write("twod_flat_bottom_refinement", payload, args.out))


if __name__ == "__main__":
    main()
