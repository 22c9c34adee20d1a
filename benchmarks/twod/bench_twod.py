"""The 2D flow solver (granular.flow2d, cpp/fv/flow2d): the silo's cost and
iteration counts under grid refinement, the speed of a residual evaluation
against the machine's memory bandwidth, and the speedup on 2 MPI ranks,
measured in one run.

    python benchmarks/twod/bench_twod.py [--quick] [--out DIR]

(--quick: tiny sizes, a smoke run; it writes only where --out is given.
Without --quick it writes DIR/twod.json and DIR/twod.png, DIR defaulting to
benchmarks/results.)

(1) Silo refinement: granular.Silo(cells=(nr, nz)) (defaults: thesis Table
3.1 material, 20 deg hopper, outlet velocity 5 cm/s) for (nr, nz) = (6, 30),
(8, 40), (12, 60), (16, 80), (24, 120), each in its own process (1 rank),
stopped after TIME_LIMIT s (the largest after LARGEST_LIMIT s: then dropped,
with how far it got). Two drivers of the same 9-step continuation in the
outlet velocity (Silo.solve's default ramp, RAMP below):
- "silo_solve": Silo.solve() itself, each step from the last converged
  state as it stands;
- "scaled_predictor": the same steps through the public StokesFlow2D API,
  with the velocity of the last converged state scaled by V_new / V_old
  before each step (the new outlet flux is then met from the start; the
  pressure and theta are kept).
Per case: wall time of the continuation, total and per-step Newton and
linear iterations, pseudo-transient steps, and from PETSc's -log_view (set
through PETSC_OPTIONS in the child) the time in the Jacobian by coloured
finite differences, in the LU factorisation (MUMPS), in the triangular
solves and the number of residual evaluations. The linear solver is a
direct LU (KSPPREONLY + MUMPS), so linear iterations = Newton iterations by
construction (but for one more per Newton attempt stopped by a failed line
search in pseudo-transient steps); the Newton counts are what matters. The Jacobian: the DMDA
box stencil of width 2 with 4 unknowns a cell gives (2 w + 1)^2 dof =
5 x 5 x 4 = 100 colours, so one Jacobian costs 100 residual evaluations
(counted from the log: MatFDColorFunc / SNESJacobianEval).

(2) Residual speed: StokesFlow2D.residual_time (mean of one native residual
evaluation) for a Newtonian lid-driven square (planar, 3 unknowns a cell)
and for the silo's grid with the granular-temperature model (axisymmetric,
4 unknowns), at 64^2, 128^2 and 256^2 cells, at a fixed random state; best
of TRIALS trials of ~0.2 s. Cells per second times the bytes a residual
evaluation moves per cell (bytes_per_cell: the state read with ghosts and
the residual written, the per-cell geometry, grid vertices and body force,
and the work arrays evaluate() allocates and streams) against a
STREAM-like triad a = b + s c on arrays of 2e7 doubles measured in the
same run with NumPy (blocked so that it is one pass: 24 bytes an element,
STREAM's count; best of several, at the start and at the end of the run).

(3) 2 MPI ranks: the silo (scaled_predictor at (12, 60), silo_solve at
(8, 40): cases that converge) and the 256^2 residual timings under
mpirun -n 2; speedup = t(1 rank) / t(2 ranks); the 2-rank silo against the
1-rank one (max relative difference of the wall normal stress and of
theta).

Every child runs with OMP_NUM_THREADS=1 (MUMPS is linked with OpenMP; one
thread a rank makes 1 vs 2 ranks a 1 vs 2 cores comparison). The machine
is shared: the 1-minute load average at the start, before the MPI runs and
at the end say how disturbed the run was. Never pass/fail on time.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402

HERE = Path(__file__).resolve()
RAMP = [1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 0.6, 1.0]  # Silo.solve's default fractions
SILO_CELLS = [(6, 30), (8, 40), (12, 60), (16, 80), (24, 120)]
RESIDUAL_SIZES = [64, 128, 256]
PREFIX = "bench2d_"
TIME_LIMIT, LARGEST_LIMIT = 300.0, 180.0  # s per silo case (the largest: ~3 min, then dropped)
TRIALS = 7
TRIAD_N = 20_000_000
COLOURS = {3: 75, 4: 100}  # (2 w + 1)^2 dof for the DMDA box stencil of width w = 2


# ---------------------------------------------------------------- worker (child process)
def _emit(comm, tag, payload):
    if comm.rank == 0:
        print(f"{tag} {json.dumps(payload)}", flush=True)


def worker_silo(nr: int, nz: int, variant: str):
    """One silo continuation; prints STEP lines as it goes and a RESULT line."""
    from mpi4py import MPI

    import granular
    from granular.errors import SolverError
    from granular.flow2d import Velocity

    comm = MPI.COMM_WORLD
    t0 = time.perf_counter()
    silo = granular.Silo(cells=(nr, nz), options_prefix=PREFIX + "silo_")
    setup = time.perf_counter() - t0
    flow = silo.flow
    steps = []
    native_solve = flow.solve

    def timed_solve(*a, **k):
        # Silo.solve calls self.flow.solve once a ramp step: time each step.
        V = -float(flow.boundary_spec["south"].v)
        ts = time.perf_counter()
        try:
            r = native_solve(*a, **k)
        except SolverError as err:
            msg = str(err)
            m = re.search(r"after (\d+) iterations and (\d+) linear iterations", msg)
            p = re.search(r"with (\d+) pseudo-transient steps", msg)
            rec = {
                "outlet_velocity": V,
                "converged": False,
                "time_s": time.perf_counter() - ts,
                "newton_iterations": int(m.group(1)) if m else None,
                "linear_iterations": int(m.group(2)) if m else None,
                "pseudo_transient_steps": int(p.group(1)) if p else 0,
                "message": msg[:600],
            }
            steps.append(rec)
            _emit(comm, "STEP", rec)
            raise
        st = r.meta["solver_statistics"]["steps"][-1]
        rec = {
            "outlet_velocity": V,
            "converged": True,
            "time_s": time.perf_counter() - ts,
            "newton_iterations": int(r.diagnostics["newton_iterations"]),
            "linear_iterations": int(r.diagnostics["linear_iterations"]),
            "pseudo_transient_steps": int(st.get("pseudo_transient_steps", 0)),
        }
        steps.append(rec)
        _emit(comm, "STEP", rec)
        return r

    flow.solve = timed_solve
    t0 = time.perf_counter()
    converged, error = True, None
    try:
        if variant == "silo_solve":
            silo.solve()
        elif variant == "scaled_predictor":
            V_old = None
            for f in RAMP:
                V = f * silo.outlet_velocity
                if V_old is not None:
                    s = flow.state()
                    s[..., :2] *= V / V_old
                    flow.set_state(s)
                flow.set_boundary("south", Velocity(0.0, -V))
                flow.solve()
                V_old = V
        else:
            raise ValueError(f"variant {variant!r}")
    except SolverError as err:
        converged, error = False, str(err)[:600]
    elapsed = time.perf_counter() - t0
    # The last converged state (the failed step leaves it in place).
    w = flow.wall_profile("east")
    theta = np.exp(flow.state()[..., 3])
    t_res = flow.residual_time(20)
    t_res = comm.allreduce(t_res, op=MPI.MAX)
    _emit(
        comm,
        "RESULT",
        {
            "cells": [nr, nz],
            "variant": variant,
            "ranks": comm.size,
            "converged": converged,
            "error": error,
            "setup_s": setup,
            "time_s": elapsed,
            "steps": steps,
            "residual_time_s": t_res,
            "newton_iterations": sum(s["newton_iterations"] or 0 for s in steps),
            "linear_iterations": sum(s["linear_iterations"] or 0 for s in steps),
            "wall_normal_stress": w["normal_stress"].tolist(),
            "theta": theta.ravel().tolist(),
        },
    )


def worker_residual(kind: str, n: int):
    """Best wall time of one residual evaluation (max over ranks) at a fixed
    random state; prints a RESULT line."""
    from mpi4py import MPI

    import granular
    from granular.flow2d import Newtonian, NoSlip, StokesFlow2D, StructuredGrid2D

    comm = MPI.COMM_WORLD
    if kind == "newtonian_planar":
        grid = StructuredGrid2D.rectangle(1.0, 1.0, n, n)
        flow = StokesFlow2D(
            grid,
            Newtonian(1.0),
            {"west": NoSlip(), "east": NoSlip(), "south": NoSlip(), "north": NoSlip(u=1.0)},
            options_prefix=PREFIX + "res_",
        )
    elif kind == "silo_temperature":
        flow = granular.Silo(cells=(n, n), options_prefix=PREFIX + "res_").flow
    else:
        raise ValueError(f"kind {kind!r}")
    rng = np.random.default_rng(1)  # the same on every rank
    s = flow.state()
    s[..., 0:2] = 1e-2 * rng.standard_normal(s[..., 0:2].shape)
    s[..., 2] = 1e3 * (1.0 + rng.standard_normal(s[..., 2].shape))
    if s.shape[-1] == 4:
        s[..., 3] = math.log(0.5) + 0.2 * rng.standard_normal(s[..., 3].shape)
    flow.set_state(s)
    once = comm.allreduce(flow.residual_time(3), op=MPI.MAX)
    reps = max(3, int(0.2 / max(once, 1e-7)))
    times = [comm.allreduce(flow.residual_time(reps), op=MPI.MAX) for _ in range(TRIALS)]
    _emit(
        comm,
        "RESULT",
        {
            "kind": kind,
            "n": n,
            "cells": n * n,
            "dof": int(s.shape[-1]),
            "ranks": comm.size,
            "repeats": reps,
            "times_s": times,
            "time_s": min(times),
            "cells_per_s": n * n / min(times),
        },
    )


# ---------------------------------------------------------------- parent
def clean_env() -> dict:
    """The environment of a child (as tests/python/test_examples.py): no
    inherited MPI rank variables, mpirun allowed as root and oversubscribed;
    one OpenMP thread; PETSc's options kept away from our own flags."""
    env = dict(os.environ)
    for k in list(env):
        if k.startswith(("OMPI_COMM_WORLD", "PMIX_", "OMPI_MCA_orte", "OMPI_MCA_ess", "OMPI_FILE")):
            env.pop(k)
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    env["OMPI_MCA_rmaps_base_oversubscribe"] = "1"
    env["OMP_NUM_THREADS"] = "1"
    env["GRANULAR_PETSC_ARGV"] = "0"
    env.pop("PETSC_OPTIONS", None)
    return env


