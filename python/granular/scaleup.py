"""Scale-up of a silo or moving bed with countercurrent gas (MODELS 6;
thesis 6.2, T6.3-6.22).

A :class:`ScaleDesign` is one plant (full scale or model scale): bed
diameter (pipe) or channel width (slot) D, grain size d, mean solids
velocity, gas pressure gradient, densities, gas viscosity, wall friction,
slip fraction and dilatancy. :attr:`ScaleDesign.state` evaluates it in
closed form:

- the wall shear band of width Delta_sb (default 10 d) shears uniformly
  from the plug velocity u_max down to the slip velocity a_s u_max, so the
  plug velocity follows from the mean velocity; the band porosity is
  ``eps_band = eps_min + a I_band``, the plug stays at eps_min;
- Janssen's asymptote for the wall pressure, ``p = rho g' D/(4 mu_w)``
  (pipe; ``rho g' D/(2 mu_w)`` in a slot, p = rho g' b/mu_w), with the
  effective gravity ``g' = g - DP/(rho L)`` under the gas and
  ``rho = rho_s (1 - eps)``;
- the band inertial number ``I = (1 - a_s) u_max (d/Delta_sb) / sqrt(p/rho_s)``
  (MODELS 1; T6.8 as printed writes sqrt(p/rho) with the bulk density, a
  value smaller by sqrt(1 - eps): both are reported, and since the porosity
  is kept between scales they scale alike);
- ``chi = DP/(L (rho_s - rho_g) g (1 - eps))`` (T6.14), the share of the
  buoyant weight the gas carries;
- the gas: Ergun's superficial velocity relative to the solids at the plug
  porosity, with its viscous (Darcy, U ~ d^2 DP/L) and inertial
  (U ~ sqrt(d DP/L)) limits (T6.16-6.22).

The porosity in rho, g' and chi is the section mean, eps_min in the plug and
eps_band in the band weighted by their areas: it is the weight the wall
carries (the fully developed momentum balance that granular.MovingBed
solves, whose effective gravity uses the same mean). It depends on I_band,
which depends on g': the state is the smallest fixed point of these
definitions, found by iteration from I = 0. Since I_band and Delta_sb/D are
kept, the mean porosity is the same at both scales, and so is the plug
porosity eps_min that sets the gas velocity.

:func:`model_operating_point` keeps d/D, the frictions, a_s and the
dilatancy, the band inertial number (so the solids velocity scales as
sqrt(g' D): a Froude rule) and chi (so DP/L scales with
(rho_s - rho_g)); :func:`compare` evaluates both scales in closed form and
with granular.MovingBed and returns a :class:`ScaleUpReport` that flags a
change of Ergun regime between the scales. MODELS 6 prints no mu(I) for
the solves: compare takes mu = mu_0 + b_mu I, the same at both scales, with
mu_0 where the stress ratio yields at the design's band edge and b_mu
calibrated on its slip fraction (:func:`calibrate_b_mu`).

    full = ScaleDesign.worked_example()
    report = compare(full, d_model=1e-3, D_model=0.1)
    print(report); report.to_csv("scaleup.csv"); report.to_hdf5("scaleup.h5")
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, NamedTuple, Optional, Union

import numpy as np

from granular import materials as _materials
from granular.errors import SolverError
from granular.result import Result, on_rank_zero
from granular.rheology import ErgunLaw
from granular.scenes import moving_bed as _moving_bed

PathLike = Union[str, "os.PathLike[str]"]

FORMAT = "granular.scaleup"
FORMAT_VERSION = 1

#: Default shear-band width in grain diameters: the thesis' worked example
#: has Delta_sb = 0.2 m for d = 0.02 m.
DEFAULT_BAND_WIDTH_D = 10.0

#: A fluidisation margin ((rho_s - rho_g)(1 - eps) g over DP/L at the
#: loosest point) below this is reported as a warning: DP/L above 83 % of
#: the wall layer's fluidisation leaves little room for the uncertain
#: dilatancy constants (a, eps_min) of the sources.
FLUIDISATION_WARNING = 1.2

#: A solved shear band wider or narrower than the design's Delta_sb by more
#: than this (relative) is reported: the closed form then describes another
#: band than the one solved.
BAND_WIDTH_TOLERANCE = 0.1

#: Relative mismatch of a kept dimensionless group between the scales
#: above which the report warns that the solids do not scale alike.
SIMILARITY_TOLERANCE = 0.01


def _check(name: str, value: Any, ok: bool, valid: str) -> float:
    if not ok:
        raise ValueError(f"{name} = {value!r} is outside its valid range {valid}")
    return float(value)


def _finite(value: Any) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


# -- one plant ---------------------------------------------------------------


@dataclass(frozen=True)
class DesignState:
    """The closed-form state of a :class:`ScaleDesign` (see the module text).

    Velocities in m/s, downward positive for the solids, upward positive for
    the gas; the gas superficial velocity ``U`` is relative to the solids
    (Ergun's), the lab-frame superficial flux is ``U - eps u``."""

    plug_velocity: float  # u_max [m/s]
    band_mean_velocity: float  # volume mean over the band [m/s]
    band_area_fraction: float  # share of the section in the band [-]
    band_inertial_number: float  # MODELS 1, sqrt(p/rho_s) [-]
    band_inertial_number_printed: float  # T6.8 as printed, sqrt(p/rho) [-]
    porosity_plug: float  # eps_min [-]
    porosity_band: float  # eps_min + a I_band [-]
    porosity_mean: float  # section mean [-]
    effective_gravity: float  # g' = g - DP/(rho L) [m/s^2]
    chi: float  # T6.14 at the mean porosity [-]
    wall_pressure: float  # Janssen [Pa]
    band_fluidisation_ratio: float  # DP/L over (rho_s - rho_g)(1 - eps_band) g [-]
    froude_D: float  # v_s / sqrt(g' D) [-]
    froude_d: float  # v_s / sqrt(g d), MovingBed's Fr_s [-]
    gas_superficial_velocity: float  # U at the plug porosity [m/s]
    gas_superficial_velocity_band: float  # U at the band porosity [m/s]
    gas_viscous_limit: float  # DP/L / A (Darcy) [m/s]
    gas_inertial_limit: float  # sqrt(DP/L / B) [m/s]
    gas_lab_superficial_velocity: float  # U - eps_min u_max [m/s]
    gas_interstitial_velocity: float  # U/eps_min - u_max, lab frame [m/s]
    reynolds: float  # rho_g U d / eta_g in the plug [-]
    ergun_inertial_ratio: float  # inertial over viscous term in the plug [-]
    ergun_regime: str  # ErgunLaw.regime in the plug
    bypass_fraction: float  # two-zone estimate (NaN without upward gas) [-]


@dataclass(frozen=True)
class ScaleDesign:
    """One plant of a scale-up: full scale or model scale (SI units).

    Attributes
    ----------
    D: bed diameter (pipe) or channel width (slot) [m].
    d: grain size [m].
    solids_velocity: v_s, mean descending solids velocity [m/s] (mass
        weighted: the solids flow rate over rho_s (1 - eps) A).
    pressure_gradient: DP/L of the rising gas [Pa/m], >= 0 and below
        fluidisation ``(rho_s - rho_g)(1 - eps) g`` of the plug and of the
        dilated band.
    rho_s: grain density [kg/m^3]; rho_g gas density [kg/m^3], 0 <= rho_g <
        rho_s (0: Darcy's law); eta_g gas viscosity [Pa s].
    wall_friction: mu_w, a Coulomb wall [-].
    slip_fraction: a_s, wall slip velocity over the plug velocity, [0, 1).
    dilatancy_slope: a in ``eps = eps_min + a I`` [-].
    eps_min: porosity of the unsheared packing, (0, 1).
    shear_band_width: Delta_sb [m], (0, D/2); None: DEFAULT_BAND_WIDTH_D d.
    geometry: "pipe" (silo, the default) or "slot".
    g: gravity [m/s^2].

    Invalid values raise ValueError naming the field and its valid range;
    so does a pressure gradient that fluidises the dilated band.
    """

    D: float
    d: float
    solids_velocity: float
    pressure_gradient: float
    rho_s: float
    rho_g: float
    eta_g: float
    wall_friction: float
    slip_fraction: float
    dilatancy_slope: float
    eps_min: float
    shear_band_width: Optional[float] = None
    geometry: str = "pipe"
    g: float = 9.81
    _state: Optional[DesignState] = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.geometry not in ("pipe", "slot"):
            raise ValueError(f"geometry = {self.geometry!r} is not one of ('pipe', 'slot')")
        pos = "(0, inf)"
        for name, unit in (
            ("D", "m"),
            ("d", "m"),
            ("solids_velocity", "m/s"),
            ("rho_s", "kg/m^3"),
            ("eta_g", "Pa s"),
            ("wall_friction", ""),
            ("g", "m/s^2"),
        ):
            v = getattr(self, name)
            _check(name, v, _finite(v) and float(v) > 0, f"{pos} {unit}".rstrip())
        _check("d", self.d, self.d < self.D, f"(0, D = {self.D!r}) m")
        _check(
            "rho_g",
            self.rho_g,
            _finite(self.rho_g) and 0 <= self.rho_g < self.rho_s,
            f"[0, rho_s = {self.rho_s!r}) kg/m^3",
        )
        _check(
            "slip_fraction", self.slip_fraction, _finite(self.slip_fraction) and 0 <= self.slip_fraction < 1, "[0, 1)"
        )
        _check(
            "dilatancy_slope",
            self.dilatancy_slope,
            _finite(self.dilatancy_slope) and self.dilatancy_slope >= 0,
            "[0, inf)",
        )
        _check("eps_min", self.eps_min, _finite(self.eps_min) and 0 < self.eps_min < 1, "(0, 1) (a porosity)")
        if self.shear_band_width is None:
            object.__setattr__(self, "shear_band_width", DEFAULT_BAND_WIDTH_D * float(self.d))
        _check(
            "shear_band_width",
            self.shear_band_width,
            _finite(self.shear_band_width) and 0 < self.shear_band_width < 0.5 * self.D,
            f"(0, D/2 = {0.5 * self.D!r}) m (a plug must remain)",
        )
        limit = self.fluidisation_gradient(self.eps_min)
        _check(
            "pressure_gradient",
            self.pressure_gradient,
            _finite(self.pressure_gradient) and 0 <= self.pressure_gradient < limit,
            f"[0, {limit:.6g}) Pa/m (below fluidisation (rho_s - rho_g)(1 - eps_min) g)",
        )
        for name in (
            "D",
            "d",
            "solids_velocity",
            "pressure_gradient",
            "rho_s",
            "rho_g",
            "eta_g",
            "wall_friction",
            "slip_fraction",
            "dilatancy_slope",
            "eps_min",
            "shear_band_width",
            "g",
        ):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "_state", self._solve_state())

    # -- derived --------------------------------------------------------------
    @property
    def state(self) -> DesignState:
        """The closed-form state (computed once, when the design is made)."""
        return self._state

    @property
    def gas(self) -> ErgunLaw:
        return ErgunLaw(eta_g=self.eta_g, rho_g=self.rho_g, d=self.d)

    @property
    def half_width(self) -> float:
        """R of the pipe or b of the slot [m]."""
        return 0.5 * self.D

    @property
    def area(self) -> float:
        """Cross-section [m^2] (pipe) or width [m] per unit depth (slot)."""
        return math.pi * self.half_width**2 if self.geometry == "pipe" else self.D

    @property
    def janssen_factor(self) -> float:
        """k in the wall pressure ``p = rho g' D k / mu_w`` (1/4 pipe, 1/2 slot)."""
        return 0.25 if self.geometry == "pipe" else 0.5

    def fluidisation_gradient(self, eps: float) -> float:
        """(rho_s - rho_g)(1 - eps) g [Pa/m] (T5.8)."""
        return (self.rho_s - self.rho_g) * (1.0 - eps) * self.g

    def band_geometry(self) -> Dict[str, float]:
        """area_fraction of the band and deficit c, with the volume-mean
        velocity ``u_max (1 - (1 - a_s) c)`` of a linear band profile."""
        x = 2.0 * self.shear_band_width / self.D  # band over the half-width
        if self.geometry == "pipe":
            return {"area_fraction": x * (2.0 - x), "deficit": x - x * x / 3.0}
        return {"area_fraction": x, "deficit": 0.5 * x}

    def kinematics(self, I: float) -> Dict[str, float]:
        """The porosities and velocity ratios at a band inertial number I:
        eps_band, eps_mean (section), band_share (band mean velocity over
        u_max) and mean_over_plug (mass-weighted mean velocity over u_max)."""
        geo = self.band_geometry()
        f_b, c = geo["area_fraction"], geo["deficit"]
        eps_b = self.eps_min + self.dilatancy_slope * I
        eps_m = self.eps_min + self.dilatancy_slope * I * f_b
        phi_p, phi_b, phi_m = 1.0 - self.eps_min, 1.0 - eps_b, 1.0 - eps_m
        band_share = 1.0 - (1.0 - self.slip_fraction) * c / f_b
        return {
            "area_fraction": f_b,
            "eps_band": eps_b,
            "eps_mean": eps_m,
            "band_share": band_share,
            "mean_over_plug": (phi_p * (1.0 - f_b) + phi_b * f_b * band_share) / phi_m,
        }

    def as_dict(self) -> Dict[str, Any]:
        """The inputs, as given (shear_band_width filled in)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}

    def replace(self, **changes) -> "ScaleDesign":
        """A copy with some inputs changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def _band_state(self, I: float) -> Dict[str, float]:
        """Everything that follows from a trial band inertial number."""
        k = self.kinematics(I)
        u_max = self.solids_velocity / k["mean_over_plug"]
        phi_m = 1.0 - k["eps_mean"]
        g_eff = self.g - self.pressure_gradient / (self.rho_s * phi_m)
        p = self.rho_s * phi_m * g_eff * self.D * self.janssen_factor / self.wall_friction
        I_new = (1.0 - self.slip_fraction) * u_max * self.d / (self.shear_band_width * math.sqrt(p / self.rho_s))
        return {"I": I_new, "u_max": u_max, "g_eff": g_eff, "p": p, **k}

    def _solve_state(self) -> DesignState:
        G = self.pressure_gradient
        # The band fluidises where (rho_s - rho_g)(1 - eps_band) g = DP/L.
        eps_fluid = 1.0 - G / ((self.rho_s - self.rho_g) * self.g)
        I = 0.0
        for _ in range(100000):
            s = self._band_state(I)
            if s["eps_band"] >= eps_fluid:
                raise ValueError(
                    f"pressure_gradient = {G!r} is outside its valid range for this design: the dilated wall "
                    f"band (eps = {s['eps_band']:.4g} at I = {I:.4g}) reaches fluidisation, "
                    f"(rho_s - rho_g)(1 - eps) g = DP/L; lower DP/L or the solids velocity"
                )
            if abs(s["I"] - I) <= 1e-14 * s["I"]:
                break
            I = s["I"]
        else:
            raise ValueError(
                f"pressure_gradient = {G!r}: the band state did not settle (the design sits at "
                "the edge of fluidisation of the dilated band)"
            )
        s = self._band_state(I)
        I = s["I"]
        eps_p, eps_b = self.eps_min, s["eps_band"]
        u_max, f_b = s["u_max"], s["area_fraction"]
        u_band = u_max * s["band_share"]
        law = self.gas
        U = law.superficial_velocity(G, eps_p)
        U_b = law.superficial_velocity(G, eps_b)
        A, B = law.viscous_coefficient(eps_p), law.inertial_coefficient(eps_p)
        q_p, q_b = U - eps_p * u_max, U_b - eps_b * u_band
        q_mean = (1.0 - f_b) * q_p + f_b * q_b
        bypass = (
            0.5 * ((1.0 - f_b) * abs(q_p / q_mean - 1.0) + f_b * abs(q_b / q_mean - 1.0))
            if q_mean > 0 and q_p > 0
            else math.nan
        )
        return DesignState(
            plug_velocity=u_max,
            band_mean_velocity=u_band,
            band_area_fraction=f_b,
            band_inertial_number=I,
            band_inertial_number_printed=I * math.sqrt(1.0 - s["eps_mean"]),
            porosity_plug=eps_p,
            porosity_band=eps_b,
            porosity_mean=s["eps_mean"],
            effective_gravity=s["g_eff"],
            chi=G / self.fluidisation_gradient(s["eps_mean"]),
            wall_pressure=s["p"],
            band_fluidisation_ratio=G / self.fluidisation_gradient(eps_b),
            froude_D=self.solids_velocity / math.sqrt(s["g_eff"] * self.D),
            froude_d=self.solids_velocity / math.sqrt(self.g * self.d),
            gas_superficial_velocity=U,
            gas_superficial_velocity_band=U_b,
            gas_viscous_limit=G / A,
            gas_inertial_limit=math.sqrt(G / B) if B > 0 else math.inf,
            gas_lab_superficial_velocity=q_p,
            gas_interstitial_velocity=U / eps_p - u_max,
            reynolds=float(law.reynolds(U)),
            ergun_inertial_ratio=float(law.inertial_ratio(U, eps_p)),
            ergun_regime=str(law.regime(U, eps_p)),
            bypass_fraction=bypass,
        )

    @classmethod
    def worked_example(cls, dilatancy_slope: float = 1.0) -> "ScaleDesign":
        """The full-scale plant of thesis Table 6.1 (MODELS 6), with the
        dilatancy constant a (printed: 1) and eps_min = 0.36 (MODELS 2.3)."""
        return cls(
            D=2.0,
            d=0.02,
            solids_velocity=0.1,
            pressure_gradient=5000.0,
            rho_s=1000.0,
            rho_g=1.0,
            eta_g=1.85e-5,
            wall_friction=0.6,
            slip_fraction=0.1,
            dilatancy_slope=dilatancy_slope,
            eps_min=0.36,
            shear_band_width=0.2,
            geometry="pipe",
        )


