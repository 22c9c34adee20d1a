"""Speed against accuracy of every solver: work-precision diagrams.

Each case solves one problem at a ladder of resolutions (cells, doubling
where a Richardson reference needs nested grids; for the stochastic wall,
force intervals) and, where the solver has one, a
ladder of Newton tolerances. For every run it records the error against a
reference and the cost: the median wall time of a few repeats
(time.perf_counter) and the solver's own counters (profile evaluations,
Newton iterations and residual evaluations, shooting evaluations, force
intervals). The observed order of accuracy is the least-squares slope of
log error against log resolution over the asymptotic range: the finest
FIT_POINTS errors above the round-off floor FLOOR.

Error: max over the output faces of |u - u_ref| / max |u_ref| (relative
max-norm of the velocity profile); the error of the case's scalar unknown
(slip velocity, pressure, surface or plug velocity, bottom shear stress) is
recorded too. References: the closed form where one exists, otherwise
Richardson extrapolation from the two finest runs of the line with the
order observed on its three finest (the grids are nested, so the coarse
faces are read without interpolation); where no asymptotic order shows,
the finest run itself, flagged. The stochastic wall model is a Monte Carlo
method: its error is the RMS over seeds and T' of the relative error of
the mean slip velocity against one long run, its order the slope against
force intervals (expected 1/2).

    from granular.study import workprecision
    summary = workprecision.run("results/bench", quick=True)

writes ``workprecision.json`` (all numbers, machine, commit), one PNG per
case and ``summary.png`` under the folder, and returns the JSON record.
"""

from __future__ import annotations

import json
import math
import statistics
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable, Dict, Iterable, List, Optional, Sequence, Union

import numpy as np

from granular import _cpp, _native
from granular import materials as _materials
from granular._progress import progress_bar
from granular.study import _provenance

#: Relative errors below this are round-off of the measurement itself.
FLOOR = 1e-13
#: The asymptotic range: the finest FIT_POINTS errors above FLOOR.
FIT_POINTS = 4
#: Observed orders outside this range are no asymptotic order: the
#: Richardson reference is then the finest run, not an extrapolation.
ORDER_RANGE = (0.5, 16.0)
#: A Richardson reference is checked against one run at this many times
#: the finest cells (quick: half as many).
CHECK_FACTOR = 8
ERROR_NORM = "max over the output faces of |u - u_ref| / max |u_ref| (relative max-norm of the velocity profile)"

# ---------------------------------------------------------------- problems
# Glass beads (thesis Table 2.1) in the slot of the main example and of
# benchmarks/oned: half-width 40 d, 28 deg Coulomb wall, 80 kg/(m s).
BEADS = _materials.get("glass_beads")
PHI, G = 0.6, 9.81
SLOT_B, SLOT_MU_W, SLOT_Q = 0.02, math.tan(math.radians(28.0)), 80.0
INCLINE_H, INCLINE_ANGLE = 20 * BEADS.d, 25.0
# Granular-temperature slot of tests/python/test_temperature_chute.py:
# silo_hopper, b = 0.05 m, mu p just below the wall stress (a hot wall band).
HOT_B, HOT_THETA_W = 0.05, 1.0
HOT_P = 0.95 * 1000.0 * G * HOT_B / 0.3
HOT_TOLERANCES = (1e-4, 1e-6, 1e-8, 1e-10, 1e-12)  # 1e-10: the scene's; 1e-12: the reference
# Shear cell of MODELS 7 (mu(I) of the shear-cell beads assumed as in benchmarks/oned).
CELL_BEADS = _materials.get("glass_beads_shear_cell").replace(mu_s=0.38, mu_2=0.64, I_0=0.279)
CELL_REGIMES = {
    "regime A (500 Pa, sidewall friction)": (500.0, True),
    "regime B (50 Pa, frictionless sidewalls)": (50.0, False),
}
# Yield-stress incline (tests/python/test_yield_stress_chute.py): H = 20 d,
# z0 = d, 25.5 deg, insulated; and the shear cell of regime A with the
# granular-temperature model (Eyring constants assumed, as in the example).
YIELD_H, YIELD_Z0, YIELD_ANGLE = 0.02, 1e-3, 25.5
CELL_TEMPERATURE = {"rho": 1500.0, "eta_0": 1.0, "k_0": 1.0, "theta_star": 10.0, "mu": 0.4}


@dataclass
class Line:
    """One method or tolerance of a case: ``solve(cells)`` returns a dict
    with grid (faces), u, scalar and counters (solver statistics)."""

    label: str
    solve: Callable[[int], dict]
    default: bool = False  # the package's default method (the summary chart shows it)
    reference_from: Optional[str] = None  # label of the line whose runs give the reference (None: itself)


@dataclass
class Case:
    name: str
    title: str
    cells: Sequence[int]
    lines: List[Line]
    scalar: str
    expected_order: float
    expected_note: str
    closed_form: Optional[Callable[[np.ndarray], tuple]] = None  # faces -> (u, scalar)
    scene: dict = field(default_factory=dict)
    timed: str = "scene construction and solve(), Result included"


