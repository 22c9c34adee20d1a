"""Where the solvers fail: Newton against pseudo-transient continuation, the
largest stable time step of an explicit march against the implicit
integrators, and the viscosity cap against its error (MODELS 2.5-2.7).

Three maps, each a dict of numbers, a figure and a set of checks against
the theory that exists for it:

* :func:`newton_map`: the granular-temperature vertical slot (fixed wall
  temperature, imposed pressure) over the viscosity cap and the load
  alpha = mu p / (rho g b), solved by plain Newton from the uniform guess
  theta = theta_wall and by Newton with pseudo-transient continuation (the
  package's default); and the yield-stress incline over the angle around
  theta_start. Theory: where both converge they find the same root; for
  alpha >= 1 the whole section cools (tau <= mu p), so by the maximum
  principle a steady state is cold (theta <= theta_wall) and, as the capped
  viscosity bounds the shear rate from below, exists only above the cap
  :func:`critical_contrast`; on the incline with insulated boundaries a
  steady flow needs tau > mu p somewhere, i.e. an angle above theta_start.
* :func:`time_step_map`: explicit Euler of the slot's theta balance (the
  discretisation of cpp/fv/temperature_chute.cpp, rewritten here in NumPy)
  against the von Neumann bound of explicit diffusion and the spectrum of
  the linearised operator; backward Euler at steps far beyond that bound,
  the package's pseudo-transient continuation and IDA's step counts.
* :func:`regularisation_map`: the slot's error against the finest cap (which
  does not bind anywhere: the unregularised solution) as the cap grows,
  with Newton iterations and the conditioning of the Newton Jacobian.

Units: SI; the cap as a contrast eta_max / (rho d^2 eta_0) over the hot
limit of the Eyring viscosity.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Union

import numpy as np

from granular import _cpp, _native
from granular.errors import SolverError

PathLike = Union[str, Path]

#: A section hotter than this many wall temperatures is the runaway root (the
#: classification of VerticalChute's diagnostics).
HOT_RUNAWAY = 10.0
#: Newton settings of the scene's solves (residual tolerance, iterations).
NEWTON_TOLERANCE, NEWTON_ITERATIONS = 1e-10, 200
#: Continuation steps allowed by default (the binding's default).
CONTINUATION_STEPS = 400
#: Two solutions are the same root when their flow rates agree to this.
SAME_ROOT = 1e-8


# --------------------------------------------------------------------- helpers
def _jsonable(x):
    """Nested dicts/lists/arrays as JSON values (NaN and inf as None)."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def save_json(maps: Dict, path: PathLike) -> Path:
    """Write the maps' numbers (the dicts the map functions return) to one
    JSON file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_jsonable(maps), indent=1) + "\n")
    return path


def _pyplot():
    # pyplot's own backend choice (Agg without a display): setting one here
    # would switch a notebook's.
    import matplotlib.pyplot as plt

    return plt


def _save_figure(plt, fig, path: Path) -> None:
    """Write ``fig`` to ``path`` all at once (granular.io.plot.save_figure:
    never a half-written PNG, nothing written through a planted link), then
    close it in pyplot."""
    from granular.io.plot import save_figure

    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)


# ----------------------------------------------------- the granular-temperature slot
def temperature_chute(
    half_width: float = 0.06,
    cells: int = 100,
    contrast: Optional[float] = None,
    wall_temperature: float = 1.0,
    material: str = "silo_hopper",
):
    """The granular-temperature vertical slot of the maps: no-slip wall at a
    fixed temperature, viscosity cap `contrast` times rho d^2 eta_0 (None:
    the scene's default)."""
    import granular
    from granular.rheology import Regularization

    m = granular.materials.get(material)
    reg = None
    if contrast is not None:
        hot = m.temperature["rho"] * m.d**2 * m.temperature["eta_0"]
        reg = Regularization(eta_max=contrast * hot)
    return granular.VerticalChute(
        m,
        half_width=half_width,
        model="granular_temperature",
        wall="no_slip",
        wall_temperature=wall_temperature,
        cells=cells,
        regularization=reg,
    )


def hot_viscosity(chute) -> float:
    """rho d^2 eta_0, the Eyring viscosity's hot limit [Pa s]."""
    e = chute.eyring
    return e.rho * e.d**2 * e.eta_0


def pressure_of(chute, alpha: float) -> float:
    """The pressure of load alpha = mu p / (rho g b) (slot)."""
    return alpha * chute.eyring.rho * chute.g * chute.half_width / chute.eyring.mu


def solve_point(chute, pressure: float, continuation: bool, theta_guess: Optional[np.ndarray] = None) -> Dict:
    """One native solve of the slot at an imposed pressure: plain Newton
    (continuation=False: max_continuation_steps = 0) or Newton, then
    pseudo-transient continuation if Newton fails. From the uniform guess
    theta = theta_wall unless `theta_guess` (cell centres) is given.

    Returns converged, newton_iterations (of the successful Newton solves),
    continuation_steps, flow_rate, plug_velocity, theta_max_over_wall,
    state ("cold" / "hot_runaway", as the scene classifies), theta (faces)
    and viscosity (faces); on failure the solver's message as error."""
    try:
        s = _cpp.fv.solve_temperature_chute(
            _native.temperature_chute_problem(
                chute,
                pressure,
                tolerance=NEWTON_TOLERANCE,
                max_iterations=NEWTON_ITERATIONS,
                max_continuation_steps=CONTINUATION_STEPS if continuation else 0,
                theta_guess=theta_guess,
            )
        )
    except SolverError as e:
        return {"converged": False, "error": str(e)}
    theta = np.asarray(s["theta"])
    ratio = float(theta.max() / chute.wall_temperature)
    return {
        "converged": True,
        "newton_iterations": int(s["newton_iterations"]),
        "continuation_steps": int(s["continuation_steps"]),
        "flow_rate": float(s["flow_rate"]),
        "plug_velocity": float(s["u"][0]),
        "theta_max_over_wall": ratio,
        "state": "hot_runaway" if ratio > HOT_RUNAWAY else "cold",
        "theta": theta,
        "theta_centres": np.asarray(s["theta_centres"]),
        "viscosity": np.asarray(s["viscosity"]),
    }


def critical_contrast(chute, alpha: float) -> float:
    """Smallest cap contrast at which a steady state can exist for alpha >= 1
    (NaN below: there the band heats and no such bound holds).

    For alpha >= 1, tau <= mu p everywhere: the source cools everywhere, so
    theta is convex with its maximum theta_wall at the wall. The capped
    viscosity bounds the shear rate, gd >= tau/eta_max, hence the cooling,
    |Q| >= tau (mu p - tau)/eta_max; integrating k theta'' = |Q| twice from
    the centre line, theta(0) <= theta_wall - (rho g)^2 b^4 (2 alpha - 1) /
    (12 k eta_max), which must stay > 0. A necessary condition only."""
    if alpha < 1.0:
        return math.nan
    e = chute.eyring
    k = e.rho * e.d**2 * e.k_0
    eta = (e.rho * chute.g) ** 2 * chute.half_width**4 * (2.0 * alpha - 1.0) / (12.0 * k * chute.wall_temperature)
    return eta / hot_viscosity(chute)


def cold_branch_end(chute, alpha_high: float = 2.0, alpha_low: float = 0.5, points: int = 49) -> float:
    """Lowest alpha of the cold branch reached by natural continuation down
    a geometric ladder from alpha_high (each plain Newton solve from the
    previous state; stops at the first failure or jump to the hot root).
    NaN when the ladder fails at its first rung."""
    guess, last = None, math.nan
    for a in np.geomspace(alpha_high, alpha_low, points):
        s = solve_point(chute, pressure_of(chute, a), False, guess)
        if not s["converged"] or s["state"] != "cold":
            break
        guess, last = s["theta_centres"], float(a)
    return last


# -------------------------------------------------------------- map 1: Newton
def _grid_records(records: List[List[Dict]], key: str, missing=math.nan) -> np.ndarray:
    return np.array([[r.get(key, missing) if r["converged"] else missing for r in row] for row in records], dtype=float)


def chute_newton_map(
    half_width: float = 0.06,
    cells: int = 100,
    contrasts: Sequence[float] = tuple(10.0 ** np.arange(4, 15)),
    alphas: Sequence[float] = tuple(np.geomspace(0.5, 2.0, 17)),
) -> Dict:
    """Plain Newton and Newton + continuation over (cap contrast, alpha) on
    the slot; rows are contrasts, columns alphas. Adds the theory checks
    (same root where both converge; cold and above critical_contrast for
    alpha >= 1), the points where only the continuation converges, and per
    contrast the end of the cold branch (:func:`cold_branch_end`)."""
    contrasts, alphas = [float(c) for c in contrasts], [float(a) for a in alphas]
    methods = {"plain": False, "continuation": True}
    records = {m: [] for m in methods}
    for c in contrasts:
        chute = temperature_chute(half_width, cells, c)
        for m, cont in methods.items():
            records[m].append([solve_point(chute, pressure_of(chute, a), cont) for a in alphas])
    base = temperature_chute(half_width, cells)
    out = {
        "half_width": half_width,
        "cells": cells,
        "wall_temperature": base.wall_temperature,
        "contrasts": contrasts,
        "alphas": alphas,
        "critical_contrast": [critical_contrast(base, a) for a in alphas],
        "cold_branch_end": [
            cold_branch_end(temperature_chute(half_width, cells, c), max(alphas), min(alphas)) for c in contrasts
        ],
    }
    for m in methods:
        rec = records[m]
        out[m] = {
            "converged": [[r["converged"] for r in row] for row in rec],
            "newton_iterations": _grid_records(rec, "newton_iterations"),
            "continuation_steps": _grid_records(rec, "continuation_steps"),
            "flow_rate": _grid_records(rec, "flow_rate"),
            "theta_max_over_wall": _grid_records(rec, "theta_max_over_wall"),
            "state": [[r.get("state", "failed") for r in row] for row in rec],
        }
    out["checks"] = _chute_checks(out)
    return out


def _chute_checks(m: Dict) -> Dict:
    """Theory checks of the chute map (see the module docstring)."""
    plain, cont = m["plain"], m["continuation"]
    both = np.array(plain["converged"]) & np.array(cont["converged"])
    qp, qc = np.asarray(plain["flow_rate"]), np.asarray(cont["flow_rate"])
    # The continuation solve begins with the same Newton solve: where plain
    # Newton converges the two agree exactly; the check guards that path.
    diff = np.abs(qp - qc) / np.abs(qc)
    rescued, violations = [], []
    for i, c in enumerate(m["contrasts"]):
        for j, a in enumerate(m["alphas"]):
            if cont["converged"][i][j] and not plain["converged"][i][j]:
                rescued.append(
                    {
                        "contrast": c,
                        "alpha": a,
                        "state": cont["state"][i][j],
                        "continuation_steps": cont["continuation_steps"][i][j],
                    }
                )
            for name, meth in (("plain", plain), ("continuation", cont)):
                if not meth["converged"][i][j] or a < 1.0:
                    continue
                # alpha >= 1: cold (theta <= theta_wall) and above the cap bound.
                if meth["theta_max_over_wall"][i][j] > 1.0 + 1e-9:
                    violations.append({"method": name, "contrast": c, "alpha": a, "rule": "theta <= theta_wall"})
                if c < m["critical_contrast"][j]:
                    violations.append({"method": name, "contrast": c, "alpha": a, "rule": "contrast > critical"})
    return {
        "both_converged": int(both.sum()),
        "max_flow_rate_difference": float(diff[both].max()) if both.any() else math.nan,
        "same_root_where_both_converge": bool(np.all(diff[both] <= SAME_ROOT)),
        "plain_converged": int(np.sum(plain["converged"])),
        "continuation_converged": int(np.sum(cont["converged"])),
        "rescued_by_continuation": rescued,
        "rescued_states": sorted({r["state"] for r in rescued}),
        "plain_only": int(np.sum(np.array(plain["converged"]) & ~np.array(cont["converged"]))),
        "theory_violations": violations,
    }


def yield_stress_incline(depth: float = 0.02, z0: float = 0.001, cells: int = 60):
    """The yield-stress incline of the maps (DEM-fitted constants, insulated
    base and surface)."""
    import granular

    return granular.InclinedChute("dem_yield_stress", depth=depth, angle=25.0, z0=z0, model="yield_stress", cells=cells)


def _incline_problem(chute, angle: float, continuation: bool):
    # The scene's native problem (YieldStressIncline._problem) with the
    # continuation switched on or off.
    y = chute.yield_stress_incline
    problem = y.native_problem(angle)
    problem.newton = _native.newton(NEWTON_TOLERANCE, NEWTON_ITERATIONS, CONTINUATION_STEPS if continuation else 0)
    return problem


def incline_point(chute, angle: float, continuation: bool, T_initial: np.ndarray) -> Dict:
    """One steady solve of the yield-stress incline: converged, state
    ("flowing" / "jammed" as the scene classifies), surface_velocity,
    flow_rate, newton_iterations, continuation_steps."""
    try:
        s = _cpp.fv.solve_yield_stress_chute(_incline_problem(chute, angle, continuation), T_initial)
    except SolverError as e:
        return {"converged": False, "state": "failed", "error": str(e)}
    jammed = s["u_surface"] < chute.yield_stress_incline.jammed_velocity()
    return {
        "converged": True,
        "state": "jammed" if jammed else "flowing",
        "surface_velocity": float(s["u_surface"]),
        "flow_rate": float(s["flow_rate"]),
        "newton_iterations": int(s["newton_iterations"]),
        "continuation_steps": int(s["continuation_steps"]),
    }


def incline_newton_map(
    angles: Optional[Sequence[float]] = None,
    depth: float = 0.02,
    z0: float = 0.001,
    cells: int = 60,
    transient_time: float = 2000.0,
) -> Dict:
    """Plain Newton and Newton + continuation on the yield-stress incline
    over the angle, from the scene's default guess (T = 0.1 g d) and from
    rest (T = 1e-6 g d). Checks: every converged flowing state lies above
    theta_start; flowing states found twice agree; above the last flowing
    angle a transient from the default state accelerates (no steady state
    to find); the jammed roots the steady solver finds above theta_start
    are left by a transient from rest (the jammed state is unstable there)."""
    chute = yield_stress_incline(depth, z0, cells)
    theta_stop, theta_start = chute.thresholds()
    if angles is None:
        angles = theta_start + np.arange(-0.45, 0.8, 0.1)
    angles = [float(a) for a in angles]
    gd = chute.g * chute.material.d
    guesses = {"default": 0.1 * gd, "rest": 1e-6 * gd}
    runs = {}
    for g_name, T in guesses.items():
        for m_name, cont in (("plain", False), ("continuation", True)):
            runs[f"{m_name}, {g_name}"] = [incline_point(chute, a, cont, np.full(cells, T)) for a in angles]
    flowing = [(a, r) for rs in runs.values() for a, r in zip(angles, rs) if r["state"] == "flowing"]
    by_angle: Dict[float, List[float]] = {}
    for a, r in flowing:
        by_angle.setdefault(a, []).append(r["flow_rate"])
    spread = max((max(q) / min(q) - 1.0 for q in by_angle.values()), default=0.0)
    top = max((a for a, _ in flowing), default=None)
    above = [a for a in angles if top is not None and a > top]
    accel = None
    if above:
        t = chute.with_angle(above[0]).transient(transient_time, initial=np.full(cells, guesses["default"]))
        accel = {"angle": above[0], "outcome": t.diagnostics["outcome"], "final_time": t.diagnostics["final_time"]}
    # Above theta_start the jammed state is linearly unstable (thesis 3.7):
    # a jammed steady root there is one the dynamics leave.
    jam_above = sorted(
        {a for rs in runs.values() for a, r in zip(angles, rs) if r["state"] == "jammed" and a > theta_start}
    )
    jam = None
    if jam_above:
        t = chute.with_angle(jam_above[0]).transient(transient_time)
        jam = {"angle": jam_above[0], "outcome": t.diagnostics["outcome"], "final_time": t.diagnostics["final_time"]}
    table = {
        k: {
            "state": [r["state"] for r in rs],
            "surface_velocity": [r.get("surface_velocity", math.nan) for r in rs],
            "flow_rate": [r.get("flow_rate", math.nan) for r in rs],
            "newton_iterations": [r.get("newton_iterations", math.nan) for r in rs],
            "continuation_steps": [r.get("continuation_steps", math.nan) for r in rs],
        }
        for k, rs in runs.items()
    }
    return {
        "depth": depth,
        "z0": z0,
        "cells": cells,
        "angles": angles,
        "theta_stop": theta_stop,
        "theta_start": theta_start,
        "guesses": guesses,
        "runs": table,
        "checks": {
            "flowing_angles": sorted(by_angle),
            "lowest_flowing_angle": min(by_angle) if by_angle else None,
            "highest_flowing_angle": top,
            "flowing_below_theta_start": [a for a in by_angle if a <= theta_start],
            "max_flow_rate_spread": spread,
            "plain_converged": {
                k: sum(s != "failed" for s in v["state"]) for k, v in table.items() if k.startswith("plain")
            },
            "above_branch_transient": accel,
            "jammed_roots_above_theta_start": jam_above,
            "jammed_root_transient_from_rest": jam,
        },
    }


def newton_map(
    half_width: float = 0.06,
    cells: int = 100,
    contrasts: Sequence[float] = tuple(10.0 ** np.arange(4, 15)),
    alphas: Sequence[float] = tuple(np.geomspace(0.5, 2.0, 17)),
    angles: Optional[Sequence[float]] = None,
    incline_cells: int = 60,
    png: Optional[PathLike] = None,
    json_path: Optional[PathLike] = None,
) -> Dict:
    """Map 1: where plain Newton fails and continuation succeeds, on the
    granular-temperature slot (:func:`chute_newton_map`) and the
    yield-stress incline (:func:`incline_newton_map`). Writes the figure to
    `png` and the numbers to `json_path` when given."""
    out = {
        "chute": chute_newton_map(half_width, cells, contrasts, alphas),
        "incline": incline_newton_map(angles, cells=incline_cells),
    }
    if png is not None:
        plot_newton_map(out, png)
    if json_path is not None:
        save_json(out, json_path)
    return out


def plot_newton_map(m: Dict, path: PathLike) -> Path:
    """Figure: the slot's two maps (plain Newton; with continuation) over
    alpha and the cap contrast, converged points coloured by Newton
    iterations (circles: cold, squares: hot runaway), failures as crosses,
    the cap bound of critical_contrast dashed; and the incline's strip of
    outcomes over the angle with theta_start marked."""
    plt = _pyplot()
    from matplotlib.colors import LogNorm

    c = m["chute"]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 3, figsize=(17, 5.0), layout="constrained")
    A, C = np.meshgrid(c["alphas"], c["contrasts"])
    its = np.concatenate([np.asarray(c[k]["newton_iterations"]).ravel() for k in ("plain", "continuation")])
    its = its[np.isfinite(its)]
    norm = LogNorm(vmin=max(its.min(), 1), vmax=max(its.max(), 2)) if its.size else None
    for ax, key, title in (
        (axes[0], "plain", "plain Newton (no continuation)"),
        (axes[1], "continuation", "Newton + pseudo-transient continuation"),
    ):
        d = c[key]
        ok = np.array(d["converged"])
        hot = np.array(d["state"]) == "hot_runaway"
        it = np.asarray(d["newton_iterations"])
        ax.scatter(A[~ok], C[~ok], marker="x", color="0.55", s=30, label="no convergence")
        sc = None
        for mask, marker, label in ((ok & ~hot, "o", "cold root"), (ok & hot, "s", "hot runaway root")):
            if mask.any():
                sc = ax.scatter(
                    A[mask],
                    C[mask],
                    c=it[mask],
                    marker=marker,
                    s=55,
                    cmap="viridis",
                    norm=norm,
                    edgecolors="k",
                    linewidths=0.4,
                    label=label,
                )
        crit = np.array(c["critical_contrast"], dtype=float)
        ax.plot(c["alphas"], crit, "r--", lw=1.2, label="existence bound (alpha >= 1)")
        ax.axvline(1.0, color="0.3", lw=0.8, ls=":")
        ax.set(
            xscale="log",
            yscale="log",
            xlabel="alpha = mu p / (rho g b)",
            ylabel="cap eta_max / (rho d^2 eta_0)",
            title=title,
            ylim=(min(c["contrasts"]) / 3, max(c["contrasts"]) * 3),
        )
        ax.legend(loc="lower left", fontsize=7)
    if sc is not None:
        fig.colorbar(sc, ax=axes[:2], label="Newton iterations")
    inc = m["incline"]
    ax = axes[2]
    colours = {"flowing": "tab:orange", "jammed": "tab:blue", "failed": "0.6"}
    for row, (name, r) in enumerate(inc["runs"].items()):
        for a, s in zip(inc["angles"], r["state"]):
            ax.scatter(a, row, marker="x" if s == "failed" else "o", color=colours[s], s=40)
    for s, col in colours.items():
        ax.scatter([], [], color=col, marker="x" if s == "failed" else "o", label=s)
    ax.axvline(inc["theta_start"], color="k", ls="--", lw=1, label="theta_start")
    ax.set_yticks(range(len(inc["runs"])), list(inc["runs"]))
    ax.set(
        xlabel="angle [deg]",
        ylim=(-0.7, len(inc["runs"]) + 0.3),  # room for the legend on top
        title=f"yield-stress incline, H = {inc['depth'] / 1e-3:.0f} d, insulated",
    )
    ax.legend(fontsize=7, loc="upper center", ncol=4)
    fig.suptitle(
        f"Newton without and with continuation; slot b = {c['half_width']} m, {c['cells']} cells, "
        f"theta_wall = {c['wall_temperature']}"
    )
    _save_figure(plt, fig, path)
    return path


