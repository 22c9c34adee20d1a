"""Generalised-Newtonian viscosities eta(|gd|, p) for the 2D solver, with
the regularisation at vanishing shear (MODELS 2.7): |gd| -> sqrt(|gd|^2 +
gd_min^2) and an optional cap eta_max (applied smoothly)."""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from granular import _cpp
from granular.rheology import FrictionLaw


def _positive(name, v, unit, allow_zero=False):
    ok = (v >= 0 if allow_zero else v > 0) and math.isfinite(v)
    if not ok:
        raise ValueError(f"{name} = {v!r} is outside its valid range {'[0' if allow_zero else '(0'}, inf) {unit}")
    return float(v)


class Viscosity:
    """Base: holds the native law; ``viscosity(gd, p)`` evaluates it."""

    _cpp: "_cpp.fv.GeneralizedNewtonian"

    def __call__(self, shear_rate, p=0.0) -> np.ndarray:
        gd = np.atleast_1d(np.asarray(shear_rate, float))
        return self._cpp(gd, np.broadcast_to(np.asarray(p, float), gd.shape))

    def with_regularisation(self, shear_rate_min: float) -> "Viscosity":
        raise NotImplementedError

    @property
    def reference_viscosity(self) -> float:
        raise NotImplementedError

    def describe(self) -> dict:
        return dict(self._params, law=type(self).__name__)


class Newtonian(Viscosity):
    def __init__(self, viscosity: float):
        self._params = {"viscosity": _positive("viscosity", viscosity, "Pa s")}
        self._cpp = _cpp.fv.GeneralizedNewtonian("newtonian", viscosity=self._params["viscosity"])

    @property
    def reference_viscosity(self):
        return self._params["viscosity"]


class Bingham(Viscosity):
    """``tau = tau_y + eta_p |gd|`` where it yields; regularised
    ``eta = eta_p + tau_y / sqrt(|gd|^2 + gd_min^2)``."""

    def __init__(self, plastic_viscosity: float, yield_stress: float, shear_rate_min: float):
        self._params = {
            "plastic_viscosity": _positive("plastic_viscosity", plastic_viscosity, "Pa s"),
            "yield_stress": _positive("yield_stress", yield_stress, "Pa", allow_zero=True),
            "shear_rate_min": _positive("shear_rate_min", shear_rate_min, "1/s"),
        }
        self._cpp = _cpp.fv.GeneralizedNewtonian(
            "bingham",
            viscosity=self._params["plastic_viscosity"],
            yield_stress=self._params["yield_stress"],
            shear_rate_min=self._params["shear_rate_min"],
        )

    def with_regularisation(self, shear_rate_min):
        p = self._params
        return Bingham(p["plastic_viscosity"], p["yield_stress"], shear_rate_min)

    @property
    def reference_viscosity(self):
        return self._params["plastic_viscosity"]


class HerschelBulkley(Viscosity):
    """``tau = tau_y + K |gd|^n`` where it yields, regularised like Bingham."""

    def __init__(self, consistency: float, exponent: float, yield_stress: float = 0.0, shear_rate_min: float = 1e-6):
        if not (0 < exponent <= 3):
            raise ValueError(f"exponent = {exponent!r} is outside its valid range (0, 3]")
        self._params = {
            "consistency": _positive("consistency", consistency, "Pa s^n"),
            "exponent": float(exponent),
            "yield_stress": _positive("yield_stress", yield_stress, "Pa", allow_zero=True),
            "shear_rate_min": _positive("shear_rate_min", shear_rate_min, "1/s"),
        }
        self._cpp = _cpp.fv.GeneralizedNewtonian("herschel_bulkley", **{k: v for k, v in self._params.items()})

    def with_regularisation(self, shear_rate_min):
        p = dict(self._params, shear_rate_min=shear_rate_min)
        return HerschelBulkley(**p)

    @property
    def reference_viscosity(self):
        return self._params["consistency"]