# -- the model scale -----------------------------------------------------------


def model_operating_point(
    full: ScaleDesign,
    d_model: float,
    D_model: Optional[float] = None,
    *,
    rho_s: Optional[float] = None,
    rho_g: Optional[float] = None,
    eta_g: Optional[float] = None,
    tolerance: float = 0.01,
) -> ScaleDesign:
    """The model-scale plant that reproduces the full-scale one (thesis 6.2).

    Kept: d/D (D_model defaults to d_model D/d; a D_model whose d/D differs
    from the full scale's by more than ``tolerance``, relative, raises
    ValueError: the shear band scales with d, so without geometric
    similarity the band fills a different share of the bed and no
    operating point reproduces the flow), Delta_sb/d, the wall friction,
    the slip fraction and the dilatancy (eps_min, a); the band inertial
    number (so the plug velocity scales as sqrt(g' D), the solids Froude
    number); chi (T6.14), which gives the model DP/L.

    rho_s, rho_g, eta_g: the model's grains and gas, if they differ (the
    full scale's by default). chi then sets DP/L proportional to
    (rho_s - rho_g), and g' = g (1 - chi (1 - rho_g/rho_s)) changes with
    rho_g/rho_s, which the solids velocity follows.
    """
    d_model = _check("d_model", d_model, _finite(d_model) and float(d_model) > 0, "(0, inf) m")
    ratio_full = full.d / full.D
    if D_model is None:
        D_model = d_model / ratio_full
    D_model = _check("D_model", D_model, _finite(D_model) and float(D_model) > 0, "(0, inf) m")
    tolerance = _check("tolerance", tolerance, _finite(tolerance) and tolerance >= 0, "[0, inf)")
    ratio_model = d_model / D_model
    if abs(ratio_model / ratio_full - 1.0) > tolerance:
        raise ValueError(
            f"d_model/D_model = {ratio_model:.6g} differs from the full scale's d/D = {ratio_full:.6g} "
            f"by more than {tolerance:.3g} (relative): the shear band scales with d, so keep d/D"
        )
    rho_s = full.rho_s if rho_s is None else rho_s
    rho_g = full.rho_g if rho_g is None else rho_g
    eta_g = full.eta_g if eta_g is None else eta_g
    _check("rho_s", rho_s, _finite(rho_s) and rho_s > 0, "(0, inf) kg/m^3")
    _check("rho_g", rho_g, _finite(rho_g) and 0 <= rho_g < rho_s, f"[0, rho_s = {rho_s!r}) kg/m^3")
    st = full.state
    I = st.band_inertial_number
    band = full.shear_band_width * d_model / full.d
    # With I_band kept every quantity of the model follows explicitly: its
    # porosities (its own band share, if d/D is kept only to the
    # tolerance), chi -> DP/L, g', Janssen's p, u_max and the mean velocity.
    # A provisional design (no gas, any velocity) supplies the kinematics.
    shape = dataclasses.replace(
        full,
        D=D_model,
        d=d_model,
        shear_band_width=band,
        pressure_gradient=0.0,
        rho_s=float(rho_s),
        rho_g=float(rho_g),
        eta_g=float(eta_g),
    )
    kin = shape.kinematics(I)
    phi_m = 1.0 - kin["eps_mean"]
    G = st.chi * (rho_s - rho_g) * full.g * phi_m
    g_eff = full.g - G / (rho_s * phi_m)
    p_over_rho = phi_m * g_eff * D_model * full.janssen_factor / full.wall_friction
    u_max = I * band * math.sqrt(p_over_rho) / ((1.0 - full.slip_fraction) * d_model)
    model = shape.replace(solids_velocity=u_max * kin["mean_over_plug"], pressure_gradient=G)
    # The model's own state is the fixed point of the same definitions: it
    # must land on the kept inertial number (a second branch would mean the
    # model sits across a fold of the band state from the full scale).
    if abs(model.state.band_inertial_number / st.band_inertial_number - 1.0) > 1e-8:
        raise ValueError(
            f"the model scale (d = {d_model!r} m, D = {D_model!r} m) has no band state with the full "
            f"scale's inertial number {st.band_inertial_number:.6g} (it settles at "
            f"{model.state.band_inertial_number:.6g}): change the model's densities"
        )
    return model


