"""Depth profile of the confined shear cell (MODELS 7; J. Fluid Mech. 849,
2018, appendix A)."""

from __future__ import annotations

import math
import time
import warnings
from typing import Optional, Union

import numpy as np

from granular import _cpp
from granular import _validate as _v
from granular import materials as _materials
from granular.errors import CalibrationWarning
from granular.result import Result
from granular.rheology.wall_laws import WallLaw
from granular.scenes.profiles import wall_diagnostics

#: Model levels, cheapest first (granular.advisor); "auto" picks among them.
MODELS = tuple(m for m in _v.SCENES["ShearCellProfile"]["model"].choices if m != "auto")


def decay_length(z, u, V) -> float:
    """e-folding length of u(z)/V from a log-linear fit over the part of the
    profile where 0.02 < u/V < 0.98; inf if fewer than 3 points qualify."""
    s = np.asarray(u) / V
    ok = (s > 0.02) & (s < 0.98)
    if ok.sum() < 3:
        return math.inf
    slope = np.polyfit(np.asarray(z)[ok], np.log(s[ok]), 1)[0]
    return float(-1.0 / slope) if slope < 0 else math.inf


def profile_diagnostics(z, ratio, gd, u, V, H, sigma_zx, sigma_zz, I, rho) -> dict:
    """Where the cell shears: stress_ratio_slope (mean d(sigma_zx/sigma_zz)/dz),
    shear_peak_height, sheared_fraction, decay_length and the regime ("A"
    ratio largest in the lower half, "B" in the upper, "C" nearly uniform:
    relative spread below 10 %); shear_band_width(_95), slip_velocity,
    slip_length from the moving wall (profiles.wall_diagnostics); flow_rate
    (rho int u dz, per unit width of the gap), wall_shear_stress and
    wall_normal_stress at the moving wall, I_min/I_max (sheared part)."""
    slope = float(np.polyfit(z, ratio, 1)[0])
    # The ratio need not be monotone (sidewall friction lowers it, the light
    # top raises it again): classify by its spread and by where it is
    # largest, which is where the shear concentrates.
    spread = (ratio.max() - ratio.min()) / max(abs(ratio).max(), 1e-300)
    regime = "C" if spread < 0.1 else ("A" if z[int(np.argmax(ratio))] < 0.5 * H else "B")
    out = {
        "stress_ratio_slope": slope,
        "shear_peak_height": float(z[int(np.argmax(gd))]),
        "sheared_fraction": float(np.mean(gd > 0)),
        "decay_length": decay_length(z, u, V),
        "regime": regime,
    }
    # From the moving bottom wall, in its frame: V - u rises from 0 (both
    # walls are rough: no slip).
    out.update(wall_diagnostics(z, V - np.asarray(u), gd[0]))
    u = np.asarray(u)
    sheared = np.asarray(gd) > 0
    mass_flux = np.broadcast_to(np.asarray(rho, dtype=float), u.shape) * u  # rho: bulk density, scalar or profile
    out.update(
        flow_rate=float(np.sum(0.5 * (mass_flux[1:] + mass_flux[:-1]) * np.diff(z))),  # per unit gap width
        wall_shear_stress=float(sigma_zx[0]),
        wall_normal_stress=float(sigma_zz[0]),
        I_min=float(np.min(I[sheared])) if sheared.any() else 0.0,
        I_max=float(np.max(I)),
    )
    return out


