"""The yield-stress (hysteretic) variant of the granular-temperature model on
an incline (MODELS 2.6; thesis 3.7): steady states and transients of the
temperature balance, for :class:`granular.InclinedChute` with
``model="yield_stress"``."""

from __future__ import annotations

import math
import time
from typing import Optional, Union

import numpy as np

from granular import _cpp, _native
from granular import _validate as _v
from granular.errors import SolverError
from granular.result import Result
from granular.rheology import Regularization
from granular.scenes.profiles import wall_diagnostics
from granular.rheology.temperature import (
    BagnoldTemperatureFunction,
    CallableTemperatureFunction,
    PowerLawTemperatureFunction,
    TemperatureFunction,
    YieldStressModel,
)

ENERGY_BOUNDARIES = ("insulated", "fixed")
# Below this surface velocity, in units of gd_min H, a state counts as
# jammed: the regularised law leaves a creep of order gd_min H (the
# transients' default stop velocity is the same).
JAMMED_VELOCITY = 10.0
# How long (in units of sqrt(d/g)) a steady solve lets the transient run
# when Newton fails; the transient stops as soon as it is decided.
STEADY_SEARCH_TIME = 2e5
#: Outcomes of a transient in which the layer runs away (no steady state):
#: the velocity grows without bound ("accelerating"), or T does while the
#: velocity levels off ("runaway": an f(T) that tends to a constant, as
#: Bagnold's, leaves the shear heating independent of T once the layer is
#: hot, and with insulated boundaries nothing balances it).
RUNAWAY = ("accelerating", "runaway")
# An undecided transient runs away at a bounded velocity when, over the
# last decade of time, ln T_max grows at least RUNAWAY_GROWTH per unit of
# ln t (T ~ t for a heating independent of T), over the decade before at
# least half that, while ln u grows at most LEVELLED_VELOCITY times as fast
# as ln T_max (while a layer heats up towards a steady state its velocity
# rises with T), and the layer still gains heat at a fraction at least
# RUNAWAY_HEATING of its heating (energy_residual; it falls to 0 where a
# steady state is approached).
RUNAWAY_GROWTH = 0.5
LEVELLED_VELOCITY = 0.1
RUNAWAY_HEATING = 0.05


# The default grid (benchmarks/oned/bench_yield_stress_grid.py, DEM fit,
# z0 = d, insulated): the steady velocities converge at second order, the
# surface velocity's error largest near the start of the steady branch; a
# tenth of the way up it, 400 cells are 0.52, 0.83, 1.3 and 1.8 % off for
# H = 10, 20, 40 and 60 d (40 cells: 56 to 250 %), the error's constant
# growing as about H^0.7. MIN_CELLS up to REFERENCE_GRAINS, growing as the
# square root of the depth beyond, keeps it within 1 % (0.83 % at worst).
MIN_CELLS = 400
REFERENCE_GRAINS = 20.0


def default_cells(depth: float, d: float) -> int:
    """The default grid of a yield-stress chute of depth `depth` [m] and
    grain size `d` [m]: MIN_CELLS, times sqrt(H / (REFERENCE_GRAINS d)) on
    deeper layers (at most the 1D grids' limit)."""
    scale = math.sqrt(max(1.0, depth / (REFERENCE_GRAINS * d)))
    return int(min(math.ceil(MIN_CELLS * scale - 1e-9), _v.CELLS.hi))


def thresholds(mu_y: float, mu: float, depth: float, z0: float) -> tuple:
    """(theta_stop, theta_start) in degrees for depth H and surface shift
    z0 (MODELS 7): ``atan(mu_y (z0 + H)/H)`` and ``atan(mu (z0 + H)/H)``.
    Below theta_stop tau < mu_y p everywhere (no flow); above theta_start
    tau > mu p at the base (the jammed state heats, thesis 3.7)."""
    r = (z0 + depth) / depth
    return math.degrees(math.atan(mu_y * r)), math.degrees(math.atan(mu * r))


def late_growth(t: np.ndarray, x: np.ndarray, t_end: float) -> Optional[tuple]:
    """Growth rates d ln x / d ln t (least squares) of a history over the
    decades [t_end/100, t_end/10] and [t_end/10, t_end]; None unless each
    holds at least three output times (and x > 0 there)."""
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    rates = []
    for lo, hi in ((1e-2 * t_end, 1e-1 * t_end), (1e-1 * t_end, t_end)):
        sel = (t >= lo * (1 - 1e-12)) & (t <= hi * (1 + 1e-12))
        if sel.sum() < 3 or not (x[sel] > 0).all():
            return None
        rates.append(float(np.polyfit(np.log(t[sel]), np.log(x[sel]), 1)[0]))
    return tuple(rates)


