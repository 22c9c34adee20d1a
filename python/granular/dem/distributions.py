"""Normal-force distributions of the stochastic wall model (MODELS 4).

Every distribution is of the rescaled force f = P/<P>: normalised and with
mean 1 (the unscaled form is divided by its mean).
"""

from __future__ import annotations

from typing import Callable, Sequence, Union

import numpy as np

from granular import _cpp
from granular._vectorize import ArrayLike, value


class ForceDistribution:
    """Base: pdf, cdf, quantile of f = P/<P>, and seeded sampling."""

    _cpp: "_cpp.dem.ForceDistribution"
    name: str

    def pdf(self, f: ArrayLike):
        return value(self._cpp.pdf, f)

    def cdf(self, f: ArrayLike):
        return value(self._cpp.cdf, f)

    def quantile(self, u: ArrayLike):
        """Inverse CDF, u in (0, 1)."""
        return value(self._cpp.quantile, u)

    def sample(self, n: int, seed: int = 0, stream: int = 0) -> np.ndarray:
        """n draws from the generator the wall model uses (same seed and
        stream, same numbers)."""
        if not (isinstance(n, (int, np.integer)) and n >= 0):
            raise ValueError(f"n = {n!r} is outside its valid range: an integer >= 0")
        return np.asarray(self._cpp.sample(int(seed), int(stream), int(n)))

    def as_dict(self) -> dict:
        return {"distribution": self.name, **getattr(self, "_params", {})}

    def __repr__(self) -> str:
        return f"{type(self).__name__}({getattr(self, '_params', {})})"


class Mueth(ForceDistribution):
    """Mueth, Jaeger & Nagel (1998): ``p(x) = a (1 - b exp(-x^2)) exp(-beta x)``
    (defaults a = 3.0, b = 0.75, beta = 1.5); b in [0, 1), beta in (0, 20].
    ``raw_normalisation`` is the integral of the printed density (0.989 for
    the defaults: "mean close to 1")."""

    name = "mueth"

    def __init__(self, a: float = 3.0, b: float = 0.75, beta: float = 1.5):
        self._params = {"a": float(a), "b": float(b), "beta": float(beta)}
        self._cpp = _cpp.dem.MuethDistribution(float(a), float(b), float(beta))

    @property
    def raw_normalisation(self) -> float:
        return self._cpp.raw_normalisation

    @property
    def raw_mean(self) -> float:
        """Mean of the printed (normalised, unscaled) density."""
        return self._cpp.raw_mean


class HalfGaussian(ForceDistribution):
    """Half-Gaussian density, rescaled to mean 1."""

    name = "half_gaussian"

    def __init__(self):
        self._params = {}
        self._cpp = _cpp.dem.HalfGaussianDistribution()


class Exponential(ForceDistribution):
    """Exponential density with mean 1."""

    name = "exponential"

    def __init__(self):
        self._params = {}
        self._cpp = _cpp.dem.ExponentialDistribution()


class Tabulated(ForceDistribution):
    """A density given by points (x_i, pdf_i), linear between them; it is
    normalised and rescaled to mean 1 here."""

    name = "tabulated"

    def __init__(self, x: Sequence[float], pdf: Sequence[float]):
        x = np.asarray(x, dtype=float)
        p = np.asarray(pdf, dtype=float)
        self._params = {"points": int(x.size)}
        self._cpp = _cpp.dem.TabulatedDistribution(x.tolist(), p.tolist())


class Empirical(ForceDistribution):
    """The distribution of measured or simulated forces (e.g. DEM contact
    forces), rescaled to mean 1; quantile by interpolation between order
    statistics."""

    name = "empirical"

    def __init__(self, samples: Sequence[float]):
        s = np.asarray(samples, dtype=float).ravel()
        self._params = {"samples": int(s.size)}
        self._cpp = _cpp.dem.EmpiricalDistribution(s.tolist())


class Quantile(ForceDistribution):
    """A user-supplied sampler given as its quantile function ``q(u)``
    (vectorised over u in (0, 1)). It is tabulated at ``points`` evenly
    spaced values of u and then used like
    :class:`Empirical`, so sampling stays native and reproducible."""

    name = "quantile"

    def __init__(self, q: Callable[[np.ndarray], np.ndarray], points: int = 65537):
        if not callable(q):
            raise ValueError("q must be a callable mapping u in (0, 1) to forces")
        if points < 3:
            raise ValueError(f"points = {points} is outside its valid range [3, inf)")
        # Uniform grid in u (the Empirical representation); ends nudged inside.
        u = np.linspace(0.0, 1.0, points)
        u[0], u[-1] = 0.5 / points, 1.0 - 0.5 / points
        f = np.asarray(q(u), dtype=float)
        if f.shape != u.shape or not np.all(np.isfinite(f)) or np.any(np.diff(f) < 0):
            raise ValueError("q(u) must return finite, non-decreasing forces, one per u")
        self._params = {"points": int(points)}
        self._cpp = _cpp.dem.EmpiricalDistribution(f.tolist())


DistributionLike = Union[str, ForceDistribution]

_NAMED = {"mueth": Mueth, "half_gaussian": HalfGaussian, "exponential": Exponential}


def get_distribution(d: DistributionLike) -> ForceDistribution:
    """A distribution from a name ("mueth", "half_gaussian", "exponential")
    or a ForceDistribution."""
    if isinstance(d, ForceDistribution):
        return d
    if isinstance(d, str) and d in _NAMED:
        return _NAMED[d]()
    raise ValueError(f"distribution = {d!r} is not one of {sorted(_NAMED)} or a ForceDistribution")


__all__ = [
    "ForceDistribution",
    "Mueth",
    "HalfGaussian",
    "Exponential",
    "Tabulated",
    "Empirical",
    "Quantile",
    "get_distribution",
]
