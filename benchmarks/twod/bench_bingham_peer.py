"""The Bingham Poiseuille channel solved by granular's 2D solver and by
OpenFOAM's simpleFoam: the largest error of the cell-centre velocity
against the closed form, against the wall time, on 1 and 2 ranks (a
work-precision comparison with a peer code).

    python benchmarks/twod/bench_bingham_peer.py [--quick] [--out DIR] [--keep-cases DIR]

The channel (both codes): walls at y = -1/2 and +1/2, periodic along x,
plastic viscosity 1, driving pressure gradient 1 (a uniform body force
along x, density 1), yield stress 0.1, so a plug of half-width 0.1 moving
at 0.08; the closed form u = (G / 2 mu_p) ((1/2 - y_p)^2 - (max(|y|, y_p) -
y_p)^2). Both viscosities are capped at 1e3 where the fluid is at rest:
OpenFOAM's HerschelBulkley model with n = 1, k = 1, tau0 = 0.1, nu0 = 1e3
(nu = min(nu0, (tau0 + k sr) / sr)), granular's Bingham(1, 0.1, gd_min)
with gd_min = tau_y / (1e3 - mu_p), so that eta_p + tau_y / sqrt(gd^2 +
gd_min^2) is 1e3 at rest. Uniform grids of Ny = 40, 80, 160, 320 square
cells across (--quick: 40, 80); granular on its narrowest periodic grid (2
cells along x), OpenFOAM on one column (1 cell along x, as its
planarPoiseuille tutorial).

granular: Newton with the exact Jacobian from rest, timed in this process
(grid, solver set-up and solve; best of 3) and as a whole process in a
subprocess (Python start, import granular, solve), on 1 rank and under
mpirun -n 2 for Ny = 160, 320 (--quick: 80). OpenFOAM: blockMesh +
simpleFoam (steady SIMPLEC, laminar; the body force an explicit
vectorSemiImplicitSource of 1 per unit volume), stopped where the initial
residual of Ux falls below 1e-9, timed as processes; on 2 ranks
decomposePar + mpirun -np 2 simpleFoam -parallel (reconstructPar timed
apart). Process timings are the best of --trials (3) runs. Each OpenFOAM
run at 1 rank is repeated to a residual of 1e-11 (the residual levels off
near 5e-13) to show that the velocity at 1e-9 is converged (relative
difference). At Ny =
40 the under-relaxation of U is varied, and the tutorials' settings run for
at most 20000 iterations (SIMPLE's iterations, not the solver's choice,
set OpenFOAM's cost here: see openfoam_channel.DEFAULTS_NOTE). Everything
runs with OMP_NUM_THREADS=1, one job at a time.

OpenFOAM is found on PATH (simpleFoam; Debian's package: apt-get install
openfoam, its project folder /usr/share/openfoam passed as
WM_PROJECT_DIR); without it granular runs alone, and the record and the
output say so.

Writes DIR/twod_bingham_peer.json and DIR/twod_bingham_peer.png (error
against wall time, log-log), DIR defaulting to benchmarks/results; with
--quick only where --out is given. Never pass/fail on time.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))
import common  # noqa: E402
import openfoam_channel  # noqa: E402

CASE = {
    "plastic_viscosity": 1.0,
    "yield_stress": 0.1,
    "pressure_gradient": 1.0,
    "viscosity_cap": 1e3,
    "walls": [-0.5, 0.5],
    "plug_half_width": 0.1,
}
GD_MIN = CASE["yield_stress"] / (CASE["viscosity_cap"] - CASE["plastic_viscosity"])
GRANULAR_NX = 2
OPENFOAM_NX = 1
LIMIT = 1800.0
REFERENCE_RESIDUAL = 1e-11


def exact_velocity(y: np.ndarray) -> np.ndarray:
    g, mu, yp = CASE["pressure_gradient"], CASE["plastic_viscosity"], CASE["plug_half_width"]
    s = np.abs(np.asarray(y, float))
    return g / (2.0 * mu) * ((0.5 - yp) ** 2 - (np.maximum(s, yp) - yp) ** 2)


# One granular solve, as a whole process (under mpirun for 2 ranks): the
# parent times the process, the child reports the in-process times.
CHILD = r"""
import json, sys, time
t_start = time.perf_counter()
import numpy as np
import granular
from granular.flow2d import Bingham, NoSlip, StokesFlow2D, StructuredGrid2D
t_import = time.perf_counter()
ny, nx, gd_min = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
h = 1.0 / ny
g = StructuredGrid2D.rectangle(nx * h, 1.0, nx, ny, origin=(0.0, -0.5), periodic_x=True)
flow = StokesFlow2D(g, Bingham(1.0, 0.1, gd_min), {"south": NoSlip(), "north": NoSlip()}, body_force=(1.0, 0.0),
                    options_prefix="peer_")