# ------------------------------------------------------- map 2: time steps
@dataclass
class SlotBalance:
    """The slot's theta balance at a fixed pressure, discretised as in
    cpp/fv/temperature_chute.cpp (cell-centred theta on the wall-graded
    grid, two-point fluxes, half a cell to the wall value, source at the
    centres), written for NumPy:

        (3/2) rho h_i dtheta_i/dt = R_i(theta) = F_{i+1} - F_i + Q_i h_i,
        F = k dtheta/dy, Q = gd (tau - mu p), gd = tau / eta(theta).

    The hard viscosity cap only (the scenes' default)."""

    chute: object
    pressure: float

    def __post_init__(self):
        ch, e = self.chute, self.chute.eyring
        if ch.geometry != "slot":
            raise ValueError("SlotBalance covers the slot geometry only")
        if e.regularization.cap_form != "hard":
            raise ValueError("SlotBalance reproduces the hard viscosity cap only")
        faces, centres = _cpp.fv.graded_grid(ch.half_width, ch.cells, "end", ch.grading)
        self.faces, self.centres = np.asarray(faces), np.asarray(centres)
        self.h = np.diff(self.faces)
        self.rho, self.k = e.rho, e.rho * e.d**2 * e.k_0
        self.mass = 1.5 * self.rho * self.h
        # Conductances k / distance: G[0] = 0 (centre line, symmetry), G[n]
        # the wall face (half a cell to the fixed wall value).
        dist = np.concatenate(([np.inf], np.diff(self.centres), [self.faces[-1] - self.centres[-1]]))
        self.G = self.k / dist
        self.tau = self.rho * ch.g * self.centres
        self.hot, self.eta_max = e.rho * e.d**2 * e.eta_0, e.regularization.eta_max
        self.theta_star, self.mu, self.theta_wall = e.theta_star, e.mu, ch.wall_temperature
        # The native solver's residual scale (diffusive flux k theta_star / b).
        self.scale = self.k * self.theta_star / ch.half_width

    def viscosity(self, theta: np.ndarray) -> np.ndarray:
        with np.errstate(over="ignore"):
            return np.minimum(self.hot * np.exp(self.theta_star / theta), self.eta_max)

    def residual(self, theta: np.ndarray) -> np.ndarray:
        """R_i [W/m^2 per unit depth]: conduction in minus out plus source."""
        ext = np.concatenate((theta[:1], theta, [self.theta_wall]))
        flux = self.G * np.diff(ext)  # at faces 0..n, F[0] = 0
        q = self.tau / self.viscosity(theta) * (self.tau - self.mu * self.pressure)
        return flux[1:] - flux[:-1] + q * self.h

    def rate(self, theta: np.ndarray) -> np.ndarray:
        """d theta/dt."""
        return self.residual(theta) / self.mass

    def jacobian(self, theta: np.ndarray, source: bool = True):
        """dR/dtheta, tridiagonal: (diagonal, off-diagonal)."""
        diag = -(self.G[:-1] + self.G[1:])
        if source:
            eta_raw = self.hot * np.exp(np.minimum(self.theta_star / theta, 700.0))
            free = eta_raw < self.eta_max  # the cap's derivative is 0 where it binds
            dq = np.where(
                free,
                self.tau
                * (self.tau - self.mu * self.pressure)
                * self.theta_star
                / (np.minimum(eta_raw, self.eta_max) * theta**2),
                0.0,
            )
            diag = diag + dq * self.h
        return diag, self.G[1:-1].copy()

    def spectrum(self, theta: np.ndarray, source: bool = True) -> np.ndarray:
        """Eigenvalues of M^-1 dR/dtheta (real: symmetric in the M inner
        product), ascending [1/s]."""
        from scipy.linalg import eigh_tridiagonal

        d, e = self.jacobian(theta, source)
        s = 1.0 / np.sqrt(self.mass)
        return eigh_tridiagonal(d * s * s, e * s[:-1] * s[1:], eigvals_only=True)

    def newton_jacobian(self, theta: np.ndarray) -> np.ndarray:
        """The native Newton's Jacobian: unknowns ln theta, residuals over
        the flux scale (dense)."""
        d, e = self.jacobian(theta)
        J = np.diag(d) + np.diag(e, 1) + np.diag(e, -1)
        return J * theta[None, :] / self.scale

    def norm(self, dev: np.ndarray) -> float:
        """Energy norm sqrt(sum (3/2) rho h dev^2): explicit Euler's
        iteration is symmetric in it, so it never grows when stable."""
        return float(np.sqrt(np.sum(self.mass * dev * dev)))

    def von_neumann_step(self) -> float:
        """min_i (3/2) rho h_i^2 / (2 k): explicit diffusion's bound."""
        return float(np.min(self.mass * self.h / (2.0 * self.k)))

    def diffusion_time(self) -> float:
        """(3/2) rho b^2 / k, the native continuation's time scale."""
        return 1.5 * self.rho * self.chute.half_width**2 / self.k