# ---------------------------------------------------------------- closed forms
def slot_closed_form(y: np.ndarray) -> tuple:
    """Quasi-static slot with a Coulomb wall (thesis T2.27, T2.31-2.32):
    p = rho g b/mu_w, mu*(y) = mu_w y/b, plug below y_s = b mu_s/mu_w,
    gd = I(mu*) sqrt(p/rho_p)/d integrated analytically; the slip velocity
    from the flow rate. Returns (u(y), slip velocity)."""
    mu_s, mu_2, i0 = BEADS.mu_s, BEADS.mu_2, BEADS.I_0
    rho, b, K = BEADS.rho_p * PHI, SLOT_B, mu_2 - mu_s
    p = rho * G * b / SLOT_MU_W
    a, scale, y_s = SLOT_MU_W / b, i0 * math.sqrt(p / BEADS.rho_p) / BEADS.d, b * mu_s / SLOT_MU_W

    def F1(s):  # int I(a s) ds / I_0
        return -s - K / a * np.log(mu_2 - a * s)

    def F2(s):  # int s I(a s) ds / I_0
        return -(s**2) / 2 + K * (-s / a - mu_2 / a**2 * np.log(mu_2 - a * s))

    u_w = (SLOT_Q / (2 * rho) - scale * (F2(b) - F2(y_s))) / b
    return u_w + scale * (F1(b) - F1(np.maximum(np.asarray(y, dtype=float), y_s))), u_w


def bagnold(z: np.ndarray) -> tuple:
    """Bagnold's profile on the no-slip incline, z0 = 0: (u(z), u(H))."""
    th = math.radians(INCLINE_ANGLE)
    I = float(BEADS.mu_i().inertial_number(math.tan(th)))
    c = 2.0 / 3.0 * I / BEADS.d * math.sqrt(PHI * G * math.cos(th))
    H = INCLINE_H
    return c * (H**1.5 - (H - np.asarray(z, dtype=float)) ** 1.5), c * H**1.5


# ---------------------------------------------------------------- solvers
def _vertical(model: str, grading: float, scalar: str) -> Callable[[int], dict]:
    from granular import VerticalChute

    def solve(n: int) -> dict:
        r = VerticalChute(
            BEADS,
            half_width=SLOT_B,
            model=model,
            wall="coulomb",
            wall_friction=SLOT_MU_W,
            solid_fraction=PHI,
            cells=n,
            grading=grading,
        ).solve(flow_rate=SLOT_Q)
        return {
            "grid": r["y"],
            "u": r["u"],
            "scalar": r.diagnostics[scalar],
            "counters": {"evaluations": r.diagnostics["evaluations"]},
        }

    return solve


def _incline(grading: float) -> Callable[[int], dict]:
    from granular import InclinedChute

    def solve(n: int) -> dict:
        r = InclinedChute(
            BEADS, depth=INCLINE_H, angle=INCLINE_ANGLE, solid_fraction=PHI, cells=n, grading=grading
        ).solve()
        return {"grid": r["z"], "u": r["u"], "scalar": r.diagnostics["surface_velocity"], "counters": {}}

    return solve


def hot_chute(cells: int):
    from granular import VerticalChute

    return VerticalChute(
        "silo_hopper",
        half_width=HOT_B,
        model="granular_temperature",
        wall="no_slip",
        wall_temperature=HOT_THETA_W,
        cells=cells,
    )


def _temperature(tolerance: float) -> Callable[[int], dict]:
    """The scene's native solve with the Newton tolerance exposed (the
    scene fixes it at 1e-10): the same arguments VerticalChute passes,
    read from the scene."""

    def solve(n: int) -> dict:
        c = hot_chute(n)
        s = _cpp.fv.solve_temperature_chute(
            _native.temperature_chute_problem(c, HOT_P, tolerance=float(tolerance), max_continuation_steps=400)
        )
        return {
            "grid": s["y"],
            "u": s["u"],
            "scalar": float(s["u"][0]),
            "counters": {
                "newton_iterations": int(s["newton_iterations"]),
                "residual_evaluations": int(s["residual_evaluations"]),
                "continuation_steps": int(s["continuation_steps"]),
            },
        }

    return solve


def _shear_cell(pressure: float, friction: bool) -> Callable[[int], dict]:
    from granular import ShearCellProfile
    from granular.rheology import SaturatingWallFriction

    sidewall = SaturatingWallFriction(0.5, 0.01, 1.0) if friction else None

    def solve(n: int) -> dict:
        d = CELL_BEADS.d
        r = ShearCellProfile(
            CELL_BEADS,
            height=45 * d,
            gap=10 * d,
            velocity=0.1,
            pressure=pressure,
            sidewall=sidewall,
            solid_fraction=PHI,
            cells=n,
        ).solve()
        return {
            "grid": r["z"],
            "u": r["u"],
            "scalar": r.diagnostics["bottom_shear_stress"],
            "counters": {"shooting_evaluations": r.diagnostics["shooting_evaluations"]},
        }

    return solve


def _incline_closure(grading: float) -> Callable[[int], dict]:
    from granular import InclinedChute

    def solve(n: int) -> dict:
        r = InclinedChute(
            BEADS, depth=INCLINE_H, angle=INCLINE_ANGLE, z0=BEADS.d, model="phi_closure", cells=n, grading=grading
        ).solve()
        return {"grid": r["z"], "u": r["u"], "scalar": r.diagnostics["surface_velocity"], "counters": {}}

    return solve


def _shear_cell_closure(n_unused: float = 0.0) -> Callable[[int], dict]:
    from granular import ShearCellProfile
    from granular.rheology import SaturatingWallFriction

    beads = CELL_BEADS.replace(phi_max=0.62, phi_min=0.55)
    sidewall = SaturatingWallFriction(0.5, 0.01, 1.0)

    def solve(n: int) -> dict:
        d = beads.d
        r = ShearCellProfile(
            beads,
            height=45 * d,
            gap=10 * d,
            velocity=0.1,
            pressure=500.0,
            sidewall=sidewall,
            model="phi_closure",
            cells=n,
        ).solve()
        return {
            "grid": r["z"],
            "u": r["u"],
            "scalar": r.diagnostics["bottom_shear_stress"],
            "counters": {
                "shooting_evaluations": r.diagnostics["shooting_evaluations"],
                "closure_iterations": r.diagnostics["closure_iterations"],
            },
        }

    return solve