# -- the comparison -------------------------------------------------------------


class Row(NamedTuple):
    """One line of the comparison: ratio is model/full (None for text, NaN
    where the full-scale value is 0)."""

    quantity: str
    unit: str
    full: Union[float, str, None]
    model: Union[float, str, None]
    ratio: Optional[float]


def _material(design: ScaleDesign, mu_0: float, b_mu: float) -> "_materials.Material":
    return _materials.Material(
        name="scaleup",
        description="Scale-up design: linear mu(I), porosity dilatancy eps = eps_min + a I",
        source="granular.scaleup (MODELS 6); mu_0 and b_mu chosen there (not printed)",
        d=design.d,
        rho_p=design.rho_s,
        mu_0=mu_0,
        b_mu=b_mu,
        phi_max=1.0 - design.eps_min,
        phi_min=0.0,
        # The solver reads a zero slope as "phi_max - phi_min"; a vanishing
        # one keeps a = 0 a bed without dilatancy.
        dilatancy_slope=max(design.dilatancy_slope, 1e-12),
        assumed=("mu_0", "b_mu"),
    )


def _bed(design: ScaleDesign, mu_0: float, b_mu: float, cells: int, grading: float) -> _moving_bed.MovingBed:
    return _moving_bed.MovingBed(
        _material(design, mu_0, b_mu),
        half_width=design.half_width,
        geometry=design.geometry,
        wall=design.wall_friction,
        gas=design.gas,
        law="linear",
        cells=cells,
        grading=grading,
        g=design.g,
    )