def classify_undecided(t, T_max, u_surface, t_end: float, energy_residual: float) -> Optional[str]:
    """ "runaway" for a transient that reached t_end undecided while its T
    grows without bound at a levelled velocity (see RUNAWAY_GROWTH); None
    if it may still settle. A velocity that grows without bound is told by
    the transient itself ("accelerating")."""
    T_rates, u_rates = late_growth(t, T_max, t_end), late_growth(t, u_surface, t_end)
    if T_rates is None or u_rates is None:
        return None
    before, last = T_rates
    growing = last >= RUNAWAY_GROWTH and before >= 0.5 * RUNAWAY_GROWTH
    levelled = abs(u_rates[1]) <= LEVELLED_VELOCITY * last
    if growing and levelled and energy_residual >= RUNAWAY_HEATING:
        return "runaway"
    return None


def describe_temperature_function(f: TemperatureFunction) -> dict:
    """f(T) as a record: its form and constants."""
    if isinstance(f, PowerLawTemperatureFunction):
        return {"form": "power_law", "prefactor": f.prefactor, "exponent": f.exponent, "T_ref": f.T_ref}
    if isinstance(f, BagnoldTemperatureFunction):
        return {"form": "bagnold", "T_ref": f.T_ref, "exponent": f.exponent}
    if isinstance(f, CallableTemperatureFunction):
        return {"form": "callable", "name": f.name}
    return {"form": type(f).__name__}


def check_temperature_function(f, gd: float) -> TemperatureFunction:
    """`f` as the ``temperature_function`` of a yield-stress chute: a
    granular.rheology.TemperatureFunction whose value is finite and > 0 and
    whose derivative is finite, and matches the value's central difference,
    from T = 1e-10 g d to 1e6 g d (`gd` = g d [m^2/s^2]): the jammed state
    sits near the temperature floor, runaway layers far above g d.
    ParameterTypeError or ValueError naming ``temperature_function``."""
    f = _v.SCENES["InclinedChute"]["temperature_function"].check("temperature_function", f)
    T = gd * np.logspace(-10.0, 6.0, 33)
    what = f"temperature_function ({type(f).__name__})"
    try:
        value = np.array([float(f(t)) for t in T])
        slope = np.array([float(f.derivative(t)) for t in T])
        h = 1e-4 * T
        central = np.array([(float(f(t + e)) - float(f(t - e))) / (2.0 * e) for t, e in zip(T, h)])
    except Exception as err:  # a user's callable may fail in any way
        raise ValueError(f"{what}: evaluating f(T) or df/dT failed: {err}") from None
    for k, (t, v, s) in enumerate(zip(T, value, slope)):
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(
                f"{what}: f(T) = {float(v)!r} at T = {t:.4g} m^2/s^2; f must be finite and > 0 "
                "(tau = mu_y p + rho d^2 |gd|^2 eta_0 f(T)) for T in [1e-10, 1e6] g d"
            )
        if not math.isfinite(s):
            raise ValueError(f"{what}: df/dT = {float(s)!r} at T = {t:.4g} m^2/s^2; it must be finite")
        # The central difference is accurate to O(h^2) for a smooth f; a
        # derivative off by more than a percent of the scale f/T is wrong.
        if abs(s - central[k]) > 1e-2 * (abs(central[k]) + v / t):
            raise ValueError(
                f"{what}: df/dT = {s:.6g} at T = {t:.4g} m^2/s^2, but f's central difference there is "
                f"{central[k]:.6g}; the derivative must be that of f (Newton and the transients use it)"
            )
    return f