def _yield_incline(grading: float) -> Callable[[int], dict]:
    from granular import InclinedChute

    def solve(n: int) -> dict:
        r = InclinedChute(
            "dem_yield_stress",
            depth=YIELD_H,
            angle=YIELD_ANGLE,
            z0=YIELD_Z0,
            model="yield_stress",
            cells=n,
            grading=grading,
        ).solve()
        st = r.meta["solver_statistics"]
        return {
            "grid": r["z"],
            "u": r["u"],
            "scalar": r.diagnostics["surface_velocity"],
            # (a transient where Newton failed adds its steps)
            "counters": {k: int(st.get(k, 0)) for k in ("newton_iterations", "residual_evaluations", "steps")},
        }

    return solve


def _shear_cell_temperature(grading: float) -> Callable[[int], dict]:
    from granular import ShearCellProfile
    from granular.rheology import SaturatingWallFriction

    beads = CELL_BEADS.replace(temperature=CELL_TEMPERATURE)
    sidewall = SaturatingWallFriction(0.5, 0.01, 1.0)

    def solve(n: int) -> dict:
        d = beads.d
        r = ShearCellProfile(
            beads,
            height=45 * d,
            gap=10 * d,
            velocity=0.1,
            pressure=500.0,
            sidewall=sidewall,
            model="granular_temperature",
            cells=n,
            grading=grading,
        ).solve()
        return {
            "grid": r["z"],
            "u": r["u"],
            "scalar": r.diagnostics["bottom_shear_stress"],
            "counters": {
                "newton_iterations": r.diagnostics["newton_iterations"],
                "continuation_steps": r.diagnostics["continuation_steps"],
            },
        }

    return solve


