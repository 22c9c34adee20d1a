"""Depth profile of the confined shear cell (MODELS 7; J. Fluid Mech. 849,
2018, appendix A)."""

from __future__ import annotations

import math
import time
import warnings
from typing import Dict, Optional, Tuple, Union

import numpy as np

from granular import _cpp, _native
from granular import _validate as _v
from granular import advisor
from granular import materials as _materials
from granular.errors import CalibrationWarning
from granular.result import Result
from granular.rheology.wall_laws import WallLaw
from granular.scenes.profiles import wall_diagnostics

#: Model levels, cheapest first (ShearCellProfile.levels); "auto" picks among them.
MODELS = tuple(m for m in _v.SCENES["ShearCellProfile"]["model"].choices if m != "auto")


#: The decay fit ends where the shear rate has fallen to this fraction of
#: its peak (the plug, or the creep and the noise level below it).
DECAY_FLOOR = 1e-3
#: Largest rms deviation of log(shear rate) from the fitted line over the
#: fit range: the fit stops where the decay stops being exponential.
DECAY_LINEARITY = 0.05
#: Regime C: every third of the height carries within this much of 1/3 of
#: the shear (a linear velocity profile carries 1/3 in each).
UNIFORM_SHEAR_TOLERANCE = 0.1


def half_peak(z, shear_rate, bottom: bool) -> int:
    """Index of the largest shear rate in the bottom (or top) half of the
    height, mid-height included."""
    z = np.asarray(z, dtype=float)
    gd = np.abs(np.asarray(shear_rate, dtype=float))
    mid = 0.5 * (z[0] + z[-1])
    half = np.flatnonzero(z <= mid if bottom else z >= mid)
    return int(half[np.argmax(gd[half])])


def decay_fit(z, u, V, shear_rate=None) -> dict:
    """Exponential decay of the shear away from the wall that takes most of
    it.

    The fit is log-linear in the shear rate ``gd`` (``-du/dz`` from ``u``
    when ``shear_rate`` is None). It starts at the shear-rate peak of the
    half of the height that carries more of the velocity difference
    u(bottom) - u(top) (the bottom half on a tie) and runs into the cell:
    upward from the bottom half's peak, downward from the top half's. It
    covers the decaying part only: it ends before ``gd`` falls to
    DECAY_FLOOR of the peak (the plug, or the creep below it), where ``gd``
    rises again, and before the rms deviation of ``log gd`` from the line
    exceeds DECAY_LINEARITY (the decay is no longer exponential). For
    ``u = u_p + (V - u_p) exp(-z/l)`` the length found is ``l``, whatever the
    plug's velocity ``u_p``. ``V`` (the moving wall's velocity) is kept for
    the signature of :func:`decay_length`; the fit does not depend on it.

    Returns length (the e-folding length [m]; inf when fewer than 3 points
    qualify or the shear does not decay), fit_from (z of the peak, where
    the fit starts), fit_to (z of its last point), points (0 without a fit;
    fit_from = fit_to then) and rms (the rms deviation of log gd)."""
    z = np.asarray(z, dtype=float)
    u = np.asarray(u, dtype=float)
    gd = np.abs(-np.gradient(u, z) if shear_rate is None else np.asarray(shear_rate, dtype=float))
    upward = shear_fractions(z, u)["shear_fraction_bottom_half"] >= 0.5 or not u[0] > u[-1]
    k0 = half_peak(z, gd, bottom=upward)
    peak = float(gd[k0])
    none = {"length": math.inf, "fit_from": float(z[k0]), "fit_to": float(z[k0]), "points": 0, "rms": 0.0}
    if not (peak > 0 and math.isfinite(peak)):
        return none
    idx = np.arange(k0, z.size) if upward else np.arange(k0, -1, -1)
    g = gd[idx]
    below = np.flatnonzero(g <= DECAY_FLOOR * peak)
    end = int(below[0]) if below.size else g.size
    rising = np.flatnonzero(np.diff(g[:end]) > 0)
    if rising.size:
        end = int(rising[0]) + 1
    if end < 3:
        return none
    idx = idx[:end]
    # Distance from the peak over the cell's height, log gd from its peak
    # value: sums of order one.
    x = np.abs(z[idx] - z[k0]) / (z[-1] - z[0])
    y = np.log(gd[idx] / peak)
    # Weighted by the length each point stands for: a graded grid does not
    # weigh its clustered points more.
    dx = np.diff(x)
    w = 0.5 * (np.concatenate(([0.0], dx)) + np.concatenate((dx, [0.0])))
    # Least squares over every window idx[:k + 1] at once (running sums).
    S, Sx, Sxx, Sy, Sxy, Syy = (np.cumsum(a) for a in (w, w * x, w * x * x, w * y, w * x * y, w * y * y))
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = (S * Sxy - Sx * Sy) / (S * Sxx - Sx**2)
        icpt = (Sy - slope * Sx) / S
        rss = Syy - 2 * icpt * Sy - 2 * slope * Sxy + icpt**2 * S + 2 * icpt * slope * Sx + slope**2 * Sxx
        rms = np.sqrt(np.maximum(rss, 0.0) / S)
    k = np.arange(end)
    bad = np.flatnonzero((k >= 2) & ~(rms <= DECAY_LINEARITY))
    last = int(bad[0]) - 1 if bad.size else end - 1
    if last < 2:
        return none
    b = slope[last] / (z[-1] - z[0])  # d log gd / d(distance from the peak)
    return {
        "length": float(-1.0 / b) if b < 0 else math.inf,
        "fit_from": float(z[idx[0]]),
        "fit_to": float(z[idx[last]]),
        "points": last + 1,
        "rms": float(rms[last]),
    }