class YieldStressIncline:
    """Native problem and post-processing for one chute (held by the scene)."""

    def __init__(
        self,
        chute,
        base_energy: str,
        surface_energy: str,
        base_temperature: float,
        surface_temperature: float,
        regularization: Optional[Regularization],
        temperature_floor: float,
        temperature_function: Optional[TemperatureFunction] = None,
    ):
        m = chute.material
        # The table is checked again: it is a plain dict, changeable since
        # the Material was made (an f or a string in it is named here).
        constants = m.yield_stress_constants()
        if not constants:
            raise ValueError(
                f"material {m.name!r} has no yield-stress constants (mu_y, mu); use "
                "material='dem_yield_stress' or material.replace(yield_stress={...})"
            )
        for name, value in (("base_energy", base_energy), ("surface_energy", surface_energy)):
            if value not in ENERGY_BOUNDARIES:
                raise ValueError(f"{name} = {value!r} is not one of {ENERGY_BOUNDARIES}")
        self.chute = chute
        self.base_energy, self.surface_energy = base_energy, surface_energy
        self.base_temperature = float(base_temperature)
        self.surface_temperature = float(surface_temperature)
        self.temperature_floor = float(temperature_floor)
        g, d = chute.g, m.d
        self.velocity_scale = math.sqrt(g * d)
        # The chute needs a minimum shear rate (jammed layers keep a small
        # conductivity); far below any flowing shear rate by default.
        self.regularization = regularization or Regularization(gd_min=1e-6 * math.sqrt(g / d))
        eta_0 = constants.pop("eta_0", 1.0)
        if temperature_function is None:
            f = PowerLawTemperatureFunction.dem_fitted(d, g, eta_0=eta_0)
        else:
            f = check_temperature_function(temperature_function, g * d)
        self.model = YieldStressModel(
            rho=m.rho_p * chute.solid_fraction,
            d=d,
            eta_0=eta_0,
            f=f,
            regularization=self.regularization,
            **constants,
        )
        self.problem = self.native_problem(chute.angle)

    def native_problem(self, angle: float):
        """The native problem of this incline at ``angle`` [deg]
        (granular._cpp.fv.YieldStressChuteProblem; Newton to 1e-10 in at most
        200 iterations)."""
        c = self.chute
        P = _cpp.fv.YieldStressChuteProblem
        return _native.problem(
            P,
            depth=c.depth,
            angle=math.radians(angle),
            z0=c.z0,
            g=c.g,
            model=self.model._cpp,
            base_energy=_native.kind(P.EnergyBoundary, self.base_energy, "base_energy"),
            T_base=self.base_temperature,
            surface_energy=_native.kind(P.EnergyBoundary, self.surface_energy, "surface_energy"),
            T_surface=self.surface_temperature,
            T_floor=self.temperature_floor,
            cells=c.cells,
            grading=c.grading,
            newton=_native.newton(1e-10, 200),
        )

    def jammed_velocity(self) -> float:
        """Surface velocity [m/s] below which a state counts as jammed."""
        return JAMMED_VELOCITY * self.regularization.gd_min * self.chute.depth

    def thresholds(self) -> tuple:
        return thresholds(self.model.mu_y, self.model.mu, self.chute.depth, self.chute.z0)

    def describe(self) -> dict:
        return {
            "base_energy": self.base_energy,
            "surface_energy": self.surface_energy,
            "base_temperature": self.base_temperature,
            "surface_temperature": self.surface_temperature,
            "temperature_floor": self.temperature_floor,
            "mu_y": self.model.mu_y,
            "mu": self.model.mu,
            "eta_0": self.model.eta_0,
            "k_0": self.model.k_0,
            "temperature_function": describe_temperature_function(self.model.f),
        }

    def _initial(self, initial: Union[None, str, float, Result, np.ndarray], default_T: float) -> np.ndarray:
        n, gd = self.chute.cells, self.chute.g * self.chute.material.d
        if initial is None:
            return np.full(n, default_T)
        if isinstance(initial, Result):
            T = initial.history.get("T_centres") if "T_centres" in initial.history else None
            if T is None:
                raise ValueError("initial Result carries no T_centres history (not a yield-stress result)")
            initial = T
        if isinstance(initial, (bool, np.bool_)) or initial is Ellipsis:
            raise _v.wrong_type("initial", initial, "'rest', a Result, a temperature [m^2/s^2] or an array")
        if isinstance(initial, str):
            if initial != "rest":
                raise ValueError(f"initial = {initial!r} is not 'rest', a Result, a temperature or an array")
            return np.full(n, 1e-6 * gd)
        try:
            T = np.asarray(initial, dtype=float)
        except (TypeError, ValueError):
            raise _v.wrong_type("initial", initial, "'rest', a Result, a temperature [m^2/s^2] or an array") from None
        if T.ndim == 0:
            T = np.full(n, float(T))
        if T.shape != (n,):
            raise ValueError(f"initial temperature has shape {T.shape}; expected ({n},) (cell centres)")
        if not (np.isfinite(T).all() and (T > 0).all()):
            raise ValueError("initial temperature must be finite and > 0 m^2/s^2")
        return T

    def _result(self, s: dict, angle: float, kind: str, elapsed: float, extra_history=None, statistics=None) -> Result:
        c, m = self.chute, self.chute.material
        theta_stop, theta_start = thresholds(self.model.mu_y, self.model.mu, c.depth, c.z0)
        jammed = s["u_surface"] < self.jammed_velocity()
        p = np.maximum(s["p"], 1e-300)
        I = s["shear_rate"] * m.d / np.sqrt(p / m.rho_p)
        flowing = s["shear_rate"] > 1e3 * self.regularization.gd_min
        diag = {
            **wall_diagnostics(s["z"], s["u"], s["shear_rate"][0]),
            "state": "jammed" if jammed else "flowing",
            "angle": angle,
            "surface_velocity": s["u_surface"],
            "flow_rate": s["flow_rate"],
            "depth_averaged_velocity": s["flow_rate"] / (self.model.rho * c.depth),
            "wall_shear_stress": float(s["tau"][0]),
            "wall_normal_stress": float(s["p"][0]),
            "yield_height": s["yield_height"],
            "heating_height": s["heating_height"],
            "theta_stop": theta_stop,
            "theta_start": theta_start,
            "T_max": float(s["T_centres"].max()),
            "T_base": float(s["T"][0]),
            "base_heat_flux": s["base_heat_flux"],
            "surface_heat_flux": s["surface_heat_flux"],
            "source_integral": s["source_integral"],
            "energy_residual": s["energy_residual"],
            "I_min": float(I[flowing].min()) if flowing.any() else 0.0,
            "I_max": float(I.max()),
            "solve_time": elapsed,
        }
        fields = {"u": s["u"], "tau": s["tau"], "p": s["p"], "shear_rate": s["shear_rate"], "theta": s["T"], "I": I}
        history = {"z_centres": s["z_centres"], "T_centres": s["T_centres"], "u_centres": s["u_centres"]}
        history.update(extra_history or {})
        return Result(
            fields=fields,
            grid={"z": s["z"]},
            diagnostics=diag,
            history=history,
            meta={
                "scene": c.describe(),
                "model_level": f"1D fully developed, yield-stress temperature model ({kind})",
                "regularization": self.regularization.as_dict(),
                "solver_statistics": statistics or {},
            },
        )

    def solve(self, angle: float, initial=None) -> Result:
        """Steady state at `angle` (degrees) from `initial` (a Result, a T
        array on the cell centres, a uniform T, or None: 0.1 g d or the
        fixed boundary value). Newton (with pseudo-transient continuation)
        first; if it fails, the transient from the same state decides: a
        steady flow is then polished by Newton, a layer that stops is
        returned as the jammed state, and a layer that accelerates raises
        SolverError (no steady state exists there)."""
        gd = self.chute.g * self.chute.material.d
        default = (
            self.base_temperature
            if self.base_energy == "fixed"
            else self.surface_temperature
            if self.surface_energy == "fixed"
            else 0.1 * gd
        )
        t0 = time.perf_counter()
        # None: the native solve seeds itself by grid sequencing.
        T0 = np.zeros(0) if initial is None else self._initial(initial, default)
        try:
            s = _cpp.fv.solve_yield_stress_chute(self.native_problem(angle), T0)
        except SolverError as direct:
            start = T0 if T0.size else np.full(self.chute.cells, default)
            return self._solve_by_transient(angle, start, direct, t0)
        elapsed = time.perf_counter() - t0
        stats = {k: s[k] for k in ("newton_iterations", "residual_evaluations", "continuation_steps")}
        stats.update(time=elapsed, method="newton")
        return self._result(s, angle, "steady", elapsed, statistics=stats)

    def _solve_by_transient(self, angle: float, T0: np.ndarray, direct: Exception, t0: float) -> Result:
        ts = math.sqrt(self.chute.material.d / self.chute.g)
        r = self.transient(angle, STEADY_SEARCH_TIME * ts, initial=T0)
        outcome = r.diagnostics["outcome"]
        if outcome == "accelerating":
            raise SolverError(
                f"no steady state at angle = {angle} deg: from the initial state the layer accelerates "
                f"(T grows without bound; the transient reached t = {r.diagnostics['final_time']:.4g} s). "
                f"Direct Newton: {direct}"
            )
        if outcome == "runaway":
            raise SolverError(
                f"no steady state at angle = {angle} deg: from the initial state the layer runs away, T "
                f"growing without bound (as t^{r.diagnostics['temperature_growth']:.2f}, T_max = "
                f"{r.diagnostics['T_max']:.4g} m^2/s^2 at t = {r.diagnostics['final_time']:.4g} s) while the "
                f"surface velocity levels off near {r.diagnostics['surface_velocity']:.4g} m/s. "
                f"Direct Newton: {direct}"
            )
        if outcome == "undecided":
            raise SolverError(
                f"no steady state found at angle = {angle} deg: the transient was still evolving "
                f"at t = {r.diagnostics['final_time']:.4g} s. Direct Newton: {direct}"
            )
        stats = dict(r.meta["solver_statistics"], method=f"transient ({outcome})")
        if outcome == "steady":
            try:
                s = _cpp.fv.solve_yield_stress_chute(self.native_problem(angle), r.history["T_centres"])
                stats.update(
                    {k: s[k] for k in ("newton_iterations", "residual_evaluations")}, method="transient, then newton"
                )
                elapsed = time.perf_counter() - t0
                stats["time"] = elapsed
                return self._result(s, angle, "steady", elapsed, statistics=stats)
            except SolverError:
                pass  # keep the transient's state, steady to its steady_rate
        stats["time"] = time.perf_counter() - t0
        out = Result(
            fields=r.fields,
            grid=r.grid,
            diagnostics=r.diagnostics,
            history={k: r.history[k] for k in ("z_centres", "T_centres", "u_centres")},
            meta=dict(r.meta, solver_statistics=stats),
        )
        return out

    def transient(
        self,
        angle: float,
        t_end: float,
        initial="rest",
        outputs: int = 200,
        relative_tolerance: float = 1e-6,
        absolute_tolerance: float = 1e-10,
        stop_velocity: float = 0.0,
        runaway_velocity: float = 0.0,
        steady_rate: float = 1e-4,
    ) -> Result:
        o = _v.arguments(
            _v.SOLVE["InclinedChute.transient"],
            dict(
                t_end=t_end,
                outputs=outputs,
                relative_tolerance=relative_tolerance,
                absolute_tolerance=absolute_tolerance,
                stop_velocity=stop_velocity,
                runaway_velocity=runaway_velocity,
                steady_rate=steady_rate,
            ),
        )
        T0 = self._initial(initial, 1e-6 * self.chute.g * self.chute.material.d)
        t0 = time.perf_counter()
        s = _cpp.fv.run_yield_stress_transient(
            self.native_problem(angle),
            T0,
            o["t_end"],
            o["outputs"],
            o["relative_tolerance"],
            o["absolute_tolerance"],
            o["stop_velocity"],
            o["runaway_velocity"],
            o["steady_rate"],
            200000,
        )
        elapsed = time.perf_counter() - t0
        stats = {
            k: s[k]
            for k in (
                "steps",
                "residual_evaluations",
                "jacobian_evaluations",
                "nonlinear_iterations",
                "error_test_failures",
                "convergence_failures",
            )
        }
        stats["time"] = elapsed
        hist = {
            "t": s["t"],
            "surface_velocity": s["history_u_surface"],
            "T_max": s["history_T_max"],
            "T_base": s["history_T_base"],
            "flow_rate": s["history_flow_rate"],
        }
        r = self._result(s, angle, "transient", elapsed, extra_history=hist, statistics=stats)
        outcome = s["outcome"]
        growth = late_growth(s["t"], s["history_T_max"], o["t_end"])
        if outcome == "undecided":
            outcome = (
                classify_undecided(
                    s["t"], s["history_T_max"], s["history_u_surface"], o["t_end"], r.diagnostics["energy_residual"]
                )
                or outcome
            )
        r.diagnostics["outcome"] = outcome
        r.diagnostics["runaway"] = outcome in RUNAWAY
        # d ln T_max / d ln t over the last decade of time (NaN: too few outputs there).
        r.diagnostics["temperature_growth"] = math.nan if growth is None else growth[1]
        r.diagnostics["final_time"] = float(s["t"][-1]) if len(s["t"]) else 0.0
        return r


__all__ = [
    "YieldStressIncline",
    "thresholds",
    "ENERGY_BOUNDARIES",
    "RUNAWAY",
    "check_temperature_function",
    "classify_undecided",
    "describe_temperature_function",
]
