"""Fully developed moving bed with countercurrent gas (MODELS 5; thesis ch. 5).

Solids descend under gravity in a slot or pipe; gas rises through them by
Ergun's law with the pressure gradient uniform across the section. The gas
carries part of the weight (the solids feel rho_s phi g - DP/L), and the
local porosity, which dilatancy opens in the wall shear band, sets the local
gas flux: the gas bypasses along the walls.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Optional, Union

import numpy as np

from granular import _cpp, _native
from granular import _validate as _v
from granular import materials as _materials
from granular.advisor import NONLOCAL_WIDTH_D
from granular.errors import CalibrationWarning, ClosureLimitError, NegativeSlipError, SolverError
from granular.result import Result
from granular.scenes.profiles import shear_band_width
from granular.rheology import ConstantWallFriction, ErgunLaw, WallLaw

#: The wall law of thesis Table 5.1 is mu_w = 3 (v'/(c_w + v'))^5 with
#: c_w = 1 as printed; it has no friction at rest, and the wall holds the
#: bed's mu_0 = 1 only at v' ~ 4, a slip of metres per second: no slow bed
#: exists with it (the solids flow rate has a minimum far above Fr_s ~ 1).
#: The default is a constant wall friction just above mu_0 instead, which
#: makes a dilated wall shear band; pass a WallLaw (e.g.
#: SaturatingWallFriction(3.0, 1.0, 5.0), the printed one) to use a law.
DEFAULT_WALL_FRICTION = 1.05

#: The loosest packing the linear dilatancy is trusted to (porosity 0.7):
#: the printed law eps = eps_min + a I would reach eps = 1 at I = 0.128.
LOOSEST_SOLID_FRACTION = 0.3


def _trapezoid(f: np.ndarray, x: np.ndarray, weight: np.ndarray) -> float:
    g = f * weight
    return float(np.sum(0.5 * (g[1:] + g[:-1]) * np.diff(x)))


def bypass_fraction(q: np.ndarray, y: np.ndarray, weight: np.ndarray) -> float:
    """The share of the gas flowing in the net direction that passes in
    excess of a uniform distribution: int max(s (q - q_mean), 0) dA over
    int max(s q, 0) dA, s the sign of the net flux, q the gas flux on the
    faces y, dA = weight dy. While the gas flows the net way everywhere it is
    (1/2) <|w - 1|> (w = q / q_mean); where part of the gas reverses (near
    the gas flow reversal at the centre) it stays in [0, 1], where the mean
    deviation would exceed 1. 1 for a circulation without net flux."""
    total = _trapezoid(q, y, weight)
    if total == 0.0:
        return 1.0 if np.any(q != 0.0) else 0.0
    s = 1.0 if total > 0.0 else -1.0
    area = _trapezoid(np.ones_like(q), y, weight)
    excess = _trapezoid(np.maximum(s * (q - total / area), 0.0), y, weight)
    carried = _trapezoid(np.maximum(s * q, 0.0), y, weight)
    return float(min(max(excess / carried, 0.0), 1.0))


class MovingBed:
    """A moving bed: solids at a mean Froude number, gas at a pressure
    gradient (or a gas flow rate), below fluidisation.

    Solids: linear mu(I) ``mu = mu_0 + b_mu I`` (thesis T5.13; or Jop's
    mu(I) with ``law="jop"``) and dilatancy ``eps = eps_min + a I`` (the
    material's ``phi_max = 1 - eps_min`` and ``dilatancy_slope = a``), down
    to LOOSEST_SOLID_FRACTION; the stress from ``d tau/dx = rho_s phi g -
    DP/L`` (x from the centre); at the wall a friction law mu_w(v') with
    ``v' = v_slip / sqrt(p/rho_s)``, or a constant wall friction (default
    DEFAULT_WALL_FRICTION: see there why not the printed law); the
    pressure p, uniform, follows from the wall condition and the slip
    velocity from the solids flow rate.

    Gas: the superficial velocity relative to the solids U(x) =
    eps (w_g + w_s) from Ergun's law at the local porosity, w_g up and w_s
    down positive; lab-frame superficial gas flux q(x) = U - eps w_s.

    Parameters
    ----------
    material: name or Material (d, rho_p, mu_0/b_mu or Jop's constants,
        phi_max, dilatancy_slope).
    half_width: b of the slot or R of the pipe [m] (default 100 d; the
        width 2 b at least 4 grains).
    geometry: "slot" or "pipe".
    wall: a granular.rheology.WallLaw or a constant wall friction (float).
    gas: a granular.rheology.ErgunLaw (default rho_g 1 kg/m^3, eta_g 1e-5
        Pa s, the material's d: thesis Table 5.1).
    law: "linear" (default) or "jop".
    cells, grading: the grid, graded towards the wall.
    """

    def __init__(
        self,
        material: Union[str, "_materials.Material"] = "moving_bed",
        half_width: Optional[float] = None,
        geometry: str = "slot",
        wall: Union[WallLaw, float, None] = None,
        gas: Optional[ErgunLaw] = None,
        law: str = "linear",
        cells: int = 400,
        grading: float = 2.0,
        g: float = 9.81,
    ):
        a = _v.arguments(
            _v.SCENES["MovingBed"],
            dict(
                material=material,
                half_width=half_width,
                geometry=geometry,
                wall=wall,
                gas=gas,
                law=law,
                cells=cells,
                grading=grading,
                g=g,
            ),
        )
        _v.require_memory_1d("cells", a["cells"], a["cells"])  # before any profile is allocated
        m = _v.material(material)
        m._need("d", "rho_p", "phi_max", "dilatancy_slope")
        self.material, self.geometry, self.law_name = m, geometry, law
        self.law = m.linear_mu_i() if law == "linear" else m.mu_i()
        self.half_width = 100 * m.d if a["half_width"] is None else a["half_width"]
        _v.grains(
            "half_width",
            self.half_width,
            m.d,
            "the slot's width 2 half_width" if geometry == "slot" else "the pipe's diameter 2 half_width",
            factor=2.0,
        )
        if not m.phi_max > LOOSEST_SOLID_FRACTION:
            raise ValueError(
                f"phi_max = {m.phi_max:g} (eps_min = {1 - m.phi_max:g}) is outside its valid range "
                f"({LOOSEST_SOLID_FRACTION}, 1): the moving bed's dilatancy is trusted down to a solid "
                f"fraction of {LOOSEST_SOLID_FRACTION}"
            )
        if wall is None:
            wall = DEFAULT_WALL_FRICTION
        if isinstance(wall, ConstantWallFriction):
            # A constant friction leaves the slip to the flow rate: the
            # Coulomb path, not the wall-law one (which sets the slip from
            # mu_w(v')).
            wall = float(wall._params["mu_w"])
        if isinstance(wall, (int, float)):
            self.wall_kind, self.mu_w, self.wall_law = "coulomb", _v.WALL_FRICTION.check("wall", wall), None
        elif isinstance(wall, WallLaw):
            self.wall_kind, self.mu_w, self.wall_law = "law", 0.0, wall
        else:
            raise ValueError(f"wall must be a granular.rheology.WallLaw or a wall friction, got {type(wall).__name__}")
        self.gas = gas if gas is not None else ErgunLaw(eta_g=1e-5, rho_g=1.0, d=m.d)
        if not isinstance(self.gas, ErgunLaw):
            raise ValueError(f"gas must be a granular.rheology.ErgunLaw, got {type(self.gas).__name__}")
        self.cells, self.grading, self.g = a["cells"], a["grading"], a["g"]

    def describe(self) -> dict:
        return {
            "scene": "MovingBed",
            "geometry": self.geometry,
            "half_width": self.half_width,
            "material": self.material.as_dict(),
            "law": self.law_name,
            "wall": self.wall_law.as_dict() if self.wall_law is not None else {"mu_w": self.mu_w},
            "gas": self.gas.as_dict(),
            "cells": self.cells,
            "grading": self.grading,
            "g": self.g,
        }

    # -- pieces ---------------------------------------------------------------
    def _area_weight(self, y: np.ndarray) -> np.ndarray:
        return 2.0 * np.ones_like(y) if self.geometry == "slot" else 2.0 * math.pi * y

    def loosest_solid_fraction(self, G: float) -> float:
        """The loosest packing the solids solver admits at DP/L = G: the
        dilatancy's trust limit, or the packing the gas just carries if that
        is denser (a looser one would be fluidised)."""
        return max(LOOSEST_SOLID_FRACTION, G / (self.material.rho_p * self.g) * (1.0 + 1e-9))

    def _solids(self, flow_rate: float, G: float) -> dict:
        m = self.material
        if not self.loosest_solid_fraction(G) < m.phi_max:
            raise SolverError(
                f"moving bed: the gas fluidises the bed: DP/L = {G:.6g} Pa/m reaches the weight of "
                f"the densest packing, rho_s phi_max g = {m.rho_p * m.phi_max * self.g:.6g} Pa/m"
            )
        loosest = self.loosest_solid_fraction(G)
        try:
            problem = _native.vertical_chute_problem(
                geometry=self.geometry,
                model="phi_closure",
                wall=self.wall_kind,
                law=self.law,
                wall_law=self.wall_law,
                half_width=self.half_width,
                d=m.d,
                rho_p=m.rho_p,
                phi_max=m.phi_max,
                phi_min=loosest,
                g=self.g,
                mu_w=self.mu_w,
                cells=self.cells,
                grading=self.grading,
                dilatancy_slope=float(m.dilatancy_slope),
                gas_pressure_gradient=float(G),
            )
            return _cpp.fv.solve_vertical_chute(problem, _cpp.fv.ChuteConstraint.flow_rate, float(flow_rate))
        except ClosureLimitError as err:
            # Past the packing the gas carries, the wall layer is fluidised.
            if loosest > LOOSEST_SOLID_FRACTION:
                raise ClosureLimitError(
                    f"moving bed: the gas fluidises the wall layer: the wall friction needs a wall "
                    f"layer looser than phi = {loosest:.4g}, whose weight DP/L = {G:.6g} Pa/m carries "
                    f"({err})"
                ) from None
            raise

    def _solids_at_froude(self, froude: float, G: float) -> dict:
        """The solids flow rate whose mass-weighted mean velocity is
        Fr sqrt(g d), by fixed-point iteration on the mean solid fraction."""
        m = self.material
        w_mean = froude * math.sqrt(self.g * m.d)
        y = None
        phi_area = m.phi_max * (2 * self.half_width if self.geometry == "slot" else math.pi * self.half_width**2)
        for _ in range(50):
            try:
                s = self._solids(m.rho_p * w_mean * phi_area, G)
            except NegativeSlipError as err:
                raise NegativeSlipError(
                    f"froude = {froude:g} is below the smallest solids Froude number this wall "
                    f"admits at DP/L = {G:.6g} Pa/m: {err}"
                ) from None
            y = s["y"]
            new = _trapezoid(s["phi"], y, self._area_weight(y))
            if abs(new / phi_area - 1.0) < 1e-12:
                return s
            if self.wall_kind == "coulomb" and s["u_wall"] > 0.0:
                # At a Coulomb wall the profile does not depend on the flow
                # rate (p = tau_w / mu_w): the flow rate is linear in the slip,
                # so the section at the settled rate is this one shifted.
                per_slip = (s["flow_rate"] - s["shear_flow_rate"]) / s["u_wall"]
                shift = m.rho_p * w_mean * (new - phi_area) / per_slip
                if s["u_wall"] + shift < 0.0:
                    raise NegativeSlipError(
                        f"froude = {froude:g} is below the smallest solids Froude number this wall "
                        f"admits at DP/L = {G:.6g} Pa/m: it would need a negative slip velocity "
                        f"(the shear zone alone carries {s['shear_flow_rate']:.6g}, more than the "
                        "flow rate)"
                    )
                s = dict(s, u=s["u"] + shift, u_wall=s["u_wall"] + shift, flow_rate=s["flow_rate"] + shift * per_slip)
                if "u_plug" in s:
                    s["u_plug"] = s["u_plug"] + shift
                return s
            phi_area = new
        raise SolverError(f"moving bed: the solids flow rate for Fr_s = {froude} did not settle in 50 iterations")

    def _gas(self, s: dict, G: float) -> dict:
        eps = 1.0 - s["phi"]
        U = self.gas.superficial_velocity(G, eps)  # relative to the solids
        w_s = s["u"]  # downward positive
        q = U - eps * w_s  # lab-frame superficial gas flux, upward positive
        y = s["y"]
        A = self._area_weight(y)
        area = _trapezoid(np.ones_like(y), y, A)
        flow = _trapezoid(q, y, A)
        return {"eps": eps, "U": U, "q": q, "w_g": U / eps - w_s, "flow": flow, "area": area}

    # -- solve ----------------------------------------------------------------
    def solve(
        self,
        froude: Optional[float] = None,
        solids_flow_rate: Optional[float] = None,
        pressure_gradient: Optional[float] = None,
        gas_flow_rate: Optional[float] = None,
    ) -> Result:
        """Solve at a solids Froude number ``Fr_s = w_s_mean / sqrt(g d)``
        (mass-weighted mean velocity) or a solids mass flow rate [kg/(m s)
        slot, kg/s pipe], and at a gas pressure gradient DP/L [Pa/m] or a
        gas flow rate (lab-frame volume flux [m^2/s] slot, [m^3/s] pipe).

        Returns a Result with x (faces, centre to wall), porosity, solids_velocity,
        gas_interstitial_velocity, gas_superficial_velocity (lab frame),
        gas_relative_superficial_velocity (U, relative to the solids),
        normalised_gas_flux w(y), I, tau, phi; diagnostics bypass_fraction
        (the share of the gas flowing in the net direction that passes in
        excess of a uniform distribution, in [0, 1]: ``(1/2) <|w - 1|>``
        while the gas rises everywhere; see :func:`bypass_fraction`),
        residence_time_ratio (wall over centre,
        L/w_g), slip_velocity, effective_gravity (g - DP/(rho_s phi_mean
        L)), Re_p_min/max, ergun_regime, pressure_gradient, gas_flow_rate,
        solids_flow_rate, froude, shear_band_width (wall to 99 % of the
        centre velocity; _95 likewise), porosity_centre, porosity_wall,
        porosity_band_mean (area mean over the band), fluidisation_margin (smallest
        (rho_s - rho_g)(1 - eps) g / (DP/L) over the section: < 1 would
        fluidise), gas_reverses_at_centre (the gas no longer rises at
        the centre), shear_band_width_d (the band in grain diameters) and
        local_rheology_valid (False, with a CalibrationWarning, for a band
        narrower than granular.advisor.NONLOCAL_WIDTH_D grains)."""
        if (froude is None) == (solids_flow_rate is None):
            raise ValueError("give exactly one of froude, solids_flow_rate")
        if (pressure_gradient is None) == (gas_flow_rate is None):
            raise ValueError("give exactly one of pressure_gradient, gas_flow_rate")
        a = _v.arguments(
            _v.SOLVE["MovingBed"],
            dict(
                froude=froude,
                solids_flow_rate=solids_flow_rate,
                pressure_gradient=pressure_gradient,
                gas_flow_rate=gas_flow_rate,
            ),
        )
        froude, solids_flow_rate = a["froude"], a["solids_flow_rate"]
        pressure_gradient, gas_flow_rate = a["pressure_gradient"], a["gas_flow_rate"]
        t0 = time.perf_counter()

        def solids(G):
            return self._solids_at_froude(froude, G) if froude is not None else self._solids(solids_flow_rate, G)

        if pressure_gradient is not None:
            G = float(pressure_gradient)
        else:
            G = self._gradient_for(gas_flow_rate, solids)
        s = solids(G)
        gas = self._gas(s, G)
        elapsed = time.perf_counter() - t0
        return self._result(s, gas, G, froude, elapsed)

    def _gradient_for(self, target: float, solids) -> float:
        """DP/L carrying the gas flow rate `target`: Brent's method
        (scipy.optimize.brentq) in DP/L up to the fluidisation of the
        loosest packing (the flux grows with DP/L), to a bracket of 1e-13
        of DP/L."""
        from scipy import optimize  # here, not at module level: scipy takes ~1 s to import

        m = self.material
        hi = m.rho_p * m.phi_max * self.g * (1 - 1e-9)
        lo = 0.0
        flows: dict = {}  # each DP/L solved once (brentq asks again for the bracket's ends)

        def flow(G):
            if G not in flows:
                flows[G] = self._gas(solids(G), G)["flow"]
            return flows[G]

        if flow(lo) >= target:
            raise SolverError(
                f"gas_flow_rate = {target:.6g} is reached without any pressure gradient "
                "(the descending solids drag less gas down than that): no upward driving needed"
            )
        # The top of the range may fluidise first: shrink it until it solves.
        for _ in range(60):
            try:
                f_hi = flow(hi)
                break
            except SolverError:
                hi *= 0.9
        else:
            raise SolverError("moving bed: no solvable pressure gradient below fluidisation")
        if f_hi < target:
            raise SolverError(
                f"gas_flow_rate = {target:.6g} needs more than the largest pressure gradient below "
                f"fluidisation ({hi:.6g} Pa/m carries {f_hi:.6g})"
            )
        if f_hi == target:
            return hi
        # Bracket width below xtol + rtol |G|: 1e-13 of DP/L, xtol only keeps
        # it positive.
        try:
            return float(optimize.brentq(lambda G: flow(G) - target, lo, hi, xtol=1e-300, rtol=1e-13, maxiter=200))
        except RuntimeError as err:
            raise SolverError(
                f"moving bed: the pressure gradient for gas_flow_rate = {target:.6g} did not "
                f"converge in 200 iterations: {err}"
            ) from None

    def _result(self, s: dict, gas: dict, G: float, froude: Optional[float], elapsed: float) -> Result:
        m, y = self.material, s["y"]
        A = self._area_weight(y)
        eps, q = gas["eps"], gas["q"]
        w = q / (gas["flow"] / gas["area"])
        bypass = bypass_fraction(q, y, A)
        phi_mean = _trapezoid(s["phi"], y, A) / gas["area"]
        with np.errstate(over="ignore"):  # a negligible gradient: a margin beyond the float range, inf
            margin = float(np.min((m.rho_p - self.gas.rho_g) * (1 - eps) * self.g) / G) if G > 0 else math.inf
        if margin <= 1.0:
            k = int(np.argmin((1 - eps)))
            raise SolverError(
                f"moving bed: the gas fluidises the bed at y = {y[k]:.4g} m (porosity {eps[k]:.4g}): "
                f"DP/L = {G:.6g} Pa/m reaches (rho_s - rho_g)(1 - eps) g there"
            )
        Re = self.gas.reynolds(gas["U"])
        ratios = np.asarray(self.gas.inertial_ratio(gas["U"], eps))
        regime = "viscous" if ratios.max() < 0.1 else "inertial" if ratios.min() > 10 else "mixed"
        w_mean_solids = s["flow_rate"] / (m.rho_p * phi_mean * gas["area"])
        w_g = gas["w_g"]
        # The band: from the wall to where the solids velocity reaches 99 %
        # of its centre value (0 for a plug sliding as a whole).
        dist = (y[-1] - y)[::-1]
        band = shear_band_width(dist, s["u"][::-1], 0.99)
        in_band = (y[-1] - y) <= band
        eps_band = (
            float(_trapezoid(np.where(in_band, eps, 0.0), y, A) / max(_trapezoid(in_band * 1.0, y, A), 1e-300))
            if band > 0
            else float(eps[-1])
        )
        diag = {
            "shear_band_width": band,
            "shear_band_width_95": shear_band_width(dist, s["u"][::-1], 0.95),
            "porosity_band_mean": eps_band,
            "bypass_fraction": float(bypass),
            "residence_time_ratio": float(w_g[0] / w_g[-1]) if w_g[-1] > 0 and w_g[0] > 0 else math.inf,
            "slip_velocity": s["u_wall"],
            "pressure": s["p"],
            "pressure_gradient": G,
            "effective_gravity": self.g - G / (m.rho_p * phi_mean),
            "Re_p_min": float(Re.min()),
            "Re_p_max": float(Re.max()),
            "ergun_regime": regime,
            "gas_flow_rate": gas["flow"],
            "solids_flow_rate": s["flow_rate"],
            "froude": w_mean_solids / math.sqrt(self.g * m.d),
            "porosity_centre": float(eps[0]),
            "porosity_wall": float(eps[-1]),
            "fluidisation_margin": margin,
            "gas_reverses_at_centre": bool(w_g[0] <= 0.0),
            "solve_time": elapsed,
        }
        # A band of a few grains is shaped by non-local effects a local
        # rheology cannot represent: said in the diagnostics, and warned
        # (one text, so that a map warns once, not at every point).
        diag["shear_band_width_d"] = band / m.d
        diag["local_rheology_valid"] = not (0.0 < band < NONLOCAL_WIDTH_D * m.d)
        if not diag["local_rheology_valid"]:
            warnings.warn(
                CalibrationWarning(
                    f"moving bed: the shear band is narrower than {NONLOCAL_WIDTH_D:g} grain diameters "
                    "(granular.advisor.NONLOCAL_WIDTH_D), below what a local rheology resolves: its porosity "
                    "and the bypass rest on the model beyond its validity (diagnostics shear_band_width_d, "
                    "local_rheology_valid)"
                ),
                stacklevel=3,
            )
        fields = {
            "porosity": eps,
            "phi": s["phi"],
            "solids_velocity": s["u"],
            "gas_interstitial_velocity": w_g,
            "gas_superficial_velocity": q,
            "gas_relative_superficial_velocity": gas["U"],
            "normalised_gas_flux": w,
            "I": s["I"],
            "tau": s["tau"],
        }
        return Result(
            fields=fields,
            grid={"x": y},
            diagnostics=diag,
            meta={
                "scene": self.describe(),
                "parameters": {"pressure_gradient": G, **({} if froude is None else {"froude": froude})},
                "model_level": "1D fully developed moving bed: mu(I) + dilatancy, Ergun gas",
                "solver_statistics": {"evaluations": s["evaluations"], "time": elapsed},
            },
        )


__all__ = ["MovingBed", "LOOSEST_SOLID_FRACTION", "DEFAULT_WALL_FRICTION"]