def _solve(design: ScaleDesign, mu_0: float, b_mu: float, cells: int, grading: float) -> Result:
    return _bed(design, mu_0, b_mu, cells, grading).solve(
        froude=design.state.froude_d, pressure_gradient=design.pressure_gradient
    )


def _slip_fraction(r: Result) -> float:
    u = r["solids_velocity"]
    return float(u[-1] / u[0])


#: Along the calibration's continuation a step that loses more than this
#: share of the wall pressure has left the dense branch (see calibrate_b_mu).
_BRANCH_PRESSURE_DROP = 0.3


def calibrate_b_mu(design: ScaleDesign, mu_0: float, cells: int = 200, grading: float = 2.0) -> float:
    """The b_mu of ``mu = mu_0 + b_mu I`` at which granular.MovingBed gives
    the design's slip fraction (wall over centre velocity) at its solids
    velocity and DP/L.

    The slip fraction falls as b_mu falls (a softer band shears more and
    slips less) until the band alone carries more than the solids flow and
    no solution exists. Much softer still, a second, loose branch of
    solutions appears, with a wide wall layer dilated to the edge of
    fluidisation that hardly weighs anything (the wall pressure collapses).
    The calibration follows the dense branch from a stiff band down
    (b_mu steps of 0.8; a failed solve or a step losing more than
    _BRANCH_PRESSURE_DROP of the wall pressure ends it), then bisects in
    log b_mu between the last step on the branch and the first off it.
    SolverError if the branch ends (the gas fluidises its wall layer)
    before the slip fraction comes down to the design's."""
    if not (0 < mu_0 < design.wall_friction):
        raise ValueError(
            f"mu_0 = {mu_0!r} is outside its valid range (0, mu_w = {design.wall_friction!r}) for a wall shear band"
        )
    a_s = design.slip_fraction

    def state(b: float):
        r = _solve(design, mu_0, b, cells, grading)
        return _slip_fraction(r), float(r.diagnostics["pressure"])

    def follows(b: float, p_on: float):
        """(slip, pressure) if b solves on the dense branch above a_s, else None."""
        try:
            s, p = state(b)
        except (SolverError, ValueError):
            return None
        return (s, p) if s >= a_s and p >= (1.0 - _BRANCH_PRESSURE_DROP) * p_on else None

    # A stiff start: far above the linear-profile estimate of b_mu, whose
    # band velocity drop is (1 - a_s) u_max (design state).
    b = 64.0 * (design.wall_friction - mu_0) / (2.0 * design.state.band_inertial_number)
    s, p = state(b)  # the stiff band must solve: its errors are the design's
    while s < a_s:
        if b > 1e12:
            raise SolverError(
                f"no b_mu gives the slip fraction {a_s:g} (mu_0 = {mu_0:g}, mu_w = "
                f"{design.wall_friction:g}): even a rigid band slips less"
            )
        b *= 4.0
        s, p = state(b)
    good = (b, s, p)
    while True:
        trial = good[0] * 0.8
        if trial < 1e-9:
            raise SolverError("calibrating b_mu: the dense branch did not end")
        nxt = follows(trial, good[2])
        if nxt is None:
            bad = trial
            break
        good = (trial, *nxt)
    for _ in range(200):
        if good[0] / bad - 1.0 < 1e-12:
            break
        mid = math.sqrt(bad * good[0])
        nxt = follows(mid, good[2])
        if nxt is None:
            bad = mid
        else:
            good = (mid, *nxt)
    if abs(good[1] - a_s) > 1e-6:
        raise SolverError(
            f"calibrating b_mu: the dense branch ends at slip fraction {good[1]:.4g} (b_mu = "
            f"{good[0]:.4g}) above the design's {a_s:g}: a softer band would have the gas fluidise "
            "its wall layer"
        )
    return good[0]


