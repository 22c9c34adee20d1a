"""Compressible mixing-length closure with phi as the state variable
(MODELS 2.4, thesis ch. 2)."""

from __future__ import annotations

from typing import Optional

from granular import _cpp
from granular import _validate as _v
from granular._vectorize import ArrayLike
from granular.rheology.friction import FrictionLaw
from granular.rheology.regularization import Regularization


class PhiClosure:
    """``eta = rho_p d^2 f(phi)^2 |gd|``, ``p = rho_p h(phi) (d |gd|)^2``,
    ``G = f^2/h = mu*``, ``F = h^-1/2 = I``, in the Pouliquen form
    ``F(phi) = (phi_max - phi)/(phi_max - phi_min)``, ``G(phi) = mu(F(phi))``:
    mu(I) plus linear dilatancy with phi as the unknown (T2.29-2.30).

    Parameters
    ----------
    law: friction law giving G = mu(F).
    phi_max, phi_min: solid fractions, 0 < phi_min < phi_max <= 1.
    d: grain diameter [m]; rho_p: grain density [kg/m^3].
    regularization: caps the viscosity as phi -> phi_max.

    Domain: phi_min <= phi < phi_max (ValueError outside). As phi -> phi_max
    pressure and viscosity diverge and G -> mu(0).
    """

    def __init__(
        self,
        law: FrictionLaw,
        phi_max: float,
        phi_min: float,
        d: float,
        rho_p: float,
        regularization: Optional[Regularization] = None,
    ):
        a = _v.arguments(
            _v.LAWS["PhiClosure"],
            {
                "law": law,
                "phi_max": phi_max,
                "phi_min": phi_min,
                "d": d,
                "rho_p": rho_p,
                "regularization": regularization,
            },
        )
        if not a["phi_min"] < a["phi_max"]:
            raise ValueError(f"phi_min = {phi_min!r} is outside its valid range (0, phi_max) = (0, {a['phi_max']!r})")
        self.law = law
        self.phi_max, self.phi_min = a["phi_max"], a["phi_min"]
        self.d, self.rho_p = a["d"], a["rho_p"]
        self.regularization = regularization or Regularization()
        self._cpp = _cpp.rheology.PhiClosure(
            law._cpp, self.phi_max, self.phi_min, self.d, self.rho_p, self.regularization._cpp
        )

    def F(self, phi: ArrayLike):
        """F(phi) = I."""
        return _v.law_value(self._cpp.F, phi=phi)

    def G(self, phi: ArrayLike):
        """G(phi) = tau/p."""
        return _v.law_value(self._cpp.G, phi=phi)

    def h(self, phi: ArrayLike):
        return _v.law_value(self._cpp.h, phi=phi)

    def f(self, phi: ArrayLike):
        """Mixing length over d."""
        return _v.law_value(self._cpp.f, phi=phi)

    def dF_dphi(self, phi: ArrayLike):
        return _v.law_derivatives(self._cpp.F, phi=phi)[0]

    def dG_dphi(self, phi: ArrayLike):
        return _v.law_derivatives(self._cpp.G, phi=phi)[0]

    def pressure(self, phi: ArrayLike, shear_rate: ArrayLike):
        """Equation of state p(phi, |gd|) [Pa]."""
        return _v.law_value(self._cpp.pressure, phi=phi, shear_rate=shear_rate)

    def pressure_derivatives(self, phi: ArrayLike, shear_rate: ArrayLike):
        """(dp/dphi, dp/dgd)."""
        return _v.law_derivatives(self._cpp.pressure, phi=phi, shear_rate=shear_rate)

    def viscosity(self, phi: ArrayLike, shear_rate: ArrayLike):
        """eta(phi, |gd|) [Pa s], regularised."""
        return _v.law_value(self._cpp.viscosity, phi=phi, shear_rate=shear_rate)

    def viscosity_derivatives(self, phi: ArrayLike, shear_rate: ArrayLike):
        """(d eta/d phi, d eta/d gd)."""
        return _v.law_derivatives(self._cpp.viscosity, phi=phi, shear_rate=shear_rate)

    def solid_fraction(self, p: ArrayLike, shear_rate: ArrayLike):
        """Inverse of the equation of state: phi from p [Pa] and |gd| [1/s]."""
        return _v.law_value(self._cpp.solid_fraction, p=p, shear_rate=shear_rate)

    def solid_fraction_from_inertial_number(self, I: ArrayLike):
        """Inverse of F: phi(I), I in [0, 1]."""
        return _v.law_value(self._cpp.solid_fraction_from_inertial_number, I=I)

    def as_dict(self) -> dict:
        return {
            "law": self.law.as_dict(),
            "phi_max": self.phi_max,
            "phi_min": self.phi_min,
            "d": self.d,
            "rho_p": self.rho_p,
            "regularization": self.regularization.as_dict(),
        }


__all__ = ["PhiClosure"]