def explicit_march(
    slot: SlotBalance,
    theta0: np.ndarray,
    dt: float,
    steps: int,
    reference: Optional[np.ndarray] = None,
    growth_limit: float = math.inf,
    tolerance: float = 0.0,
    record: bool = False,
) -> Dict:
    """Explicit Euler, theta += dt R/M, for at most `steps` steps; stops when
    the energy norm of theta - reference exceeds growth_limit times its
    start or falls below tolerance theta_wall (max norm), or theta leaves
    (0, inf). Returns theta, steps taken, the final/initial norm ratio and
    (record) the norm after every step."""
    theta = np.array(theta0, dtype=float)
    ref = theta if reference is None else reference
    n0 = slot.norm(theta - ref) or 1.0
    history, ratio, k = [], 1.0, 0
    for k in range(1, steps + 1):
        theta = theta + dt * slot.rate(theta)
        dev = theta - ref
        if not (np.all(np.isfinite(theta)) and theta.min() > 0):
            ratio = math.inf
            break
        ratio = slot.norm(dev) / n0
        if record:
            history.append(ratio)
        if ratio > growth_limit or (tolerance > 0 and np.abs(dev).max() < tolerance * slot.theta_wall):
            break
    return {"theta": theta, "steps": k, "ratio": ratio, "history": np.array(history)}