r = flow.solve()
t_end = time.perf_counter()
y = r["y"][:, 0]
s = np.abs(y)
exact = 0.5 * (0.4 ** 2 - (np.maximum(s, 0.1) - 0.1) ** 2)
if flow.comm.rank == 0:
    print(json.dumps({"import_s": t_import - t_start, "solve_s": t_end - t_import,
                      "newton_iterations": r.diagnostics["newton_iterations"],
                      "max_velocity_error": float(np.abs(r["u"] - exact[:, None]).max()),
                      "residual_norm": r.diagnostics["residual_norm"], "ranks": flow.comm.size,
                      "linear_solver": r.meta["solver_statistics"]["linear_solver"]}))
"""


def child_env() -> dict:
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("OMPI_COMM_WORLD", "PMIX_", "OMPI_MCA_orte", "OMPI_MCA_ess", "OMPI_FILE"))
    }
    env.update(
        OMP_NUM_THREADS="1",
        OMPI_ALLOW_RUN_AS_ROOT="1",
        OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
        OMPI_MCA_rmaps_base_oversubscribe="1",
    )
    return env


def granular_process(ny: int, ranks: int) -> dict:
    cmd = [sys.executable, "-c", CHILD, str(ny), str(GRANULAR_NX), repr(GD_MIN)]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), "--allow-run-as-root", "--oversubscribe"] + cmd
    rec = {"code": "granular", "ny": ny, "nx": GRANULAR_NX, "ranks": ranks, "timing": "process"}
    t0 = time.perf_counter()
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=LIMIT, env=child_env())
    except subprocess.TimeoutExpired:
        return dict(rec, finished=False, wall_time_s=time.perf_counter() - t0, reason=f"stopped after {LIMIT:.0f} s")
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        tail = out.stderr.strip().splitlines()[-1] if out.stderr.strip() else f"rc {out.returncode}"
        return dict(rec, finished=False, wall_time_s=wall, reason=tail)
    child = json.loads(out.stdout.strip().splitlines()[-1])
    return dict(rec, finished=True, wall_time_s=wall, iterations=child.pop("newton_iterations"), **child)


def granular_in_process(ny: int, trials: int) -> dict:
    """Grid, solver set-up and Newton solve in this process (granular already
    imported), best of ``trials``."""
    from granular.flow2d import Bingham, NoSlip, StokesFlow2D, StructuredGrid2D

    best, r = float("inf"), None
    for k in range(trials):
        t0 = time.perf_counter()
        h = 1.0 / ny
        g = StructuredGrid2D.rectangle(GRANULAR_NX * h, 1.0, GRANULAR_NX, ny, origin=(0.0, -0.5), periodic_x=True)
        flow = StokesFlow2D(
            g,
            Bingham(CASE["plastic_viscosity"], CASE["yield_stress"], GD_MIN),
            {"south": NoSlip(), "north": NoSlip()},
            body_force=(CASE["pressure_gradient"], 0.0),
            options_prefix=f"peer_in_{ny}_{k}_",
        )
        r = flow.solve()
        best = min(best, time.perf_counter() - t0)
    err = float(np.abs(r["u"] - exact_velocity(r["y"][:, 0])[:, None]).max())
    plug = float(r["u"][np.abs(r["y"][:, 0]) < CASE["plug_half_width"]].max())
    return {
        "code": "granular",
        "ny": ny,
        "nx": GRANULAR_NX,
        "ranks": 1,
        "timing": "in_process",
        "finished": True,
        "wall_time_s": best,
        "iterations": r.diagnostics["newton_iterations"],
        "max_velocity_error": err,
        "plug_velocity": plug,
        "residual_norm": r.diagnostics["residual_norm"],
    }


def openfoam_run(of: dict, root: Path, ny: int, ranks: int, tag: str, **settings) -> dict:
    case = root / f"{tag}_ny{ny}_np{ranks}"
    params = {"ny": ny, "nx": OPENFOAM_NX, "ranks": ranks, **settings}
    rec = {
        "code": "openfoam",
        "ny": ny,
        "nx": OPENFOAM_NX,
        "ranks": ranks,
        "timing": "process",
        "settings": tag,
        "parameters": {k: v for k, v in params.items() if k not in ("ny", "ranks")},
    }
    try:
        r = openfoam_channel.solve(
            case,
            ny,
            nx=OPENFOAM_NX,
            ranks=ranks,
            openfoam=of,
            plastic_viscosity=CASE["plastic_viscosity"],
            yield_stress=CASE["yield_stress"],
            viscosity_cap=CASE["viscosity_cap"],
            gradient=CASE["pressure_gradient"],
            **settings,
        )
    except (RuntimeError, subprocess.SubprocessError) as err:
        return dict(rec, finished=False, reason=str(err).splitlines()[0])
    u = r.pop("u")
    y = r.pop("y")
    r.pop("v")
    err = float(np.abs(u - exact_velocity(y)[:, None]).max())
    plug = float(u[np.abs(y) < CASE["plug_half_width"]].max())
    rec.update(r, finished=True, max_velocity_error=err, plug_velocity=plug)
    rec["_u"] = u[:, 0]
    return rec


def best_of(run, trials: int) -> dict:
    """The run with the least wall time of ``trials`` (the least disturbed by
    other load on a shared machine), with every trial's wall time."""
    recs = [run() for _ in range(trials)]
    done = [r for r in recs if r.get("finished")]
    if not done:
        return recs[-1]
    best = min(done, key=lambda r: r["wall_time_s"])
    best["trial_wall_times_s"] = [r.get("wall_time_s") for r in recs]
    return best


