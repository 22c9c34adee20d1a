"""The 2D solver's Newton Jacobian: the exact one (forward-mode
differentiation of the residual, cpp/fv/flow2d_jacobian.cpp) against
coloured finite differences, measured in one run.

    python benchmarks/twod/bench_jacobian.py [--quick] [--out DIR]

(1) Cost: one Jacobian in residual evaluations, exact and by coloured
differences (75 colours with 3 unknowns a cell, 100 with 4, plus the
base evaluation), for a Newtonian box (planar, 3 unknowns) and the silo's
grid with the granular-temperature model (axisymmetric, 4 unknowns) at a
fixed smooth state; best of several trials.

(2) Robustness: the Bingham Poiseuille channel (walls at y = 0 and 1,
plastic viscosity 1, driving gradient 1, yield stress 0.1: a plug of
half-width 0.1; regularisation gd_min = 1e-4 1/s) on Ny = 40 ... 640 cells
across, solved by Newton from rest without pseudo-transient continuation,
with each Jacobian: converged or not, Newton iterations, wall time, and the
largest error of the cell-centre velocity against the closed form.

Writes DIR/twod_jacobian.json (DIR defaulting to benchmarks/results; with
--quick only where --out is given). Never pass/fail on time.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402

import granular  # noqa: E402
from granular.flow2d import (
    Bingham,
    Newtonian,
    NoSlip,
    StokesFlow2D,  # noqa: E402
    StructuredGrid2D,
    Velocity,
)


def smooth_state(flow, p0=100.0, theta0=1.0):
    x, y = flow.grid.centroids[..., 0], flow.grid.centroids[..., 1]
    s = np.zeros((flow.grid.ny, flow.grid.nx, 4 if flow.thermal else 3))
    s[..., 0] = 0.01 * (1.0 + 0.3 * np.sin(7.0 * x) * np.cos(5.0 * y))
    s[..., 1] = -0.05 * (1.0 + 0.2 * np.cos(3.0 * x) * np.sin(4.0 * y))
    s[..., 2] = p0 * (1.0 + 0.1 * np.sin(2.0 * x + y))
    if flow.thermal:
        s[..., 3] = np.log(theta0 * (1.0 + 0.3 * np.cos(5.0 * x - 2.0 * y)))
    flow.set_state(s)
    return flow


def jacobian_cost(case: str, n: int, trials: int) -> dict:
    if case == "newtonian_box":
        g = StructuredGrid2D.rectangle(1.0, 1.0, n, n)
        flow = StokesFlow2D(
            g,
            Newtonian(1.0),
            {"south": NoSlip(), "north": Velocity(1.0, 0.0), "west": NoSlip(), "east": NoSlip()},
            options_prefix=f"bj_box{n}_",
        )
    else:
        silo = granular.Silo(cells=(n, 5 * n), options_prefix=f"bj_silo{n}_")
        flow = silo.flow
    smooth_state(flow)
    residual = min(flow.residual_time(5) for _ in range(trials))
    exact = min(flow.jacobian_time(1, exact=True) for _ in range(trials))
    fd = min(flow.jacobian_time(1, exact=False) for _ in range(trials))
    cells = flow.grid.nx * flow.grid.ny
    return {
        "case": case,
        "cells": [flow.grid.nx, flow.grid.ny],
        "unknowns": cells * flow._solver.dof,
        "residual_s": residual,
        "exact_jacobian_s": exact,
        "fd_jacobian_s": fd,
        "exact_in_residuals": exact / residual,
        "fd_in_residuals": fd / residual,
        "exact_speedup_over_fd": fd / exact,
    }


def bingham_channel(ny: int, kind: str) -> dict:
    prefix = f"bj_bingham_{kind}_{ny}_"
    granular.set_options({"jacobian": kind, "ptc_max_steps": 0}, prefix=prefix)
    g = StructuredGrid2D.rectangle(0.5, 1.0, 10, ny, periodic_x=True)
    t0 = time.perf_counter()
    flow = StokesFlow2D(
        g, Bingham(1.0, 0.1, 1e-4), {"south": NoSlip(), "north": NoSlip()}, body_force=(1.0, 0.0), options_prefix=prefix
    )
    out = {"ny": ny, "jacobian": kind}
    try:
        r = flow.solve()
    except granular.errors.SolverError as err:
        out.update(converged=False, time_s=time.perf_counter() - t0, reason=str(err).split(";")[0])
        return out
    y = r["y"][:, 0]
    s, yp = np.abs(y - 0.5), 0.1
    exact = 0.5 * ((0.5 - yp) ** 2 - (np.maximum(s, yp) - yp) ** 2)
    out.update(
        converged=True,
        time_s=time.perf_counter() - t0,
        newton_iterations=r.diagnostics["newton_iterations"],
        max_velocity_error=float(np.abs(r["u"][:, 0] - exact).max()),
    )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    trials = 2 if args.quick else 5
    sizes = {"newtonian_box": (16,) if args.quick else (32, 64, 128), "silo": (6,) if args.quick else (8, 16, 32)}
    cost = []
    for case, ns in sizes.items():
        for n in ns:
            c = jacobian_cost(case, n, trials)
            cost.append(c)
            print(
                f"{case} {c['cells']}: residual {c['residual_s'] * 1e3:.2f} ms, exact Jacobian "
                f"{c['exact_in_residuals']:.1f} residuals, differences {c['fd_in_residuals']:.1f} "
                f"(exact {c['exact_speedup_over_fd']:.2f}x faster)",
                flush=True,
            )
    channel = []
    for ny in (40, 80) if args.quick else (40, 80, 160, 320, 640):
        for kind in ("exact", "fd"):
            b = bingham_channel(ny, kind)
            channel.append(b)
            print(
                f"Bingham channel Ny {ny}, {kind}: "
                + (
                    f"{b['newton_iterations']} Newton iterations, {b['time_s']:.2f} s, "
                    f"error {b['max_velocity_error']:.3g}"
                    if b["converged"]
                    else f"failed ({b['reason']}) after {b['time_s']:.2f} s"
                ),
                flush=True,
            )
    if args.quick and args.out is None:
        return
    payload = {"load_average": os.getloadavg(), "jacobian_cost": cost, "bingham_channel": channel}
    print("wrote", common.write("twod_jacobian", payload, args.out))


if __name__ == "__main__":
    main()