def _ratio(full: Any, model: Any) -> Optional[float]:
    if isinstance(full, str) or isinstance(model, str) or full is None or model is None:
        return None
    if full == 0 or not (math.isfinite(full) and math.isfinite(model)):
        return math.nan
    return float(model) / float(full)


def _design_rows(s: ScaleDesign) -> List[tuple]:
    st = s.state
    width = "bed diameter D" if s.geometry == "pipe" else "channel width D"
    return [
        (width, "m", s.D),
        ("grain size d", "m", s.d),
        ("d/D", "-", s.d / s.D),
        ("shear band width Delta_sb (design)", "m", s.shear_band_width),
        ("shear band width Delta_sb (design) / d", "-", s.shear_band_width / s.d),
        ("solids velocity v_s (mass mean)", "m/s", s.solids_velocity),
        ("plug velocity u_max (design)", "m/s", st.plug_velocity),
        ("Froude number v_s/sqrt(g' D)", "-", st.froude_D),
        ("Fr_s = v_s/sqrt(g d)", "-", st.froude_d),
        ("gas pressure gradient DP/L", "Pa/m", s.pressure_gradient),
        ("chi = DP/(L (rho_s-rho_g) g (1-eps)) (T6.14)", "-", st.chi),
        ("DP/L over fluidisation at the band porosity", "-", st.band_fluidisation_ratio),
        ("effective gravity g' (design)", "m/s^2", st.effective_gravity),
        ("wall pressure, Janssen (design)", "Pa", st.wall_pressure),
        ("band inertial number I (design, sqrt(p/rho_s))", "-", st.band_inertial_number),
        ("band inertial number I (T6.8 as printed)", "-", st.band_inertial_number_printed),
        ("porosity plug eps_min", "-", st.porosity_plug),
        ("porosity band (design)", "-", st.porosity_band),
        ("porosity section mean (design)", "-", st.porosity_mean),
        ("gas U rel. solids, plug (Ergun)", "m/s", st.gas_superficial_velocity),
        ("gas U rel. solids, band (Ergun)", "m/s", st.gas_superficial_velocity_band),
        ("gas U viscous limit DP/(L A) ~ d^2", "m/s", st.gas_viscous_limit),
        ("gas U inertial limit sqrt(DP/(L B)) ~ d^1/2", "m/s", st.gas_inertial_limit),
        ("gas superficial velocity, plug (lab)", "m/s", st.gas_lab_superficial_velocity),
        ("gas interstitial velocity, plug (lab)", "m/s", st.gas_interstitial_velocity),
        ("Re_p plug (design)", "-", st.reynolds),
        ("Ergun inertial/viscous, plug (design)", "-", st.ergun_inertial_ratio),
        ("Ergun regime (design)", "", st.ergun_regime),
        ("bypass fraction (design, two zones)", "-", st.bypass_fraction),
    ]


def _solve_quantities(s: ScaleDesign, r: Result) -> Dict[str, Any]:
    dg, u = r.diagnostics, r["solids_velocity"]
    band, p = float(dg["shear_band_width"]), float(dg["pressure"])
    drop = float(u[0] - u[-1])
    return {
        "band": band,
        "band_d": band / s.d,
        "plug": s.D - 2.0 * band,
        "plug_D": 1.0 - 2.0 * band / s.D,
        "u_centre": float(u[0]),
        "u_wall": float(u[-1]),
        "slip_fraction": float(u[-1] / u[0]),
        "I_band": drop * s.d / (band * math.sqrt(p / s.rho_s)) if band > 0 else 0.0,
        "I_wall": float(r["I"][-1]),
        "pressure": p,
        "gas_mean": float(dg["gas_flow_rate"]) / s.area,
        "q_centre": float(r["gas_superficial_velocity"][0]),
        "q_wall": float(r["gas_superficial_velocity"][-1]),
        "w_centre": float(r["gas_interstitial_velocity"][0]),
        "w_wall": float(r["gas_interstitial_velocity"][-1]),
    }


def _solve_rows(s: ScaleDesign, r: Result, rheology: Mapping[str, Any]) -> List[tuple]:
    dg, q = r.diagnostics, _solve_quantities(s, r)
    flow_unit = "m^3/s" if s.geometry == "pipe" else "m^2/s"
    return [
        ("internal friction mu_0 (solve)", "-", rheology["mu_0"]),
        ("b_mu (solve)", "-", rheology["b_mu"]),
        ("shear band width (solve, 99 %)", "m", q["band"]),
        ("shear band width (solve) / d", "-", q["band_d"]),
        ("plug width D - 2 band (solve)", "m", q["plug"]),
        ("plug width (solve) / D", "-", q["plug_D"]),
        ("centre velocity (solve)", "m/s", q["u_centre"]),
        ("slip velocity (solve)", "m/s", q["u_wall"]),
        ("slip fraction (solve)", "-", q["slip_fraction"]),
        ("band inertial number I (solve, uniform equivalent)", "-", q["I_band"]),
        ("inertial number at the wall (solve)", "-", q["I_wall"]),
        ("porosity centre (solve)", "-", dg["porosity_centre"]),
        ("porosity band mean (solve)", "-", dg["porosity_band_mean"]),
        ("porosity wall (solve)", "-", dg["porosity_wall"]),
        ("effective gravity g' (solve)", "m/s^2", dg["effective_gravity"]),
        ("wall pressure (solve)", "Pa", q["pressure"]),
        ("Re_p min (solve)", "-", dg["Re_p_min"]),
        ("Re_p max (solve)", "-", dg["Re_p_max"]),
        ("gas superficial velocity, centre (lab)", "m/s", q["q_centre"]),
        ("gas superficial velocity, wall (lab)", "m/s", q["q_wall"]),
        ("gas superficial velocity, section mean (lab)", "m/s", q["gas_mean"]),
        ("gas interstitial velocity, centre (lab)", "m/s", q["w_centre"]),
        ("gas interstitial velocity, wall (lab)", "m/s", q["w_wall"]),
        ("gas flow rate (solve)", flow_unit, dg["gas_flow_rate"]),
        ("bypass fraction (solve)", "-", dg["bypass_fraction"]),
        ("gas residence time ratio wall/centre (solve)", "-", dg["residence_time_ratio"]),
        ("fluidisation margin (solve)", "-", dg["fluidisation_margin"]),
        ("Ergun regime (solve)", "", dg["ergun_regime"]),
    ]


