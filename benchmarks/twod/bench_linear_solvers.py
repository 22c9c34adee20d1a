"""The 2D solver's linear solvers against each other, measured in one run:
MUMPS's LU and the block preconditioner (-<prefix>linear_solver
fieldsplit: FGMRES, a lower Schur factorisation of the saddle point with
the Rhie-Chow block plus the viscosity-weighted pressure mass matrix as
the Schur approximation, BoomerAMG on each block).

    python benchmarks/twod/bench_linear_solvers.py [--quick] [--out DIR]

(1) The silo of Table 3.1 (granular temperature, axisymmetric): the
finest level of grid sequencing, Newton from the prolongated state of the
grid half as fine (solved first with LU, not timed), on 16 x 80 ...
128 x 640 cells, with each solver: Newton and Krylov iterations, wall
time, the process's peak memory, and the largest difference of the
velocity between the two solvers relative to the largest velocity.
(2) A Newtonian lid-driven box from rest (Newton converges in a few
steps), 64^2 ... 512^2 cells, the same records.
(3) Both on 2 ranks (the silo at 64 x 320), beside what two independent
CPU-bound processes get from the machine at that moment.
A plot (twod_linear_solvers.png) shows time, Krylov iterations per Newton
step and memory against the unknowns; `--plot-only` redraws it from the
JSON.

Each case runs in its own process (OMP_NUM_THREADS=1) and is stopped
after LIMIT s. Writes DIR/twod_linear_solvers.json (DIR defaulting to
benchmarks/results; with --quick only where --out is given). Never
pass/fail on time.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402
from twod.bench_sequencing import child_environment, parallel_capacity  # noqa: E402

LIMIT = 1500.0
SOLVERS = ("lu", "fieldsplit")

CHILD = r"""
import json, resource, sys, time, warnings
import numpy as np
import granular
from granular.flow2d import Newtonian, NoSlip, StokesFlow2D, StructuredGrid2D, Velocity
from granular.flow2d.sequence import prolong
warnings.simplefilter("ignore")
case, n1, n2, solver, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5]
granular.set_options({"linear_solver": solver}, prefix="fine_")
if case == "silo":
    coarse = granular.Silo(cells=(n1 // 2, n2 // 2), options_prefix="coarse_")
    coarse.solve(progress=False)
    silo = granular.Silo(cells=(n1, n2), options_prefix="fine_")
    flow = silo.flow
    flow.set_boundary("south", Velocity(0.0, -silo.outlet_velocity))
    flow.set_state(prolong(coarse.flow.state()))
else:
    g = StructuredGrid2D.rectangle(1.0, 1.0, n1, n2)
    flow = StokesFlow2D(g, Newtonian(1.0), {"south": NoSlip(), "north": Velocity(1.0, 0.0), "west": NoSlip(),
                        "east": NoSlip()}, options_prefix="fine_")
t0 = time.perf_counter()
r = flow.solve(pseudo_transient_steps=0)
elapsed = time.perf_counter() - t0
state = flow.state()
if flow.comm.rank == 0:
    np.save(out, state[..., :2])
    print(json.dumps({"time_s": elapsed, "newton_iterations": int(r.diagnostics["newton_iterations"]),
                      "linear_iterations": int(r.diagnostics["linear_iterations"]),
                      "linear_solver": r.meta["solver_statistics"]["linear_solver"],
                      "peak_memory_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""


def run(case: str, cells, solver: str, workdir: Path, ranks: int = 1) -> dict:
    env = child_environment()
    out = workdir / f"{case}_{cells[0]}x{cells[1]}_{solver}_{ranks}.npy"
    cmd = [sys.executable, "-c", CHILD, case, str(cells[0]), str(cells[1]), solver, str(out)]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks)] + cmd
    rec = {"case": case, "cells": list(cells), "solver": solver, "ranks": ranks}
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=LIMIT, env=env)
    except subprocess.TimeoutExpired:
        return {**rec, "finished": False, "reason": f"stopped after {LIMIT:.0f} s"}
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()
        return {**rec, "finished": False, "reason": tail[-1] if tail else f"rc {proc.returncode}"}
    rec.update(json.loads(proc.stdout.strip().splitlines()[-1]))
    rec["process_time_s"] = time.perf_counter() - t0
    rec["krylov_per_newton"] = rec["linear_iterations"] / max(rec["newton_iterations"], 1)
    rec["finished"] = True
    rec["velocity_file"] = str(out)
    return rec


def compare(records: list) -> None:
    """The velocity difference between the solvers of each case and size."""
    by_key: dict = {}
    for r in records:
        if r.get("finished"):
            by_key.setdefault((r["case"], tuple(r["cells"]), r["ranks"]), {})[r["solver"]] = r
    for pair in by_key.values():
        if len(pair) < 2:
            continue
        a, b = (np.load(pair[s]["velocity_file"]) for s in SOLVERS)
        diff = float(np.max(np.abs(a - b)) / np.max(np.abs(a)))
        for s in SOLVERS:
            pair[s]["velocity_difference_between_solvers"] = diff
        lu, fs = pair["lu"], pair["fieldsplit"]
        fs["time_over_lu"] = fs["time_s"] / lu["time_s"]
        fs["memory_over_lu"] = fs["peak_memory_mb"] / lu["peak_memory_mb"]
    for r in records:
        r.pop("velocity_file", None)


def report(r: dict) -> None:
    label = f"{r['case']} {r['cells'][0]}x{r['cells'][1]} {r['solver']} ({r['ranks']} rank{'s' * (r['ranks'] > 1)})"
    if not r.get("finished"):
        print(f"{label}: not finished ({r['reason']})", flush=True)
        return
    print(
        f"{label}: {r['time_s']:.2f} s, {r['newton_iterations']} Newton, {r['krylov_per_newton']:.0f} Krylov "
        f"a step, {r['peak_memory_mb']:.0f} MB [{r['linear_solver']}]",
        flush=True,
    )


def plot(records: list, path: Path) -> None:
    """Wall time, Krylov iterations per Newton step and peak memory against
    the number of unknowns, per case and solver (one rank)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for case, dof, marker in (("silo", 4, "o"), ("box", 3, "s")):
        for solver, colour in zip(SOLVERS, ("C0", "C1")):
            rs = [
                r
                for r in records
                if r["case"] == case and r["solver"] == solver and r["ranks"] == 1 and r.get("finished")
            ]
            if not rs:
                continue
            n = [dof * r["cells"][0] * r["cells"][1] for r in rs]
            label = f"{case}, {solver}"
            for ax, key in zip(axes, ("time_s", "krylov_per_newton", "peak_memory_mb")):
                ax.plot(n, [r[key] for r in rs], marker=marker, color=colour, label=label)
    for ax, title in zip(
        axes,
        ("wall time of the finest level [s]", "Krylov iterations per Newton step", "peak memory of the process [MB]"),
    ):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("unknowns")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("LU (MUMPS) against the block preconditioner (FGMRES, Schur, BoomerAMG), one rank")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--plot-only", action="store_true", help="redraw the plot from the JSON in --out")
    args = ap.parse_args()
    if args.plot_only:
        path = (args.out or common.RESULTS) / "twod_linear_solvers.json"
        plot(json.loads(path.read_text())["cases"], path.with_suffix(".png"))
        return
    silo = [(16, 80), (32, 160)] if args.quick else [(16, 80), (32, 160), (64, 320), (128, 640)]
    box = [(32, 32), (64, 64)] if args.quick else [(64, 64), (128, 128), (256, 256), (512, 512)]
    parallel = [(16, 80)] if args.quick else [(64, 320)]
    load = [os.getloadavg()[0]]
    records = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for case, sizes in (("silo", silo), ("box", box)):
            for cells in sizes:
                for solver in SOLVERS:
                    records.append(run(case, cells, solver, work))
                    report(records[-1])
        capacity = parallel_capacity()
        print(f"two independent processes here run at {capacity['two_process_speedup']:.2f}x one", flush=True)
        for cells in parallel:
            for solver in SOLVERS:
                two = run("silo", cells, solver, work, ranks=2)
                one = next(
                    (
                        r
                        for r in records
                        if r["case"] == "silo"
                        and r["cells"] == list(cells)
                        and r["solver"] == solver
                        and r["ranks"] == 1
                    ),
                    None,
                )
                if two.get("finished") and one and one.get("finished"):
                    two["speedup_over_one_rank"] = one["time_s"] / two["time_s"]
                    a, b = np.load(one["velocity_file"]), np.load(two["velocity_file"])
                    two["velocity_difference_to_one_rank"] = float(np.max(np.abs(a - b)) / np.max(np.abs(a)))
                records.append(two)
                report(two)
        compare(records)
    load.append(os.getloadavg()[0])
    if args.quick and args.out is None:
        return
    path = common.write(
        "twod_linear_solvers",
        {"load_average_1min": load, "limit_s": LIMIT, "cases": records, "parallel_capacity": capacity},
        args.out,
    )
    plot(records, path.with_suffix(".png"))
    print("wrote", path, "and", path.with_suffix(".png"))


if __name__ == "__main__":
    main()
