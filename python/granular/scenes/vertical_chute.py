"""Fully developed gravity flow in a vertical chute: a planar slot or a pipe
(MODELS 2, 3, 7; thesis ch. 2)."""

from __future__ import annotations

import math
import time
from typing import Dict, Optional, Sequence, Tuple, Union

import numpy as np

from granular import _cpp, _native
from granular import _validate as _v
from granular import advisor
from granular import materials as _materials
from granular.batch import BatchResult
from granular.errors import SolverError
from granular.result import Result
from granular.scenes.profiles import shear_band_width
from granular.scenes.walls import WallLike, wall_spec

#: Model levels, cheapest first (from the catalogue, granular._validate.SCENES).
MODELS = tuple(m for m in _v.SCENES["VerticalChute"]["model"].choices if m != "auto")

#: Default viscosity cap of the granular-temperature chute, over the hot
#: limit rho d^2 eta_0: the creep it allows in the core must cool far less
#: than the band heats (a contrast of 1e6 cools a centimetre-wide core by
#: several theta_star), hence much stiffer than the law's own default.
TEMPERATURE_CHUTE_CONTRAST = 1e12


def _material(material) -> "_materials.Material":
    return _v.material(material)


def _imposed(**candidates) -> dict:
    """The one imposed quantity among flow_rate, plug_velocity, pressure
    (those not None); ValueError unless exactly one is given."""
    given = {k: v for k, v in candidates.items() if v is not None}
    if len(given) != 1:
        raise ValueError(f"give exactly one of flow_rate, plug_velocity, pressure (got {sorted(given) or 'none'})")
    return given