def run_worker(argv, ranks=1, timeout=None, log=None) -> dict:
    """Run this script with --worker argv (under mpirun -n ranks if > 1) in
    its own session; on timeout the session is stopped (SIGTERM, then
    SIGKILL) by its id. Returns the RESULT, the STEP lines, whether it
    timed out, and the -log_view events when ``log`` is given."""
    env = clean_env()
    if log is not None:
        env["PETSC_OPTIONS"] = f"-log_view :{log}"
    cmd = [sys.executable, str(HERE), "--worker", *map(str, argv)]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, start_new_session=True
    )
    timed_out = False
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        timed_out = True
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            out, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
    wall = time.perf_counter() - t0
    out = out.decode() if isinstance(out, bytes) else (out or "")
    err = err.decode() if isinstance(err, bytes) else (err or "")
    result, steps = None, []
    for line in out.splitlines():
        if line.startswith("RESULT "):
            result = json.loads(line[7:])
        elif line.startswith("STEP "):
            steps.append(json.loads(line[5:]))
    if result is None and not timed_out:
        raise RuntimeError(f"worker {argv} (ranks {ranks}) failed (exit {proc.returncode}):\n{err[-3000:]}")
    events = parse_log_view(Path(log)) if (log is not None and not timed_out and Path(log).is_file()) else None
    return {"result": result, "steps": steps, "timed_out": timed_out, "process_wall_s": wall, "events": events}


