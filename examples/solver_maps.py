"""Where the solvers fail: Newton against continuation, explicit against
implicit time steps, and the viscosity cap against its error, charted as
maps (granular.study.solver_maps).

    python examples/solver_maps.py [--out results/solver_maps] [--quick]

1. Newton map: the granular-temperature slot (silo_hopper, b = 20 d, fixed
   wall temperature) over the cap eta_max / (rho d^2 eta_0) and the load
   alpha = mu p / (rho g b), plain Newton from theta = theta_wall against
   Newton + pseudo-transient continuation; the yield-stress incline (H = 20 d)
   over the angle around theta_start, from T = 0.1 g d and from rest.
2. Time-step map: the largest stable explicit Euler step of the slot's theta
   balance against the von Neumann bound across grids, the growth beyond
   it, and the step counts of backward Euler, the package's continuation
   and IDA.
3. Regularisation map: the slot (b = 50 d) as the cap grows: error against
   the cap-free reference, Newton iterations, conditioning.

--quick: coarser maps, for the tests (about 20 s; the full run about 40 s
on one core). Writes newton_map.png,
time_step_map.png, regularisation_map.png and solver_maps.json. Under
mpirun rank 0 does the work.
"""

import argparse
import math
from pathlib import Path

import numpy as np
from mpi4py import MPI

from granular.study import solver_maps


def sizes(quick: bool) -> dict:
    """Map sizes: quick for the tests, full for the README figures."""
    if quick:
        return {
            "contrasts": 10.0 ** np.arange(4, 15, 2),
            "alphas": np.geomspace(0.5, 2.0, 9),
            "angle_step": 0.2,
            "cells": (25, 50, 100),
            "caps": np.geomspace(1e7, 1e14, 8),
            "approach": np.geomspace(0.01, 2.0, 5),
        }
    return {
        "contrasts": 10.0 ** np.arange(4, 14.5, 0.5),
        "alphas": np.geomspace(0.5, 2.0, 25),
        "angle_step": 0.05,
        "cells": (25, 50, 100, 200, 400, 800),
        "caps": np.geomspace(1e7, 1e14, 15),
        "approach": np.geomspace(0.01, 2.0, 9),
    }


def summary(maps: dict) -> None:
    """Print the maps' main numbers."""
    c, inc = maps["newton"]["chute"], maps["newton"]["incline"]
    ck, ik = c["checks"], inc["checks"]
    print(
        f"solver maps: granular-temperature slot b = {c['half_width']} m, {c['cells']} cells; "
        f"yield-stress incline H = {inc['depth']} m"
    )
    print(
        f"  Newton: plain converges at {ck['plain_converged']} of {len(c['contrasts']) * len(c['alphas'])} "
        f"points, with continuation {ck['continuation_converged']}; rescued: {len(ck['rescued_by_continuation'])} "
        f"points, all {ck['rescued_states']}; both: same flow rate to {ck['max_flow_rate_difference']:.1e}; "
        f"theory violations: {len(ck['theory_violations'])}"
    )
    ends = [e for e in c["cold_branch_end"] if math.isfinite(e)]
    if ends:
        print(f"  cold branch (continuation in alpha) ends at alpha = {min(ends):.3f} .. {max(ends):.3f}")
    print(
        f"  incline: theta_start = {inc['theta_start']:.3f} deg; flowing steady states at "
        f"{ik['lowest_flowing_angle']:.3f} .. {ik['highest_flowing_angle']:.3f} deg; "
        f"flowing below theta_start: {len(ik['flowing_below_theta_start'])}; above the branch the "
        f"transient is {ik['above_branch_transient']['outcome'] if ik['above_branch_transient'] else 'not run'}"
    )
    t = maps["time_step"]
    print(
        f"  time steps: dt_max ~ h_min^{t['slope_dt_vs_h_min']:.3f}; dt_max / von Neumann = "
        + ", ".join(f"{g['cells']}: {r:.3f}" for g, r in zip(t["grids"], t["ratio_to_von_neumann"]))
        + f"; dt_max / linear bound = {min(t['ratio_to_linear_bound']):.4f} .. {max(t['ratio_to_linear_bound']):.4f}"
    )
    mr = t["march"]
    be = ", ".join(f"{b['dt_over_diffusion_time']:.0e} t_diff: {b['steps']}" for b in mr["backward_euler"])
    print(
        f"  explicit march ({mr['cells']} cells) to the steady state: {mr['explicit_steps']} steps; "
        f"backward Euler steps at dt = {be}; continuation from 200 theta_w: "
        f"{t['continuation']['continuation_steps']} steps (plain Newton converged: "
        f"{t['continuation']['plain_converged']}); beyond dt_max: x{t['history']['growth_per_step']:.3f} per step"
    )
    ida = t["ida"]
    print(
        f"  IDA on the incline at {ida['angle']} deg: {ida['ida_steps']} steps to t = {ida['final_time']:.3g} s "
        f"({ida['outcome']}); explicit would need ~{ida['explicit_steps_estimate']}"
    )
    r = maps["regularisation"]
    rk = r["checks"]
    print(
        f"  regularisation (b = {r['half_width']} m, alpha = {r['alpha']}): error 0 from eta* = "
        f"{r['threshold_contrast']:.4g} on; below, order {rk['order_near_threshold']:.3f} in ln(eta*/eta_max) "
        f"(theory 5/3); smallest converged cap {rk['smallest_converged_contrast']:.3g} (bound "
        f"{r['critical_contrast']:.3g}); Newton iterations {min(rk['iterations_below_threshold'])}.."
        f"{max(rk['iterations_below_threshold'])}; cond {rk['condition_range'][0]:.3g} .. "
        f"{rk['condition_range'][1]:.3g}"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="results/solver_maps")
    parser.add_argument(
        "--quick", action="store_true", help="coarse maps, for the tests (about 20 s; the full run about 40 s)"
    )
    args, _ = parser.parse_known_args()
    if MPI.COMM_WORLD.Get_rank() != 0:
        return
    s, out = sizes(args.quick), Path(args.out)
    theta_start = solver_maps.yield_stress_incline().thresholds()[1]
    angles = theta_start + np.arange(-0.45, 0.8, s["angle_step"])
    maps = {
        "newton": solver_maps.newton_map(
            contrasts=s["contrasts"], alphas=s["alphas"], angles=angles, png=out / "newton_map.png"
        ),
        "time_step": solver_maps.time_step_map(cells=s["cells"], png=out / "time_step_map.png"),
        "regularisation": solver_maps.regularisation_map(
            contrasts=s["caps"], approach=s["approach"], png=out / "regularisation_map.png"
        ),
    }
    path = solver_maps.save_json(maps, out / "solver_maps.json")
    summary(maps)
    print(f"  -> {out / 'newton_map.png'}, {out / 'time_step_map.png'}, {out / 'regularisation_map.png'}, {path}")


if __name__ == "__main__":
    main()
