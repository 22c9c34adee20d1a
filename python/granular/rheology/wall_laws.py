"""Wall laws: the interface the solvers take for frictional walls (MODELS 3).

A wall law gives the effective wall friction ``mu_w = tau_w / sigma_n`` as a
function of the dimensionless slip velocity ``v = v_s / sqrt(sigma_n/rho_p)``
(and, for laws that use it, of the inertial number I next to the wall), and
optionally a dimensionless wall granular temperature
``theta_w' = theta_w / (sigma_n/rho_p)`` as a function of v. Every value comes
with its derivatives.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from granular import _cpp
from granular import _validate as _v
from granular._vectorize import ArrayLike


class WallLaw:
    """Base of the wall laws."""

    _cpp: "_cpp.rheology.WallLaw"

    def friction(self, v: ArrayLike, I: ArrayLike = 0.0):
        """mu_w(v[, I]); v >= 0 dimensionless slip velocity."""
        return _v.law_value(self._cpp.friction, "mu_w(v, I)", v=v, I=I)

    def friction_derivatives(self, v: ArrayLike, I: ArrayLike = 0.0):
        """(d mu_w/dv, d mu_w/dI)."""
        return _v.law_derivatives(self._cpp.friction, "d mu_w", v=v, I=I)

    @property
    def has_temperature(self) -> bool:
        return self._cpp.has_temperature

    def temperature(self, v: ArrayLike):
        """theta_w'(v); ValueError if the law gives none."""
        return _v.law_value(self._cpp.temperature, "theta_w'(v)", v=v)

    def temperature_derivative(self, v: ArrayLike):
        return _v.law_derivatives(self._cpp.temperature, "d theta_w'/dv", v=v)[0]

    def as_dict(self) -> dict:
        return {"law": type(self).__name__, **getattr(self, "_params", {})}


class ConstantWallFriction(WallLaw):
    """Coulomb wall: constant mu_w >= 0."""

    def __init__(self, mu_w: float):
        self._params = _v.arguments(_v.LAWS["ConstantWallFriction"], {"mu_w": mu_w})
        self._cpp = _cpp.rheology.ConstantWallFriction(self._params["mu_w"])


class SaturatingWallFriction(WallLaw):
    """``mu_w = mu_inf (v / (c + v))^zeta`` (thesis T5.12), optionally with
    ``theta_w' = c_2 v^beta_t`` (T4.8). With ``mu_inf = mu_pw``, ``c = c_1``,
    ``zeta = gamma`` it is the fitted stochastic law T4.7."""

    def __init__(
        self, mu_inf: float, c: float, zeta: float, c_2: Optional[float] = None, beta_t: Optional[float] = None
    ):
        a = _v.arguments(
            _v.LAWS["SaturatingWallFriction"], {"mu_inf": mu_inf, "c": c, "zeta": zeta, "c_2": c_2, "beta_t": beta_t}
        )
        if (a["c_2"] is None) != (a["beta_t"] is None):
            raise ValueError(
                f"c_2 = {c_2!r}, beta_t = {beta_t!r}: give both (the wall temperature "
                "theta_w' = c_2 v^beta_t) or neither"
            )
        self._params = a
        self._cpp = _cpp.rheology.SaturatingWallFriction(a["mu_inf"], a["c"], a["zeta"], a["c_2"], a["beta_t"])


class TabulatedWallLaw(WallLaw):
    """mu_w(v) (and optionally theta_w'(v)) through points, interpolated
    monotonically (Fritsch-Carlson cubic), constant beyond the last point."""

    def __init__(self, v: Sequence[float], mu: Sequence[float], theta: Optional[Sequence[float]] = None):
        v, mu = self._points("v", v), self._points("mu", mu)
        th = np.zeros(0) if theta is None else self._points("theta", theta)
        if mu.size != v.size or (th.size and th.size != v.size):
            raise ValueError(
                f"v, mu{', theta' if th.size else ''} have {v.size}, {mu.size}"
                f"{f', {th.size}' if th.size else ''} points: they need as many each"
            )
        if v.size < 2 or np.any(np.diff(v) <= 0):
            raise ValueError(f"v = {_v.show(v.tolist())}: at least 2 points, strictly increasing, are needed")
        self._params = {"v": v.tolist(), "mu": mu.tolist(), "theta": th.tolist()}
        self._cpp = _cpp.rheology.TabulatedWallLaw(v.tolist(), mu.tolist(), th.tolist())

    @staticmethod
    def _points(name: str, values) -> np.ndarray:
        """A 1-D sequence of finite values >= 0 (granular._validate)."""
        if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
            raise _v.wrong_type(name, values, "a sequence of numbers")
        spec = _v.LAWS["TabulatedWallLaw"][name]
        out = np.array([spec.check(f"{name}[{i}]", x) for i, x in enumerate(values)], dtype=float)
        return out


class GeneralizedWallLaw(WallLaw):
    """The law from dimensional analysis (MODELS 3.6):
    ``v = g(x) f_2(I)`` with ``x = mu_w/mu_pw``, ``f_2(I) = I^b1 + c_I I^b2``
    and ``g(x) = c_g x^a / (1 - x)^m``. Defaults (b1 = 0, b2 = 1) give
    v_s ~ sqrt(p/rho) at low I and v_s ~ |gd| d at high I; the printed DEM
    constants are damaged, so all are parameters."""

    def __init__(
        self,
        mu_pw: float,
        b1: float = 0.0,
        c_I: float = 1.0,
        b2: float = 1.0,
        c_g: float = 1.0,
        a: float = 1.0,
        m: float = 1.0,
    ):
        self._params = _v.arguments(
            _v.LAWS["GeneralizedWallLaw"], dict(mu_pw=mu_pw, b1=b1, c_I=c_I, b2=b2, c_g=c_g, a=a, m=m)
        )
        self._cpp = _cpp.rheology.GeneralizedWallLaw(*self._params.values())

    def slip_velocity(self, x: ArrayLike, I: ArrayLike):
        """The forward law v(x, I), x = mu_w/mu_pw in [0, 1)."""
        return _v.law_value(self._cpp.slip_velocity, "v(x, I)", x=x, I=I)


__all__ = ["WallLaw", "ConstantWallFriction", "SaturatingWallFriction", "TabulatedWallLaw", "GeneralizedWallLaw"]