LOG_EVENTS = (
    "SNESSolve",
    "SNESFunctionEval",
    "SNESJacobianEval",
    "SNESLineSearch",
    "MatFDColorApply",
    "MatFDColorFunc",
    "MatLUFactorSym",
    "MatLUFactorNum",
    "MatSolve",
    "PCSetUp",
    "KSPSolve",
    "VecScatterBegin",
    "VecScatterEnd",
)


def parse_log_view(path: Path) -> dict:
    """{event: {"count": max over ranks, "time_s": max over ranks}} from a
    -log_view text file."""
    events = {}
    pat = re.compile(r"^(\w+)\s+(\d+)\s+[\d.]+\s+([\d.]+e[+-]\d+)\s")
    for line in path.read_text().splitlines():
        m = pat.match(line)
        if m and m.group(1) in LOG_EVENTS:
            events[m.group(1)] = {"count": int(m.group(2)), "time_s": float(m.group(3))}
    return events


def cost_split(events: dict, wall: float) -> dict:
    """Where the continuation's time went, from -log_view (times are the
    maximum over ranks; the LU factorisation is MatLUFactorSym + Num)."""
    if not events:
        return {}

    def t(name):
        return events.get(name, {}).get("time_s", 0.0)

    def c(name):
        return events.get(name, {}).get("count", 0)

    jac, lu, solve = t("SNESJacobianEval"), t("MatLUFactorSym") + t("MatLUFactorNum"), t("MatSolve")
    colour_evals = c("MatFDColorFunc")
    evals = c("SNESFunctionEval")
    return {
        "jacobian_fd_colouring_s": jac,
        "lu_factorisation_s": lu,
        "lu_solve_s": solve,
        "line_search_s": t("SNESLineSearch"),
        "snes_solve_s": t("SNESSolve"),
        "other_s": max(wall - jac - lu - solve - t("SNESLineSearch"), 0.0),
        "share_jacobian": jac / wall,
        "share_lu_factorisation": lu / wall,
        "share_lu_solve": solve / wall,
        "jacobians": c("SNESJacobianEval"),
        "lu_factorisations": c("MatLUFactorNum"),
        "symbolic_factorisations": c("MatLUFactorSym"),
        "residual_evaluations": evals,
        "residual_evaluations_in_jacobians": colour_evals,
        "colours_per_jacobian": colour_evals / c("SNESJacobianEval") if c("SNESJacobianEval") else None,
        "mean_residual_evaluation_in_jacobian_s": t("MatFDColorFunc") / colour_evals if colour_evals else None,
        "mean_lu_factorisation_s": t("MatLUFactorNum") / c("MatLUFactorNum") if c("MatLUFactorNum") else None,
    }


def triad(n: int, repeat: int) -> dict:
    """STREAM-like triad a = b + s c with NumPy: blocked (a chunk's s c in a
    cache-resident buffer) so that it is one pass over memory, 24 bytes an
    element as STREAM counts them; also the plain two-pass NumPy triad (40
    bytes an element: c read and a written, then a and b read and a
    written) and copy a = b (16 bytes). Best of ``repeat``; GB = 1e9 bytes;
    write-allocate traffic is not counted (as STREAM)."""
    a, b, c = np.zeros(n), np.full(n, 1.0), np.full(n, 2.0)
    s, chunk = 3.0, 32768
    tmp = np.empty(chunk)
    best = {"blocked": math.inf, "two_pass": math.inf, "copy": math.inf}
    for _ in range(repeat):
        t0 = time.perf_counter()
        for k in range(0, n, chunk):
            m = min(chunk, n - k)
            np.multiply(c[k : k + m], s, out=tmp[:m])
            np.add(tmp[:m], b[k : k + m], out=a[k : k + m])
        best["blocked"] = min(best["blocked"], time.perf_counter() - t0)
        t0 = time.perf_counter()
        np.multiply(c, s, out=a)
        np.add(a, b, out=a)
        best["two_pass"] = min(best["two_pass"], time.perf_counter() - t0)
        t0 = time.perf_counter()
        np.copyto(a, b)
        best["copy"] = min(best["copy"], time.perf_counter() - t0)
    np.multiply(c, s, out=a)
    np.add(a, b, out=a)
    assert np.all(a == 7.0)
    return {
        "n": n,
        "repeat": repeat,
        "array_MB": 8 * n / 1e6,
        "triad_GBps": 24 * n / best["blocked"] / 1e9,
        "triad_two_pass_GBps": 40 * n / best["two_pass"] / 1e9,
        "copy_GBps": 16 * n / best["copy"] / 1e9,
        "best_times_s": best,
    }