class VerticalChute:
    """Fully developed flow down a vertical slot (half-width b) or pipe
    (radius R).

    The momentum balance gives the shear stress, ``tau = rho g y`` (slot) or
    ``rho g r/2`` (pipe), and a pressure p uniform across the section. With a
    Coulomb wall ``p = tau_w / mu_w`` and the flow rate (or plug velocity)
    fixes the slip velocity. With a no-slip, Navier or velocity-dependent
    wall the pressure follows from the imposed flow rate (or plug velocity),
    or is itself imposed (``solve(pressure=...)``, e.g. from a Janssen
    asymptote ``p = rho g D / (4 mu_w)``).

    Parameters
    ----------
    material: a name of :mod:`granular.materials` or a Material (needs d,
        rho_p and the mu(I) constants).
    half_width: b of the slot or R of the pipe [m]: the width 2 b (the
        diameter 2 R) at least 4 grains (a narrower channel is no
        continuum: ValueError).
    geometry: "slot" or "pipe".
    model: "mu_i" (incompressible mu(I); the velocity is the integral of the
        inverted law, exact in the plug) or "phi_closure" (compressible,
        MODELS 2.4 in the Pouliquen form: phi = phi_max - (phi_max - phi_min)
        I(tau/p) from the material's dilatancy constants, and the weight of
        the column from phi; solid_fraction is then unused) or
        "granular_temperature" (MODELS 2.5: Eyring viscosity set by theta,
        theta from its balance with shear heating and frictional cooling;
        needs the material's temperature constants, e.g. "silo_hopper"; the
        fully developed reduction leaves the pressure open: impose it, or
        impose the flow rate and the pressure is solved for)
        or "auto": the level :func:`granular.advise` recommends for the
        operating point given to :meth:`solve`, checked on its own result
        and escalated when its assumptions fail (:func:`granular.advisor.solve_auto`,
        with :attr:`levels`, :meth:`at_level` and :meth:`checks`).
    wall_temperature: granular_temperature model: theta at the wall
        [m^2/s^2] (default 1.0 when model="granular_temperature"; model="auto"
        moves to that level only when it is given) or "insulated": zero heat
        flux, so the balance int gd (tau - mu p) dy = 0 ties the pressure to
        the level of theta (MODELS 2.5). Then solve(flow_rate=...) finds the
        pressure; solve(pressure=...) has no steady state above the largest
        alpha = mu p/tau_wall of the family and two below it, the cold and
        the hot runaway root (granular.scenes.temperature_slot); the
        diagnostics give the family's alpha_max and where it is
        (alpha_max_edge_temperature, alpha_max_flow_rate, alpha_max_pressure)
        and the state's theta_w (edge_temperature).
    temperature_root: "cold" (default) or "hot": the root taken at an
        imposed pressure with an insulated wall.
    regularization: granular_temperature model: the viscosity cap (default
        TEMPERATURE_CHUTE_CONTRAST times the hot limit).
    wall: "coulomb", "no_slip", "navier" or a granular.rheology.WallLaw.
    wall_friction: mu_w of a Coulomb wall (default: the material's wall
        friction, when it has exactly one).
    slip_length_factor: k_lambda of a Navier wall, lambda = k_lambda d.
    solid_fraction: phi, bulk density rho_p phi.
    cells, grading: grid cells across the half-section and their
        clustering towards the wall.
    """

    def __init__(
        self,
        material: Union[str, "_materials.Material"] = "glass_beads",
        half_width: float = 0.02,
        geometry: str = "slot",
        model: str = "mu_i",
        wall: WallLike = "coulomb",
        wall_friction: Optional[float] = None,
        slip_length_factor: float = 1.0,
        solid_fraction: float = 0.6,
        g: float = 9.81,
        cells: int = 400,
        grading: float = 2.0,
        wall_temperature: Union[float, str, None] = None,
        regularization=None,
        temperature_root: str = "cold",
    ):
        # Kept so that the same chute can be built at another model level
        # (model="auto" and at_level).
        self._arguments = dict(
            material=material,
            half_width=half_width,
            geometry=geometry,
            model=model,
            wall=wall,
            wall_friction=wall_friction,
            slip_length_factor=slip_length_factor,
            solid_fraction=solid_fraction,
            g=g,
            cells=cells,
            grading=grading,
            wall_temperature=wall_temperature,
            regularization=regularization,
            temperature_root=temperature_root,
        )
        a = _v.arguments(_v.SCENES["VerticalChute"], self._arguments)
        _v.require_memory_1d("cells", a["cells"], a["cells"])  # before any profile is allocated
        self.temperature_root = temperature_root
        if model == "auto":
            self._init_auto()
            return
        self.material = _material(material)
        self.half_width, self.geometry, self.model = a["half_width"], geometry, model
        self.material._need("d", "rho_p")
        _v.grains(
            "half_width",
            self.half_width,
            self.material.d,
            "the slot's width 2 half_width" if geometry == "slot" else "the pipe's diameter 2 half_width",
            factor=2.0,
        )
        if model == "granular_temperature":
            self._init_temperature(wall, wall_temperature, slip_length_factor, regularization)
            self.solid_fraction, self.g = a["solid_fraction"], a["g"]
            self.cells, self.grading = a["cells"], a["grading"]
            return
        self.law = self.material.mu_i()
        if model == "phi_closure":
            self.material._need("phi_max", "phi_min")
            self.material.phi_closure()  # validates the constants
        if wall == "coulomb" and wall_friction is None and self.material.wall_friction_deg:
            wall_friction = self.material.wall_friction()
        self.wall = wall_spec(wall, self.material.d, wall_friction, slip_length_factor)
        self.solid_fraction, self.g = a["solid_fraction"], a["g"]
        self.cells, self.grading = a["cells"], a["grading"]

    def _init_auto(self) -> None:
        """model="auto": resolved at solve time. The cheapest level this chute
        can be built at validates the arguments and provides the attributes."""
        self.model = "auto"
        errors = []
        for model in MODELS:
            try:
                base = self._with_model(model)
            except ValueError as err:
                errors.append(f"{model}: {err}")
                continue
            self.__dict__.update(base.__dict__)
            self._arguments = dict(base._arguments, model="auto")
            self.model = "auto"
            return
        raise ValueError("model = 'auto': this chute cannot be built at any model level: " + "; ".join(errors))

    def _with_model(self, model: str) -> "VerticalChute":
        """The same chute at another model level (ValueError naming what that
        level lacks)."""
        if model == self.model:
            return self
        other = VerticalChute(**dict(self._arguments, model=model))
        if model == "granular_temperature" and self._arguments["wall_temperature"] is None:
            raise ValueError(
                "model = 'granular_temperature' needs the fixed wall temperature, which this "
                "chute was not given (wall_temperature=... m^2/s^2)"
            )
        return other

    # -- model levels, as granular.advisor uses them (advisor.LeveledScene) --
    #: What granular.advise can be asked for (granular.advisor.OUTPUTS).
    advice_outputs = (
        "velocity",
        "flow_rate",
        "plug_velocity",
        "slip_velocity",
        "shear_band_width",
        "pressure",
        "wall_stress",
        "solid_fraction",
        "creep",
        "granular_temperature",
    )
    #: The context granular.advise takes: the operating point of solve, the
    #: chute's length [m] and a gas pressure gradient [Pa/m].
    advice_context = ("flow_rate", "plug_velocity", "pressure", "length", "gas_pressure_gradient")

    @property
    def levels(self) -> Tuple[str, ...]:
        """The model levels, cheapest first (MODELS; "auto" picks among them)."""
        return MODELS

    def at_level(
        self,
        level: str,
        flow_rate: Optional[float] = None,
        plug_velocity: Optional[float] = None,
        pressure: Optional[float] = None,
    ) -> "VerticalChute":
        """The same chute at model level `level` (one of :attr:`levels`;
        this chute itself at its own level). ValueError naming what that
        level lacks: its material constants, the granular_temperature
        level's fixed wall temperature, or, given the operating point solve
        will take, an imposed pressure (the granular_temperature level is
        chosen only where the pressure is imposed: its fully developed
        reduction leaves it open)."""
        if level not in MODELS:
            raise ValueError(f"level = {level!r} is not one of the chute's model levels {MODELS}")
        other = self._with_model(level)
        given = [k for k, v in (("flow_rate", flow_rate), ("plug_velocity", plug_velocity)) if v is not None]
        if level == "granular_temperature" and given and pressure is None:
            raise ValueError(
                "the granular_temperature chute needs an imposed pressure (the fully developed "
                f"reduction leaves it open), and this operating point gives {given[0]}"
            )
        return other

    def operating_point(self, context: dict) -> dict:
        """The solve arguments among the advisor's `context`: exactly one of
        flow_rate, plug_velocity, pressure (ValueError otherwise)."""
        op = {k: context[k] for k in ("flow_rate", "plug_velocity", "pressure") if k in context}
        if len(op) != 1:
            raise ValueError(
                "advising a VerticalChute needs its operating point, exactly one of flow_rate, "
                f"plug_velocity, pressure (got {sorted(op) or 'none'})"
            )
        return op

    def _result_level(self, result: Result) -> str:
        solved = result.meta.get("scene", {}).get("model")
        if self.model == "auto":
            if solved not in MODELS:
                raise ValueError("checks(result) of a model='auto' chute takes a Result of its solve")
            return solved
        if solved is not None and solved != self.model:
            raise ValueError(
                f"checks(result): the result is of the {solved!r} level, this chute's is {self.model!r} "
                "(at_level gives the chute at that level)"
            )
        return self.model

    def checks(self, result: Result) -> Dict[str, dict]:
        """The checks of this level's assumptions on `result`, a Result of
        its own solve (of a model="auto" chute: the level it was solved at),
        criterion name -> granular.advisor.criterion: the solid-fraction
        variation (levels assuming incompressibility), the dilatancy range
        (when the chute has a phi_closure level and the material a
        dilatancy law), band and plug widths in grains (levels assuming a
        local rheology) and the root of the temperature balance (levels
        assuming the physical root)."""
        level = self._result_level(result)
        made, m, out = advisor.assumptions(level), self.material, {}
        if "incompressible" in made:
            out["solid_fraction_variation"] = advisor.phi_variation(m, result["I"])
        if "phi_closure" in self.levels and m.phi_max is not None:
            out["dilatancy_range"] = advisor.dilatancy_range(m, result["I"])
        if "local" in made:
            diag = result.diagnostics
            band = advisor.nonlocal_width(diag["shear_band_width"] / m.d, "shear band (99 % of the velocity rise)")
            if not np.any(result["shear_rate"] > 0):
                band["reason"] += (
                    f" (no shear at all: the wall stress ratio {diag['wall_shear_stress'] / diag['pressure']:.3g}"
                    f" is below mu_s = {m.mu_s:.3g}, so mu(I) holds the chute static and any "
                    "motion is creep)"
                )
            out["shear_band_width_d"] = band
            out["plug_width_d"] = advisor.nonlocal_width(2.0 * diag["plug_edge"] / m.d, "plug (full width)")
        if "physical_root" in made:
            out["temperature_root"] = advisor.temperature_root(result.diagnostics["state"])
        return out

    def context_checks(self, context: dict, estimate: Optional[Result]) -> Dict[str, dict]:
        """The advisor's criteria from `context`: gas drag against the bed
        weight and the length against the development length, estimated as
        DEVELOPMENT_EFOLDS Janssen lengths b / (K mu_w) (pipe: R / (2 K
        mu_w)) with mu_w = tau_w / p of the `estimate` Result."""
        out = {"gas_drag_to_weight": advisor.gas_drag(context, self.material.rho_p * self.solid_fraction, self.g)}
        how = (
            f"Janssen saturation of the wall stress, {advisor.DEVELOPMENT_EFOLDS:g} lambda with lambda = "
            + ("b" if self.geometry == "slot" else "R/2")
            + f" / (K mu_w), K = {advisor.JANSSEN_K:g}"
        )
        est = None
        if estimate is not None and context.get("length") is not None:
            diag = estimate.diagnostics
            mu_w = diag["wall_shear_stress"] / diag["wall_normal_stress"]
            lam = self.half_width / (1.0 if self.geometry == "slot" else 2.0) / (advisor.JANSSEN_K * mu_w)
            est = advisor.DEVELOPMENT_EFOLDS * lam
            how += f", mu_w = tau_w/p = {mu_w:.3g}"
        out["development_length"] = advisor.development_length(context.get("length"), est, how)
        return out

    def _init_temperature(self, wall, wall_temperature, slip_length_factor, regularization):
        from granular.rheology import Regularization

        m = self.material
        if wall_temperature is None:
            wall_temperature = 1.0
        if not m.temperature:
            raise ValueError(
                f"model = 'granular_temperature' needs the material's temperature constants; "
                f"{m.name!r} has none (try 'silo_hopper')"
            )
        if regularization is None:
            hot = m.temperature["rho"] * m.d**2 * m.temperature["eta_0"]
            regularization = Regularization(eta_max=TEMPERATURE_CHUTE_CONTRAST * hot)
        self.eyring = m.eyring(regularization)
        if wall not in ("no_slip", "navier"):
            raise ValueError(f"wall = {wall!r}: the granular_temperature model takes 'no_slip' or 'navier'")
        self.wall = wall_spec(wall, m.d, None, slip_length_factor)
        if wall_temperature == "insulated":
            # Zero heat flux: the integrated balance int Q = 0 ties the
            # pressure to the level of theta (MODELS 2.5); see
            # granular.scenes.temperature_slot.
            self.wall_temperature = "insulated"
        elif isinstance(wall_temperature, (int, float)) and wall_temperature > 0 and math.isfinite(wall_temperature):
            self.wall_temperature = float(wall_temperature)
        else:
            raise ValueError(
                f"wall_temperature = {wall_temperature!r} is outside its valid range: (0, inf) m^2/s^2 or 'insulated'"
            )

    def describe(self) -> dict:
        if self.model == "granular_temperature":
            return {
                "scene": "VerticalChute",
                "geometry": self.geometry,
                "half_width": self.half_width,
                "model": self.model,
                "material": self.material.as_dict(),
                "wall": self.wall.as_dict(),
                "wall_temperature": self.wall_temperature,
                "temperature_root": self.temperature_root,
                "eyring": self.eyring.as_dict(),
                "g": self.g,
                "cells": self.cells,
                "grading": self.grading,
            }
        return {
            "scene": "VerticalChute",
            "geometry": self.geometry,
            "half_width": self.half_width,
            "model": self.model,
            "material": self.material.as_dict(),
            "wall": self.wall.as_dict(),
            "solid_fraction": self.solid_fraction,
            "g": self.g,
            "cells": self.cells,
            "grading": self.grading,
        }

    def solve(
        self, flow_rate: Optional[float] = None, plug_velocity: Optional[float] = None, pressure: Optional[float] = None
    ) -> Result:
        """Solve at an imposed mass flow rate (per unit depth [kg/(m s)] for
        the slot, [kg/s] for the pipe), plug (centre-line) velocity [m/s] or
        pressure [Pa]: exactly one of them.

        Returns a Result with y (faces, centre to wall), u, tau, p, phi,
        mu_star, I, shear_rate, and diagnostics shear_band_width (level
        0.99), shear_band_width_95, slip_velocity, slip_length, flow_rate,
        plug_velocity, shear_flow_rate (carried by the shear alone: the
        smallest flow rate a Coulomb wall admits), wall_shear_stress,
        wall_normal_stress, pressure, plug_edge, I_min/I_max (over the
        sheared part), evaluations. I_max above 1, beyond the dense flows
        mu(I) is calibrated on, gives a CalibrationWarning.
        """
        given = _imposed(flow_rate=flow_rate, plug_velocity=plug_velocity, pressure=pressure)
        ((constraint, value),) = _v.arguments(_v.SOLVE["VerticalChute"], given).items()
        if self.model == "auto":
            return advisor.solve_auto(self, **{constraint: value})
        if self.model == "granular_temperature":
            return self._solve_temperature(constraint, value)
        t0 = time.perf_counter()
        problem = self._native_problem()
        imposed = _native.kind(_cpp.fv.ChuteConstraint, constraint, "constraint")
        s = _cpp.fv.solve_vertical_chute(problem, imposed, float(value))
        elapsed = time.perf_counter() - t0
        y, u = s["y"], s["u"]
        dist = self.half_width - y[::-1]
        sheared = s["shear_rate"] > 0
        diag = {
            "shear_band_width": shear_band_width(dist, u[::-1], 0.99),
            "shear_band_width_95": shear_band_width(dist, u[::-1], 0.95),
            "slip_velocity": s["u_wall"],
            "slip_length": s["u_wall"] / s["wall_shear_rate"] if s["wall_shear_rate"] > 0 else math.inf,
            "flow_rate": s["flow_rate"],
            "plug_velocity": s["u_plug"],
            "shear_flow_rate": s["shear_flow_rate"],
            "wall_shear_stress": float(s["tau"][-1]),
            "wall_normal_stress": s["p"],
            "pressure": s["p"],
            "plug_edge": s["plug_edge"],
            "I_min": float(s["I"][sheared].min()) if sheared.any() else 0.0,
            "I_max": float(s["I"].max()),
            "evaluations": s["evaluations"],
            "solve_time": elapsed,
        }
        _v.warn_uncalibrated(f"VerticalChute ({self.geometry}, {self.model})", diag["I_max"])
        n = y.size
        fields = {
            "u": u,
            "tau": s["tau"],
            "p": np.full(n, s["p"]),
            "phi": s["phi"],
            "mu_star": s["mu_star"],
            "I": s["I"],
            "shear_rate": s["shear_rate"],
        }
        return Result(
            fields=fields,
            grid={"y": y},
            diagnostics=diag,
            meta={
                "scene": self.describe(),
                "parameters": {constraint: float(value)},
                "model_level": "1D fully developed, "
                + (
                    "incompressible mu(I)"
                    if self.model == "mu_i"
                    else "compressible phi closure (mu(I) + linear dilatancy)"
                ),
                "regularization": None,
                "solver_statistics": {"evaluations": s["evaluations"], "time": elapsed},
            },
        )

    def _native_problem(self):
        """The native problem of the mu(I) and phi-closure levels."""
        m, w = self.material, self.wall
        return _native.vertical_chute_problem(
            geometry=self.geometry,
            model=self.model,
            wall=w.kind,
            law=self.law,
            wall_law=w.law,
            half_width=self.half_width,
            d=m.d,
            rho_p=m.rho_p,
            phi=self.solid_fraction,
            phi_max=m.phi_max or 0.0,
            phi_min=m.phi_min or 0.0,
            g=self.g,
            mu_w=w.mu_w,
            slip_length=w.slip_length,
            cells=self.cells,
            grading=self.grading,
        )

    def solve_many(
        self,
        flow_rate: Optional[Sequence[float]] = None,
        plug_velocity: Optional[Sequence[float]] = None,
        pressure: Optional[Sequence[float]] = None,
    ) -> BatchResult:
        """:meth:`solve` at every value of one imposed quantity (exactly one
        of flow_rate, plug_velocity, pressure: a sequence of values, each in
        the range solve takes), as a :class:`granular.batch.BatchResult`:
        the profiles of solve's Result stacked (one row per solved case)
        and its scalar diagnostics as arrays; a value that cannot be solved
        (below the flow the wall admits, no state within the closure) is
        recorded in ``failed`` with its error instead. The mu(I) and
        phi-closure levels run in one native loop; the other levels solve
        case by case."""
        given = _imposed(flow_rate=flow_rate, plug_velocity=plug_velocity, pressure=pressure)
        ((constraint, values),) = given.items()
        arr = np.atleast_1d(np.asarray(values, dtype=float))
        if arr.ndim != 1 or arr.size == 0:
            raise ValueError(f"{constraint} must be a non-empty sequence of numbers, got shape {arr.shape}")
        for v in arr:
            _v.arguments(_v.SOLVE["VerticalChute"], {constraint: float(v)})
        if self.model not in ("mu_i", "phi_closure"):
            return self._solve_many_by_case(constraint, arr)
        t0 = time.perf_counter()
        imposed = _native.kind(_cpp.fv.ChuteConstraint, constraint, "constraint")
        s = _cpp.fv.solve_vertical_chute_many(self._native_problem(), imposed, arr)
        elapsed = time.perf_counter() - t0
        ok = np.asarray(s["ok"], dtype=bool)
        y = np.asarray(s["y"])
        u, I, gd = s["u"], s["I"], s["shear_rate"]
        dist = self.half_width - y[::-1]
        n = int(ok.sum())
        sheared = gd > 0
        wall_rate = s["wall_shear_rate"]
        with np.errstate(divide="ignore", invalid="ignore"):
            slip_length = np.where(wall_rate > 0, s["u_wall"] / np.where(wall_rate > 0, wall_rate, 1.0), np.inf)
        diagnostics = {
            "shear_band_width": np.array([shear_band_width(dist, u[k, ::-1], 0.99) for k in range(n)]),
            "shear_band_width_95": np.array([shear_band_width(dist, u[k, ::-1], 0.95) for k in range(n)]),
            "slip_velocity": s["u_wall"],
            "slip_length": slip_length,
            "flow_rate": s["flow_rate"],
            "plug_velocity": s["u_plug"],
            "shear_flow_rate": s["shear_flow_rate"],
            "wall_shear_stress": s["tau"][:, -1] if n else np.zeros(0),
            "wall_normal_stress": s["p"],
            "pressure": s["p"],
            "plug_edge": s["plug_edge"],
            "I_min": np.where(sheared.any(axis=1), np.where(sheared, I, np.inf).min(axis=1), 0.0) if n else np.zeros(0),
            "I_max": I.max(axis=1) if n else np.zeros(0),
            "evaluations": s["evaluations"],
        }
        if n:
            _v.warn_uncalibrated(f"VerticalChute ({self.geometry}, {self.model})", float(diagnostics["I_max"].max()))
        fields = {
            "u": u,
            "tau": s["tau"],
            "p": np.repeat(s["p"][:, None], y.size, axis=1),
            "phi": s["phi"],
            "mu_star": s["mu_star"],
            "I": I,
            "shear_rate": gd,
        }
        return BatchResult(
            parameter=constraint,
            values=arr[ok],
            grid={"y": y},
            fields=fields,
            diagnostics=diagnostics,
            failed={float(v): e for v, e, good in zip(arr, s["errors"], ok) if not good},
            meta={"scene": self.describe(), "solver_statistics": {"time": elapsed, "cases": int(arr.size)}},
        )

    def _solve_many_by_case(self, constraint: str, values: np.ndarray) -> BatchResult:
        """solve_many one case at a time (levels without a native batch)."""
        results, solved, failed = [], [], {}
        t0 = time.perf_counter()
        for v in values:
            try:
                results.append(self.solve(**{constraint: float(v)}))
                solved.append(float(v))
            except (ValueError, SolverError) as err:
                failed[float(v)] = f"{type(err).__name__}: {err}"
        if not results:
            return BatchResult(constraint, np.zeros(0), {}, {}, {}, failed, {"scene": self.describe()})
        scalar = [
            k for k, v in results[0].diagnostics.items() if isinstance(v, (int, float)) and not isinstance(v, bool)
        ]
        return BatchResult(
            parameter=constraint,
            values=np.array(solved),
            grid={"y": np.asarray(results[0]["y"])},
            fields={k: np.stack([r[k] for r in results]) for k in results[0].fields},
            diagnostics={k: np.array([r.diagnostics[k] for r in results], dtype=float) for k in scalar},
            failed=failed,
            meta={
                "scene": self.describe(),
                "solver_statistics": {"time": time.perf_counter() - t0, "cases": int(values.size)},
            },
        )

    def _solve_temperature(self, constraint: str, value: float) -> Result:
        from granular.scenes import temperature_slot

        if constraint == "plug_velocity":
            raise ValueError("the granular_temperature model takes an imposed flow_rate or pressure, not plug_velocity")
        insulated = self.wall_temperature == "insulated"
        t0 = time.perf_counter()
        if insulated:
            s = temperature_slot.solve_insulated(self, **{constraint: value}, root=self.temperature_root)
        elif constraint == "flow_rate":
            s = temperature_slot.solve_fixed_flow_rate(self, value)
        else:
            s = _cpp.fv.solve_temperature_chute(
                _native.temperature_chute_problem(self, value, max_continuation_steps=400)
            )
        elapsed = time.perf_counter() - t0
        pressure = float(s["pressure"])
        y, u = s["y"], s["u"]
        dist = self.half_width - y[::-1]
        theta = s["theta"]
        theta_ref = theta[-1]
        diag = {
            "shear_band_width": shear_band_width(dist, u[::-1], 0.99),
            "shear_band_width_95": shear_band_width(dist, u[::-1], 0.95),
            "slip_velocity": s["u_wall"],
            "slip_length": self.wall.slip_length,
            "flow_rate": s["flow_rate"],
            "plug_velocity": float(u[0]),
            "wall_shear_stress": float(s["tau"][-1]),
            "wall_normal_stress": pressure,
            "pressure": pressure,
            "wall_heat_flux": s["wall_heat_flux"],
            "source_integral": s["source_integral"],
            "energy_residual": s["energy_residual"],
            "theta_max_over_wall": float(theta.max() / theta_ref),
            # With a fixed wall temperature the physical (cold) root keeps the
            # section near or below the wall value; a section far hotter than
            # its wall is the runaway root MODELS 2.5 warns of. With an
            # insulated wall the family says which root it is.
            "state": (
                ("hot_runaway" if s["root"] == "hot" else "cold")
                if insulated
                else "hot_runaway"
                if theta.max() > 10.0 * theta_ref
                else "cold"
            ),
            "alpha": temperature_slot.alpha_of(self, pressure),
            "theta_contrast": float(theta.max() / theta.min()),
            "newton_iterations": s["newton_iterations"],
            "continuation_steps": s["continuation_steps"],
            "solve_time": elapsed,
        }
        if insulated:  # the family: alpha_max and where it is (theta_w, flow rate, pressure)
            diag.update(s["family"], edge_temperature=float(s["edge_temperature"]))
        rho = self.eyring.rho
        I = s["shear_rate"] * self.material.d / np.sqrt(pressure / rho)
        sheared = s["shear_rate"] > 0
        diag.update(I_min=float(I[sheared].min()) if sheared.any() else 0.0, I_max=float(I.max()))
        fields = {
            "u": u,
            "tau": s["tau"],
            "p": np.full(y.size, pressure),
            "theta": theta,
            "viscosity": s["viscosity"],
            "shear_rate": s["shear_rate"],
            "I": I,
            "mu_star": s["tau"] / pressure,
        }
        return Result(
            fields=fields,
            grid={"y": y},
            diagnostics=diag,
            meta={
                "scene": self.describe(),
                "parameters": {constraint: value},
                "model_level": "1D fully developed, granular temperature (Eyring)",
                "regularization": self.eyring.regularization.as_dict(),
                "solver_statistics": {
                    "newton_iterations": s["newton_iterations"],
                    "continuation_steps": s["continuation_steps"],
                    "time": elapsed,
                },
            },
        )


__all__ = ["VerticalChute"]