def one_d_cases(quick: bool) -> Dict[str, Case]:
    """The 1D scenes and models, coarse to fine (cells doubling: nested grids)."""
    ladder = lambda lo, k: [lo * 2**i for i in range(k)]  # noqa: E731
    slot = {
        "material": "glass_beads",
        "half_width": SLOT_B,
        "wall": "coulomb",
        "wall_friction": SLOT_MU_W,
        "flow_rate": SLOT_Q,
        "solid_fraction": PHI,
    }
    out = [
        Case(
            "vertical_chute_mu_i",
            "Vertical chute, mu(I), Coulomb wall: closed form",
            # (closed form: the grids need not be nested; the error reaches
            # round-off within a few dozen cells, so sample them densely)
            [4, 6, 8, 12] if quick else [4, 5, 6, 7, 8, 10, 12, 14, 16, 20, 24, 28, 32],
            [
                Line("graded grid (2, default)", _vertical("mu_i", 2.0, "slip_velocity"), default=True),
                Line("uniform grid", _vertical("mu_i", 0.0, "slip_velocity")),
            ],
            "slip_velocity",
            10.0,
            "5-point Gauss-Legendre per cell (order 2 x 5) on a smooth integrand, "
            "split at the plug edge; the pressure is exact (Coulomb wall)",
            closed_form=slot_closed_form,
            scene={**slot, "model": "mu_i"},
        ),
        Case(
            "vertical_chute_phi_closure",
            "Vertical chute, phi closure, Coulomb wall: Richardson",
            ladder(128, 4) if quick else ladder(16, 8),
            [
                Line("graded grid (2, default)", _vertical("phi_closure", 2.0, "pressure"), default=True),
                Line("uniform grid", _vertical("phi_closure", 0.0, "pressure")),
            ],
            "pressure",
            4.0,
            "RK4 table of the stress (4 steps per cell, at least 200: below 50 cells the "
            "table does not refine), cubic Hermite between its points, Gauss-Legendre for u; 4 where the "
            "stress slope is smooth, but phi(I) has a corner at the plug edge (I = 0)",
            scene={**slot, "model": "phi_closure", "phi_max": BEADS.phi_max, "phi_min": BEADS.phi_min},
        ),
        Case(
            "vertical_chute_temperature",
            "Vertical chute, granular temperature, no-slip wall: Richardson",
            ladder(50, 4) if quick else ladder(25, 8),
            [
                Line(
                    f"Newton tol {tol:.0e}"
                    + (" (default)" if tol == 1e-10 else "")
                    + (" (reference)" if tol == HOT_TOLERANCES[-1] else ""),
                    _temperature(tol),
                    default=tol == 1e-10,
                    reference_from=f"Newton tol {HOT_TOLERANCES[-1]:.0e} (reference)",
                )
                for tol in HOT_TOLERANCES
            ],
            "plug_velocity",
            2.0,
            "cell-centred finite volumes for the theta balance, banded Newton (KINSOL) to a scaled residual tolerance",
            scene={
                "material": "silo_hopper",
                "half_width": HOT_B,
                "wall": "no_slip",
                "wall_temperature": HOT_THETA_W,
                "pressure": HOT_P,
                "grading": 2.0,
            },
            timed="the native solve (granular._cpp.fv.solve_temperature_chute, the Result not built), "
            "with the tolerance the scene leaves fixed",
        ),
        Case(
            "inclined_chute_bagnold",
            "Inclined chute, mu(I), no-slip base: Bagnold closed form",
            ladder(8, 4) if quick else ladder(4, 10),
            [Line("graded grid (1.5, default)", _incline(1.5), default=True), Line("uniform grid", _incline(0.0))],
            "surface_velocity",
            1.5,
            "5-point Gauss-Legendre per cell, but the shear rate ~ (H - z)^(1/2) "
            "at the free surface: the top cell errs as h^1.5",
            closed_form=bagnold,
            scene={
                "material": "glass_beads",
                "depth": INCLINE_H,
                "angle": INCLINE_ANGLE,
                "z0": 0.0,
                "base": "no_slip",
                "solid_fraction": PHI,
            },
        ),
        Case(
            "shear_cell",
            "Shear-cell depth profile, mu(I): Richardson",
            ladder(50, 4) if quick else ladder(25, 7),
            [
                Line(label, _shear_cell(P, friction), default=label.startswith("regime A"))
                for label, (P, friction) in CELL_REGIMES.items()
            ],
            "bottom_shear_stress",
            4.0,
            "RK4 shooting on the bottom shear stress (Brent), each cell refined "
            "by step doubling until two resolutions agree to 1e-10: once that binds, the tolerance and "
            "not the cell count sets the error",
            scene={
                "material": "glass_beads_shear_cell (mu_s 0.38, mu_2 0.64, I_0 0.279)",
                "height": 45 * CELL_BEADS.d,
                "gap": 10 * CELL_BEADS.d,
                "velocity": 0.1,
                "sidewall": "SaturatingWallFriction(0.5, 0.01, 1.0) in regime A",
            },
        ),
        Case(
            "inclined_chute_yield_stress",
            "Inclined chute, yield-stress model, insulated: Richardson",
            ladder(25, 4) if quick else ladder(25, 7),
            [
                Line("graded grid (1.5, default)", _yield_incline(1.5), default=True),
                Line("uniform grid", _yield_incline(0.0)),
            ],
            "surface_velocity",
            2.0,
            "cell-centred finite volumes for ln T, face shear rates from the "
            "regularised law, banded Newton with pseudo-transient continuation (a transient where Newton "
            "fails)",
            scene={
                "material": "dem_yield_stress",
                "depth": YIELD_H,
                "z0": YIELD_Z0,
                "angle": YIELD_ANGLE,
                "base_energy": "insulated",
                "surface_energy": "insulated",
            },
        ),
        Case(
            "inclined_chute_phi_closure",
            "Inclined chute, phi closure, z0 = d: Richardson",
            ladder(25, 4) if quick else ladder(25, 8),
            [
                Line("graded grid (1.5, default)", _incline_closure(1.5), default=True),
                Line("uniform grid", _incline_closure(0.0)),
            ],
            "surface_velocity",
            2.0,
            "RK4 (8 steps a cell) for the overburden and cubic Hermite between "
            "faces (4), but phi(I) has a corner at the plug edge, inside a cell of the overburden table: 2 at "
            "best there; 5-point Gauss-Legendre for u, split at the plug edge",
            scene={
                "material": "glass_beads",
                "depth": INCLINE_H,
                "angle": INCLINE_ANGLE,
                "z0": BEADS.d,
                "model": "phi_closure",
            },
        ),
        Case(
            "shear_cell_phi_closure",
            "Shear-cell depth profile, phi closure: Richardson",
            ladder(50, 4) if quick else ladder(25, 7),
            [Line("regime A (500 Pa, sidewall friction)", _shear_cell_closure(), default=True)],
            "bottom_shear_stress",
            2.0,
            "fixed-point passes on sigma_zz, built by the trapezoid rule from phi "
            "at the faces (order 2), each pass an RK4 shooting solve",
            scene={
                "material": "glass_beads_shear_cell (phi_max 0.62, phi_min 0.55 assumed)",
                "height": 45 * CELL_BEADS.d,
                "gap": 10 * CELL_BEADS.d,
                "velocity": 0.1,
                "pressure": 500.0,
            },
        ),
        Case(
            "shear_cell_temperature",
            "Shear-cell depth profile, granular temperature: Richardson",
            ladder(50, 4) if quick else ladder(25, 7),
            [
                Line("graded grid (2.5, default)", _shear_cell_temperature(2.5), default=True),
                Line("graded grid (1.5)", _shear_cell_temperature(1.5)),
            ],
            "bottom_shear_stress",
            2.0,
            "finite volumes (sigma_zx at faces, u and ln theta at centres) in one "
            "banded Newton system with pseudo-transient continuation",
            scene={
                "material": "glass_beads_shear_cell (Eyring constants assumed)",
                "height": 45 * CELL_BEADS.d,
                "gap": 10 * CELL_BEADS.d,
                "velocity": 0.1,
                "pressure": 500.0,
                "sidewall": "SaturatingWallFriction(0.5, 0.01, 1.0)",
            },
        ),
    ]
    return {c.name: c for c in out}


# ---------------------------------------------------------------- measuring
def timed(fn: Callable[[], dict], repeats: int, min_time: float) -> tuple:
    """(result of the first call, median seconds per call over ``repeats``
    trials of enough calls to last ``min_time``). The first call warms up."""
    t0 = time.perf_counter()
    result = fn()
    once = time.perf_counter() - t0
    number = max(1, math.ceil(min_time / max(once, 1e-7)))
    trials = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        trials.append((time.perf_counter() - t0) / number)
    return result, statistics.median(trials)


def _rel_max(u: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(u - ref)) / np.max(np.abs(ref)))


def _rel(x: float, ref: float) -> float:
    return abs(x / ref - 1.0) if ref != 0 else abs(x)


def _restrict(run: dict, grid: np.ndarray) -> np.ndarray:
    """u of a run on the faces of a nested grid (every k-th face)."""
    n_run, n_grid = run["grid"].size - 1, grid.size - 1
    if n_run % n_grid:
        raise ValueError(f"grids of {n_run} and {n_grid} cells are not nested")
    k = n_run // n_grid
    faces = run["grid"][::k]
    if np.max(np.abs(faces - grid)) > 8 * np.finfo(float).eps * abs(grid[-1]):
        raise ValueError("the grids are not nested")
    return run["u"][::k]