def bytes_per_cell(dof: int) -> dict:
    """Bytes one residual evaluation (cpp/fv/flow2d.cpp evaluate()) moves
    per cell, two estimates. Sizes: the state and residual dof doubles;
    CellGeometry 64 B (centroid 16, volume 8, area 8, lsq[3] 24, has_lsq
    padded to 8); the work arrays evaluate() allocates: grad, 4 Point2 =
    64 B (always 4), vert, 3 doubles = 24 B a vertex, cell_stress, 5
    doubles = 40 B; MappedGrid2D::face() recomputes faces from the vertices
    (16 B a vertex); body force 16 B (StokesFlow2D always passes one).
    compulsory: each datum once (state read, residual written, geometry,
    vertices, body force). streamed: every array read or written once in
    each loop that touches it (neighbours from cache), the work arrays
    value-initialised by std::vector and then filled, and the global-to-
    local copy of the state (read X, write Xl): the global-to-local copy
    16 dof, zero-fills 64 + 24 + 40, the gradient loop 64 + 8 dof + 64, the
    vertex loop 8 dof + 24, the cell-stress loop 64 + 64 + 8 dof + 40, the
    flux loop 64 + 8 dof + 64 + 24 + 40 + 16 + 16 + 8 dof."""
    compulsory = 8 * dof + 8 * dof + 64 + 16 + 16
    streamed = (
        16 * dof
        + (64 + 24 + 40)
        + (64 + 8 * dof + 64)
        + (8 * dof + 24)
        + (64 + 64 + 8 * dof + 40)
        + (64 + 8 * dof + 64 + 24 + 40 + 16 + 16 + 8 * dof)
    )
    return {"compulsory": compulsory, "streamed": streamed}


