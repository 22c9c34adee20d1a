"""Granular-temperature models (MODELS 2.5, 2.6): the Eyring pseudo-fluid and
its yield-stress variant with a pluggable f(T)."""

from __future__ import annotations

from typing import Callable, Optional

from granular import _cpp
from granular import _validate as _v
from granular._vectorize import ArrayLike
from granular.rheology.regularization import Regularization

#: Default viscosity cap of the Eyring model, as a multiple of its hot-limit
#: viscosity rho d^2 eta_0: a viscosity contrast of 1e6 between plug and band.
DEFAULT_EYRING_CONTRAST = 1e6


class EyringTemperatureModel:
    """``eta = rho d^2 eta_0 exp(theta_star/theta)``, ``k = rho d^2 k_0``,
    source ``Q = eta |gd|^2 - mu p |gd|`` (thesis T3.14, T3.16, T3.22-3.24).

    Parameters (thesis Table 3.1 values in brackets)
    ----------
    rho: bulk density [kg/m^3] [1000].
    d: grain diameter [m] [3e-3].
    eta_0, k_0: prefactors [1/s] [1, 1].
    theta_star: activation temperature, in units of theta [m^2/s^2] [10].
    mu: friction coefficient of the cooling term [-] [0.3].
    regularization: its eta_max caps the exponential, which would otherwise
        overflow; default cap ``1e6 rho d^2 eta_0``, hard.

    theta -> 0 gives eta -> eta_max; theta -> inf gives rho d^2 eta_0.
    """

    def __init__(
        self,
        rho: float = 1000.0,
        d: float = 3e-3,
        eta_0: float = 1.0,
        k_0: float = 1.0,
        theta_star: float = 10.0,
        mu: float = 0.3,
        regularization: Optional[Regularization] = None,
    ):
        a = _v.arguments(
            _v.LAWS["EyringTemperatureModel"],
            dict(rho=rho, d=d, eta_0=eta_0, k_0=k_0, theta_star=theta_star, mu=mu, regularization=regularization),
        )
        self.rho, self.d, self.eta_0, self.k_0 = a["rho"], a["d"], a["eta_0"], a["k_0"]
        self.theta_star, self.mu = a["theta_star"], a["mu"]
        if regularization is None:
            hot = self.rho * self.d**2 * self.eta_0
            regularization = Regularization(eta_max=DEFAULT_EYRING_CONTRAST * hot if hot > 0 else 1.0)
        self.regularization = regularization
        self._cpp = _cpp.rheology.EyringTemperatureModel(
            self.rho, self.d, self.eta_0, self.k_0, self.theta_star, self.mu, regularization._cpp
        )

    def _rho(self, rho):
        return self.rho if rho is None else rho

    def viscosity(self, theta: ArrayLike, rho: Optional[ArrayLike] = None):
        """eta(theta[, rho]) [Pa s], capped."""
        return _v.law_value(self._cpp.viscosity, theta=theta, rho=self._rho(rho))

    def viscosity_derivatives(self, theta: ArrayLike, rho: Optional[ArrayLike] = None):
        """(d eta/d theta, d eta/d rho)."""
        return _v.law_derivatives(self._cpp.viscosity, theta=theta, rho=self._rho(rho))

    def conductivity(self, rho: Optional[ArrayLike] = None):
        """k = rho d^2 k_0 [kg/(m s)]."""
        return _v.law_value(self._cpp.conductivity, rho=self._rho(rho))

    def energy_source(self, shear_rate: ArrayLike, p: ArrayLike, theta: ArrayLike, rho: Optional[ArrayLike] = None):
        """Q = eta |gd|^2 - mu p |gd| [W/m^3]."""
        return _v.law_value(self._cpp.energy_source, shear_rate=shear_rate, p=p, theta=theta, rho=self._rho(rho))

    def energy_source_derivatives(
        self, shear_rate: ArrayLike, p: ArrayLike, theta: ArrayLike, rho: Optional[ArrayLike] = None
    ):
        """(dQ/d gd, dQ/dp, dQ/d theta)."""
        return _v.law_derivatives(self._cpp.energy_source, shear_rate=shear_rate, p=p, theta=theta, rho=self._rho(rho))

    def temperature(self, eta: ArrayLike, rho: Optional[ArrayLike] = None):
        """Inverse of the capped viscosity: theta from eta [Pa s]."""
        return _v.law_value(self._cpp.temperature, eta=eta, rho=self._rho(rho))

    def as_dict(self) -> dict:
        return {
            "rho": self.rho,
            "d": self.d,
            "eta_0": self.eta_0,
            "k_0": self.k_0,
            "theta_star": self.theta_star,
            "mu": self.mu,
            "regularization": self.regularization.as_dict(),
        }