def _order(coarse, medium, fine) -> float:
    """Observed order from three values (or profiles on common faces,
    max-norm) on doubling grids."""
    d1 = float(np.max(np.abs(coarse - medium)))
    d2 = float(np.max(np.abs(medium - fine)))
    return math.log2(d1 / d2) if d1 > 0 and d2 > 0 else math.nan


def _usable(order: float) -> bool:
    return ORDER_RANGE[0] <= order <= ORDER_RANGE[1]


def richardson(runs: Sequence[dict]) -> dict:
    """Reference from the two finest runs of a line (cells doubling),
    extrapolated with the order observed on the three finest, the profile
    on the faces of the second finest; profile and scalar separately. An
    order outside ORDER_RANGE (no asymptotic convergence) gives the finest
    run itself."""
    a, b, c = runs[-3:]
    order_u = _order(a["u"], _restrict(b, a["grid"]), _restrict(c, a["grid"]))
    fine, medium = _restrict(c, b["grid"]), b["u"]
    u = fine + (fine - medium) / (2.0**order_u - 1.0) if _usable(order_u) else fine
    order_s = _order(a["scalar"], b["scalar"], c["scalar"])
    s = c["scalar"] + (c["scalar"] - b["scalar"]) / (2.0**order_s - 1.0) if _usable(order_s) else c["scalar"]
    return {
        "grid": b["grid"],
        "u": u,
        "scalar": float(s),
        "order_u": order_u,
        "extrapolated_u": _usable(order_u),
        "order_scalar": order_s,
        "extrapolated_scalar": _usable(order_s),
    }


def _error_against(run: dict, ref: dict) -> float:
    """Profile error of a run against a Richardson reference, on the
    coarser of the two (nested) grids."""
    if run["grid"].size > ref["grid"].size:
        return _rel_max(_restrict(run, ref["grid"]), ref["u"])
    return _rel_max(run["u"], _restrict(ref, run["grid"]))


