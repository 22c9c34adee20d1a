"""Friction laws mu(I) and their well-posedness (MODELS 2.1, 2.2, 2.8).

All methods take scalars or NumPy arrays (broadcast together) and evaluate in
one native loop.
"""

from __future__ import annotations

import math
from typing import List, Tuple

import numpy as np

from granular import _cpp
from granular import _validate as _v
from granular._vectorize import ArrayLike


def _check_law(owner: str, **values) -> dict:
    """The constructor keywords of ``owner`` checked (types, ranges) and as
    floats; mu_2 (when given with mu_s) above mu_s."""
    out = _v.arguments(_v.LAWS[owner], values)
    if "mu_2" in out and not out["mu_2"] > out["mu_s"]:
        raise ValueError(f"mu_2 = {values['mu_2']!r} is outside its valid range (mu_s, inf) = ({out['mu_s']!r}, inf)")
    return out


class FrictionLaw:
    """Base of the friction laws: mu(I), dmu/dI, the inverse and the
    well-posedness criterion of Barker et al. (2015). Dimensionless."""

    _cpp: "_cpp.rheology.FrictionLaw"
    #: dmu/dI as I -> inf (None: not known; I = inf is then refused).
    _slope_at_infinity = None

    def _at_I(self, row: int, I: ArrayLike, limit):
        """Row ``row`` of the native mu (0: mu, 1: dmu/dI) at I >= 0; at
        I = inf the limit ``limit`` (ValueError if it is infinite or not
        known: an unbounded law has no value there)."""
        (arr,) = _v.law_inputs({"I": I})[1]
        if (arr < 0).any():
            bad = float(arr[arr < 0].reshape(-1)[0])
            raise ValueError(f"I = {bad!r} is outside its valid range [0, inf)")
        at_inf = np.isinf(arr)
        if at_inf.any():
            if limit is None or not math.isfinite(limit):
                raise ValueError(
                    f"I = inf: {'mu' if row == 0 else 'dmu/dI'} of {type(self).__name__} grows "
                    "without bound (no finite limit)"
                )
            arr = np.where(at_inf, 0.0, arr)
        out = _v.law_evaluate(self._cpp.mu, {"I": arr}, slice(row, row + 1), what="mu(I)" if row == 0 else "dmu/dI")[
            row
        ]
        if at_inf.any():
            out = np.where(at_inf, limit, out)
        return float(out) if out.ndim == 0 else out

    def mu(self, I: ArrayLike):
        """Effective friction mu(I) = tau/p for I >= 0 (I = inf: the limit
        mu_sup of a bounded law)."""
        return self._at_I(0, I, self.mu_sup)

    def dmu_dI(self, I: ArrayLike):
        """dmu/dI for I >= 0 (I = inf: its limit)."""
        return self._at_I(1, I, self._slope_at_infinity)

    def inertial_number(self, mu: ArrayLike):
        """The inverse I(mu*): 0 below yield (mu* <= mu(0)); ValueError for
        mu* at or above the supremum of mu (no steady state)."""
        return _v.law_value(self._cpp.inertial_number, "I(mu*)", mu_star=mu)

    def ill_posedness_indicator(self, I: ArrayLike):
        """Q(I) = 4 nu^2 - 4 nu + mu^2 (1 - nu/2)^2 with nu = I mu'/mu:
        negative where incompressible flow is well posed, positive where ill
        posed (Barker, Schaeffer, Bohorquez & Gray 2015). I > 0."""
        return _v.law_value(self._cpp.ill_posedness_indicator, "Q(I)", I=I)

    def is_well_posed(self, I: ArrayLike):
        """True where Q(I) < 0. I = 0 (no deformation) gives False."""
        out = _v.law_evaluate(self._cpp.is_well_posed, {"I": I})[0] > 0.5
        return bool(out) if out.ndim == 0 else out

    def well_posed_window(
        self, I_lo: float = 1e-12, I_hi: float = 1e4, samples: int = 4000
    ) -> List[Tuple[float, float]]:
        """Intervals of I in (I_lo, I_hi) where the law is well posed.

        An interval open at I_lo starts at 0; one open at I_hi ends at inf.
        Edges are refined by bisection to relative precision 1e-13.
        """
        a = _v.arguments(_v.LAWS["well_posed_window"], {"I_lo": I_lo, "I_hi": I_hi, "samples": samples})
        if not a["I_hi"] > a["I_lo"]:
            raise ValueError(f"I_hi = {I_hi!r} is outside its valid range (I_lo, inf) = ({a['I_lo']!r}, inf)")
        return [tuple(w) for w in self._cpp.well_posed_intervals(a["I_lo"], a["I_hi"], a["samples"])]

    @property
    def mu_static(self) -> float:
        """mu(0), the yield friction coefficient."""
        return self._cpp.mu_static

    @property
    def mu_sup(self) -> float:
        """Supremum of mu(I) (inf for unbounded laws)."""
        return self._cpp.mu_sup

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={getattr(self, k)!r}" for k in self._fields)
        return f"{type(self).__name__}({fields})"

    def as_dict(self) -> dict:
        return {"law": type(self).__name__, **{k: getattr(self, k) for k in self._fields}}