def fmt(r: dict) -> str:
    if not r.get("finished"):
        return (
            f"{r['code']:9s} Ny {r['ny']:4d} {r['ranks']} rank(s) {r.get('settings', r['timing'])}: "
            f"not finished ({r.get('reason')})"
        )
    conv = "" if r.get("converged", True) else " (NOT converged)"
    return (
        f"{r['code']:9s} Ny {r['ny']:4d} {r['ranks']} rank(s) {r.get('settings', r['timing']):10s} "
        f"{r['iterations']:7d} iterations {r['wall_time_s']:8.2f} s  error {r['max_velocity_error']:.3e}{conv}"
    )


def plot(payload: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.2, 5.8))
    series = [
        ("granular", 1, "process", None, "o-", "C0", "granular, 1 rank (whole process: import + solve)"),
        ("granular", 1, "in_process", None, "o--", "C9", "granular, 1 rank (set-up + solve in process)"),
        ("granular", 2, "process", None, "s-", "C2", "granular, 2 ranks (mpirun, whole process)"),
        (
            "openfoam",
            1,
            "process",
            "fastest",
            "^-",
            "C3",
            "OpenFOAM simpleFoam (U relax. 0.99999), 1 rank (blockMesh + simpleFoam)",
        ),
        (
            "openfoam",
            2,
            "process",
            "fastest",
            "v-",
            "C1",
            "OpenFOAM, 2 ranks (blockMesh + decomposePar + mpirun simpleFoam)",
        ),
    ]
    rows = payload["runs"]
    for code, ranks, timing, settings, style, col, label in series:
        pts = sorted(
            (
                r
                for r in rows
                if r["code"] == code
                and r["ranks"] == ranks
                and r["timing"] == timing
                and r.get("finished")
                and (settings is None or r.get("settings") == settings)
            ),
            key=lambda r: r["ny"],
        )
        if not pts:
            continue
        t = [r["wall_time_s"] for r in pts]
        e = [r["max_velocity_error"] for r in pts]
        ax.plot(t, e, style, color=col, label=label, ms=6, mfc="none" if timing == "in_process" else col)
        for r in pts:
            ax.annotate(
                str(r["ny"]),
                (r["wall_time_s"], r["max_velocity_error"]),
                textcoords="offset points",
                xytext=(5, 3) if ranks == 1 else (4, -11),
                fontsize=7,
                color=col,
            )
    study = [r for r in payload.get("openfoam_relaxation_study", []) if r.get("finished")]
    for r in study:
        mark = "x" if not r.get("converged") else "+"
        a = r["parameters"]["relaxation"]
        ax.plot(r["wall_time_s"], r["max_velocity_error"], mark, color="C3", ms=8, mew=1.5)
        lab = f"U relax. {a:g}" + ("" if r.get("converged") else f", not converged in {r['iterations']}")
        ax.annotate(
            lab,
            (r["wall_time_s"], r["max_velocity_error"]),
            textcoords="offset points",
            xytext=(5, 4) if r.get("converged") else (-6, -11),
            ha="left" if r.get("converged") else "right",
            fontsize=6.5,
            color="C3",
        )
    if study:
        ax.plot([], [], "+", color="C3", label="OpenFOAM at Ny = 40, other U relaxations (x: not converged)")
    ax.set(xscale="log", yscale="log", xlabel="wall time [s]", ylabel="max |u - u_exact| over cell centres")
    ax.set_title(
        "Bingham Poiseuille channel (tau_y = 0.1, viscosity cap 1e3): error against wall time\n"
        "labels: Ny cells across; OMP_NUM_THREADS=1; 2 cores shared with other jobs\n"
        f"(1-min load average {payload['load_average_1min'][0]:.1f} at the start, "
        f"{payload['load_average_1min'][1]:.1f} at the end)",
        fontsize=10,
    )
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    ax.legend(fontsize=7, loc="best")
    if not payload["openfoam"]["found"]:
        ax.text(0.02, 0.02, "OpenFOAM not found: granular alone", transform=ax.transAxes, fontsize=9, color="C3")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--trials", type=int, default=3, help="process runs: the best of this many (default 3)")
    ap.add_argument("--keep-cases", type=Path, default=None, help="leave the OpenFOAM cases in this folder")
    args = ap.parse_args()
    os.environ["OMP_NUM_THREADS"] = "1"
    sizes = (40, 80) if args.quick else (40, 80, 160, 320)
    mpi_sizes = (80,) if args.quick else (160, 320)
    load = [os.getloadavg()[0]]
    of = openfoam_channel.find_openfoam()
    if of is None:
        print(
            "OpenFOAM not found (no simpleFoam on PATH, or no project folder with etc/controlDict): "
            "granular runs alone",
            flush=True,
        )
    else:
        print(f"OpenFOAM {of['version']}: {of['simpleFoam']}, WM_PROJECT_DIR={of['project_dir']}", flush=True)
    runs = []

    def add(r):
        runs.append(r)
        print(fmt(r), flush=True)

    import granular  # noqa: F401  (imported here: the in-process timings exclude the import)

    for ny in sizes:
        add(granular_in_process(ny, trials=2 if args.quick else 3))
    for ny in sizes:
        add(best_of(lambda: granular_process(ny, 1), args.trials))
    for ny in mpi_sizes:
        add(best_of(lambda: granular_process(ny, 2), args.trials))

    study, checks = [], []
    if of is not None:
        root = Path(args.keep_cases) if args.keep_cases else Path(tempfile.mkdtemp(prefix="bingham_peer_"))
        root.mkdir(parents=True, exist_ok=True)
        try:
            for ny in sizes:
                r = best_of(lambda: openfoam_run(of, root, ny, 1, "fastest"), args.trials)
                u = r.pop("_u", None)
                add(r)
                if r.get("finished"):
                    # the initial residual of Ux levels off near 5e-13 (round-off)
                    ref = openfoam_run(
                        of,
                        root,
                        ny,
                        1,
                        "reference",
                        residual=REFERENCE_RESIDUAL,
                        max_iterations=10 * r["iterations"] + 1000,
                    )
                    ur = ref.pop("_u", None)
                    chk = {
                        "ny": ny,
                        "residual": 1e-9,
                        "reference_residual": REFERENCE_RESIDUAL,
                        "reference_iterations": ref.get("iterations"),
                        "reference_converged": ref.get("converged"),
                    }
                    if ref.get("finished") and u is not None:
                        chk["relative_velocity_difference"] = float(np.abs(u - ur).max() / np.abs(ur).max())
                        print(
                            f"  converged check Ny {ny}: residual 1e-9 against {REFERENCE_RESIDUAL:g} "
                            f"({ref['iterations']} "
                            f"iterations): relative difference {chk['relative_velocity_difference']:.2e}",
                            flush=True,
                        )
                    checks.append(chk)
            for ny in mpi_sizes:
                r = best_of(lambda: openfoam_run(of, root, ny, 2, "fastest"), args.trials)
                r.pop("_u", None)
                add(r)
            if not args.quick:
                for a in (0.999, 0.9999):
                    r = openfoam_run(of, root, 40, 1, f"relax_{a:g}", relaxation=a)
                    r.pop("_u", None)
                    study.append(r)
                    print(fmt(r), flush=True)
                r = openfoam_run(of, root, 40, 1, "tutorial", max_iterations=20000, **openfoam_channel.TUTORIAL)
                r.pop("_u", None)
                study.append(r)
                print(fmt(r), flush=True)
        finally:
            if args.keep_cases is None:
                shutil.rmtree(root, ignore_errors=True)
    load.append(os.getloadavg()[0])

    of_runs = [r for r in runs if r["code"] == "openfoam" and r.get("finished")]
    gr_runs = [r for r in runs if r["code"] == "granular" and r["timing"] == "process" and r.get("finished")]
    ratio = []
    for g in gr_runs:
        o = next((r for r in of_runs if r["ny"] == g["ny"] and r["ranks"] == g["ranks"]), None)
        if o is not None:
            ratio.append(
                {
                    "ny": g["ny"],
                    "ranks": g["ranks"],
                    "openfoam_over_granular_wall_time": o["wall_time_s"] / g["wall_time_s"],
                    "openfoam_over_granular_error": o["max_velocity_error"] / g["max_velocity_error"],
                }
            )
    payload = {
        "case": dict(
            CASE,
            granular_gd_min=GD_MIN,
            granular_nx=GRANULAR_NX,
            openfoam_nx=OPENFOAM_NX,
            sizes=list(sizes),
            two_rank_sizes=list(mpi_sizes),
        ),
        "openfoam": (
            {
                "found": True,
                **of,
                "settings": "fastest found (openfoam_channel defaults): " + openfoam_channel.DEFAULTS_NOTE,
                "tutorial_settings": openfoam_channel.TUTORIAL,
            }
            if of is not None
            else {"found": False, "note": "OpenFOAM not found (no simpleFoam on PATH): granular ran alone"}
        ),
        "load_average_1min": load,
        "limit_s": LIMIT,
        "process_trials": args.trials,
        "runs": runs,
        "openfoam_converged_check": checks,
        "openfoam_relaxation_study": study,
        "ratios_process_time": ratio,
        "notes": {
            "timing": "wall_time_s of 'process' runs: the whole process(es), for granular Python start + import "
            "granular + solve (import_s, solve_s inside), for OpenFOAM blockMesh + simpleFoam (and "
            "decomposePar on 2 ranks; reconstructPar and writeCellCentres afterwards are not counted). "
            "'in_process': granular's grid, set-up and solve in the benchmark's process, best of 3.",
            "iterations": "granular: Newton iterations (exact Jacobian, LU); OpenFOAM: SIMPLE iterations.",
            "regularisation": "Both cap the viscosity at 1e3 at rest, in different shapes: OpenFOAM's "
            "min(nu0, (tau0 + k sr) / sr) reaches the cap at sr = tau0 / (nu0 - k); granular's "
            "eta_p + tau_y / sqrt(gd^2 + gd_min^2) bends smoothly onto it.",
        },
    }
    print("\nNy  code      ranks timing      iterations  wall [s]   max error")
    for r in runs:
        if r.get("finished"):
            print(
                f"{r['ny']:4d} {r['code']:9s} {r['ranks']:3d}   {r['timing']:10s} {r['iterations']:8d} "
                f"{r['wall_time_s']:9.2f}   {r['max_velocity_error']:.3e}"
            )
    if of is None:
        print("(OpenFOAM not found: granular alone)")
    if args.quick and args.out is None:
        return
    out = Path(args.out) if args.out else common.RESULTS
    print("wrote", common.write("twod_bingham_peer", payload, out))
    try:
        plot(payload, out / "twod_bingham_peer.png")
        print("wrote", out / "twod_bingham_peer.png")
    except ImportError:
        print("matplotlib not available: no twod_bingham_peer.png")


if __name__ == "__main__":
    main()
