"""Steady uniform free-surface flow down an incline (MODELS 2, 3, 7;
thesis 3.7)."""

from __future__ import annotations

import copy
import math
import time
from typing import Dict, Optional, Tuple, Union

import numpy as np

from granular import _cpp, _native
from granular import _validate as _v
from granular import advisor
from granular import materials as _materials
from granular.result import Result
from granular.rheology import Regularization, TemperatureFunction
from granular.scenes.profiles import wall_diagnostics
from granular.scenes.walls import WallLike, wall_spec
from granular.scenes.yield_stress_incline import YieldStressIncline, default_cells
from granular.scenes.yield_stress_incline import thresholds as hysteresis_thresholds

#: Model levels, cheapest first (from the catalogue, granular._validate.SCENES).
MODELS = _v.SCENES["InclinedChute"]["model"].choices
#: Cells across the depth when none are given (model="yield_stress":
#: granular.scenes.yield_stress_incline.default_cells).
DEFAULT_CELLS = 400


class InclinedChute:
    """Uniform flow of a layer of depth H on a base inclined at ``angle``
    degrees: ``tau = rho g sin(theta) (H - z)``,
    ``p = rho g cos(theta) (H - z + z0)``.

    ``model="mu_i"``: incompressible mu(I), steady. ``model="phi_closure"``:
    the compressible closure (MODELS 2.4), phi = phi_max - (phi_max -
    phi_min) I(tau/p) from the material's dilatancy constants and the weight
    of the layer from phi (solid_fraction unused); with z0 = 0 phi is
    uniform, phi(I_theta). With z0 = 0 and a
    no-slip base the velocity is Bagnold's profile
    ``u = (2/3) (I_theta/d) sqrt(phi g cos theta) (H^1.5 - (H - z)^1.5)``,
    I_theta from mu(I_theta) = tan(theta). Below mu_s the layer is static;
    at or above the largest friction of mu(I) no steady flow exists (error).

    ``model="yield_stress"``: the yield-stress variant of the temperature
    model (MODELS 2.6), ``tau = mu_y p + rho d^2 |gd|^2 eta_0 f(T)`` with f
    pluggable (``temperature_function``; default the DEM fit
    ``f = (10/eta_0) (T/(g d))^-1.75``), the temperature T from its balance
    with shear heating and frictional cooling ``mu p |gd|``; steady states
    (:meth:`solve`) and transients from rest or from a flowing state
    (:meth:`transient`), whose thresholds :mod:`granular.scenes.hysteresis`
    locates. The energy boundaries at base and surface are insulated or at a
    fixed T. Transients follow the temperature balance with the velocity in
    equilibrium with T (the inertia of the mean flow is neglected; see the
    C++ header). Base: no slip.

    Parameters
    ----------
    material: name or Material (d, rho_p, mu(I) constants).
    depth: H [m], at least 4 grains.  angle: theta in degrees, in (0, 90).
    z0: shift of the hydrodynamic surface into the material [m] (T3.46),
        in [0, depth] (z0 ~ d).
    base: "no_slip", "navier" or a granular.rheology.WallLaw.
    slip_length_factor: k_lambda of a Navier base, lambda = k_lambda d.
    solid_fraction: phi.  cells, grading: grid across the depth, clustered
        towards base and surface. cells None: 400; for
        model="yield_stress" 400 up to H = 20 d and 400 sqrt(H/(20 d))
        beyond (its velocities converge at second order; this grid keeps
        the steady surface velocity within 1 % of the converged one,
        benchmarks/oned/bench_yield_stress_grid.py).
    base_energy, surface_energy: "insulated" or "fixed" (yield_stress).
    base_temperature, surface_temperature: the fixed T [m^2/s^2].
    regularization: minimum shear rate of the yield-stress law (default
        1e-6 sqrt(g/d)).
    temperature_floor: T below which frictional cooling switches off
        [m^2/s^2] (0: 1e-8 g d); the jammed state sits near it.
    temperature_function: f(T) of the yield-stress law, a
        granular.rheology.TemperatureFunction (PowerLawTemperatureFunction,
        BagnoldTemperatureFunction, CallableTemperatureFunction); None: the
        DEM fit for the material's d and eta_0. It must be finite and > 0
        (model="yield_stress" only). mu_y, mu, eta_0 and k_0 come from the
        material's yield_stress table.
    """

    def __init__(
        self,
        material: Union[str, "_materials.Material"] = "glass_beads",
        depth: float = 0.01,
        angle: float = 25.0,
        z0: float = 0.0,
        model: str = "mu_i",
        base: WallLike = "no_slip",
        slip_length_factor: float = 1.0,
        solid_fraction: float = 0.6,
        g: float = 9.81,
        cells: Optional[int] = None,
        grading: float = 1.5,
        base_energy: str = "insulated",
        surface_energy: str = "insulated",
        base_temperature: float = 0.0,
        surface_temperature: float = 0.0,
        regularization: Optional[Regularization] = None,
        temperature_floor: float = 0.0,
        temperature_function: Optional[TemperatureFunction] = None,
    ):
        a = _v.arguments(
            _v.SCENES["InclinedChute"],
            dict(
                material=material,
                depth=depth,
                angle=angle,
                z0=z0,
                model=model,
                base=base,
                slip_length_factor=slip_length_factor,
                solid_fraction=solid_fraction,
                g=g,
                cells=cells,
                grading=grading,
                base_energy=base_energy,
                surface_energy=surface_energy,
                base_temperature=base_temperature,
                surface_temperature=surface_temperature,
                regularization=regularization,
                temperature_floor=temperature_floor,
                temperature_function=temperature_function,
            ),
        )
        self.material = _v.material(material)
        self.depth, self.angle, self.z0, self.model = a["depth"], a["angle"], a["z0"], model
        self.material._need("d", "rho_p")
        _v.grains("depth", self.depth, self.material.d, "the layer's depth")
        self._cells_given = a["cells"] is not None  # else each level's default grid (at_level)
        if a["cells"] is None:
            a["cells"] = default_cells(self.depth, self.material.d) if model == "yield_stress" else DEFAULT_CELLS
        _v.require_memory_1d("cells", a["cells"], a["cells"])  # before any profile is allocated
        if not self.z0 <= self.depth:
            # z0 ~ d (T3.46): a shift beyond the layer itself is no surface
            # correction, and unbounded it overflows the pressure.
            raise ValueError(
                f"z0 = {z0!r} is outside its valid range [0, depth] = [0, {self.depth:g}] m (the "
                "shift of the hydrodynamic surface is of the order of a grain, T3.46)"
            )
        self.solid_fraction, self.g = a["solid_fraction"], a["g"]
        self.cells, self.grading = a["cells"], a["grading"]
        base_temperature, surface_temperature = a["base_temperature"], a["surface_temperature"]
        temperature_floor = a["temperature_floor"]
        self._yield = None
        if model == "yield_stress":
            if base != "no_slip":
                raise ValueError(f"base = {base!r}: the yield-stress chute has a no-slip base")
            self._yield = YieldStressIncline(
                self,
                base_energy,
                surface_energy,
                base_temperature,
                surface_temperature,
                regularization,
                temperature_floor,
                temperature_function,
            )
        else:
            if temperature_function is not None:
                raise ValueError(
                    f"temperature_function applies to model='yield_stress' only (this chute has model={model!r})"
                )
            self.law = self.material.mu_i()
            if model == "phi_closure":
                self.material._need("phi_max", "phi_min")
        if base == "coulomb":
            raise ValueError(
                "base = 'coulomb': a rough base for steady uniform flow is no_slip, navier or a "
                "wall law (a Coulomb base either holds the layer or lets it slide away)"
            )
        self.base = wall_spec(base, self.material.d, None, slip_length_factor, what="base")

    def describe(self) -> dict:
        out = {
            "scene": "InclinedChute",
            "depth": self.depth,
            "angle": self.angle,
            "z0": self.z0,
            "model": self.model,
            "material": self.material.as_dict(),
            "base": self.base.as_dict(),
            "solid_fraction": self.solid_fraction,
            "g": self.g,
            "cells": self.cells,
            "grading": self.grading,
        }
        if self._yield is not None:
            out["yield_stress"] = self._yield.describe()
        return out

    @property
    def yield_stress_incline(self) -> YieldStressIncline:
        """The yield-stress model of this chute (model="yield_stress"; read
        only): the granular.scenes.yield_stress_incline.YieldStressIncline
        holding its law (``.model``, a granular.rheology YieldStressModel),
        its energy boundaries (base_energy, surface_energy, base_temperature,
        surface_temperature), temperature_floor and jammed_velocity().
        ValueError for another model."""
        return self._need_yield("yield_stress_incline")

    # -- model levels, as granular.advisor uses them (advisor.LeveledScene) --
    #: What granular.advise can be asked for (granular.advisor.OUTPUTS).
    advice_outputs = (
        "velocity",
        "flow_rate",
        "surface_velocity",
        "slip_velocity",
        "wall_stress",
        "solid_fraction",
        "creep",
        "granular_temperature",
        "hysteresis",
        "start_angle",
        "stop_angle",
    )
    #: The context granular.advise takes: the chute's length [m] and a gas
    #: pressure gradient [Pa/m] (solve takes no operating point).
    advice_context = ("length", "gas_pressure_gradient")
    #: Levels the advisor does not solve, and why: the yield-stress steady
    #: state is no cheap estimate, and model="auto" is not offered.
    unsolved_levels = {"yield_stress": "its yield-stress level needs transients and initial states"}

    @property
    def levels(self) -> Tuple[str, ...]:
        """The model levels, cheapest first (MODELS)."""
        return MODELS

    def at_level(self, level: str) -> "InclinedChute":
        """The same chute at model level `level` (one of :attr:`levels`;
        this chute itself at its own level): a mu_i or phi_closure chute
        from a yield-stress one has a no-slip base; a yield-stress chute
        keeps the grid only when it was given (else its own default), and
        its energy boundaries are the defaults. ValueError naming what
        that level lacks (mu(I), dilatancy or yield-stress constants, a
        no-slip base)."""
        if level not in MODELS:
            raise ValueError(f"level = {level!r} is not one of the chute's model levels {MODELS}")
        m = self.material
        if level == self.model:
            return self
        if level == "yield_stress":
            if not m.yield_stress:
                raise ValueError(f"material {m.name!r} has no yield-stress constants (mu_y, mu)")
            if self.base.kind != "no_slip":
                raise ValueError("the yield-stress chute has a no-slip base")
            base, slip_length_factor = "no_slip", 1.0
        else:
            m._need("mu_s", "mu_2", "I_0")
            base = self.base.law if self.base.law is not None else self.base.kind
            if self.model == "yield_stress":
                base = "no_slip"
            slip_length_factor = self.base.slip_length / m.d if self.base.kind == "navier" else 1.0
        return InclinedChute(
            m,
            depth=self.depth,
            angle=self.angle,
            z0=self.z0,
            model=level,
            base=base,
            slip_length_factor=slip_length_factor,
            solid_fraction=self.solid_fraction,
            g=self.g,
            cells=self.cells if level != "yield_stress" or self._cells_given else None,
            grading=self.grading,
        )

    def checks(self, result: Result) -> Dict[str, dict]:
        """The checks of mu(I)'s assumptions on `result`, a steady Result of
        this chute's solve, criterion name -> granular.advisor.criterion:
        the solid-fraction variation over its I range and the thickness of
        the sheared layer in grains (a level that relaxes an assumption is
        not held to its check)."""
        m = self.material
        return {
            "solid_fraction_variation": advisor.phi_variation(m, result["I"]),
            "sheared_thickness_d": advisor.sheared_thickness(result, "z", m.d),
        }

    def context_checks(self, context: dict, estimate: Optional[Result]) -> Dict[str, dict]:
        """The advisor's criteria from `context`: gas drag against the bed
        weight; the length against the development length, estimated as
        DEVELOPMENT_EFOLDS relaxation lengths u^2 / (g cos(theta) I mu'(I))
        of the depth-averaged momentum at the base I of the `estimate`
        Result; the angle against the hysteresis band of the material's
        yield-stress constants (MODELS 7)."""
        m = self.material
        out = {"gas_drag_to_weight": advisor.gas_drag(context, m.rho_p * self.solid_fraction, self.g)}
        how = (
            f"relaxation of the depth-averaged momentum, {advisor.DEVELOPMENT_EFOLDS:g} u^2 / "
            "(g cos(theta) I mu'(I)) at the base I"
        )
        est = None
        if estimate is not None and context.get("length") is not None:
            u, I = estimate.diagnostics["depth_averaged_velocity"], float(estimate["I"][0])
            rate = self.g * math.cos(math.radians(self.angle)) * I * float(m.mu_i().dmu_dI(I))
            est = advisor.DEVELOPMENT_EFOLDS * u * u / rate if rate > 0 else 0.0
            how += f", u = {u:.3g} m/s, I = {I:.3g}"
        out["development_length"] = advisor.development_length(context.get("length"), est, how)
        band = None
        if m.yield_stress:
            band = hysteresis_thresholds(m.yield_stress["mu_y"], m.yield_stress["mu"], self.depth, self.z0)
        out["hysteresis_band"] = advisor.hysteresis_band(self.angle, band, m.name)
        return out

    def with_angle(self, angle: float) -> "InclinedChute":
        """The same chute at another angle (degrees)."""
        other = copy.copy(self)
        other.angle = _v.SCENES["InclinedChute"]["angle"].check("angle", angle)
        return other

    def thresholds(self) -> tuple:
        """(theta_stop, theta_start) of the yield-stress model for this depth
        and z0, in degrees (MODELS 7)."""
        return self._need_yield("thresholds").thresholds()

    def _need_yield(self, what: str) -> YieldStressIncline:
        if self._yield is None:
            raise ValueError(f"{what} needs model='yield_stress' (this chute has model={self.model!r})")
        return self._yield

    def transient(self, t_end: float, initial="rest", **options) -> Result:
        """Transient of the yield-stress model from `initial` ("rest": T =
        1e-6 g d; a Result, e.g. a flowing steady state; a T array on the
        cell centres) until `t_end` [s] or until an outcome is decided:
        diagnostics["outcome"] is "stopped", "steady", "accelerating" (the
        velocity grows without bound), "runaway" (T grows without bound,
        as a power of t over the last two decades of time, while the
        velocity levels off: the heating no longer depends on T) or
        "undecided" (still evolving at t_end); diagnostics["runaway"] is
        True for the two without a steady state, and
        diagnostics["temperature_growth"] is d ln T_max/d ln t over the
        last decade. The Result carries the final profiles and the history
        t, surface_velocity, T_max, T_base, flow_rate. Options: outputs,
        relative_tolerance, absolute_tolerance, stop_velocity,
        runaway_velocity, steady_rate."""
        return self._need_yield("transient").transient(self.angle, t_end, initial, **options)

    def solve(self, initial=None) -> Result:
        """Returns a Result with z (faces, base to surface), u, tau, p, phi,
        mu_star, I, shear_rate, and diagnostics surface_velocity,
        depth_averaged_velocity, flow_rate (per unit width [kg/(m s)]),
        slip_velocity (at the base), wall_shear_stress, wall_normal_stress
        (at the base), plug_edge, static (bool), I_min, I_max (above 1,
        beyond the dense flows mu(I) is calibrated on: a CalibrationWarning).

        With model="yield_stress": the steady state reached by Newton (with
        pseudo-transient continuation) from `initial` (a Result, T array or
        uniform T); fields u, tau, p, shear_rate, theta, I; diagnostics
        state ("flowing"/"jammed"), yield_height, heating_height,
        theta_stop, theta_start, T_max, heat fluxes and energy_residual."""
        if _v.SOLVE["InclinedChute"]["initial"].takes(initial) and initial is not None:
            initial = _v.SOLVE["InclinedChute"]["initial"].check("initial", initial)  # a uniform temperature
        if self._yield is not None:
            return self._yield.solve(self.angle, initial)
        if initial is not None:
            raise ValueError("initial applies to model='yield_stress' only")
        m, b = self.material, self.base
        compressible = self.model == "phi_closure"
        t0 = time.perf_counter()
        P = _cpp.fv.InclinedChuteProblem
        problem = _native.problem(
            P,
            depth=self.depth,
            angle=math.radians(self.angle),
            z0=self.z0,
            law=self.law._cpp,
            d=m.d,
            rho_p=m.rho_p,
            phi=self.solid_fraction,
            g=self.g,
            base=_native.kind(P.Base, b.kind, "base"),
            slip_length=b.slip_length,
            wall_law=None if b.law is None else b.law._cpp,
            cells=self.cells,
            grading=self.grading,
            phi_max=m.phi_max if compressible else 0.0,
            phi_min=m.phi_min if compressible else 0.0,
        )
        s = _cpp.fv.solve_inclined_chute(problem)
        elapsed = time.perf_counter() - t0
        sheared = s["shear_rate"] > 0
        # Mass per unit area of the layer: rho_p int phi dz (trapezoid on the faces).
        phi = s["phi"]
        mass = m.rho_p * float(np.sum(0.5 * (phi[1:] + phi[:-1]) * np.diff(s["z"])))
        diag = {
            **wall_diagnostics(s["z"], s["u"], s["shear_rate"][0]),
            "surface_velocity": s["u_surface"],
            "depth_averaged_velocity": s["flow_rate"] / mass,
            "flow_rate": s["flow_rate"],
            "slip_velocity": s["u_base"],
            "wall_shear_stress": float(s["tau"][0]),
            "wall_normal_stress": float(s["p"][0]),
            "plug_edge": s["plug_edge"],
            "static": bool(s["static_bed"]),
            "I_min": float(s["I"][sheared].min()) if sheared.any() else 0.0,
            "I_max": float(s["I"].max()),
            "phi_min": float(phi.min()),
            "phi_max": float(phi.max()),
            "solve_time": elapsed,
        }
        _v.warn_uncalibrated(f"InclinedChute ({self.model})", diag["I_max"])
        fields = {
            "u": s["u"],
            "tau": s["tau"],
            "p": s["p"],
            "phi": phi,
            "mu_star": s["mu_star"],
            "I": s["I"],
            "shear_rate": s["shear_rate"],
        }
        level = "compressible phi closure (mu(I) + linear dilatancy)" if compressible else "incompressible mu(I)"
        return Result(
            fields=fields,
            grid={"z": s["z"]},
            diagnostics=diag,
            meta={
                "scene": self.describe(),
                "model_level": "1D fully developed, " + level,
                "solver_statistics": {"time": elapsed},
            },
        )


__all__ = ["InclinedChute"]