def decay_length(z, u, V, shear_rate=None) -> float:
    """e-folding length of the shear's decay away from its peak
    (:func:`decay_fit`); inf if there is no exponential decay to fit."""
    return decay_fit(z, u, V, shear_rate)["length"]


def shear_fractions(z, u) -> dict:
    """Where the shear is: the fraction of the velocity difference across
    the cell, u(bottom) - u(top), taken up in the bottom, middle and top
    thirds of the height and in the bottom half (shear_fraction_bottom_third,
    _middle_third, _top_third, _bottom_half); all 0 if the cell does not
    shear."""
    z = np.asarray(z, dtype=float)
    u = np.asarray(u, dtype=float)
    total, L = float(u[0] - u[-1]), float(z[-1] - z[0])

    def part(a: float, b: float) -> float:
        if not total > 0:
            return 0.0
        return float((np.interp(z[0] + a * L, z, u) - np.interp(z[0] + b * L, z, u)) / total)

    return {
        "shear_fraction_bottom_third": part(0.0, 1.0 / 3.0),
        "shear_fraction_middle_third": part(1.0 / 3.0, 2.0 / 3.0),
        "shear_fraction_top_third": part(2.0 / 3.0, 1.0),
        "shear_fraction_bottom_half": part(0.0, 0.5),
    }


def classify(fractions: dict, bottom_peak_height: float, z0: float, H: float) -> str:
    """The regime from where the shear is (:func:`shear_fractions`): "C"
    when it is spread nearly evenly (each third of the height carries
    within UNIFORM_SHEAR_TOLERANCE of 1/3 of it); else "A" when it is
    localised at the moving bottom (more than half of it in the bottom half,
    and the largest shear rate of the bottom half, at bottom_peak_height,
    in the bottom third); else "B" (localised elsewhere: at the top, or in a
    band away from the bottom). A thin, strongly sheared layer under a
    lightly loaded top does not make an A profile B: the shear rate's peak
    is looked for in the bottom half only."""
    thirds = (
        fractions["shear_fraction_bottom_third"],
        fractions["shear_fraction_middle_third"],
        fractions["shear_fraction_top_third"],
    )
    if all(abs(f - 1.0 / 3.0) <= UNIFORM_SHEAR_TOLERANCE for f in thirds):
        return "C"
    if fractions["shear_fraction_bottom_half"] > 0.5 and bottom_peak_height - z0 < H / 3.0:
        return "A"
    return "B"