def _rows(full_rows: List[tuple], model_rows: List[tuple]) -> List[Row]:
    return [Row(q, unit, f, m, _ratio(f, m)) for (q, unit, f), (_, _, m) in zip(full_rows, model_rows)]


@dataclass
class ScaleUpReport:
    """Both scales of a scale-up, evaluated in closed form and (unless
    compare(solve=False)) with granular.MovingBed.

    Attributes: name; full, model (ScaleDesign); full_result, model_result
    (the MovingBed Results, or None); rheology (mu_0, b_mu and how they were
    chosen); design_rows, solve_rows (list of Row); regime_change (the
    Ergun regime, or the dominant Ergun term, differs between the scales)
    with regime_message; warnings (list of str)."""

    name: str
    full: ScaleDesign
    model: ScaleDesign
    full_result: Optional[Result]
    model_result: Optional[Result]
    rheology: Dict[str, Any]
    design_rows: List[Row]
    solve_rows: List[Row]
    regime_change: bool
    regime_message: str
    warnings: List[str]

    def table(self) -> List[Row]:
        """Rows (quantity, unit, full, model, ratio model/full)."""
        return list(self.design_rows) + list(self.solve_rows)

    def __str__(self) -> str:
        def fmt(v: Any) -> str:
            if v is None:
                return ""
            if isinstance(v, str):
                return v
            return "-" if not math.isfinite(v) else f"{v:.4g}"

        w = max(len(r.quantity) for r in self.table()) + 2
        head = f"{'quantity':<{w}}{'unit':<8}{'full':>12}{'model':>12}{'model/full':>12}"
        lines = [
            f"scale-up {self.name}: {self.full.geometry}, full scale D = {self.full.D:g} m, d = {self.full.d:g} m;"
            f" model scale D = {self.model.D:g} m, d = {self.model.d:g} m; dilatancy a = "
            f"{self.full.dilatancy_slope:g}, eps_min = {self.full.eps_min:g}",
            (
                f"  rheology of the solves: mu = {self.rheology['mu_0']:.4g} + {self.rheology['b_mu']:.4g} I "
                f"({self.rheology['how']}), wall mu_w = {self.full.wall_friction:g}, "
                f"{self.rheology['cells']} cells"
                if self.full_result is not None
                else "  closed form only (no MovingBed solves)"
            ),
            head,
            "-" * len(head),
        ]
        sections = [("closed form (T6.3-6.22)", self.design_rows), ("granular.MovingBed", self.solve_rows)]
        for title, rows in sections:
            if not rows:
                continue
            lines.append(f"[{title}]")
            for r in rows:
                ratio = ("same" if r.full == r.model else "CHANGES") if isinstance(r.full, str) else fmt(r.ratio)
                lines.append(f"{r.quantity:<{w}}{r.unit:<8}{fmt(r.full):>12}{fmt(r.model):>12}{ratio:>12}")
        lines.append(f"regime change: {'YES' if self.regime_change else 'no'}: {self.regime_message}")
        lines += [f"warning: {m}" for m in self.warnings]
        return "\n".join(lines)

    def as_dict(self) -> Dict[str, Any]:
        """Everything as plain Python values (Results as their diagnostics)."""

        def scale(design: ScaleDesign, result: Optional[Result]) -> Dict[str, Any]:
            return {
                "design": design.as_dict(),
                "state": dataclasses.asdict(design.state),
                "solve": None if result is None else dict(result.diagnostics),
            }

        return {
            "name": self.name,
            "full": scale(self.full, self.full_result),
            "model": scale(self.model, self.model_result),
            "rheology": dict(self.rheology),
            "table": [r._asdict() for r in self.table()],
            "regime_change": self.regime_change,
            "regime_message": self.regime_message,
            "warnings": list(self.warnings),
        }

    def to_csv(self, path: PathLike, comm: Any = None) -> Path:
        """write_csv(path, {name: self})."""
        return write_csv(path, {self.name: self}, comm)

    def to_hdf5(self, path: PathLike, comm: Any = None) -> Path:
        """write_hdf5(path, {name: self})."""
        return write_hdf5(path, {self.name: self}, comm)


def _regimes(full: ScaleDesign, model: ScaleDesign, rf: Optional[Result], rm: Optional[Result]):
    sf, sm = full.state, model.state

    def dominant(st: DesignState) -> str:
        return "inertial" if st.ergun_inertial_ratio > 1 else "viscous"

    changed = sf.ergun_regime != sm.ergun_regime or dominant(sf) != dominant(sm)
    text = (
        f"Ergun regime in the plug: full scale {sf.ergun_regime} (Re_p {sf.reynolds:.4g}, inertial/viscous "
        f"{sf.ergun_inertial_ratio:.3g}), model scale {sm.ergun_regime} (Re_p {sm.reynolds:.4g}, "
        f"inertial/viscous {sm.ergun_inertial_ratio:.3g})"
    )
    if rf is not None and rm is not None:
        df, dm = rf.diagnostics, rm.diagnostics
        changed = changed or df["ergun_regime"] != dm["ergun_regime"]
        text += (
            f"; over the section (solve): full scale {df['ergun_regime']} (Re_p {df['Re_p_min']:.4g}-"
            f"{df['Re_p_max']:.4g}), model scale {dm['ergun_regime']} (Re_p {dm['Re_p_min']:.4g}-"
            f"{dm['Re_p_max']:.4g})"
        )
    if changed:
        text += (
            f". The gas is {dominant(sf)}-dominated at full scale and {dominant(sm)}-dominated at model scale: "
            "U scales as d^2 DP/L in the viscous and as sqrt(d DP/L) in the inertial limit (T6.16-6.22), "
            "so gas velocities, residence times and bypass do not scale alike"
        )
    return changed, text