def fit_order(
    x: Sequence[float], err: Sequence[Optional[float]], floor: float = FLOOR, points: int = FIT_POINTS
) -> dict:
    """Least-squares slope of log error against log x (cells, or force
    intervals) over the finest ``points`` errors above ``floor``:
    error ~ x^-order. Local orders between successive points too."""
    x = np.asarray(x, dtype=float)
    e = np.array([math.nan if v is None else v for v in err], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        local = np.log(e[:-1] / e[1:]) / np.log(x[1:] / x[:-1])
    idx = np.flatnonzero(np.isfinite(e) & (e > floor))[-points:]
    order = float(-np.polyfit(np.log(x[idx]), np.log(e[idx]), 1)[0]) if idx.size >= 2 else None
    return {
        "observed_order": order,
        "fit_range": x[idx].tolist(),
        "local_orders": [float(v) if np.isfinite(v) else None for v in local],
    }


def check_reference(line: Line, ref: dict, cells: int, coarse_cells: int, coarse_error: float) -> dict:
    """The Richardson reference against one independent, much finer run
    (nested, read on the reference's faces). Their difference is mostly
    the fine run's own error; if the extrapolation holds, it is the error
    of the second finest run scaled down with the order used."""
    fine = line.solve(cells)
    diff = _error_against(fine, ref)
    predicted = coarse_error * (coarse_cells / cells) ** ref["order_u"] if ref["extrapolated_u"] else None
    return {
        "cells": cells,
        "u_difference": diff,
        "u_difference_predicted": predicted,
        "ratio_to_predicted": diff / predicted if predicted else None,
        "scalar_difference": _rel(ref["scalar"], fine["scalar"]),
    }


def _line_record(case: Case, line: Line, runs: List[dict], ref: Optional[dict], fit_points: int) -> dict:
    """Errors, costs and observed orders of one line. ``ref``: its
    Richardson reference, None for the closed form."""
    own = ref is not None and (line.reference_from or line.label) == line.label
    # The finest run of a line that makes its own reference is half of that
    # reference: it has no error of its own to show.
    shown = runs[:-1] if own else runs
    err, serr = [], []
    for run in shown:
        if ref is None:
            u_ref, s_ref = case.closed_form(run["grid"])
            err.append(_rel_max(run["u"], u_ref))
        else:
            err.append(_error_against(run, ref))
            s_ref = ref["scalar"]
        serr.append(_rel(run["scalar"], s_ref))
    cells = list(case.cells[: len(shown)])
    fit, sfit = fit_order(cells, err, points=fit_points), fit_order(cells, serr, points=fit_points)
    counters = {k: [r["counters"][k] for r in shown] for k in runs[0]["counters"]}
    return {
        "default": line.default,
        "cells": cells,
        "error": err,
        f"{case.scalar}_error": serr,
        "time_s": [r["time_s"] for r in shown],
        **counters,
        **fit,
        f"observed_order_{case.scalar}": sfit["observed_order"],
        "reference_runs_cells": list(case.cells[-2:]) if own else [],
        "reference_runs_time_s": [r["time_s"] for r in runs[-2:]] if own else [],
    }


def _reference_record(case: Case, refs: Dict[str, dict], lines: Dict[str, dict], check_factor: int) -> dict:
    if case.closed_form is not None:
        return {"kind": "closed form", "description": case.closed_form.__doc__.split("\n\n")[0]}
    per_line = {}
    for label, r in refs.items():
        line = next(x for x in case.lines if x.label == label)
        per_line[label] = {
            "from_cells": list(case.cells[-2:]),
            "order_used_u": r["order_u"],
            "extrapolated_u": r["extrapolated_u"],
            f"order_used_{case.scalar}": r["order_scalar"],
            f"extrapolated_{case.scalar}": r["extrapolated_scalar"],
            "check": check_reference(line, r, check_factor * case.cells[-1], case.cells[-2], lines[label]["error"][-1]),
        }
    return {
        "kind": "Richardson",
        "description": "from the two finest runs of the line, with the order observed on its three finest "
        f"(nested grids); where that order is outside {list(ORDER_RANGE)}, the finest run "
        "itself (not extrapolated)",
        "per_line": per_line,
    }


def measure_case(case: Case, repeats: int, min_time: float, fit_points: int, check_factor: int) -> dict:
    """Every line of a 1D case at every resolution: runs, references,
    errors, costs and observed orders."""
    runs: Dict[str, List[dict]] = {}
    for line in case.lines:
        runs[line.label] = []
        for n in case.cells:
            run, seconds = timed(lambda: line.solve(n), repeats, min_time)
            run["time_s"] = seconds
            runs[line.label].append(run)
    refs: Dict[str, dict] = {}
    if case.closed_form is None:
        for line in case.lines:
            source = line.reference_from or line.label
            if source not in refs:
                refs[source] = richardson(runs[source])
    lines = {
        line.label: _line_record(case, line, runs[line.label], refs.get(line.reference_from or line.label), fit_points)
        for line in case.lines
    }
    default = next(line.label for line in case.lines if line.default)
    return {
        "title": case.title,
        "scene": case.scene,
        "resolution": "cells",
        "error_norm": ERROR_NORM,
        "scalar": case.scalar,
        "reference": _reference_record(case, refs, lines, check_factor),
        "expected_order": case.expected_order,
        "expected_note": case.expected_note,
        "timed": case.timed,
        "default_line": default,
        "observed_order": lines[default]["observed_order"],
        "lines": lines,
    }


# ---------------------------------------------------------------- stochastic wall
def stochastic_case(quick: bool) -> dict:
    """The exact event-by-event integrator: the mean slip velocity V'_ave
    at imposed T' (the points of the mean friction law mu_w/mu_pw = T'(V'))
    against one long independent run. Two ways to spend force intervals:
    longer runs of 64 grains, or more grains of one duration. Error: RMS
    over seeds and T' of V'_ave/V'_ref - 1; cost: median wall time of
    run() over the seeds (model construction not timed) and force
    intervals per run."""
    from mpi4py import MPI

    from granular.dem import StochasticWall

    T = [0.3, 0.6, 0.9]
    seeds = list(range(1, 1 + (4 if quick else 8)))
    ref_grains, ref_duration = (64, 1e5) if quick else (128, 1e6)
    t0 = time.perf_counter()
    ref = StochasticWall(seed=10**6).run(T, duration=ref_duration, grains=ref_grains, comm=MPI.COMM_SELF)
    ref_time = time.perf_counter() - t0
    V_ref = ref.fields["V_mean"]
    t0 = time.perf_counter()
    walls = {s: StochasticWall(seed=s) for s in seeds}
    construct = (time.perf_counter() - t0) / len(seeds)
    durations = [100.0 * 4**k for k in range(4 if quick else 6)]
    grains = [16 * 4**k for k in range(4 if quick else 5)]
    fixed_duration = 400.0 if quick else 1600.0
    plan = {
        "64 grains, longer runs (default)": [(64, D) for D in durations],
        f"duration {fixed_duration:g}, more grains": [(g, fixed_duration) for g in grains],
    }
    lines = {}
    for label, points in plan.items():
        rows = []
        for g, D in points:
            rel, est, secs, intervals = [], [], [], 0
            for s in seeds:
                t0 = time.perf_counter()
                r = walls[s].run(T, duration=D, grains=g, comm=MPI.COMM_SELF)
                secs.append(time.perf_counter() - t0)
                rel.extend(r.fields["V_mean"] / V_ref - 1.0)
                est.extend(r.fields["V_mean_err"] / V_ref)
                intervals = int(r.fields["segments"].sum())
            rows.append(
                {
                    "grains": g,
                    "duration": D,
                    "intervals": intervals,
                    "time_s": statistics.median(secs),
                    "error": float(np.sqrt(np.mean(np.square(rel)))),
                    "estimated_standard_error": float(np.sqrt(np.mean(np.square(est)))),
                    # mean over seeds, per T': a bias shows as a deviation
                    # that more samples do not shrink
                    "mean_deviation": np.mean(np.reshape(rel, (len(seeds), len(T))), axis=0).tolist(),
                }
            )
        x = [r["intervals"] for r in rows]
        fit = fit_order(x, [r["error"] for r in rows], floor=0.0, points=len(rows))
        lines[label] = {
            "default": label.endswith("(default)"),
            "force_intervals": x,
            "grains": [r["grains"] for r in rows],
            "duration": [r["duration"] for r in rows],
            "error": [r["error"] for r in rows],
            "time_s": [r["time_s"] for r in rows],
            "estimated_standard_error": [r["estimated_standard_error"] for r in rows],
            "mean_deviation_per_T_prime": [r["mean_deviation"] for r in rows],
            **fit,
        }
    default = next(k for k, v in lines.items() if v["default"])
    return {
        "title": "Stochastic wall model, mean slip velocity at imposed T': long-run reference",
        "scene": {"model": StochasticWall().parameters(), "T_prime": T, "seeds": seeds, "blocks": 16},
        "resolution": "force_intervals",
        "error_norm": "RMS over seeds and T' of |V'_ave / V'_ref - 1| (V'_ave: mean slip velocity at "
        "imposed T', i.e. the mean friction law T'(V'))",
        "scalar": None,
        "notes": "estimated_standard_error: RMS of the runs' own standard errors (V_mean_err, from "
        "blocks) over V'_ref; mean_deviation_per_T_prime: mean over the seeds of V'_ave/V'_ref - 1 "
        "for each T' (a bias shows as a deviation that more samples do not shrink)",
        "reference": {
            "kind": "long run",
            "description": f"one independent run (seed 10^6) of {ref_grains} grains x duration {ref_duration:g} per T'",
            "V_mean": V_ref.tolist(),
            "relative_standard_error": (ref.fields["V_mean_err"] / V_ref).tolist(),
            "force_intervals": int(ref.fields["segments"].sum()),
            "time_s": ref_time,
        },
        "expected_order": 0.5,
        "expected_note": "Monte Carlo: the integrator is exact (no step error), the "
        "statistical error falls as (force intervals)^-1/2; order = -slope of log error vs log intervals",
        "timed": f"StochasticWall.run (one call per seed, median); constructing the model costs "
        f"{construct:.3f} s once, not timed",
        "default_line": default,
        "observed_order": lines[default]["observed_order"],
        "lines": lines,
    }


# ---------------------------------------------------------------- charts
def _positive(values: Sequence[Optional[float]]) -> np.ndarray:
    v = np.array([math.nan if x is None else x for x in values], dtype=float)
    v[~(v > 0)] = math.nan  # zero errors have no place on log axes
    return v


def _tidy_log_axes(ax) -> None:
    """At least a decade on each log axis (the solve times of the cheap
    cases span less), labelled at the decades only."""
    from matplotlib.ticker import NullFormatter

    for get, set_, axis in ((ax.get_xlim, ax.set_xlim, ax.xaxis), (ax.get_ylim, ax.set_ylim, ax.yaxis)):
        lo, hi = get()
        if hi / lo < 10.0:
            mid = math.sqrt(lo * hi)
            set_(mid / math.sqrt(10.0), mid * math.sqrt(10.0))
        axis.set_minor_formatter(NullFormatter())


def _order_text(order: Optional[float]) -> str:
    return "no order" if order is None else f"order {order:.2f}"


def plot_case(name: str, case: dict, path: Path) -> None:
    """Error against wall time (work precision, one line per method or
    tolerance) and against resolution with the fitted slope."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from granular.io.plot import save_figure

    fig = Figure(figsize=(11, 4.6), layout="constrained")
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2)
    xkey = case["resolution"]
    for k, (label, line) in enumerate(case["lines"].items()):
        colour = f"C{k}"
        err = _positive(line["error"])
        text = f"{label}: {_order_text(line['observed_order'])}"
        left.loglog(line["time_s"], err, "o-", color=colour, label=text)
        x = np.asarray(line[xkey], dtype=float)
        right.loglog(x, err, "o-", color=colour, label=text)
        if line["observed_order"] is not None and line["fit_range"]:
            xf = np.asarray(line["fit_range"], dtype=float)
            e0 = err[np.searchsorted(x, xf[-1])]
            right.loglog(xf, e0 * (xf / xf[-1]) ** -line["observed_order"], "--", color=colour, lw=2.5, alpha=0.5)
    lowest = np.nanmin([np.nanmin(_positive(line["error"])) for line in case["lines"].values()])
    for ax in (left, right):
        if xkey == "cells" and lowest < 1e3 * FLOOR:  # round-off in sight
            ax.axhline(FLOOR, color="0.6", ls=":", lw=1)
        ax.grid(True, which="both", alpha=0.3)
        ax.set_ylabel("error (relative max-norm of u)" if xkey == "cells" else "RMS relative error of V'_ave")
        _tidy_log_axes(ax)
    left.set_xlabel("wall time per solve [s]" if xkey == "cells" else "wall time per run [s]")
    right.set_xlabel("cells" if xkey == "cells" else "force intervals per run (all T')")
    left.set_title("work precision", fontsize=10)
    right.set_title(f"convergence (dashed: fit; expected order {case['expected_order']:g})", fontsize=10)
    left.legend(fontsize=7, loc="best", framealpha=0.8)
    fig.suptitle(f"{case['title']} (reference: {case['reference']['kind']})", fontsize=10)
    save_figure(fig, path, dpi=110)


def plot_summary(cases: Dict[str, dict], path: Path) -> None:
    """The default line of every case on one work-precision chart, and the
    observed against the expected orders."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from granular.io.plot import save_figure

    fig = Figure(figsize=(12, 6.0), layout="constrained")
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 2]})
    names = list(cases)
    for k, name in enumerate(names):
        case = cases[name]
        line = case["lines"][case["default_line"]]
        left.loglog(
            line["time_s"],
            _positive(line["error"]),
            "o-",
            color=f"C{k}",
            label=f"{name}: {_order_text(line['observed_order'])}",
        )
    left.set_xlabel("wall time per solve (stochastic wall: per run) [s]")
    left.set_ylabel("error against the reference")
    left.grid(True, which="both", alpha=0.3)
    _tidy_log_axes(left)
    # The legend below the chart: ten lines would cover the points inside.
    left.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False)
    left.set_title("work precision, default method of each case", fontsize=10)
    # Horizontal bars: the case names read along the axis, first on top.
    pos = np.arange(len(names))
    observed = [cases[n]["observed_order"] if cases[n]["observed_order"] is not None else 0.0 for n in names]
    right.barh(pos - 0.2, observed, 0.4, label="observed")
    right.barh(pos + 0.2, [cases[n]["expected_order"] for n in names], 0.4, label="expected", alpha=0.6)
    right.set_yticks(pos)
    right.set_yticklabels(names, fontsize=7)
    right.invert_yaxis()
    right.set_xlabel("order of accuracy")
    right.grid(True, axis="x", alpha=0.3)
    right.legend(fontsize=7, loc="lower right")
    right.set_title("observed against expected order (none: 0)", fontsize=10)
    save_figure(fig, path, dpi=110)