def grid_perturbation(slot: SlotBalance, amplitude: float = 1e-4) -> np.ndarray:
    """Alternating (grid-scale) perturbation of amplitude times theta_wall:
    it holds the fastest modes, which decide explicit stability."""
    return amplitude * slot.theta_wall * (-1.0) ** np.arange(slot.centres.size)


def largest_stable_step(slot: SlotBalance, theta_ss: np.ndarray, rtol: float = 2e-3, amplitude: float = 1e-4) -> Dict:
    """Largest dt for which explicit Euler from theta_ss plus a grid-scale
    perturbation stays bounded and decays back to theta_ss, by bisection
    (geometric, to rtol). A step counts as stable when the perturbation's
    energy norm after 8/rtol steps is below its start (an unstable mode at
    dt (1 + rtol/2) times the limit grows by e^8 over them)."""
    steps = int(math.ceil(8.0 / rtol))
    start = theta_ss + grid_perturbation(slot, amplitude)

    def stable(dt):
        return explicit_march(slot, start, dt, steps, theta_ss, growth_limit=10.0)["ratio"] < 1.0

    lo = hi = slot.von_neumann_step()
    while not stable(lo):
        lo *= 0.5
    while stable(hi):
        hi *= 2.0
    tries = 0
    while hi / lo > 1.0 + rtol:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
        tries += 1
    return {"dt": lo, "dt_unstable": hi, "bisection_marches": tries, "steps_per_march": steps}


