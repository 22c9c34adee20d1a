"""The viscoplastic mu(I) rheology of a material, and linear dilatancy
(MODELS 2.1-2.3, 2.7)."""

from __future__ import annotations

from typing import Optional

from granular import _cpp
from granular import _validate as _v
from granular._vectorize import ArrayLike
from granular.rheology.friction import FrictionLaw
from granular.rheology.regularization import Regularization


class InertialRheology:
    """mu(I) rheology: ``I = |gd| d / sqrt(p/rho_p)``, ``tau = mu(I) p``,
    ``eta = mu(I) p / |gd|``, regularised at vanishing shear.

    Parameters
    ----------
    law: the friction law mu(I).
    d: grain diameter [m], > 0.
    rho_p: grain material density [kg/m^3], > 0.
    regularization: see :class:`Regularization`; without one, a zero shear
        rate raises ValueError (infinite viscosity).

    Inputs: pressure p [Pa] > 0, shear rate gd [1/s] >= 0, stress tau [Pa].
    """

    def __init__(self, law: FrictionLaw, d: float, rho_p: float, regularization: Optional[Regularization] = None):
        a = _v.arguments(
            _v.LAWS["InertialRheology"], {"law": law, "d": d, "rho_p": rho_p, "regularization": regularization}
        )
        self.law = law
        self.d, self.rho_p = a["d"], a["rho_p"]
        self.regularization = regularization or Regularization()
        self._cpp = _cpp.rheology.InertialRheology(law._cpp, self.d, self.rho_p, self.regularization._cpp)

    def inertial_number(self, p: ArrayLike, shear_rate: ArrayLike):
        """I from pressure [Pa] and (raw) shear rate [1/s]."""
        return _v.law_value(self._cpp.inertial_number, p=p, shear_rate=shear_rate)

    def viscosity(self, p: ArrayLike, shear_rate: ArrayLike):
        """Regularised apparent viscosity [Pa s]."""
        return _v.law_value(self._cpp.viscosity, p=p, shear_rate=shear_rate)

    def viscosity_derivatives(self, p: ArrayLike, shear_rate: ArrayLike):
        """(d eta/d p, d eta/d shear_rate)."""
        return _v.law_derivatives(self._cpp.viscosity, p=p, shear_rate=shear_rate)

    def shear_stress(self, p: ArrayLike, shear_rate: ArrayLike):
        """Regularised shear stress ``eta(p, gd) gd`` [Pa]."""
        return _v.law_value(self._cpp.shear_stress, p=p, shear_rate=shear_rate)

    def shear_stress_derivatives(self, p: ArrayLike, shear_rate: ArrayLike):
        """(d tau/d p, d tau/d shear_rate)."""
        return _v.law_derivatives(self._cpp.shear_stress, p=p, shear_rate=shear_rate)

    def shear_rate(self, tau: ArrayLike, p: ArrayLike):
        """Inverse of the unregularised law: the shear rate [1/s] at which
        tau/p = mu*; 0 below yield."""
        return _v.law_value(self._cpp.shear_rate, tau=tau, p=p)

    def as_dict(self) -> dict:
        return {
            "law": self.law.as_dict(),
            "d": self.d,
            "rho_p": self.rho_p,
            "regularization": self.regularization.as_dict(),
        }


class LinearDilatancy:
    """Linear dilatancy ``phi(I) = phi_max - slope I`` down to ``phi_min``
    (MODELS 2.3; constant beyond, where the linear law no longer holds).

    Parameters
    ----------
    phi_max: densest (static) solid fraction, in (0, 1].
    phi_min: loosest solid fraction, in [0, phi_max).
    slope: dphi/dI magnitude, > 0; default ``phi_max - phi_min`` (phi_min
        reached at I = 1, thesis Table 2.1).
    """

    def __init__(self, phi_max: float, phi_min: float, slope: Optional[float] = None):
        a = _v.arguments(_v.LAWS["LinearDilatancy"], {"phi_max": phi_max, "phi_min": phi_min, "slope": slope})
        self.phi_max, self.phi_min = a["phi_max"], a["phi_min"]
        if not self.phi_min < self.phi_max:
            raise ValueError(f"phi_min = {phi_min!r} is outside its valid range [0, phi_max) = [0, {self.phi_max!r})")
        self.slope = self.phi_max - self.phi_min if a["slope"] is None else a["slope"]
        self._cpp = _cpp.rheology.LinearDilatancy(self.phi_max, self.phi_min, self.slope)

    @classmethod
    def from_porosity(cls, eps_min: float, a: float, eps_max: float = 1.0) -> "LinearDilatancy":
        """The porosity form ``eps = eps_min + a I`` (thesis T5.15, T6.7),
        saturating at eps_max."""
        v = _v.arguments(_v.LAWS["LinearDilatancy.from_porosity"], {"eps_min": eps_min, "a": a, "eps_max": eps_max})
        if not v["eps_max"] > v["eps_min"]:
            raise ValueError(f"eps_max = {eps_max!r} is outside its valid range (eps_min, 1] = ({v['eps_min']!r}, 1]")
        return cls(1.0 - v["eps_min"], 1.0 - v["eps_max"], v["a"])

    @property
    def I_saturation(self) -> float:
        """The inertial number at which phi_min is reached."""
        return self._cpp.I_saturation

    def solid_fraction(self, I: ArrayLike):
        """phi(I) for I >= 0."""
        return _v.law_value(self._cpp.solid_fraction, I=I)

    def porosity(self, I: ArrayLike):
        """eps(I) = 1 - phi(I)."""
        return 1.0 - self.solid_fraction(I)

    def dphi_dI(self, I: ArrayLike):
        return _v.law_derivatives(self._cpp.solid_fraction, I=I)[0]

    def inertial_number(self, phi: ArrayLike):
        """The inverse I(phi), phi in [phi_min, phi_max]."""
        return _v.law_value(self._cpp.inertial_number, phi=phi)

    def as_dict(self) -> dict:
        return {"phi_max": self.phi_max, "phi_min": self.phi_min, "slope": self.slope}


__all__ = ["InertialRheology", "LinearDilatancy"]
