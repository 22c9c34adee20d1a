"""The silo of Table 3.1 under refinement with grid sequencing
(granular.Silo.solve(levels="auto"): the outlet ramp on the coarsest grid
of at least Silo.COARSEST cells, then Newton on each finer nested grid from
the prolongated state), measured in one run.

    python benchmarks/twod/bench_sequencing.py [--quick] [--out DIR] [--sizes 16x80,32x160,...]

Each size runs in its own process on one rank (OMP_NUM_THREADS=1) and is
stopped after LIMIT s; the --mpi-sizes again under mpirun -n 2 (speedup
against the 1-rank run of the same size, and the relative difference of
the peak wall normal stress), beside what two independent CPU-bound
processes get from the machine at that moment. Per size: wall time, per level (coarsest first) the
cells, Newton and linear iterations and time, the linear solver, and the
cost per unknown of the finest level. The exponent of the total cost per
unknown against the number of unknowns is fitted between consecutive
sizes. Writes DIR/twod_sequencing.json (DIR defaulting to
benchmarks/results; with --quick only where --out is given). Never
pass/fail on time.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402

LIMIT = 1500.0

CHILD = r"""
import json, sys, time
import granular
nr, nz = int(sys.argv[1]), int(sys.argv[2])
t0 = time.perf_counter()
silo = granular.Silo(cells=(nr, nz), options_prefix="bench_seq_")
r = silo.solve()
st = r.meta["solver_statistics"]
print(json.dumps({"cells": [nr, nz], "time_s": time.perf_counter() - t0, "levels": st["levels"],
                  "linear_solver": st["linear_solver"],
                  "peak_wall_normal_stress": r.diagnostics["peak_wall_normal_stress"],
                  "janssen_wall_friction": r.diagnostics.get("janssen_wall_friction")}))
"""


def child_environment() -> dict:
    """The environment of a benchmark's child process: one thread, mpirun
    allowed as root and oversubscribed, no inherited MPI rank."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_COMM_WORLD", "PMIX_RANK"))}
    env.update(
        OMP_NUM_THREADS="1",
        OMPI_ALLOW_RUN_AS_ROOT="1",
        OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
        OMPI_MCA_rmaps_base_oversubscribe="1",
    )
    return env


def run(nr: int, nz: int, ranks: int = 1) -> dict:
    env = child_environment()
    cmd = [sys.executable, "-c", CHILD, str(nr), str(nz)]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks)] + cmd
    t0 = time.perf_counter()
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=LIMIT, env=env)
    except subprocess.TimeoutExpired:
        return {
            "cells": [nr, nz],
            "finished": False,
            "time_s": time.perf_counter() - t0,
            "reason": f"stopped after {LIMIT:.0f} s",
        }
    if out.returncode != 0:
        return {
            "cells": [nr, nz],
            "finished": False,
            "time_s": time.perf_counter() - t0,
            "reason": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else f"rc {out.returncode}",
        }
    rec = json.loads(out.stdout.strip().splitlines()[-1])
    rec["finished"] = True
    rec["ranks"] = ranks
    unknowns = 4 * nr * nz
    rec["unknowns"] = unknowns
    rec["finest_time_per_unknown_s"] = rec["levels"][-1]["time_s"] / unknowns
    rec["time_per_unknown_s"] = rec["time_s"] / unknowns
    return rec


def parallel_capacity(n: int = 2 * 10**8) -> dict:
    """What two processes get from this machine at the moment: a CPU-bound
    loop alone and in two processes at once (shared or hyperthreaded cores
    give less than 2); the speedup two ranks could reach at best."""
    code = f"sum(range({n}))"
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    alone = time.perf_counter() - t0
    t0 = time.perf_counter()
    procs = [subprocess.Popen([sys.executable, "-c", code]) for _ in range(2)]
    for p in procs:
        p.wait()
    both = time.perf_counter() - t0
    return {"alone_s": alone, "two_at_once_s": both, "two_process_speedup": 2 * alone / both}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--sizes", default=None, help="comma-separated NRxNZ, e.g. 16x80,32x160")
    ap.add_argument("--name", default="twod_sequencing", help="name of the JSON record")
    ap.add_argument("--mpi-sizes", default=None, help="sizes also run on 2 ranks (default 64x320; quick 16x80)")
    args = ap.parse_args()
    spec = args.sizes or ("8x40,16x80" if args.quick else "16x80,32x160,64x320,128x640")
    sizes = [tuple(int(v) for v in s.split("x")) for s in spec.split(",")]
    load = [os.getloadavg()[0]]
    records = []
    for nr, nz in sizes:
        rec = run(nr, nz)
        records.append(rec)
        if rec["finished"]:
            lv = ", ".join(
                f"{l['cells'][0]}x{l['cells'][1]}: {l['newton_iterations']} Newton {l['time_s']:.1f} s"
                for l in rec["levels"]
            )
            print(f"silo {nr} x {nz}: {rec['time_s']:.1f} s ({lv})", flush=True)
        else:
            print(f"silo {nr} x {nz}: not finished ({rec['reason']})", flush=True)
            break
    done = [r for r in records if r["finished"]]
    for a, b in zip(done, done[1:]):
        b["cost_exponent_vs_previous"] = math.log(b["time_s"] / a["time_s"]) / math.log(b["unknowns"] / a["unknowns"])
    mpi = []
    capacity = parallel_capacity()
    print(f"two independent processes here run at {capacity['two_process_speedup']:.2f}x one", flush=True)
    for s in (args.mpi_sizes or ("16x80" if args.quick else "64x320")).split(","):
        nr, nz = (int(v) for v in s.split("x"))
        one = next((r for r in done if r["cells"] == [nr, nz]), None)
        if one is None:
            continue
        two = run(nr, nz, ranks=2)
        if two["finished"]:
            two["speedup"] = one["time_s"] / two["time_s"]
            two["peak_wall_normal_stress_relative_difference"] = abs(
                two["peak_wall_normal_stress"] / one["peak_wall_normal_stress"] - 1.0
            )
            print(f"silo {nr} x {nz} on 2 ranks: {two['time_s']:.1f} s, speedup {two['speedup']:.2f}", flush=True)
        mpi.append(two)
    load.append(os.getloadavg()[0])
    if args.quick and args.out is None:
        return
    print(
        "wrote",
        common.write(
            args.name,
            {
                "load_average_1min": load,
                "limit_s": LIMIT,
                "sizes": records,
                "two_ranks": mpi,
                "parallel_capacity": capacity,
            },
            args.out,
        ),
    )


if __name__ == "__main__":
    main()