def backward_euler(
    slot: SlotBalance,
    theta0: np.ndarray,
    dt: float,
    reference: np.ndarray,
    tolerance: float = 1e-8,
    max_steps: int = 10000,
) -> Dict:
    """Fixed-step backward Euler, M (theta - theta_old)/dt = R(theta), each
    step by Newton on ln theta (as the native solver) with step halving,
    until max |theta - reference| < tolerance theta_wall. Returns converged,
    steps, newton iterations and the largest excursion from the reference."""
    from scipy.linalg import solve_banded

    s, iters, excursion = np.log(np.asarray(theta0, dtype=float)), 0, 0.0
    for step in range(1, max_steps + 1):
        old = np.exp(s)

        def g(x):
            th = np.exp(x)
            return slot.mass * (th - old) / dt - slot.residual(th)

        for _ in range(60):
            f = g(s)
            if np.abs(f).max() <= 1e-12 * slot.scale:
                break
            th = np.exp(s)
            d, e = slot.jacobian(th)
            ab = np.zeros((3, th.size))
            ab[0, 1:], ab[1], ab[2, :-1] = -e * th[1:], (slot.mass / dt - d) * th, -e * th[:-1]
            ds = solve_banded((1, 1), ab, -f)
            # Halve the step until the residual falls (and stays finite).
            lam, fmax = 1.0, np.abs(f).max()
            while lam > 1e-6:
                with np.errstate(over="ignore", invalid="ignore"):
                    trial = g(s + lam * ds)
                if np.all(np.isfinite(trial)) and np.abs(trial).max() < fmax:
                    break
                lam *= 0.5
            s = s + lam * ds
            iters += 1
        else:
            return {"converged": False, "steps": step, "newton_iterations": iters, "excursion": excursion}
        dev = np.exp(s) - reference
        excursion = max(excursion, float(np.abs(dev).max()))
        if np.abs(dev).max() < tolerance * slot.theta_wall:
            return {"converged": True, "steps": step, "newton_iterations": iters, "excursion": excursion}
    return {"converged": False, "steps": max_steps, "newton_iterations": iters, "excursion": excursion}


def _steady(chute, pressure: float) -> Dict:
    s = solve_point(chute, pressure, continuation=True)
    if not s["converged"]:
        raise SolverError(f"time_step_map: no steady state of the slot at p = {pressure:.6g} Pa: {s['error']}")
    return s


def _yield_stress_explicit_step(chute, result) -> float:
    """Explicit diffusion bound of the yield-stress chute at a state:
    min_i (3/2) rho h_i / (k_i/dz_i + k_{i+1}/dz_{i+1}) with the face
    conductivities k = k_0 rho d^2 |gd| (regularised) and insulated
    boundary faces (no flux); on a uniform grid 1.5 rho h^2 / (2 k)."""
    model = chute.yield_stress_incline.model
    faces, centres = (np.asarray(a) for a in _cpp.fv.graded_grid(chute.depth, chute.cells, "both", chute.grading))
    h = np.diff(faces)
    dz = np.concatenate(([centres[0]], np.diff(centres), [chute.depth - centres[-1]]))
    cond = model.conductivity(np.asarray(result["shear_rate"])) / dz
    cond[0] = cond[-1] = 0.0  # insulated base and surface
    return float(np.min(1.5 * model.rho * h / (cond[:-1] + cond[1:])))