class TemperatureFunction:
    """f(T) of the yield-stress model: diverges as T -> 0; for Bagnold
    scaling tends to 1 as T -> inf. T in m^2/s^2."""

    _cpp: "_cpp.rheology.TemperatureFunction"

    def __call__(self, T: ArrayLike):
        return _v.law_value(self._cpp.evaluate, "f(T)", T=T)

    def derivative(self, T: ArrayLike):
        return _v.law_derivatives(self._cpp.evaluate, "df/dT", T=T)[0]


class PowerLawTemperatureFunction(TemperatureFunction):
    """``f(T) = prefactor (T/T_ref)^-exponent``."""

    def __init__(self, prefactor: float, exponent: float, T_ref: float):
        a = _v.arguments(
            _v.LAWS["PowerLawTemperatureFunction"], {"prefactor": prefactor, "exponent": exponent, "T_ref": T_ref}
        )
        self.prefactor, self.exponent, self.T_ref = a["prefactor"], a["exponent"], a["T_ref"]
        self._cpp = _cpp.rheology.PowerLawTemperatureFunction(self.prefactor, self.exponent, self.T_ref)

    @classmethod
    def dem_fitted(cls, d: float, g: float = 9.81, eta_0: float = 1.0) -> "PowerLawTemperatureFunction":
        """The DEM fit of thesis T7.20-7.21,
        ``(tau - mu_y p)/(rho d^2 |gd|^2) = 10 (theta/(g d))^-1.75``,
        as f for a model with prefactor eta_0 (f = 10/eta_0 (T/(g d))^-1.75)."""
        a = _v.arguments(_v.LAWS["PowerLawTemperatureFunction.dem_fitted"], {"d": d, "g": g, "eta_0": eta_0})
        return cls(10.0 / a["eta_0"], 1.75, a["g"] * a["d"])


class BagnoldTemperatureFunction(TemperatureFunction):
    """``f(T) = 1 + (T_ref/T)^exponent``: diverges at T -> 0, tends to 1."""

    def __init__(self, T_ref: float, exponent: float = 1.0):
        a = _v.arguments(_v.LAWS["BagnoldTemperatureFunction"], {"T_ref": T_ref, "exponent": exponent})
        self.T_ref, self.exponent = a["T_ref"], a["exponent"]
        self._cpp = _cpp.rheology.BagnoldTemperatureFunction(self.T_ref, self.exponent)


class _CallbackFunction(_cpp.rheology.TemperatureFunction):
    def __init__(self, fn, dfn, label):
        super().__init__()
        self._fn, self._dfn, self._label = fn, dfn, label

    def value(self, T):
        return float(self._fn(T))

    def derivative(self, T):
        return float(self._dfn(T))

    def name(self):
        return self._label


class CallableTemperatureFunction(TemperatureFunction):
    """A user-supplied f(T) with its derivative (scalar callables). Evaluated
    point by point through Python: slower than the built-in forms."""

    def __init__(self, f: Callable[[float], float], df_dT: Callable[[float], float], name: str = "custom"):
        for label, fn in (("f", f), ("df_dT", df_dT)):
            if not callable(fn):
                raise _v.ParameterTypeError(f"{label} must be a callable of one float, got {type(fn).__name__}")
        self.name = _v.Text().check("name", name)
        self._cpp = _CallbackFunction(f, df_dT, name)