class MuI(FrictionLaw):
    """mu(I) of Jop, Forterre & Pouliquen (2006),
    ``mu(I) = mu_s + (mu_2 - mu_s) / (I_0/I + 1)``,
    optionally with the high-I term of Barker & Gray (2017),
    ``mu(I) = (mu_s I_0 + mu_2 I + mu_inf I^2) / (I_0 + I)``.

    Parameters
    ----------
    mu_s: static friction, > 0.
    mu_2: limiting friction at large I, > mu_s.
    I_0: inertial number at which mu is half-way between mu_s and mu_2, > 0.
    mu_inf: coefficient of the high-I term, >= 0 (0: Jop's law).
    """

    _fields = ("mu_s", "mu_2", "I_0", "mu_inf")

    def __init__(self, mu_s: float, mu_2: float, I_0: float, mu_inf: float = 0.0):
        a = _check_law("MuI", mu_s=mu_s, mu_2=mu_2, I_0=I_0, mu_inf=mu_inf)
        self._cpp = _cpp.rheology.MuI(a["mu_s"], a["mu_2"], a["I_0"], a["mu_inf"])
        self.mu_s, self.mu_2, self.I_0, self.mu_inf = a["mu_s"], a["mu_2"], a["I_0"], a["mu_inf"]

    @property
    def _slope_at_infinity(self) -> float:
        return self.mu_inf

    @classmethod
    def from_angles(cls, static_deg: float, limit_deg: float, I_0: float, mu_inf: float = 0.0) -> "MuI":
        """From friction angles in degrees (mu = tan(angle))."""
        a = _v.arguments(_v.LAWS["MuI.from_angles"], {"static_deg": static_deg, "limit_deg": limit_deg})
        return cls(math.tan(math.radians(a["static_deg"])), math.tan(math.radians(a["limit_deg"])), I_0, mu_inf)


class LinearMuI(FrictionLaw):
    """Linear mu(I) of da Cruz et al. (2005): ``mu(I) = mu_0 + b_mu I``
    (thesis T5.13). mu_0 > 0, b_mu > 0."""

    _fields = ("mu_0", "b_mu")

    def __init__(self, mu_0: float, b_mu: float):
        a = _check_law("LinearMuI", mu_0=mu_0, b_mu=b_mu)
        self._cpp = _cpp.rheology.LinearMuI(a["mu_0"], a["b_mu"])
        self.mu_0, self.b_mu = a["mu_0"], a["b_mu"]

    @property
    def _slope_at_infinity(self) -> float:
        return self.b_mu


class PartiallyRegularizedMuI(FrictionLaw):
    """Partially regularised mu(I) of Barker & Gray (2017).

    Above :attr:`threshold` (I_1, the low-I edge of the well-posed window of
    the extended law ``MuI(mu_s, mu_2, I_0, mu_inf)``, found from the
    criterion of Barker et al. 2015) the extended law applies; below it
    ``mu(I) = sqrt(alpha / ln(A / I))`` with A set by continuity at I_1. This
    keeps incompressible flow well posed as I -> 0, with mu(0) = 0: the law
    has no yield stress. Published constants: alpha = 1.9, mu_inf = 0.05.

    The threshold is computed from the extended law (with mu_inf); mu_inf
    changes it by a relative amount of order mu_inf I_1 / (mu_2 - mu_s).
    """

    _fields = ("mu_s", "mu_2", "I_0", "mu_inf", "alpha")

    def __init__(self, mu_s: float, mu_2: float, I_0: float, mu_inf: float = 0.05, alpha: float = 1.9):
        a = _check_law("PartiallyRegularizedMuI", mu_s=mu_s, mu_2=mu_2, I_0=I_0, mu_inf=mu_inf, alpha=alpha)
        self._cpp = _cpp.rheology.PartiallyRegularizedMuI(a["mu_s"], a["mu_2"], a["I_0"], a["mu_inf"], a["alpha"])
        self.mu_s, self.mu_2, self.I_0 = a["mu_s"], a["mu_2"], a["I_0"]
        self.mu_inf, self.alpha = a["mu_inf"], a["alpha"]

    @property
    def _slope_at_infinity(self) -> float:
        return self.mu_inf

    @property
    def threshold(self) -> float:
        """I_1: below it the regularised branch applies."""
        return self._cpp.threshold

    @property
    def log_A(self) -> float:
        """ln A, A = I_1 exp(alpha/mu(I_1)^2) the constant of the regularised
        branch (kept as a logarithm: A overflows for small mu_s)."""
        return self._cpp.log_A

    @property
    def base(self) -> MuI:
        """The extended law used above the threshold."""
        return MuI(self.mu_s, self.mu_2, self.I_0, self.mu_inf)

    def as_dict(self) -> dict:
        d = super().as_dict()
        d["threshold"] = self.threshold
        return d


__all__ = ["FrictionLaw", "MuI", "LinearMuI", "PartiallyRegularizedMuI"]