def time_step_map(
    half_width: float = 0.06,
    alpha: float = 1.2,
    cells: Sequence[int] = (25, 50, 100, 200, 400),
    march_cells: int = 25,
    history_cells: int = 100,
    rtol: float = 2e-3,
    implicit_steps: Sequence[float] = (1e-2, 1.0, 1e6),
    incline_angle: float = 25.5,
    png: Optional[PathLike] = None,
    json_path: Optional[PathLike] = None,
) -> Dict:
    """Map 2: the largest stable explicit step against the bounds, across
    grids, and the implicit integrators at steps far beyond it.

    For each grid: dt_max measured (:func:`largest_stable_step`) from the
    Newton steady state at load alpha; the von Neumann bound; the linear
    bound 2 / |lambda|_max of the linearised operator with and without the
    source; h_min. On `march_cells` the explicit march from the uniform
    state theta_wall (plain Newton's guess) at 0.9 dt_max to the steady
    state (1e-8), and backward Euler from the same state at the steps
    `implicit_steps` (in diffusion times). On `history_cells` the
    perturbation's history at 0.9 and 1.1 dt_max (beyond: grid-scale
    growth). The package's continuation from a far guess (uniform 200
    theta_wall: plain Newton fails), and IDA's steps on the yield-stress
    incline from rest against the explicit steps its steady state's
    diffusion bound would need for the same time."""
    chute0 = temperature_chute(half_width, march_cells)
    p = pressure_of(chute0, alpha)
    grids = []
    states = {}
    for n in sorted(set(cells) | {march_cells, history_cells}):
        ch = temperature_chute(half_width, n)
        slot = SlotBalance(ch, p)
        s = _steady(ch, p)
        th = s["theta_centres"]
        lam, lam_d = slot.spectrum(th), slot.spectrum(th, source=False)
        meas = largest_stable_step(slot, th, rtol) if n in cells else None
        states[n] = (slot, s)
        if n in cells:
            grids.append(
                {
                    "cells": n,
                    "h_min": float(slot.h.min()),
                    "dt_max": meas["dt"],
                    "dt_unstable": meas["dt_unstable"],
                    "von_neumann": slot.von_neumann_step(),
                    "linear_bound": 2.0 / abs(lam[0]),
                    "linear_bound_diffusion": 2.0 / abs(lam_d[0]),
                    "slowest_rate": float(-lam[-1]),
                    "stable_steady_state": bool(lam[-1] < 0),
                    "residual_check": float(np.abs(slot.residual(th)).max() / slot.scale),
                }
            )
    h = np.array([g["h_min"] for g in grids])
    dtm = np.array([g["dt_max"] for g in grids])
    slope = float(np.polyfit(np.log(h), np.log(dtm), 1)[0]) if len(grids) > 1 else math.nan
    out = {
        "half_width": half_width,
        "alpha": alpha,
        "pressure": p,
        "grids": grids,
        "slope_dt_vs_h_min": slope,
        "ratio_to_von_neumann": [g["dt_max"] / g["von_neumann"] for g in grids],
        "ratio_to_linear_bound": [g["dt_max"] / g["linear_bound"] for g in grids],
    }
    out["march"] = _march_to_steady(states[march_cells], grids, march_cells, implicit_steps)
    known = next((g["dt_max"] for g in grids if g["cells"] == history_cells), None)
    out["history"] = _history(*states[history_cells], rtol, known)
    out["continuation"] = _package_continuation(states[march_cells][0].chute, p, states[march_cells][1])
    out["ida"] = _ida_against_explicit(incline_angle)
    if png is not None:
        plot_time_step_map(out, png)
    if json_path is not None:
        save_json(out, json_path)
    return out


def _march_to_steady(state, grids, n: int, implicit_steps) -> Dict:
    """Explicit (0.9 dt_max) and backward Euler marches from uniform
    theta_wall to the steady state, and the explicit step counts the same
    physical time needs on the other grids."""
    slot, s = state
    ref = s["theta_centres"]
    dt_max = next(g["dt_max"] for g in grids if g["cells"] == n)
    start = np.full(ref.size, slot.theta_wall)
    dt = 0.9 * dt_max
    ex = explicit_march(slot, start, dt, 5_000_000, ref, tolerance=1e-8)
    converged = bool(np.abs(ex["theta"] - ref).max() < 1e-8 * slot.theta_wall)
    t_conv = ex["steps"] * dt
    td = slot.diffusion_time()
    implicit = []
    for q in implicit_steps:
        be = backward_euler(slot, start, q * td, ref)
        implicit.append(dict(be, dt=q * td, dt_over_diffusion_time=q, dt_over_explicit_limit=q * td / dt_max))
    return {
        "cells": n,
        "dt": dt,
        "explicit_steps": ex["steps"],
        "explicit_converged": converged,
        "time_to_steady": t_conv,
        "diffusion_time": td,
        "explicit_steps_same_time": {g["cells"]: int(math.ceil(t_conv / (0.9 * g["dt_max"]))) for g in grids},
        "backward_euler": implicit,
    }


def _history(slot: SlotBalance, s: Dict, rtol: float, dt_max: Optional[float] = None) -> Dict:
    """The perturbation's energy norm at 0.9 and 1.1 dt_max (measured here
    unless given), and the shape of the deviation where it grows."""
    ref = s["theta_centres"]
    if dt_max is None:
        dt_max = largest_stable_step(slot, ref, rtol)["dt"]
    start = ref + grid_perturbation(slot)
    steps = 400
    below = explicit_march(slot, start, 0.9 * dt_max, steps, ref, record=True)
    above = explicit_march(slot, start, 1.1 * dt_max, steps, ref, growth_limit=1e6, record=True)
    dev = above["theta"] - ref
    big = np.abs(dev) > 1e-3 * np.abs(dev).max()
    flips = np.sign(dev[:-1]) != np.sign(dev[1:])
    both = big[:-1] & big[1:]
    return {
        "cells": slot.centres.size,
        "dt_max": dt_max,
        "y_over_b": slot.centres / slot.chute.half_width,
        "stable_history": below["history"],
        "unstable_history": above["history"],
        "unstable_deviation": dev / np.abs(dev).max(),
        "sign_change_fraction": float(flips[both].mean()) if both.any() else 0.0,
        "growth_per_step": float(above["history"][-1] ** (1.0 / above["steps"])),
    }


def _package_continuation(chute, pressure: float, steady: Dict) -> Dict:
    """The native solver from a far guess (uniform 200 theta_wall): plain
    Newton against Newton + pseudo-transient continuation, and whether the
    latter finds the steady state plain Newton finds from theta_wall."""
    guess = np.full(chute.cells, 200.0 * chute.wall_temperature)
    plain = solve_point(chute, pressure, False, guess)
    cont = solve_point(chute, pressure, True, guess)
    diff = abs(cont["flow_rate"] / steady["flow_rate"] - 1.0) if cont["converged"] else math.nan
    return {
        "guess_over_wall": 200.0,
        "plain_converged": plain["converged"],
        "continuation_converged": cont["converged"],
        "continuation_steps": cont.get("continuation_steps"),
        "newton_iterations": cont.get("newton_iterations"),
        "flow_rate_difference": diff,
    }


def _ida_against_explicit(angle: float) -> Dict:
    """IDA's steps from rest to the decided steady state of the yield-stress
    incline, and the explicit steps its steady state's diffusion bound needs
    for the same time; plus the scene's steady solve (continuation steps)."""
    chute = yield_stress_incline().with_angle(angle)
    r = chute.transient(2000.0)
    st = r.meta["solver_statistics"]
    dt = _yield_stress_explicit_step(chute, r)
    steady = chute.solve()
    t_end = r.diagnostics["final_time"]
    return {
        "angle": angle,
        "outcome": r.diagnostics["outcome"],
        "final_time": t_end,
        "ida_steps": int(st["steps"]),
        "ida_residual_evaluations": int(st["residual_evaluations"]),
        "explicit_step_bound": dt,
        "explicit_steps_estimate": int(math.ceil(t_end / dt)),
        "mean_ida_step": t_end / st["steps"],
        "steady_solve": {
            k: steady.meta["solver_statistics"].get(k) for k in ("method", "newton_iterations", "continuation_steps")
        },
        "steady_surface_velocity": steady.diagnostics["surface_velocity"],
        "transient_surface_velocity": r.diagnostics["surface_velocity"],
    }