def profile_diagnostics(z, ratio, gd, u, V, H, sigma_zx, sigma_zz, I, rho) -> dict:
    """Where the cell shears: stress_ratio_slope (mean d(sigma_zx/sigma_zz)/dz),
    shear_peak_height, sheared_fraction; the shear fractions of
    :func:`shear_fractions` (shear_fraction_bottom_third, _middle_third,
    _top_third, _bottom_half: parts of the velocity difference u(0) - u(H)),
    shear_peak_height_bottom_half (z of the largest shear rate below
    mid-height) and the regime they give (:func:`classify`: "A" shear
    localised at the moving bottom, more than half of it in the bottom half
    and the bottom half's shear-rate peak in the bottom third; "B"
    localised elsewhere; "C" nearly uniform, each third carrying
    1/3 +- UNIFORM_SHEAR_TOLERANCE); decay_length from the
    fit of :func:`decay_fit` over the decaying part only, with its range
    decay_fit_from, decay_fit_to (z of its first and last point),
    decay_fit_points and decay_fit_rms; shear_band_width(_95), slip_velocity,
    slip_length from the moving wall (profiles.wall_diagnostics); flow_rate
    (rho int u dz, per unit width of the gap), wall_shear_stress and
    wall_normal_stress at the moving wall, I_min/I_max (sheared part)."""
    slope = float(np.polyfit(z, ratio, 1)[0])
    peak = float(z[int(np.argmax(gd))])
    fractions = shear_fractions(z, u)
    bottom_peak = float(z[half_peak(z, gd, bottom=True)])
    fit = decay_fit(z, u, V, gd)
    out = {
        "stress_ratio_slope": slope,
        "shear_peak_height": peak,
        "sheared_fraction": float(np.mean(gd > 0)),
        "decay_length": fit["length"],
        "regime": classify(fractions, bottom_peak, float(z[0]), H),
        **fractions,
        "shear_peak_height_bottom_half": bottom_peak,
        "decay_fit_from": fit["fit_from"],
        "decay_fit_to": fit["fit_to"],
        "decay_fit_points": fit["points"],
        "decay_fit_rms": fit["rms"],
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
    with height, the velocity decays upward from the moving wall); no
    sidewall friction and a light load localise it at the top (regime B:
    the ratio rises); a heavy load makes the ratio nearly uniform and
    spreads the shear (regime C, uniform shear when the ratio's variation
    over the height is small against mu(I) - mu_s). The diagnosed regime
    is read from where the shear is, not from the ratio
    (:func:`classify`).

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
        """The same cell at another model level."""
        return ShearCellProfile(**dict(self._arguments, model=model))

    # -- model levels, as granular.advisor uses them (advisor.LeveledScene) --
    #: What granular.advise can be asked for (granular.advisor.OUTPUTS).
    advice_outputs = ("velocity", "decay_length", "regime", "stress_ratio", "wall_stress", "solid_fraction", "creep")
    #: The context granular.advise takes (the cell's solve takes no operating
    #: point): a gas pressure gradient [Pa/m].
    advice_context = ("gas_pressure_gradient",)

    @property
    def levels(self) -> Tuple[str, ...]:
        """The model levels, cheapest first (MODELS; "auto" picks among them)."""
        return MODELS

    def at_level(self, level: str) -> "ShearCellProfile":
        """The same cell at model level `level` (one of :attr:`levels`; this
        cell itself at its own level); ValueError naming what that level
        lacks (e.g. the material's temperature constants)."""
        if level not in MODELS:
            raise ValueError(f"level = {level!r} is not one of the cell's model levels {MODELS}")
        return self if level == self.model else self._with_model(level)

    def checks(self, result: Result) -> Dict[str, dict]:
        """The checks of mu(I)'s assumptions on `result`, a Result of this
        cell's solve, criterion name -> granular.advisor.criterion: the
        solid-fraction variation over its I range and the thickness of the
        sheared layer in grains. Every level is checked on both; a level
        that relaxes an assumption (phi_closure incompressibility,
        granular_temperature locality) is not held to its check."""
        m = self.material
        return {
            "solid_fraction_variation": advisor.phi_variation(m, result["I"]),
            "sheared_thickness_d": advisor.sheared_thickness(result, "z", m.d),
        }

    def context_checks(self, context: dict, estimate: Optional[Result]) -> Dict[str, dict]:
        """The advisor's criteria from `context`: gas drag against the bed
        weight; the cell is fully developed by construction."""
        return {
            "gas_drag_to_weight": advisor.gas_drag(context, self.material.rho_p * self.solid_fraction, self.g),
            "development_length": advisor.criterion(
                None,
                1.0,
                None,
                "fully_developed",
                "fully developed by construction: the annular cell is periodic in the shearing direction",
            ),
        }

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
        rate), sheared_fraction, static_from, the shear fractions
        shear_fraction_bottom_third, _middle_third, _top_third,
        _bottom_half (parts of the velocity difference u(0) - u(H)), regime
        (from them, :func:`classify`: "A" more than half of the shear in the
        bottom half and the bottom half's shear-rate peak in the bottom
        third, shear_peak_height_bottom_half, "C" each third carrying
        1/3 +- UNIFORM_SHEAR_TOLERANCE of it, "B" otherwise), decay_length
        (the e-folding length of the shear rate away from its peak, fitted
        over the decaying, log-linear part only: :func:`decay_fit`) with the
        fit's range decay_fit_from, decay_fit_to [m], decay_fit_points and
        decay_fit_rms, and the rest of :func:`profile_diagnostics`."""
        if self.model == "auto":
            return advisor.solve_auto(self)
        if self._temperature is not None:
            return self._temperature.solve()
        m = self.material
        compressible = self.model == "phi_closure"
        t0 = time.perf_counter()
        problem = _native.problem(
            _cpp.fv.ShearCellProblem,
            height=self.height,
            gap=self.gap,
            velocity=self.velocity,
            pressure=self.pressure,
            lateral_ratio=self.lateral_ratio,
            law=self.law._cpp,
            sidewall=None if self.sidewall is None else self.sidewall._cpp,
            d=m.d,
            rho_p=m.rho_p,
            phi=self.solid_fraction,
            g=self.g,
            cells=self.cells,
            phi_max=m.phi_max if compressible else 0.0,
            phi_min=m.phi_min if compressible else 0.0,
        )
        s = _cpp.fv.solve_shear_cell(problem)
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


__all__ = ["ShearCellProfile", "classify", "decay_fit", "decay_length", "half_peak", "shear_fractions"]