def _warnings(full: ScaleDesign, model: ScaleDesign, rf: Optional[Result], rm: Optional[Result]) -> List[str]:
    out = []
    rd = (full.d / full.D) / (model.d / model.D)
    if abs(rd - 1.0) > SIMILARITY_TOLERANCE:
        out.append(
            f"d/D differs between the scales ({full.d / full.D:.4g} full, {model.d / model.D:.4g} model): "
            "the shear band fills a different share of the bed"
        )
    for label, design, r in (("full scale", full, rf), ("model scale", model, rm)):
        margin = (
            r.diagnostics["fluidisation_margin"]
            if r is not None
            else 1.0 / design.state.band_fluidisation_ratio
            if design.pressure_gradient > 0
            else math.inf
        )
        if margin < FLUIDISATION_WARNING:
            out.append(
                f"{label}: DP/L is {100 / margin:.3g} % of the fluidisation gradient of the loosest "
                f"packing (margin (rho_s - rho_g)(1 - eps) g / (DP/L) = {margin:.4g} < "
                f"{FLUIDISATION_WARNING:g})"
            )
        if r is not None and r.diagnostics["gas_reverses_at_centre"]:
            out.append(f"{label}: the gas does not rise at the centre (the descending solids drag it down)")
    if rf is not None:
        band = _solve_quantities(full, rf)["band"]
        if abs(band / full.shear_band_width - 1.0) > BAND_WIDTH_TOLERANCE:
            out.append(
                f"full scale: the solved shear band ({band / full.d:.3g} d) differs from the design's "
                f"Delta_sb ({full.shear_band_width / full.d:.3g} d): "
                + (
                    "the dilated band weighs less, so the stress ratio reaches mu_0 further from the wall"
                    if band > full.shear_band_width
                    else "mu_0 yields nearer the wall than the design's band edge"
                )
            )
    if rf is not None and rm is not None:
        qf, qm = _solve_quantities(full, rf), _solve_quantities(model, rm)
        # The band width relative to its own size, the slip as a share of
        # the plug velocity (a vanishing slip has no relative error).
        for key, what, scale in (
            ("band_d", "shear band width / d", qf["band_d"]),
            ("slip_fraction", "slip fraction", 1.0),
        ):
            if abs(qm[key] - qf[key]) > SIMILARITY_TOLERANCE * scale:
                out.append(f"the solids do not scale alike: {what} {qf[key]:.4g} full, {qm[key]:.4g} model")
        ef, em = rf.diagnostics["porosity_band_mean"], rm.diagnostics["porosity_band_mean"]
        if abs(em / ef - 1.0) > SIMILARITY_TOLERANCE:
            out.append(f"the solids do not scale alike: band porosity {ef:.4g} full, {em:.4g} model")
    return out


def compare(
    full: ScaleDesign,
    model: Optional[ScaleDesign] = None,
    *,
    d_model: Optional[float] = None,
    D_model: Optional[float] = None,
    mu_0: Optional[float] = None,
    b_mu: Optional[float] = None,
    cells: int = 200,
    grading: float = 2.0,
    solve: bool = True,
    name: str = "scaleup",
) -> ScaleUpReport:
    """Compare a full-scale design with its model scale.

    model: a ScaleDesign, or None for model_operating_point(full, d_model,
        D_model).
    mu_0, b_mu: the linear mu(I) of the solves, the same at both scales
        (internal friction is kept). MODELS 6 prints none. Defaults: mu_0 =
        mu_w (1 - 2 Delta_sb/D), the friction at which the fully developed
        stress ratio tau/p = mu_w x/b (uniform density) yields at the
        design's band edge; b_mu calibrated (calibrate_b_mu) so that the
        full-scale solve has the design's slip fraction.
    cells, grading: MovingBed's grid.
    solve: False for the closed form only (no MovingBed).

    Each scale is solved as granular.MovingBed(geometry, half_width D/2,
    a Coulomb wall mu_w, ErgunLaw(eta_g, rho_g, d), grains d, rho_s,
    phi_max = 1 - eps_min, dilatancy slope a) at Fr_s = v_s/sqrt(g d) (its
    mass-weighted mean velocity) and the design's DP/L.

    A scale that cannot be solved raises the solver's SolverError or
    ValueError, its message prefixed with the scale ("model scale: ...").
    """
    if model is None:
        if d_model is None:
            raise ValueError("give a model ScaleDesign or d_model (and optionally D_model)")
        model = model_operating_point(full, d_model, D_model)
    elif d_model is not None or D_model is not None:
        raise ValueError("give either a model ScaleDesign or d_model/D_model, not both")
    if model.geometry != full.geometry:
        raise ValueError(f"model geometry {model.geometry!r} differs from the full scale's {full.geometry!r}")
    how = []
    if mu_0 is None:
        mu_0 = full.wall_friction * (1.0 - 2.0 * full.shear_band_width / full.D)
        how.append("mu_0 yields at the design band edge")
    mu_0 = _check("mu_0", mu_0, _finite(mu_0) and mu_0 > 0, "(0, inf)")
    rf = rm = None
    if solve:
        if b_mu is None:
            _check(
                "mu_0",
                mu_0,
                mu_0 < full.wall_friction,
                f"(0, mu_w = {full.wall_friction!r}) for a wall shear band whose slip calibrates b_mu "
                "(give b_mu for a plug sliding as a whole)",
            )
            try:
                b_mu = calibrate_b_mu(full, mu_0, cells, grading)
            except (SolverError, ValueError) as err:
                raise type(err)(f"full scale: calibrating b_mu: {err}") from err
            how.append("b_mu gives the design slip fraction at full scale")
        b_mu = _check("b_mu", b_mu, _finite(b_mu) and b_mu > 0, "(0, inf)")
        results = []
        for label, design in (("full scale", full), ("model scale", model)):
            try:
                results.append(_solve(design, mu_0, b_mu, cells, grading))
            except (SolverError, ValueError) as err:
                raise type(err)(f"{label}: {err}") from err
        rf, rm = results
    rheology = {
        "mu_0": mu_0,
        "b_mu": math.nan if b_mu is None else float(b_mu),
        "how": "; ".join(how) if how else "given",
        "cells": int(cells),
        "grading": float(grading),
    }
    design_rows = _rows(_design_rows(full), _design_rows(model))
    solve_rows = _rows(_solve_rows(full, rf, rheology), _solve_rows(model, rm, rheology)) if solve else []
    changed, message = _regimes(full, model, rf, rm)
    return ScaleUpReport(
        name=name,
        full=full,
        model=model,
        full_result=rf,
        model_result=rm,
        rheology=rheology,
        design_rows=design_rows,
        solve_rows=solve_rows,
        regime_change=changed,
        regime_message=message,
        warnings=_warnings(full, model, rf, rm),
    )


# -- files ------------------------------------------------------------------------


def _reports(reports: Union[ScaleUpReport, Mapping[str, ScaleUpReport]]) -> Dict[str, ScaleUpReport]:
    if isinstance(reports, ScaleUpReport):
        return {reports.name: reports}
    out = dict(reports)
    for key in out:
        if not isinstance(key, str) or not key or "/" in key or key in (".", ".."):
            raise ValueError(f"case name {key!r} is invalid: names must be non-empty strings without '/'")
    return out