def plot_time_step_map(m: Dict, path: PathLike) -> Path:
    """Figure: dt_max against h_min with the bounds; the perturbation's
    history at 0.9 and 1.1 dt_max; the growing deviation's profile; step
    counts of the explicit march against the implicit integrators."""
    plt = _pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 4, figsize=(20, 4.8), layout="constrained")
    g = m["grids"]
    h = np.array([x["h_min"] for x in g])
    ax = axes[0]
    ax.loglog(h, [x["dt_max"] for x in g], "ko", label="measured dt_max (explicit Euler)")
    ax.loglog(h, [x["von_neumann"] for x in g], "b--", label="von Neumann min 1.5 rho h^2 / 2k")
    ax.loglog(h, [x["linear_bound"] for x in g], "r:", label="2 / |lambda|max (with source)")
    ax.loglog(h, [x["linear_bound_diffusion"] for x in g], "g-.", lw=0.8, label="2 / |lambda|max (diffusion)")
    for x in g:
        ax.annotate(str(x["cells"]), (x["h_min"], x["dt_max"]), textcoords="offset points", xytext=(4, -10), fontsize=7)
    from matplotlib.ticker import NullFormatter

    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set(
        xlabel="h_min [m] (wall cell)",
        ylabel="dt [s]",
        title=f"largest stable explicit step: dt ~ h_min^{m['slope_dt_vs_h_min']:.3f}",
    )
    ax.legend(fontsize=7)
    hist = m["history"]
    ax = axes[1]
    ax.semilogy(np.arange(1, len(hist["stable_history"]) + 1), hist["stable_history"], label="0.9 dt_max")
    ax.semilogy(np.arange(1, len(hist["unstable_history"]) + 1), hist["unstable_history"], label="1.1 dt_max")
    ax.set(
        xlabel="step",
        ylabel="||theta - theta_steady|| / start",
        title=f"explicit Euler from a perturbed steady state, {hist['cells']} cells",
    )
    ax.legend(fontsize=8)
    ax = axes[2]
    dev = np.asarray(hist["unstable_deviation"])[::-1]  # from the wall cell inwards
    shown = min(dev.size, 30)
    ax.plot(np.arange(shown), dev[:shown], "o-", lw=0.8, ms=3)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set(
        xlabel="cell, counted from the wall (smallest cells)",
        ylabel="(theta - theta_steady) / max",
        title=f"at 1.1 dt_max: grid-scale growth, x{hist['growth_per_step']:.3f} per step",
    )
    ax = axes[3]
    mr, ida = m["march"], m["ida"]
    labels = [f"explicit, {mr['cells']} cells"]
    counts = [mr["explicit_steps"]]
    for n, k in mr["explicit_steps_same_time"].items():
        if int(n) != mr["cells"]:
            labels.append(f"explicit, {n} cells (same time)")
            counts.append(k)
    for be in mr["backward_euler"]:
        labels.append(f"backward Euler dt = {be['dt_over_diffusion_time']:.0e} t_diff")
        counts.append(be["steps"])
    if m["continuation"]["continuation_converged"]:
        labels.append("package continuation (from 200 theta_w)")
        counts.append(m["continuation"]["continuation_steps"])
    labels += ["incline: explicit (estimate)", "incline: IDA"]
    counts += [ida["explicit_steps_estimate"], ida["ida_steps"]]
    ax.barh(range(len(counts)), counts, color=["tab:red" if "explicit" in s else "tab:blue" for s in labels])
    ax.set_yticks(range(len(counts)), labels, fontsize=7)
    ax.set(xscale="log", xlabel="steps to the steady state", title="explicit against implicit")
    fig.suptitle(
        f"Time steps: granular-temperature slot b = {m['half_width']} m, alpha = {m['alpha']}; "
        f"yield-stress incline at {ida['angle']} deg"
    )
    _save_figure(plt, fig, path)
    return path


# ---------------------------------------------------- map 3: regularisation
def _cap_row(half_width: float, cells: int, alpha: float, contrast: float) -> Dict:
    """One cap: plain Newton from theta_wall (continuation only if it
    fails), the flow rate, plug velocity, iterations, the cells where the cap
    binds, the viscosity ratio and the Newton Jacobian's condition number."""
    ch = temperature_chute(half_width, cells, contrast)
    p = pressure_of(ch, alpha)
    s, method = solve_point(ch, p, continuation=False), "plain"
    if not s["converged"]:
        s, method = solve_point(ch, p, continuation=True), "continuation"
    row = {"contrast": float(contrast), "converged": s["converged"], "method": method}
    if s["converged"]:
        slot = SlotBalance(ch, p)
        th = s["theta_centres"]
        eta = slot.viscosity(th)
        row.update(
            flow_rate=s["flow_rate"],
            plug_velocity=s["plug_velocity"],
            newton_iterations=s["newton_iterations"],
            continuation_steps=s["continuation_steps"],
            binding_cells=int(np.sum(eta >= slot.eta_max)),
            viscosity_ratio=float(eta.max() / eta.min()),
            max_viscosity=float(eta.max()),
            theta_min_over_wall=float(th.min() / ch.wall_temperature),
            jacobian_condition=float(np.linalg.cond(slot.newton_jacobian(th))),
            state=s["state"],
        )
    return row


def regularisation_map(
    half_width: float = 0.15,
    alpha: float = 1.2,
    cells: int = 100,
    contrasts: Sequence[float] = tuple(np.geomspace(1e7, 1e14, 15)),
    approach: Sequence[float] = tuple(np.geomspace(0.01, 2.0, 9)),
    png: Optional[PathLike] = None,
    json_path: Optional[PathLike] = None,
) -> Dict:
    """Map 3: the viscosity cap against its error, Newton iterations and
    conditioning on the slot at load alpha.

    The mu(I) chute has no regularisation to vary (its velocity is the
    integral of the inverted law, exact in the plug), so the
    granular-temperature slot is used. Reference: the largest cap, checked
    not to bind anywhere; it is then the unregularised solution (the uncapped
    Eyring viscosity is finite wherever theta > 0, so a cap at or above the
    solution's largest viscosity eta* changes nothing). The caps are
    `contrasts` plus eta* exp(-D) for D in `approach`, which close in on the
    threshold.

    Theory: error exactly 0 for caps >= eta*; below, the cap binds where
    theta < theta_c = theta_star / ln(eta_max / rho d^2 eta_0), a band
    |y| < y_c around the centre line. There tau = rho g y and the source
    Q ~ -mu p rho g y / eta vanishes linearly, so k theta'' ~ y and theta ~
    theta_min + a y^3: y_c ~ (theta_c - theta_min)^(1/3). The change of
    1/eta is ~ (theta_c - theta), weighted by tau ~ y, so every error is ~
    int_0^y_c y (theta_c - theta) dy ~ (theta_c - theta_min)^(5/3) ~
    D^(5/3), D = ln(eta*/eta_max) -> 0 (theta_c - theta_min is linear in
    D). Per cap see :func:`_cap_row`; no cap below
    :func:`critical_contrast` can converge."""
    ref = _cap_row(half_width, cells, alpha, max(contrasts))
    if not ref["converged"]:
        raise SolverError(f"regularisation_map: the reference cap {max(contrasts):.3g} did not converge")
    hot = hot_viscosity(temperature_chute(half_width, cells))
    threshold = ref["max_viscosity"] / hot  # eta*, as a contrast
    caps = sorted(set(float(c) for c in contrasts if c < max(contrasts)) | {threshold * math.exp(-d) for d in approach})
    rows = [_cap_row(half_width, cells, alpha, c) for c in caps] + [ref]
    ok = [r for r in rows if r["converged"]]
    for r in ok:
        r["flow_rate_error"] = abs(r["flow_rate"] / ref["flow_rate"] - 1.0)
        r["plug_velocity_error"] = abs(r["plug_velocity"] / ref["plug_velocity"] - 1.0)
        r["distance"] = math.log(threshold / r["contrast"])  # D = ln(eta*/eta_max)
    out = {
        "half_width": half_width,
        "alpha": alpha,
        "cells": cells,
        "rows": rows,
        "reference_contrast": ref["contrast"],
        "reference_binding_cells": ref["binding_cells"],
        "threshold_contrast": threshold,
        "critical_contrast": critical_contrast(temperature_chute(half_width, cells), alpha),
        "checks": _regularisation_checks(ok, threshold),
    }
    if png is not None:
        plot_regularisation_map(out, png)
    if json_path is not None:
        save_json(out, json_path)
    return out