class YieldStressModel:
    """``tau = mu_y p + rho d^2 |gd|^2 eta_0 f(T)``, ``k = k_0 rho d^2 |gd|``,
    ``Q = |gd| (tau - mu p)`` with mu > mu_y (thesis T3.41-3.43).

    Parameters
    ----------
    mu_y: yield friction, > 0 [0.37 in the DEM fit].
    mu: dissipation friction, > mu_y.
    rho: bulk density [kg/m^3]; d: grain diameter [m].
    eta_0, k_0: dimensionless prefactors.
    f: a :class:`TemperatureFunction`; default the DEM-fitted power law.
    regularization: needed for finite viscosity at zero shear.
    """

    def __init__(
        self,
        mu_y: float = 0.37,
        mu: float = 0.45,
        rho: float = 1500.0,
        d: float = 1e-3,
        eta_0: float = 1.0,
        k_0: float = 1.0,
        f: Optional[TemperatureFunction] = None,
        regularization: Optional[Regularization] = None,
    ):
        a = _v.arguments(
            _v.LAWS["YieldStressModel"],
            dict(mu_y=mu_y, mu=mu, rho=rho, d=d, eta_0=eta_0, k_0=k_0, f=f, regularization=regularization),
        )
        if not a["mu"] > a["mu_y"]:
            raise ValueError(f"mu = {mu!r} is outside its valid range (mu_y, inf) = ({a['mu_y']!r}, inf)")
        self.mu_y, self.mu, self.rho, self.d = a["mu_y"], a["mu"], a["rho"], a["d"]
        self.eta_0, self.k_0 = a["eta_0"], a["k_0"]
        if f is None:
            f = PowerLawTemperatureFunction.dem_fitted(self.d, eta_0=self.eta_0)
        self.f = f  # kept alive: the native model holds a reference to it
        self.regularization = regularization or Regularization()
        self._cpp = _cpp.rheology.YieldStressModel(
            self.mu_y, self.mu, self.rho, self.d, self.eta_0, self.k_0, f._cpp, self.regularization._cpp
        )

    def shear_stress(self, p: ArrayLike, shear_rate: ArrayLike, T: ArrayLike):
        """Unregularised tau [Pa]."""
        return _v.law_value(self._cpp.shear_stress, p=p, shear_rate=shear_rate, T=T)

    def shear_stress_derivatives(self, p, shear_rate, T):
        """(d tau/dp, d tau/d gd, d tau/dT)."""
        return _v.law_derivatives(self._cpp.shear_stress, p=p, shear_rate=shear_rate, T=T)

    def viscosity(self, p: ArrayLike, shear_rate: ArrayLike, T: ArrayLike):
        """Regularised tau/|gd| [Pa s]."""
        return _v.law_value(self._cpp.viscosity, p=p, shear_rate=shear_rate, T=T)

    def viscosity_derivatives(self, p, shear_rate, T):
        return _v.law_derivatives(self._cpp.viscosity, p=p, shear_rate=shear_rate, T=T)

    def conductivity(self, shear_rate: ArrayLike):
        """k = k_0 rho d^2 |gd| (regularised |gd|) [kg/(m s)]."""
        return _v.law_value(self._cpp.conductivity, shear_rate=shear_rate)

    def energy_source(self, p: ArrayLike, shear_rate: ArrayLike, T: ArrayLike):
        """Q = eta |gd|^2 - mu p |gd| [W/m^3]."""
        return _v.law_value(self._cpp.energy_source, p=p, shear_rate=shear_rate, T=T)

    def energy_source_derivatives(self, p, shear_rate, T):
        return _v.law_derivatives(self._cpp.energy_source, p=p, shear_rate=shear_rate, T=T)

    def shear_rate(self, tau: ArrayLike, p: ArrayLike, T: ArrayLike):
        """Inverse: |gd| at which tau is reached; 0 at or below yield."""
        return _v.law_value(self._cpp.shear_rate, tau=tau, p=p, T=T)


__all__ = [
    "EyringTemperatureModel",
    "TemperatureFunction",
    "PowerLawTemperatureFunction",
    "BagnoldTemperatureFunction",
    "CallableTemperatureFunction",
    "YieldStressModel",
    "DEFAULT_EYRING_CONTRAST",
]