def rel_diff(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def silo_case(cells, variant, limit, logdir, ranks=1) -> dict:
    nr, nz = cells
    log = Path(logdir) / f"silo_{variant}_{nr}x{nz}_{ranks}.log"
    run = run_worker(["silo", nr, nz, variant], ranks=ranks, timeout=limit, log=log)
    res = run["result"]
    row = {"cells": [nr, nz], "cells_total": nr * nz, "variant": variant, "ranks": ranks}
    if run["timed_out"]:
        steps = run["steps"]
        row.update(
            dropped=True,
            converged=False,
            reason=f"stopped after {limit:.0f} s (limit)",
            steps_completed=sum(s["converged"] for s in steps),
            steps=steps,
            newton_iterations_so_far=sum(s["newton_iterations"] or 0 for s in steps),
            process_wall_s=run["process_wall_s"],
        )
        return row
    row.update(
        {
            k: res[k]
            for k in (
                "converged",
                "error",
                "setup_s",
                "time_s",
                "newton_iterations",
                "linear_iterations",
                "residual_time_s",
                "steps",
            )
        }
    )
    row["dropped"] = False
    row["failed_step"] = next((i + 1 for i, s in enumerate(res["steps"]) if not s["converged"]), None)
    row["last_step"] = res["steps"][-1]
    row["pseudo_transient_steps"] = sum(s["pseudo_transient_steps"] for s in res["steps"])
    row["cost"] = cost_split(run["events"], res["time_s"])
    row["_fields"] = {"wall_normal_stress": res["wall_normal_stress"], "theta": res["theta"]}
    if row["cost"] and row["cost"].get("jacobians"):
        # The colouring cost predicted from the residual timing: colours x
        # one residual evaluation x Jacobians.
        row["cost"]["predicted_jacobian_s"] = COLOURS[4] * res["residual_time_s"] * row["cost"]["jacobians"]
    return row


def print_silo(row):
    nr, nz = row["cells"]
    name = f"{row['variant']:17s} {nr:3d} x {nz:<4d}"
    if row.get("dropped"):
        print(
            f"{name} dropped: {row['reason']}, {row['steps_completed']} steps done, "
            f"{row['newton_iterations_so_far']} Newton iterations so far",
            flush=True,
        )
        return
    per_step = " ".join(str(s["newton_iterations"]) for s in row["steps"])
    cost = row["cost"]
    status = "ok" if row["converged"] else f"FAILED at step {row['failed_step']}"
    split = (
        (
            f" jac {cost['share_jacobian']:4.0%} LU {cost['share_lu_factorisation']:4.0%} "
            f"solve {cost['share_lu_solve']:4.0%}"
        )
        if cost
        else ""
    )
    print(
        f"{name} {row['time_s']:8.1f} s {row['newton_iterations']:5d} Newton (PTC steps "
        f"{row['pseudo_transient_steps']:3d}) per step [{per_step}]{split} {status}",
        flush=True,
    )


def plot(payload, path: Path):
    # A Figure with its own canvas (no pyplot, no backend switch); constrained
    # layout keeps the titles, labels and legends apart.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from granular.io.plot import save_figure

    fig = Figure(figsize=(15, 5.6), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots(1, 3)
    colours = {"silo_solve": "C3", "scaled_predictor": "C0"}
    labels = {"silo_solve": "Silo.solve()", "scaled_predictor": "scaled velocity predictor"}
    for variant, rows in payload["silo_refinement"]["cases"].items():
        done = [r for r in rows if not r.get("dropped")]
        n = [r["cells_total"] for r in done]
        its = [r["newton_iterations"] for r in done]
        last = [r["last_step"]["newton_iterations"] for r in done]
        ok = [r["converged"] for r in done]
        col = colours[variant]
        ax[0].plot(n, its, "-", color=col, label=f"{labels[variant]}: total (x: failed there)")
        full = [(x, y) for x, y, good in zip(n, last, ok) if good]
        ax[0].plot(
            [x for x, _ in full],
            [y for _, y in full],
            "s--",
            color=col,
            ms=4,
            label=f"{labels[variant]}: step at full outlet velocity",
        )
        for x, y, good in zip(n, its, ok):
            ax[0].plot(x, y, "o" if good else "x", color=col, ms=7, mew=2)
        ax[1].plot(n, [r["time_s"] for r in done], "-", color=col, label=f"{labels[variant]}: wall")
        for x, r, good in zip(n, done, ok):
            ax[1].plot(x, r["time_s"], "o" if good else "x", color=col, ms=7, mew=2)
        if variant == "scaled_predictor":
            with_cost = [r for r in done if r["cost"]]
            ax[1].plot(
                [r["cells_total"] for r in with_cost],
                [r["cost"]["jacobian_fd_colouring_s"] for r in with_cost],
                ":",
                color=col,
                label="  of it: Jacobian (colouring)",
            )
            ax[1].plot(
                [r["cells_total"] for r in with_cost],
                [r["cost"]["lu_factorisation_s"] for r in with_cost],
                "-.",
                color=col,
                label="  of it: LU factorisation",
            )
    ax[0].set(
        xscale="log",
        yscale="log",
        xlabel="cells",
        ylabel="Newton iterations",
        title="silo: Newton iterations (x: failed)",
    )
    ax[1].set(xscale="log", yscale="log", xlabel="cells", ylabel="time [s]", title="silo: wall time (x: failed)")
    ticks = sorted({r["cells_total"] for rows in payload["silo_refinement"]["cases"].values() for r in rows})
    for a in ax[:2]:
        a.set_xticks(ticks, [str(t) for t in ticks], minor=False)
        a.set_xticks([], minor=True)
    ax[0].legend(fontsize=7, loc="best", framealpha=0.8)
    ax[1].legend(fontsize=7, loc="best", framealpha=0.8)
    bw = payload["bandwidth"]["triad_GBps"] * 1e9
    for kind, col in (("newtonian_planar", "C2"), ("silo_temperature", "C1")):
        rows = payload["residual"][kind]
        ax[2].plot(
            [r["cells"] for r in rows],
            [r["cells_per_s"] for r in rows],
            "o-",
            color=col,
            label=f"{kind} ({rows[0]['dof']} dof)",
        )
        b = rows[0]["bytes_per_cell"]
        ax[2].axhline(
            bw / b["streamed"], color=col, ls="--", lw=1, label=f"triad bandwidth / {b['streamed']} B (streamed)"
        )
        ax[2].axhline(
            bw / b["compulsory"], color=col, ls=":", lw=1, label=f"triad bandwidth / {b['compulsory']} B (compulsory)"
        )
    ax[2].set(
        xscale="log",
        yscale="log",
        xlabel="cells",
        ylabel="cells / s",
        title=f"residual evaluation, 1 rank\n(triad {payload['bandwidth']['triad_GBps']:.1f} GB/s)",
    )
    sizes = [r["cells"] for r in payload["residual"]["newtonian_planar"]]
    ax[2].set_xticks(sizes, [f"{int(round(math.sqrt(c)))}^2" for c in sizes], minor=False)
    ax[2].set_xticks([], minor=True)
    # Below the axes: the bandwidth lines run across the whole panel.
    ax[2].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
    save_figure(fig, path, dpi=110)


def write(out: Path, payload: dict) -> Path:
    return common.write("twod", payload, out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="tiny sizes; writes only with --out")
    ap.add_argument("--out", default=None, help="directory of twod.json and twod.png (default benchmarks/results)")
    ap.add_argument("--worker", nargs="+", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        w = args.worker
        if w[0] == "silo":
            worker_silo(int(w[1]), int(w[2]), w[3])
        elif w[0] == "residual":
            worker_residual(w[1], int(w[2]))
        return
    quick = args.quick
    silo_cells = SILO_CELLS[:1] if quick else SILO_CELLS
    sizes = [16, 32] if quick else RESIDUAL_SIZES
    triad_n, triad_repeat = (2_000_000, 3) if quick else (TRIAD_N, 10)
    mpi_silo = (
        [("scaled_predictor", (6, 30)), ("silo_solve", (6, 30))]
        if quick
        else [("scaled_predictor", (12, 60)), ("silo_solve", (8, 40))]
    )

    load = {"start": os.getloadavg()[0]}
    bandwidth = {"start": triad(triad_n, triad_repeat)}
    # Against cache effects: the same at 3 times the arrays (1.4 GB in all).
    bandwidth["large_arrays"] = triad(3 * triad_n, max(3, triad_repeat // 3))
    print(
        f"triad a = b + s c, {triad_n:.0e} doubles: {bandwidth['start']['triad_GBps']:.2f} GB/s "
        f"(two-pass NumPy {bandwidth['start']['triad_two_pass_GBps']:.2f}, copy "
        f"{bandwidth['start']['copy_GBps']:.2f}); at {3 * triad_n:.0e} doubles "
        f"{bandwidth['large_arrays']['triad_GBps']:.2f} GB/s",
        flush=True,
    )
    logdir = tempfile.mkdtemp(prefix="bench2d_")

    # (1) silo refinement
    cases = {}
    for variant in ("silo_solve", "scaled_predictor"):
        rows = []
        for cells in silo_cells:
            limit = LARGEST_LIMIT if cells == SILO_CELLS[-1] else TIME_LIMIT
            row = silo_case(cells, variant, limit, logdir)
            print_silo(row)
            rows.append(row)
        cases[variant] = rows

    # (2) residual speed, 1 rank
    residual = {}
    for kind in ("newtonian_planar", "silo_temperature"):
        rows = []
        for n in sizes:
            r = run_worker(["residual", kind, n])["result"]
            r["bytes_per_cell"] = bytes_per_cell(r["dof"])
            rows.append(r)
            print(
                f"residual {kind:17s} {n:4d}^2: {r['time_s'] * 1e3:8.3f} ms, {r['cells_per_s'] / 1e6:6.2f} M cells/s",
                flush=True,
            )
        residual[kind] = rows

    # (3) 2 ranks
    load["before_mpi"] = os.getloadavg()[0]
    mpi = {"silo": [], "residual": []}
    for variant, cells in mpi_silo:
        # Best of 2 runs on each side (the refinement's run and one more on
        # 1 rank, next to the 2-rank runs): the machine is shared.
        serials = [r for r in cases[variant] if r["cells"] == list(cells) and not r.get("dropped")]
        serials += [silo_case(cells, variant, TIME_LIMIT, logdir) for _ in range(2 - len(serials))]
        twos = [silo_case(cells, variant, TIME_LIMIT, logdir, ranks=2) for _ in range(2)]
        serial = min(serials, key=lambda r: r["time_s"] if not r.get("dropped") else math.inf)
        two = min(twos, key=lambda r: r["time_s"] if not r.get("dropped") else math.inf)
        row = {
            "variant": variant,
            "cells": list(cells),
            "converged_1": serial.get("converged", False),
            "converged_2": two.get("converged", False),
            "times_1_s": [r.get("time_s") for r in serials],
            "times_2_s": [r.get("time_s") for r in twos],
        }
        if not two.get("dropped") and not serial.get("dropped"):
            row.update(
                time_1_s=serial["time_s"],
                time_2_s=two["time_s"],
                speedup=serial["time_s"] / two["time_s"],
                newton_1=serial["newton_iterations"],
                newton_2=two["newton_iterations"],
                newton_per_step_1=[s["newton_iterations"] for s in serial["steps"]],
                newton_per_step_2=[s["newton_iterations"] for s in two["steps"]],
                cost_2=two["cost"],
                residual_time_1_s=serial["residual_time_s"],
                residual_time_2_s=two["residual_time_s"],
            )
            if serial["converged"] and two["converged"]:
                row["max_rel_diff_wall_normal_stress"] = rel_diff(
                    two["_fields"]["wall_normal_stress"], serial["_fields"]["wall_normal_stress"]
                )
                row["max_rel_diff_theta"] = rel_diff(two["_fields"]["theta"], serial["_fields"]["theta"])
            if serial["cost"] and two["cost"]:
                for part in ("jacobian_fd_colouring_s", "lu_factorisation_s", "lu_solve_s"):
                    row[f"speedup_{part[:-2]}"] = (
                        serial["cost"][part] / two["cost"][part] if two["cost"][part] else None
                    )
        else:
            row.update(dropped=True, reason=two["reason"])
        mpi["silo"].append(row)
        print(
            f"2 ranks silo {variant} {cells}: "
            + ", ".join(
                f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
                for k, v in row.items()
                if k
                in (
                    "time_1_s",
                    "time_2_s",
                    "speedup",
                    "newton_1",
                    "newton_2",
                    "max_rel_diff_wall_normal_stress",
                    "max_rel_diff_theta",
                )
            ),
            flush=True,
        )
    n = sizes[-1]
    for kind in ("newtonian_planar", "silo_temperature"):
        one = next(r for r in residual[kind] if r["n"] == n)
        two = run_worker(["residual", kind, n], ranks=2)["result"]
        mpi["residual"].append(
            {
                "kind": kind,
                "n": n,
                "time_1_s": one["time_s"],
                "time_2_s": two["time_s"],
                "speedup": one["time_s"] / two["time_s"],
                "cells_per_s_2": two["cells_per_s"],
                "times_2_s": two["times_s"],
            }
        )
        print(
            f"2 ranks residual {kind} {n}^2: {one['time_s'] * 1e3:.3f} -> {two['time_s'] * 1e3:.3f} ms, speedup "
            f"{one['time_s'] / two['time_s']:.2f}",
            flush=True,
        )

    bandwidth["end"] = triad(triad_n, triad_repeat)
    load["end"] = os.getloadavg()[0]
    bw = max(bandwidth["start"]["triad_GBps"], bandwidth["end"]["triad_GBps"])
    bandwidth["triad_GBps"] = bw
    print(
        f"triad at the end: {bandwidth['end']['triad_GBps']:.2f} GB/s; load average (1 min, {os.cpu_count()} "
        f"cores): start {load['start']:.2f}, before MPI {load['before_mpi']:.2f}, end {load['end']:.2f}"
    )

    for kind, rows in residual.items():
        for r in rows:
            b = r["bytes_per_cell"]
            r["GBps_compulsory"] = r["cells_per_s"] * b["compulsory"] / 1e9
            r["GBps_streamed"] = r["cells_per_s"] * b["streamed"] / 1e9
            r["fraction_of_triad_compulsory"] = r["GBps_compulsory"] / bw
            r["fraction_of_triad_streamed"] = r["GBps_streamed"] / bw
            r["ns_per_cell"] = 1e9 / r["cells_per_s"]
            r["bound"] = "compute" if r["fraction_of_triad_streamed"] < 0.5 else "bandwidth (or close)"
            print(
                f"  {kind:17s} {r['n']:4d}^2: {r['GBps_compulsory']:.2f} GB/s (compulsory {b['compulsory']} B/cell) .. "
                f"{r['GBps_streamed']:.2f} GB/s (streamed {b['streamed']} B/cell) = "
                f"{r['fraction_of_triad_compulsory']:.0%} .. {r['fraction_of_triad_streamed']:.0%} of the triad"
            )

    payload = {
        "quick": quick,
        "threads_per_rank": 1,
        "load_average_1min": load,
        "notes": NOTES,
        "silo_refinement": {
            "ramp_fractions": RAMP,
            "outlet_velocity": 0.05,
            "time_limit_s": TIME_LIMIT,
            "largest_time_limit_s": LARGEST_LIMIT,
            "cases": cases,
        },
        "bandwidth": bandwidth,
        "residual": residual,
        "mpi_2_ranks": mpi,
    }
    failed = [r for r in cases["silo_solve"] if not r.get("dropped") and not r["converged"]]
    notes = dict(
        NOTES,
        iteration_counts=NOTES["iteration_counts"].replace(
            "{first_failure}", "{} x {}".format(*failed[0]["cells"]) if failed else "(none in this run)"
        ),
    )
    payload["notes"] = notes
    payload["summary"] = summary(payload)
    for rows in cases.values():
        for r in rows:
            r.pop("_fields", None)
    print("\n" + payload["summary"]["text"])
    if quick and args.out is None:
        return
    out = Path(args.out) if args.out else common.RESULTS
    path = write(out, payload)
    print(f"wrote {path}")
    try:
        plot(payload, out / "twod.png")
        print(f"wrote {out / 'twod.png'}")
    except ImportError:
        print("matplotlib not available: no twod.png")


NOTES = {
    "linear_solver": "KSPPREONLY + MUMPS LU: one factorisation and one pair of triangular solves per Newton "
    "iteration, so linear iterations = Newton iterations by construction; they differ only in "
    "steps with pseudo-transient continuation, by one for each Newton attempt that stopped on "
    "a failed line search (its last linear solve is counted, the iteration is not). The "
    "symbolic factorisation is done once per solver (MatLUFactorSym count 1), the numeric one "
    "every Newton iteration.",
    "jacobian": "SNESComputeJacobianDefaultColor on the DMDA colouring: a box stencil of width 2 with dof "
    "unknowns a cell needs (2 * 2 + 1)^2 * dof colours, 5 x 5 x 4 = 100 for the silo (75 for "
    "u, v, p alone), and one residual evaluation per colour: a Newton iteration costs ~100 residual "
    "evaluations plus the line search's. cost.colours_per_jacobian is the measured ratio "
    "MatFDColorFunc / SNESJacobianEval; cost.predicted_jacobian_s = 100 x residual_time x Jacobians.",
    "iteration_counts": "With a fixed 9-step ramp, bounded Newton counts would mean a fixed number per step as "
    "the grid is refined. They are not bounded: Silo.solve() needs more iterations at the "
    "second step (outlet velocity x10) as the grid is refined and fails from {first_failure} on. "
    "Each step starts from the last converged state with the new outlet velocity, so the "
    "interior still carries the old flux and the initial residual is the continuity of the "
    "outlet cells (the cell named in the failure message); the velocity correction is "
    "concentrated in cells of width h at the outlet (strain rates ~ dV / h), which the "
    "Eyring viscosity and the shear heating turn into a strongly nonlinear step, worse as h "
    "falls. The pseudo-transient fallback cannot absorb a jump in boundary data: it relaxes "
    "momentum and energy but not continuity, so as dt falls the outlet's mass imbalance has "
    "to be carried by the pressure through the Rhie-Chow term alone (coefficient beta "
    "delta^2 / eta with eta at the 1e6 Pa s cap in the jammed zone): separate diagnostic "
    "runs (-snes_linesearch_monitor) show Newton steps of norm 1e9-1e11 clipped at the line "
    "search's maxstep 1e8, every pseudo-transient attempt failing (15 attempts = dt cut by "
    "0.2 from 1e-2 until below 1e-10 of it) and, at 16 x 96, MUMPS reporting the Jacobian "
    "numerically singular (INFOG(1) = -10, DIVERGED_LINEAR_SOLVE). The scaled_predictor rows "
    "remove the flux mismatch (velocity scaled by V_new / V_old before each step) and converge "
    "where Silo.solve() fails; what would make the counts bounded: that predictor (or a "
    "secant one) in Silo.solve, an adaptive ramp that halves a failed increment instead of "
    "raising, and a pseudo-transient continuation that ramps the boundary data (or relaxes "
    "continuity too) instead of only shrinking dt.",
    "residual_bytes": "bytes_per_cell: compulsory = state read + residual written (8 dof each) + CellGeometry "
    "64 + grid vertex 16 + body force 16; streamed = every array evaluate() reads or writes "
    "streamed once per loop that touches it (the global-to-local copy, the value-initialised "
    "work arrays grad 64 B, vert 24 B, cell_stress 40 B, then the gradient, vertex, cell "
    "stress and flux loops). GB/s = cells/s x bytes/cell; a fraction of the triad well below 1 "
    "even with the streamed count means the evaluation is compute-bound.",
    "mpi": "mpirun -n 2 on the 2 shared cores, one OpenMP thread a rank; times are the slowest rank's. The silo "
    "speedup is that of the whole continuation (the same Newton path: counts compared; best of 2 runs "
    "each side), the residual one of StokesFlow2D.residual_time (best of 7 trials). Another process "
    "on either core slows the rank sharing it and so the whole 2-rank run (the ranks wait for each "
    "other at every ghost exchange and in MUMPS): with a 1-minute load average above ~0.5 before the "
    "2-rank runs, their speedups are lower bounds.",
}


def summary(p) -> dict:
    """The note: what the figures say, quoted from this run."""
    lines = []
    cases = p["silo_refinement"]["cases"]
    for variant, rows in cases.items():
        parts = []
        for r in rows:
            nr, nz = r["cells"]
            if r.get("dropped"):
                parts.append(
                    f"{nr}x{nz}: dropped ({r['reason']}; {r['steps_completed']} of 9 steps done, "
                    f"{r['newton_iterations_so_far']} Newton iterations)"
                )
            elif r["converged"]:
                parts.append(
                    f"{nr}x{nz}: {r['time_s']:.1f} s, {r['newton_iterations']} Newton "
                    f"(last step {r['last_step']['newton_iterations']}, max step "
                    f"{max(s['newton_iterations'] for s in r['steps'])})"
                )
            else:
                parts.append(
                    f"{nr}x{nz}: FAILED at step {r['failed_step']} (V = "
                    f"{r['last_step']['outlet_velocity']:.3g} m/s) after {r['time_s']:.1f} s, "
                    f"{r['newton_iterations']} Newton"
                )
        lines.append(f"Silo {variant}: " + "; ".join(parts) + ".")
    for variant, rows in cases.items():
        lines.append(
            f"Newton iterations per ramp step, {variant}: "
            + "; ".join(
                "{}x{} [{}]".format(*r["cells"], " ".join(str(s["newton_iterations"]) for s in r["steps"]))
                + ("" if r.get("converged") else (" (stopped)" if r.get("dropped") else " (failed)"))
                for r in rows
            )
            + "."
        )
    sp = [r for r in cases["scaled_predictor"] if not r.get("dropped") and r["cost"]]
    if sp:
        big = sp[-1]
        c = big["cost"]
        lines.append(
            f"Cost ({big['cells'][0]}x{big['cells'][1]}, scaled predictor): Jacobian by colouring "
            f"{c['share_jacobian']:.0%} of the time ({c['colours_per_jacobian']:.0f} residual evaluations per "
            f"Jacobian = 5 x 5 x 4 colours, {c['mean_residual_evaluation_in_jacobian_s'] * 1e3:.3f} ms each), LU "
            f"factorisation {c['share_lu_factorisation']:.0%} ({c['mean_lu_factorisation_s'] * 1e3:.1f} ms each, "
            f"{c['symbolic_factorisations']} symbolic), triangular solves {c['share_lu_solve']:.1%}. One LU "
            f"solve per Newton iteration (linear iterations = Newton iterations, but for one more per Newton "
            f"attempt stopped by a failed line search in pseudo-transient steps)."
        )
    bw = p["bandwidth"]["triad_GBps"]
    res_parts = []
    for kind, rows in p["residual"].items():
        r = rows[-1]
        res_parts.append(
            f"{kind} {r['n']}^2: {r['cells_per_s'] / 1e6:.2f} M cells/s ({r['ns_per_cell']:.0f} ns a "
            f"cell) = {r['GBps_compulsory']:.2f}..{r['GBps_streamed']:.2f} GB/s "
            f"({r['bytes_per_cell']['compulsory']}..{r['bytes_per_cell']['streamed']} B a cell), "
            f"{r['fraction_of_triad_compulsory']:.0%}..{r['fraction_of_triad_streamed']:.0%} of the triad"
        )
    bound = {r["bound"] for rows in p["residual"].values() for r in rows}
    lines.append(
        f"Residual: triad {bw:.2f} GB/s; "
        + "; ".join(res_parts)
        + ". The residual evaluation is "
        + (f"{bound.pop()}-bound" if len(bound) == 1 else "mixed (" + ", ".join(sorted(bound)) + ")")
        + " by this comparison."
    )
    mp = []
    for r in p["mpi_2_ranks"]["silo"]:
        if r.get("dropped"):
            mp.append(f"silo {r['variant']} {r['cells']}: 2-rank run dropped ({r['reason']})")
            continue
        s = (
            f"silo {r['variant']} {r['cells'][0]}x{r['cells'][1]}: speedup {r['speedup']:.2f} ({r['time_1_s']:.1f} -> "
            f"{r['time_2_s']:.1f} s; Newton {r['newton_1']} vs {r['newton_2']})"
        )
        if "max_rel_diff_theta" in r:
            s += (
                f", 2 vs 1 rank: wall normal stress {r['max_rel_diff_wall_normal_stress']:.1e}, theta "
                f"{r['max_rel_diff_theta']:.1e} (max rel. difference)"
            )
        mp.append(s)
    for r in p["mpi_2_ranks"]["residual"]:
        mp.append(f"residual {r['kind']} {r['n']}^2: speedup {r['speedup']:.2f}")
    load = p["load_average_1min"]
    caveat = (
        f" Other processes shared the 2 cores (1-minute load average {load['before_mpi']:.2f} before the "
        f"2-rank runs, {load['end']:.2f} at the end): these speedups are lower bounds."
        if load["before_mpi"] > 0.5
        else ""
    )
    lines.append("2 MPI ranks: " + "; ".join(mp) + "." + caveat)
    lines.append(
        f"Load average (1 min, 2 cores shared): start {load['start']:.2f}, before MPI "
        f"{load['before_mpi']:.2f}, end {load['end']:.2f}."
    )
    return {"text": "\n".join(lines), "lines": lines}


if __name__ == "__main__":
    main()