class ShearCellProfile:
    """The confined shear cell: bottom wall moving at ``velocity``, a rough
    top wall at rest carrying ``pressure``, flat sidewalls ``gap`` apart with
    a wall law (None: frictionless), incompressible mu(I).

    The balances of J-A3, ``d sigma_zx/dz = -(2/W) mu_w(v) K sigma_zz`` and
    ``d sigma_zz/dz = -rho g``, with the velocity from mu(I) at
    mu* = sigma_zx/sigma_zz, are shot from the bottom on the unknown bottom
    shear stress until the top is at rest. Strong sidewall friction
    localises the shear at the bottom (regime A: sigma_zx/sigma_zz falls
    with height); no sidewall friction and a light load localise it at the
    top (regime B: the ratio rises); a heavy load makes the ratio nearly
    uniform and spreads the shear (regime C).

    Parameters
    ----------
    material: name or Material (d, rho_p, mu(I) constants; the shear-cell
        glass beads of the article need mu(I) constants supplied).
    height: H [m] (at least 4 grains); gap: W [m] (at least a grain; below 4
        grains a CalibrationWarning: the sidewall friction is averaged
        over the gap); velocity: V [m/s]; pressure: P [Pa].
    sidewall: a granular.rheology.WallLaw or None.
    lateral_ratio: K, sidewall normal stress over sigma_zz.
    model: "mu_i", "phi_closure" (MODELS 2.4: phi from the stress ratio,
        sigma_zz from the weight of phi; the material's phi_max, phi_min),
        "granular_temperature" (MODELS 2.5: Eyring viscosity
        set by theta, theta from its balance; needs the material's
        temperature constants; the velocity creeps into the bulk instead of
        stopping) or "auto" (:func:`granular.advisor.solve_auto`: the
        cheapest level, its assumptions checked on the result, escalated
        when they fail).
    bottom_temperature: theta at the moving wall [m^2/s^2] (granular_temperature;
        default 1.0).
    top_temperature: "insulated" or theta at the top wall [m^2/s^2].
    regularization: the viscosity cap of the temperature model (default
        TEMPERATURE_CONTRAST times the hot limit).
    grading: clustering of the temperature model's grid towards both walls.
    """

    def __init__(
        self,
        material: Union[str, "_materials.Material"] = "glass_beads",
        height: float = 0.02,
        gap: float = 0.005,
        velocity: float = 0.05,
        pressure: float = 1000.0,
        sidewall: Optional[WallLaw] = None,
        lateral_ratio: float = 1.0,
        solid_fraction: float = 0.6,
        g: float = 9.81,
        cells: int = 1600,
        model: str = "mu_i",
        bottom_temperature: Optional[float] = None,
        top_temperature: Union[str, float] = "insulated",
        regularization=None,
        grading: float = 2.5,
    ):
        self._arguments = dict(
            material=material,
            height=height,
            gap=gap,
            velocity=velocity,
            pressure=pressure,
            sidewall=sidewall,
            lateral_ratio=lateral_ratio,
            solid_fraction=solid_fraction,
            g=g,
            cells=cells,
            model=model,
            bottom_temperature=bottom_temperature,
            top_temperature=top_temperature,
            regularization=regularization,
            grading=grading,
        )
        a = _v.arguments(_v.SCENES["ShearCellProfile"], self._arguments)
        _v.require_memory_1d("cells", a["cells"], a["cells"])  # before any profile is allocated
        self.model = model
        self.material = _v.material(material)
        self.material._need("d", "rho_p")
        self.height, self.gap, self.velocity, self.pressure = a["height"], a["gap"], a["velocity"], a["pressure"]
        d = self.material.d
        _v.grains("height", self.height, d, "the cell's height")
        # The gap is not resolved (the sidewalls enter through their mean
        # friction, J-A3): grains must fit in it, and below a few grains
        # that mean is a rough one.
        _v.grains("gap", self.gap, d, "the gap between the sidewalls", least=1.0)
        if self.gap < _v.MIN_GRAINS * d:
            warnings.warn(
                f"ShearCellProfile: the gap {self.gap:g} m is {self.gap / d:.3g} grains wide, below "
                f"{_v.MIN_GRAINS:g}: the sidewall friction averaged over it (J-A3) is uncertain",
                CalibrationWarning,
                stacklevel=2,
            )
        self.sidewall, self.lateral_ratio = sidewall, a["lateral_ratio"]
        self.solid_fraction, self.g, self.cells = a["solid_fraction"], a["g"], a["cells"]
        self.grading = a["grading"]
        self._temperature = None
        if model == "granular_temperature":
            from granular.scenes.shear_cell_temperature import TemperatureShearCell

            self._temperature = TemperatureShearCell(self, bottom_temperature, top_temperature, regularization)
        else:
            self.law = self.material.mu_i()
            if model == "phi_closure":
                self.material._need("phi_max", "phi_min")

    def _with_model(self, model: str) -> "ShearCellProfile":
        """The same cell at another model level (granular.advisor)."""
        return ShearCellProfile(**dict(self._arguments, model=model))

    def describe(self) -> dict:
        return {
            "scene": "ShearCellProfile",
            "height": self.height,
            "gap": self.gap,
            "velocity": self.velocity,
            "pressure": self.pressure,
            "lateral_ratio": self.lateral_ratio,
            "sidewall": None if self.sidewall is None else self.sidewall.as_dict(),
            "material": self.material.as_dict(),
            "solid_fraction": self.solid_fraction,
            "g": self.g,
            "cells": self.cells,
            "model": self.model,
            **({} if self._temperature is None else {"temperature": self._temperature.describe()}),
        }

    def solve(self) -> Result:
        """Returns a Result with z (bottom to top), u, sigma_zx, sigma_zz,
        mu_star, I, shear_rate, sidewall_shear and diagnostics
        bottom_shear_stress, top_shear_stress, stress_ratio_slope (mean
        d(sigma_zx/sigma_zz)/dz), shear_peak_height (z of the largest shear
        rate), sheared_fraction, static_from, decay_length, regime ("A"
        ratio falling with height, "B" rising, "C" nearly uniform: relative
        change below 10 %)."""
        if self.model == "auto":
            from granular.advisor import solve_auto  # here: the advisor imports the scenes

            return solve_auto(self)
        if self._temperature is not None:
            return self._temperature.solve()
        m = self.material
        compressible = self.model == "phi_closure"
        t0 = time.perf_counter()
        s = _cpp.fv.solve_shear_cell(
            self.height,
            self.gap,
            self.velocity,
            self.pressure,
            self.lateral_ratio,
            self.law._cpp,
            None if self.sidewall is None else self.sidewall._cpp,
            m.d,
            m.rho_p,
            self.solid_fraction,
            self.g,
            self.cells,
            m.phi_max if compressible else 0.0,
            m.phi_min if compressible else 0.0,
        )
        elapsed = time.perf_counter() - t0
        z, ratio, gd = s["z"], s["mu_star"], s["shear_rate"]
        rho = self.material.rho_p * (s["phi"] if compressible else self.solid_fraction)
        diag = dict(
            profile_diagnostics(
                z, ratio, gd, s["u"], self.velocity, self.height, s["sigma_zx"], s["sigma_zz"], s["I"], rho
            ),
            closure_iterations=s["closure_iterations"],
            phi_min=float(s["phi"].min()),
            phi_max=float(s["phi"].max()),
            bottom_shear_stress=s["bottom_shear_stress"],
            top_shear_stress=s["top_shear_stress"],
            static_from=s["static_from"],
            shooting_evaluations=s["shooting_evaluations"],
            solve_time=elapsed,
        )
        _v.warn_uncalibrated(f"ShearCellProfile ({self.model})", diag["I_max"])
        fields = {k: s[k] for k in ("u", "sigma_zx", "sigma_zz", "mu_star", "I", "shear_rate", "sidewall_shear", "phi")}
        level = "compressible phi closure" if compressible else "incompressible mu(I)"
        return Result(
            fields=fields,
            grid={"z": z},
            diagnostics=diag,
            meta={
                "scene": self.describe(),
                "model_level": "1D depth profile, " + level,
                "solver_statistics": {"shooting_evaluations": s["shooting_evaluations"], "time": elapsed},
            },
        )


__all__ = ["ShearCellProfile", "decay_length"]