def _on_rank0(path: Path, write, comm: Any) -> Path:
    """Run write(tmp) on rank 0, rename tmp to path; every rank returns once
    the file exists, or raises rank 0's error (as Result.save does)."""

    def action():
        tmp = path.with_name(f"{path.name}.tmp-{os.getpid()}")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            write(tmp)
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise

    on_rank_zero(action, path, comm)
    return path


def _csv_value(v: Any) -> str:
    if v is None:
        return ""
    return v if isinstance(v, str) else repr(float(v))


def write_csv(path: PathLike, reports: Union[ScaleUpReport, Mapping[str, ScaleUpReport]], comm: Any = None) -> Path:
    """One CSV of the tables: columns case, quantity, unit, full, model,
    ratio (numbers as Python's shortest round-trip repr; text as is; an
    empty ratio for text rows). Rank 0 writes (collective over comm)."""
    cases = _reports(reports)

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["case", "quantity", "unit", "full", "model", "ratio"])
            for name, rep in cases.items():
                for r in rep.table():
                    w.writerow([name, r.quantity, r.unit, _csv_value(r.full), _csv_value(r.model), _csv_value(r.ratio)])

    return _on_rank0(Path(path), write, comm)


def _attrs(group: Any, values: Mapping[str, Any]) -> None:
    for key, v in values.items():
        group.attrs[key] = "" if v is None else v


def write_hdf5(path: PathLike, reports: Union[ScaleUpReport, Mapping[str, ScaleUpReport]], comm: Any = None) -> Path:
    """One HDF5 file, a group per case::

        /                          attrs format="granular.scaleup", format_version, version
        /<case>                    attrs name, regime_change, regime_message, warnings (JSON), rheology (JSON)
        /<case>/table              quantity, unit (text); full, model, ratio (float, NaN for text);
                                   full_text, model_text (text rows, "" for numbers)
        /<case>/<full|model>/design     attrs: the inputs
        /<case>/<full|model>/state      attrs: the closed-form state
        /<case>/<full|model>/solve      attrs: the MovingBed diagnostics; datasets x and the fields

    Rank 0 writes (collective over comm); read it with read_hdf5."""
    import h5py

    import granular

    cases = _reports(reports)
    text = h5py.string_dtype()

    def num(v: Any) -> float:
        return math.nan if v is None or isinstance(v, str) else float(v)

    def write(tmp: Path) -> None:
        with h5py.File(tmp, "w", track_order=True) as f:
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["version"] = granular.__version__
            for name, rep in cases.items():
                g = f.create_group(name, track_order=True)
                _attrs(
                    g,
                    {
                        "name": rep.name,
                        "regime_change": bool(rep.regime_change),
                        "regime_message": rep.regime_message,
                        "warnings": json.dumps(rep.warnings),
                        "rheology": json.dumps(rep.rheology, allow_nan=True),
                    },
                )
                rows = rep.table()
                t = g.create_group("table", track_order=True)
                t.create_dataset("quantity", data=[r.quantity for r in rows], dtype=text)
                t.create_dataset("unit", data=[r.unit for r in rows], dtype=text)
                for col in ("full", "model", "ratio"):
                    t.create_dataset(col, data=np.array([num(getattr(r, col)) for r in rows], dtype=float))
                for col in ("full", "model"):
                    t.create_dataset(
                        f"{col}_text",
                        dtype=text,
                        data=[v if isinstance(v := getattr(r, col), str) else "" for r in rows],
                    )
                for label, design, result in (
                    ("full", rep.full, rep.full_result),
                    ("model", rep.model, rep.model_result),
                ):
                    s = g.create_group(label, track_order=True)
                    _attrs(s.create_group("design", track_order=True), design.as_dict())
                    _attrs(s.create_group("state", track_order=True), dataclasses.asdict(design.state))
                    if result is not None:
                        sol = s.create_group("solve", track_order=True)
                        _attrs(sol, {k: v for k, v in result.diagnostics.items() if not isinstance(v, np.ndarray)})
                        sol.create_dataset("x", data=result.grid["x"])
                        for key, arr in result.fields.items():
                            sol.create_dataset(key, data=arr)

    return _on_rank0(Path(path), write, comm)


def read_hdf5(path: PathLike) -> Dict[str, Dict[str, Any]]:
    """The cases of a file written by write_hdf5: {case: {"table": [Row],
    "regime_change", "regime_message", "warnings", "rheology", "full",
    "model"}}, each scale {"design", "state", "solve" (attrs, or None),
    "fields" (arrays)}."""
    import h5py

    def plain(v: Any) -> Any:
        if isinstance(v, bytes):
            return v.decode()
        return v.item() if isinstance(v, np.generic) else v

    out: Dict[str, Dict[str, Any]] = {}
    with h5py.File(path, "r") as f:
        fmt = plain(f.attrs.get("format"))
        if fmt != FORMAT:
            raise ValueError(f"{path} is not a granular scale-up file (format {fmt!r}, expected {FORMAT!r})")
        for name, g in f.items():
            t = g["table"]
            strs = {k: [plain(v) for v in t[k][()]] for k in ("quantity", "unit", "full_text", "model_text")}
            nums = {k: t[k][()] for k in ("full", "model", "ratio")}
            rows = []
            for i, q in enumerate(strs["quantity"]):
                full = strs["full_text"][i] or float(nums["full"][i])
                model = strs["model_text"][i] or float(nums["model"][i])
                ratio = None if isinstance(full, str) else float(nums["ratio"][i])
                rows.append(Row(q, strs["unit"][i], full, model, ratio))
            case = {
                "table": rows,
                "regime_change": bool(g.attrs["regime_change"]),
                "regime_message": plain(g.attrs["regime_message"]),
                "warnings": json.loads(plain(g.attrs["warnings"])),
                "rheology": json.loads(plain(g.attrs["rheology"])),
            }
            for label in ("full", "model"):
                s = g[label]
                solve = s.get("solve")
                case[label] = {
                    "design": {k: plain(v) for k, v in s["design"].attrs.items()},
                    "state": {k: plain(v) for k, v in s["state"].attrs.items()},
                    "solve": None if solve is None else {k: plain(v) for k, v in solve.attrs.items()},
                    "fields": {} if solve is None else {k: d[()] for k, d in solve.items()},
                }
            out[name] = case
    return out


__all__ = [
    "ScaleDesign",
    "DesignState",
    "ScaleUpReport",
    "Row",
    "model_operating_point",
    "compare",
    "calibrate_b_mu",
    "write_csv",
    "write_hdf5",
    "read_hdf5",
    "DEFAULT_BAND_WIDTH_D",
    "FLUIDISATION_WARNING",
    "SIMILARITY_TOLERANCE",
    "BAND_WIDTH_TOLERANCE",
]