class MuIViscosity(Viscosity):
    """mu(I) as a viscosity, ``eta = mu(I) p / |gd|`` with ``I = |gd| d /
    sqrt(p / rho_p)``, regularised by gd_min and capped at eta_max;
    ``viscosity_min`` [Pa s] is added to it (default none): mu(I) vanishes
    where the pressure does (a free outlet, the free-fall arch above an
    orifice), and the floor keeps the momentum equations well posed there.
    ``pressure_smoothing`` [Pa] smooths the pressure's positive part that
    mu(I) takes, p_+ = (p + sqrt(p^2 + s^2)) / 2 (default none: max(p, 0)),
    whose kink where a free fall meets the dense flow stalls Newton; one
    grain layer's weight rho g d is a scale a continuum does not resolve."""

    def __init__(
        self,
        law: FrictionLaw,
        d: float,
        rho_p: float,
        shear_rate_min: float,
        viscosity_max: Optional[float] = None,
        viscosity_min: Optional[float] = None,
        pressure_smoothing: Optional[float] = None,
    ):
        if not isinstance(law, FrictionLaw):
            raise ValueError(f"law must be a granular.rheology.FrictionLaw, got {type(law).__name__}")
        self.law = law
        self._params = {
            "friction_law": law.as_dict(),
            "d": _positive("d", d, "m"),
            "rho_p": _positive("rho_p", rho_p, "kg/m^3"),
            "shear_rate_min": _positive("shear_rate_min", shear_rate_min, "1/s"),
            "viscosity_max": 0.0 if viscosity_max is None else _positive("viscosity_max", viscosity_max, "Pa s"),
            "viscosity_min": 0.0 if viscosity_min is None else _positive("viscosity_min", viscosity_min, "Pa s"),
            "pressure_smoothing": 0.0
            if pressure_smoothing is None
            else _positive("pressure_smoothing", pressure_smoothing, "Pa"),
        }
        p = self._params
        if p["viscosity_max"] and not p["viscosity_min"] < p["viscosity_max"]:
            raise ValueError(
                f"viscosity_min = {viscosity_min!r} is outside its valid range "
                f"(0, viscosity_max = {viscosity_max}) Pa s"
            )
        self._cpp = _cpp.fv.GeneralizedNewtonian(
            "mu_i",
            law=law._cpp,
            d=p["d"],
            rho_p=p["rho_p"],
            shear_rate_min=p["shear_rate_min"],
            viscosity_max=p["viscosity_max"],
            viscosity_min=p["viscosity_min"],
            pressure_smoothing=p["pressure_smoothing"],
        )

    def with_regularisation(self, shear_rate_min):
        p = self._params
        return MuIViscosity(
            self.law,
            p["d"],
            p["rho_p"],
            shear_rate_min,
            p["viscosity_max"] or None,
            p["viscosity_min"] or None,
            p["pressure_smoothing"] or None,
        )

    @property
    def reference_viscosity(self):
        p = self._params
        return p["viscosity_max"] if p["viscosity_max"] > 0 else p["rho_p"] * p["d"] ** 2 * p["shear_rate_min"]


class GranularTemperatureModel(Viscosity):
    """The fluctuating-energy model of MODELS 2.5 (thesis ch. 3),
    incompressible form: a pseudo-fluid with the Eyring viscosity ``eta =
    rho d^2 eta_0 exp(theta_star / theta)`` and conductivity ``k = rho d^2
    k_0``, theta from ``(3/2) rho v.grad theta = div(k grad theta) + |gd|
    (tau - mu p)`` (shear heating less frictional cooling). The viscosity is
    capped smoothly at viscosity_max (jammed zones), the regularisation that
    continuation lowers (``with_regularisation`` sets the cap); the cooling
    uses ``sqrt(|gd|^2 + gd_min^2) - gd_min`` for |gd| (smooth at rest,
    where jammed zones sit).

    Defaults: thesis Table 3.1 (converging-hopper silo): mu = 0.3,
    theta_star = 10 (in units of theta), eta_0 = k_0 = 1 1/s, rho = 1000
    kg/m^3, d = 3 mm.
    """

    def __init__(
        self,
        rho: float = 1000.0,
        d: float = 3e-3,
        eta_0: float = 1.0,
        k_0: float = 1.0,
        theta_star: float = 10.0,
        friction: float = 0.3,
        viscosity_max: float = 1e6,
        shear_rate_min: float = 1e-3,
    ):
        self._params = {
            "rho": _positive("rho", rho, "kg/m^3"),
            "d": _positive("d", d, "m"),
            "eta_0": _positive("eta_0", eta_0, "1/s"),
            "k_0": _positive("k_0", k_0, "1/s"),
            "theta_star": _positive("theta_star", theta_star, "m^2/s^2"),
            "friction": _positive("friction", friction, "", allow_zero=True),
            "viscosity_max": _positive("viscosity_max", viscosity_max, "Pa s"),
            "shear_rate_min": _positive("shear_rate_min", shear_rate_min, "1/s"),
        }
        self._cpp = _cpp.fv.TemperatureModel2D(**self._params)

    def viscosity(self, theta) -> np.ndarray:
        """eta(theta) with the smooth cap: the law the solver evaluates
        (granular.rheology.EyringTemperatureModel, one implementation)."""
        return np.asarray(self.law.viscosity(theta), float)

    @property
    def law(self):
        """The Eyring law (granular.rheology.EyringTemperatureModel) with this
        model's constants and the smooth cap at viscosity_max."""
        from granular.rheology import EyringTemperatureModel, Regularization

        p = self._params
        return EyringTemperatureModel(
            rho=p["rho"],
            d=p["d"],
            eta_0=p["eta_0"],
            k_0=p["k_0"],
            theta_star=p["theta_star"],
            mu=p["friction"],
            regularization=Regularization(eta_max=p["viscosity_max"], cap_form="smooth"),
        )

    def __call__(self, shear_rate, p=0.0):
        raise ValueError("the granular-temperature viscosity depends on theta: use viscosity(theta)")

    def with_regularisation(self, viscosity_max):
        return GranularTemperatureModel(**dict(self._params, viscosity_max=float(viscosity_max)))

    @property
    def reference_viscosity(self):
        return self._params["viscosity_max"]

    @property
    def conductivity(self) -> float:
        p = self._params
        return p["rho"] * p["d"] ** 2 * p["k_0"]