# ---------------------------------------------------------------- driver
CASES = (
    "vertical_chute_mu_i",
    "vertical_chute_phi_closure",
    "vertical_chute_temperature",
    "inclined_chute_bagnold",
    "inclined_chute_phi_closure",
    "inclined_chute_yield_stress",
    "shear_cell",
    "shear_cell_phi_closure",
    "shear_cell_temperature",
    "stochastic_wall",
)


def _plain(x):
    """JSON-ready: NumPy scalars to Python, NaN and inf to None."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _check_temperature_line(cells: int = 64) -> dict:
    """The tolerance-exposing solve against VerticalChute.solve at the
    scene's own tolerance: the same numbers (difference 0) if the two
    calls agree."""
    ours = _temperature(1e-10)(cells)["u"]
    theirs = hot_chute(cells).solve(pressure=HOT_P)["u"]
    return {"cells": cells, "max_difference_from_scene_solve": float(np.max(np.abs(ours - theirs)))}


def run(
    out_dir: Union[str, Path],
    quick: bool = False,
    cases: Optional[Iterable[str]] = None,
    *,
    json_path: Optional[Union[str, Path]] = None,
    source_tree: Optional[Union[str, Path]] = None,
    progress: bool = True,
) -> dict:
    """Measure every case (or those named in ``cases``, from CASES), write
    one PNG per case, ``summary.png`` and the JSON record (default
    ``out_dir/workprecision.json``) under ``out_dir``, and return the
    record. ``quick``: fewer resolutions and repeats (for tests; well under
    a minute). ``source_tree``: the git work tree whose commit is recorded
    (default: the current directory). Under MPI every rank measures and
    rank 0 writes. ``progress``: a bar over the cases (standard error, rank
    0, on a terminal) and one line per case on standard output as it
    finishes; False: silent."""
    from mpi4py import MPI

    import granular

    names = list(CASES) if cases is None else list(cases)
    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise ValueError(f"cases = {unknown} not among {list(CASES)}")
    repeats, min_time, fit_points = (3, 5e-3, 3) if quick else (5, 2e-2, FIT_POINTS)
    check_factor = CHECK_FACTOR // 2 if quick else CHECK_FACTOR
    out_dir = Path(out_dir)
    one_d = one_d_cases(quick)
    started = time.perf_counter()
    results = {}
    # One unit per case; the line of each finished case above the bar (or
    # alone, in a log, where no bar is drawn).
    bar = progress_bar(len(names), "workprecision", unit="case", enabled=progress)
    try:
        for name in names:
            t0 = time.perf_counter()
            bar.set_postfix(case=name)
            if name == "stochastic_wall":
                results[name] = stochastic_case(quick)
            else:
                results[name] = measure_case(one_d[name], repeats, min_time, fit_points, check_factor)
                if name == "vertical_chute_temperature":
                    results[name]["scene_solve_check"] = _check_temperature_line()
            results[name]["png"] = f"{name}.png"
            if progress:
                r = results[name]
                order = r["observed_order"]
                bar.write(
                    f"workprecision: {name}: observed order {'-' if order is None else f'{order:.2f}'} "
                    f"(expected {r['expected_order']:g}), {len(r['lines'])} lines, "
                    f"{time.perf_counter() - t0:.1f} s",
                    file=sys.stdout,
                )
                sys.stdout.flush()
            bar.update()
    finally:
        bar.close()
    root = Path(source_tree) if source_tree is not None else Path.cwd()
    record = _plain(
        {
            "benchmark": "workprecision",
            "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "commit": _provenance.commit(root) or "unknown",
            "source_tree": str(root.resolve()),
            "machine": _provenance.machine(),
            "granular": granular.info(),
            "quick": quick,
            "threads": 1,
            "settings": {
                "repeats": repeats,
                "min_time_per_trial_s": min_time,
                "fit_points": fit_points,
                "floor": FLOOR,
                "order_range_for_extrapolation": list(ORDER_RANGE),
                "reference_check_factor": check_factor,
                "timing": "median over the repeats of the mean time of enough calls to last "
                "min_time_per_trial_s (time.perf_counter), after one warm-up call",
            },
            "error_norm": ERROR_NORM,
            "observed_order": "least-squares slope of log error against log cells "
            "(stochastic wall: log force intervals), sign reversed, over the finest fit_points errors above floor",
            "total_time_s": time.perf_counter() - started,
            "summary": {
                n: {
                    "observed_order": r["observed_order"],
                    "expected_order": r["expected_order"],
                    "reference": r["reference"]["kind"],
                }
                for n, r in results.items()
            },
            "cases": results,
        }
    )
    if MPI.COMM_WORLD.Get_rank() == 0:
        out_dir.mkdir(parents=True, exist_ok=True)
        for name, case in record["cases"].items():
            plot_case(name, case, out_dir / case["png"])
        plot_summary(record["cases"], out_dir / "summary.png")
        path = Path(json_path) if json_path is not None else out_dir / "workprecision.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(record, indent=2) + "\n")
    MPI.COMM_WORLD.Barrier()  # every rank returns once the files exist
    return record


__all__ = ["run", "CASES", "fit_order", "richardson", "slot_closed_form", "bagnold"]
