"""Interstitial gas through a packed or slowly moving bed (MODELS 5; thesis
T5.5-5.8, T5.25-5.27): Ergun's law, Darcy's limit, fluidisation and the
fixed-bed axial dispersion of Wen & Fan."""

from __future__ import annotations

import numpy as np

from granular import _cpp
from granular import _validate as _v
from granular._vectorize import ArrayLike


class ErgunLaw:
    """``G = A U + B U |U|`` between the pressure gradient G = DP/L [Pa/m]
    and the superficial velocity U relative to the solids [m/s], with
    ``A = 150 eta_g (1 - eps)^2/(eps^3 d^2)`` and
    ``B = 1.75 rho_g (1 - eps)/(eps^3 d)``. ``rho_g = 0`` is Darcy's law.

    Parameters
    ----------
    eta_g: gas viscosity [Pa s], > 0.
    rho_g: gas density [kg/m^3], >= 0.
    d: particle diameter [m], > 0.
    """

    def __init__(self, eta_g: float = 1.8e-5, rho_g: float = 1.2, d: float = 1e-3):
        a = _v.arguments(_v.LAWS["ErgunLaw"], {"eta_g": eta_g, "rho_g": rho_g, "d": d})
        self.eta_g, self.rho_g, self.d = a["eta_g"], a["rho_g"], a["d"]
        self._cpp = _cpp.rheology.ErgunLaw(self.eta_g, self.rho_g, self.d)

    def pressure_gradient(self, U: ArrayLike, eps: ArrayLike):
        """G(U, eps) [Pa/m], odd in U."""
        return _v.law_value(self._cpp.pressure_gradient, U=U, eps=eps)

    def pressure_gradient_derivatives(self, U: ArrayLike, eps: ArrayLike):
        """(dG/dU, dG/deps)."""
        return _v.law_derivatives(self._cpp.pressure_gradient, U=U, eps=eps)

    def superficial_velocity(self, G: ArrayLike, eps: ArrayLike):
        """The inverse U(G, eps) [m/s] (the positive root for G > 0)."""
        return _v.law_value(self._cpp.superficial_velocity, pressure_gradient=G, eps=eps)

    def superficial_velocity_derivatives(self, G: ArrayLike, eps: ArrayLike):
        """(dU/dG, dU/deps)."""
        return _v.law_derivatives(self._cpp.superficial_velocity, pressure_gradient=G, eps=eps)

    def viscous_coefficient(self, eps: ArrayLike):
        return _v.law_value(self._cpp.viscous_coefficient, eps=eps)

    def inertial_coefficient(self, eps: ArrayLike):
        return _v.law_value(self._cpp.inertial_coefficient, eps=eps)

    def inertial_ratio(self, U: ArrayLike, eps: ArrayLike):
        """Inertial over viscous term, ``1.75 Re / (150 (1 - eps))``."""
        return _v.law_value(self._cpp.inertial_ratio, U=U, eps=eps)

    def regime(self, U: ArrayLike, eps: ArrayLike):
        """ "viscous" (inertial ratio < 0.1), "inertial" (> 10) or "mixed"."""
        r = np.asarray(self.inertial_ratio(U, eps))
        out = np.where(r < 0.1, "viscous", np.where(r > 10.0, "inertial", "mixed"))
        return str(out) if out.ndim == 0 else out

    def reynolds(self, U: ArrayLike):
        """Particle Reynolds number ``rho_g |U| d / eta_g``."""
        (u,) = _v.law_inputs({"U": U})[1]
        with np.errstate(over="ignore", invalid="ignore"):  # _finite names an overflow
            return _finite("reynolds", "U", u, self.rho_g * np.abs(u) * self.d / self.eta_g)

    def dimensionless_gradient(self, G: ArrayLike):
        """``DP' = G rho_g d^3 / eta_g^2`` (thesis T5.7)."""
        (g,) = _v.law_inputs({"G": G})[1]
        with np.errstate(over="ignore", invalid="ignore"):  # _finite names an overflow
            return _finite("dimensionless_gradient", "G", g, g * self.rho_g * self.d**3 / self.eta_g**2)

    def as_dict(self) -> dict:
        return {"law": "Ergun", "eta_g": self.eta_g, "rho_g": self.rho_g, "d": self.d}


def _finite(what: str, name: str, x: np.ndarray, out: np.ndarray):
    """``out`` (computed from the input ``x``) as a float or array;
    ValueError naming the input where it is not finite (an overflow)."""
    out = np.asarray(out, dtype=float)
    bad = ~np.isfinite(out)
    if bad.any():
        i = int(np.argmax(bad.reshape(-1)))
        raise ValueError(
            f"{what} is not finite at {name} = {np.broadcast_to(x, out.shape).reshape(-1)[i]:.6g}: "
            "outside the range where it is finite in double precision"
        )
    return float(out) if out.ndim == 0 else out


def fluidisation_gradient(rho_s: float, rho_g: float, eps: float, g: float = 9.81) -> float:
    """The pressure gradient [Pa/m] that carries the buoyant weight of a bed
    of porosity eps: ``(rho_s - rho_g)(1 - eps) g`` (T5.8)."""
    a = _v.arguments(_v.LAWS["fluidisation_gradient"], {"rho_s": rho_s, "rho_g": rho_g, "eps": eps, "g": g})
    out = _cpp.rheology.fluidisation_gradient(a["rho_s"], a["rho_g"], a["eps"], a["g"])
    return _finite("fluidisation_gradient", "rho_s", np.asarray(a["rho_s"]), out)


def wen_fan_peclet(reynolds: float, schmidt: float) -> float:
    """Particle Peclet number of fixed-bed axial dispersion (Wen & Fan):
    ``1/Pe = 0.3/(Sc Re) + 0.5/(1 + 3.8/(Sc Re))``."""
    specs = _v.LAWS["wen_fan_peclet"]
    re = specs["reynolds"].check("reynolds (Re_p)", reynolds)
    sc = specs["schmidt"].check("schmidt (Sc)", schmidt)
    return _cpp.rheology.wen_fan_peclet(re, sc)


__all__ = ["ErgunLaw", "fluidisation_gradient", "wen_fan_peclet"]