def _regularisation_checks(ok: List[Dict], threshold: float) -> Dict:
    below = [r for r in ok if r["contrast"] < threshold]
    above = [r for r in ok if r["contrast"] >= threshold]
    err = [r["flow_rate_error"] for r in below]
    # Observed order in D over the two caps nearest the threshold.
    near = sorted((r for r in below if r["flow_rate_error"] > 0), key=lambda r: r["distance"])[:2]
    order = (
        (
            math.log(near[1]["flow_rate_error"] / near[0]["flow_rate_error"])
            / math.log(near[1]["distance"] / near[0]["distance"])
        )
        if len(near) == 2
        else math.nan
    )
    return {
        "smallest_converged_contrast": ok[0]["contrast"],
        "error_monotone_below_threshold": bool(np.all(np.diff(err) < 0)) if len(err) > 1 else True,
        "max_error_at_or_above_threshold": max(
            (max(r["flow_rate_error"], r["plug_velocity_error"]) for r in above), default=math.nan
        ),
        "binding_above_threshold": sum(r["binding_cells"] for r in above),
        "order_near_threshold": order,
        "iterations_below_threshold": [r["newton_iterations"] for r in below],
        "iterations_above_threshold": sorted({r["newton_iterations"] for r in above}),
        "condition_range": [min(r["jacobian_condition"] for r in ok), max(r["jacobian_condition"] for r in ok)],
        "viscosity_ratio_range": [min(r["viscosity_ratio"] for r in ok), max(r["viscosity_ratio"] for r in ok)],
    }


def plot_regularisation_map(m: Dict, path: PathLike) -> Path:
    """Figure: errors of flow rate and plug velocity against the cap (zero
    errors drawn at the axis floor) and against D = ln(eta*/eta_max) with
    the D^(5/3) law, Newton iterations with the cells where the cap binds,
    and the conditioning (Jacobian condition number, viscosity ratio), with
    the threshold eta* (the reference's largest viscosity) marked."""
    plt = _pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ok = [r for r in m["rows"] if r["converged"]]
    bad = [r["contrast"] for r in m["rows"] if not r["converged"]]
    c = np.array([r["contrast"] for r in ok])
    fig, axes = plt.subplots(1, 4, figsize=(20, 4.6), layout="constrained")
    floor = 1e-16
    keys = (("flow_rate_error", "flow rate"), ("plug_velocity_error", "plug velocity"))
    ax = axes[0]
    for key, label in keys:
        ax.loglog(c, np.maximum([r[key] for r in ok], floor), "o-", ms=4, label=label)
    ax.axvline(m["threshold_contrast"], color="r", ls="--", lw=1, label="eta* (reference's largest eta)")
    if math.isfinite(m["critical_contrast"]):
        ax.axvline(m["critical_contrast"], color="k", ls=":", lw=1, label="existence bound")
    for b in bad:
        ax.axvline(b, color="0.8", lw=3, zorder=0)
    ax.plot([], [], color="0.8", lw=3, label="no steady state")
    ax.set(
        xlabel="cap eta_max / (rho d^2 eta_0)",
        ylabel="relative error against the largest cap",
        ylim=(floor / 3, 1.0),
        title="error (exactly 0 drawn at 1e-16)",
    )
    ax.legend(fontsize=7)
    ax = axes[1]
    below = sorted((r for r in ok if r["distance"] > 0), key=lambda r: r["distance"])
    D = np.array([r["distance"] for r in below])
    for key, label in keys:
        ax.loglog(D, [r[key] for r in below], "o-", ms=4, label=label)
    if D.size:
        e0 = below[0]["flow_rate_error"]
        ax.loglog(D, e0 * (D / D[0]) ** (5.0 / 3.0), "k--", lw=0.8, label="D^(5/3)")
    ax.set(xlabel="D = ln(eta* / eta_max)", title=f"approach to eta*: order {m['checks']['order_near_threshold']:.3f}")
    ax.legend(fontsize=8)
    ax = axes[2]
    ax.semilogx(c, [r["newton_iterations"] for r in ok], "ks-", ms=4, label="Newton iterations")
    ax.semilogx(c, [r["binding_cells"] for r in ok], "c^-", ms=4, label="cells where the cap binds")
    ax.set(xlabel="cap eta_max / (rho d^2 eta_0)", title="plain Newton from theta_wall")
    ax.legend(fontsize=8)
    ax = axes[3]
    ax.loglog(c, [r["jacobian_condition"] for r in ok], "mo-", ms=4, label="cond(Newton Jacobian)")
    ax.loglog(c, [r["viscosity_ratio"] for r in ok], "gd-", ms=4, label="eta_max / eta_min in the section")
    ax.set(xlabel="cap eta_max / (rho d^2 eta_0)", title="conditioning")
    ax.legend(fontsize=8)
    for a in axes[2:]:
        a.axvline(m["threshold_contrast"], color="r", ls="--", lw=1)
    fig.suptitle(
        f"Regularisation: granular-temperature slot b = {m['half_width']} m, alpha = {m['alpha']}, {m['cells']} cells"
    )
    _save_figure(plt, fig, path)
    return path


__all__ = [
    "newton_map",
    "chute_newton_map",
    "incline_newton_map",
    "time_step_map",
    "regularisation_map",
    "SlotBalance",
    "explicit_march",
    "largest_stable_step",
    "backward_euler",
    "critical_contrast",
    "solve_point",
    "incline_point",
    "temperature_chute",
    "yield_stress_incline",
    "pressure_of",
    "save_json",
    "plot_newton_map",
    "plot_time_step_map",
    "plot_regularisation_map",
]
