"""The yield-stress (hysteretic) variant of the granular-temperature model on
an incline (MODELS 2.6; thesis 3.7): steady states and transients of the
temperature balance, for :class:`granular.InclinedChute` with
``model="yield_stress"``."""

from __future__ import annotations

import math
import time
from typing import Optional, Union

import numpy as np

from granular import _cpp
from granular import _validate as _v
from granular.errors import SolverError
from granular.result import Result
from granular.rheology import Regularization
from granular.scenes.profiles import wall_diagnostics
from granular.rheology.temperature import PowerLawTemperatureFunction, YieldStressModel

ENERGY_BOUNDARIES = ("insulated", "fixed")
# Below this surface velocity, in units of gd_min H, a state counts as
# jammed: the regularised law leaves a creep of order gd_min H (the
# transients' default stop velocity is the same).
JAMMED_VELOCITY = 10.0
# How long (in units of sqrt(d/g)) a steady solve lets the transient run
# when Newton fails; the transient stops as soon as it is decided.
STEADY_SEARCH_TIME = 2e5


def thresholds(mu_y: float, mu: float, depth: float, z0: float) -> tuple:
    """(theta_stop, theta_start) in degrees for depth H and surface shift
    z0 (MODELS 7): ``atan(mu_y (z0 + H)/H)`` and ``atan(mu (z0 + H)/H)``.
    Below theta_stop tau < mu_y p everywhere (no flow); above theta_start
    tau > mu p at the base (the jammed state heats, thesis 3.7)."""
    r = (z0 + depth) / depth
    return math.degrees(math.atan(mu_y * r)), math.degrees(math.atan(mu * r))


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
    ):
        m = chute.material
        if not m.yield_stress:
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
        constants = dict(m.yield_stress)
        eta_0 = constants.pop("eta_0", 1.0)
        self.model = YieldStressModel(
            rho=m.rho_p * chute.solid_fraction,
            d=d,
            eta_0=eta_0,
            f=PowerLawTemperatureFunction.dem_fitted(d, g, eta_0=eta_0),
            regularization=self.regularization,
            **constants,
        )
        self.problem = self._problem(chute.angle)

    def _problem(self, angle: float):
        c = self.chute
        return _cpp.fv.YieldStressChuteProblem(
            c.depth,
            math.radians(angle),
            c.z0,
            c.g,
            self.model._cpp,
            self.base_energy,
            self.base_temperature,
            self.surface_energy,
            self.surface_temperature,
            self.temperature_floor,
            c.cells,
            c.grading,
            1e-10,
            200,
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
            s = _cpp.fv.solve_yield_stress_chute(self._problem(angle), T0)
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
        if outcome == "undecided":
            raise SolverError(
                f"no steady state found at angle = {angle} deg: the transient was still evolving "
                f"at t = {r.diagnostics['final_time']:.4g} s. Direct Newton: {direct}"
            )
        stats = dict(r.meta["solver_statistics"], method=f"transient ({outcome})")
        if outcome == "steady":
            try:
                s = _cpp.fv.solve_yield_stress_chute(self._problem(angle), r.history["T_centres"])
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
            self._problem(angle),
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
        r.diagnostics["outcome"] = s["outcome"]
        r.diagnostics["final_time"] = float(s["t"][-1]) if len(s["t"]) else 0.0
        return r


__all__ = ["YieldStressIncline", "thresholds", "ENERGY_BOUNDARIES"]
