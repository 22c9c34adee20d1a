"""Fit of Beverloo's law to the discharge rate of a silo against the size of
its orifice (MODELS 7, flat-bottomed silo: discharge rate).

Beverloo's law for the mass discharge rate through an orifice of size D_o:

    Q = C rho_b sqrt(g) (D_o - k d)^(5/2)   axisymmetric (3D silo, diameter D_o, kg/s)
    Q = C rho_b sqrt(g) (D_o - k d)^(3/2)   planar (2D bin, width D_o, kg/(m s))

with rho_b the bulk density, d the grain diameter, C the (dimensionless)
discharge coefficient and k d the width of the empty annulus along the
edge of the orifice, through which no grain centre passes.

The fit is least squares on ln Q (relative errors: rates over a range of
orifices span orders of magnitude, and a fit of Q itself would be set by
the largest orifices alone), solved by SciPy's trust-region least squares
(:mod:`granular.analysis._lsq`). The standard errors come from the
Jacobian at the solution, ``s^2 (J^T J)^-1`` with ``s^2`` the residual
variance; they assume independent relative errors of equal variance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

import numpy as np

from granular.analysis._lsq import covariance, least_squares
from granular.analysis.silo import _positive
from granular.errors import SolverError

GEOMETRIES = ("axisymmetric", "planar")
LAW_EXPONENTS = {"axisymmetric": 2.5, "planar": 1.5}
RATE_UNITS = {"axisymmetric": "kg/s", "planar": "kg/(m s)"}


def _data(orifice_sizes, rates, needed: int, why: str) -> Tuple[np.ndarray, np.ndarray]:
    try:
        D = np.asarray(orifice_sizes, dtype=float)
        Q = np.asarray(rates, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("orifice_sizes and rates must be 1-D arrays of numbers") from None
    if D.ndim != 1 or Q.ndim != 1 or D.shape != Q.shape:
        raise ValueError(
            f"orifice_sizes and rates must be 1-D arrays of the same length, got shapes {D.shape} and {Q.shape}"
        )
    for name, a in (("orifice_sizes", D), ("rates", Q)):
        if not np.isfinite(a).all():
            raise ValueError(f"{name} contains non-finite values")
        if a.size and not (a.min() > 0):
            raise ValueError(f"{name} = {float(a.min())!r} at its least is outside its valid range (0, inf)")
    distinct = int(np.unique(D).size)
    if distinct < needed:
        raise ValueError(
            f"orifice_sizes holds {distinct} distinct sizes; {why} needs at least {needed} (its valid range "
            f"is [{needed}, inf) distinct sizes)"
        )
    return D, Q


def _k_grid(d_min: float, d: float) -> np.ndarray:
    """Trial values of k for the starting point: k d from just below the
    smallest orifice down to -3 times it (the model needs D_o > k d)."""
    return d_min / d * (1.0 - np.geomspace(1e-4, 4.0, 400))


def _solve(residual, u0, which: str) -> Tuple[np.ndarray, int]:
    try:
        return least_squares(residual, u0)
    except SolverError as err:
        raise SolverError(f"fit_beverloo: {which} did not converge: {err}") from err


def _at_boundary(D: np.ndarray, k: float, d: float) -> bool:
    return not (math.isfinite(k) and float(D.min()) - k * d > 1e-9 * float(D.min()))


@dataclass(frozen=True)
class BeverlooFit:
    """Beverloo's law fitted to discharge rates (see :func:`fit_beverloo`).

    Fitted at ``exponent`` (the law's 5/2 or 3/2 unless given:
    ``exponent_fixed``): the discharge coefficient ``C`` and the annulus
    coefficient ``k``, with standard errors ``C_err`` and ``k_err`` and their
    ``covariance``. Fitted with a free exponent, ``Q = A (D_o - k d)^n``:
    ``fitted_exponent`` n and ``free_k`` with their standard errors (NaN
    when the data hold too few sizes for it). ``residual_rms`` is the RMS of
    the fitted minus the given rates (in their units),
    ``relative_residual_rms`` that of ln(fitted / given).
    """

    geometry: str
    d: float
    rho_bulk: float
    g: float
    C: float
    C_err: float
    k: float
    k_err: float
    exponent: float
    exponent_fixed: bool
    fitted_exponent: float
    fitted_exponent_err: float
    free_k: float
    free_k_err: float
    residual_rms: float
    relative_residual_rms: float
    n_points: int
    iterations: int
    covariance: np.ndarray = field(repr=False)

    @property
    def stderr(self) -> Dict[str, float]:
        """The standard errors by parameter name."""
        return {
            "C": self.C_err,
            "k": self.k_err,
            "fitted_exponent": self.fitted_exponent_err,
            "free_k": self.free_k_err,
        }

    @property
    def annulus_width(self) -> float:
        """``k d``, the width of the empty annulus [m]."""
        return self.k * self.d

    def rate(self, orifice_sizes) -> np.ndarray:
        """The fitted discharge rate at orifice sizes D_o [m] (kg/s, or kg/(m s)
        planar); NaN where D_o <= k d."""
        D = np.asarray(orifice_sizes, dtype=float)
        gap = D - self.k * self.d
        with np.errstate(invalid="ignore"):
            q = self.C * self.rho_bulk * math.sqrt(self.g) * np.where(gap > 0, gap, np.nan) ** self.exponent
        return q

    __call__ = rate

    def __str__(self) -> str:
        return (
            f"Beverloo fit ({self.geometry}, {self.n_points} points, residual RMS {self.residual_rms:.4g} "
            f"{RATE_UNITS[self.geometry]}, {100 * self.relative_residual_rms:.3g} %): C = {self.C:.4g} +- "
            f"{self.C_err:.2g}, k = {self.k:.4g} +- {self.k_err:.2g} at exponent {self.exponent:g}; free exponent "
            f"{self.fitted_exponent:.4g} +- {self.fitted_exponent_err:.2g}"
        )


def fit_beverloo(
    orifice_sizes,
    rates,
    d: float,
    rho_bulk: float,
    geometry: str = "axisymmetric",
    g: float = 9.81,
    exponent: Optional[float] = None,
) -> BeverlooFit:
    """Fit Beverloo's law ``Q = C rho_b sqrt(g) (D_o - k d)^n`` to discharge
    rates Q measured or computed at orifice sizes D_o.

    Two fits on ln Q:

    - C and k at the exponent n = ``exponent``: by default the law's, 5/2
      axisymmetric (Q in kg/s) or 3/2 planar (Q per unit depth, kg/(m s));
      at another exponent C has the units m^(5/2 - n) (m^(3/2 - n) planar).
    - A, k and n of ``Q = A (D_o - k d)^n`` with the exponent free, which
      tells how well the data follow the law's exponent
      (``fitted_exponent``); it needs at least 4 distinct sizes.

    Parameters
    ----------
    orifice_sizes: D_o, the orifice diameters (axisymmetric) or widths
        (planar) [m], positive; at least 3 distinct (4 unless ``exponent`` is
        given).
    rates: the discharge rates there, positive [kg/s, or kg/(m s) planar].
    d: grain diameter [m]; rho_bulk: bulk density [kg/m^3];
        g: gravity [m/s^2] (default 9.81).
    geometry: "axisymmetric" (default) or "planar".
    exponent: None (default) for the law's, or the exponent n > 0 at which
        C and k are fitted. With a given exponent and only 3 sizes, the
        free-exponent results are NaN.

    Returns a :class:`BeverlooFit`; raises ValueError on invalid input and
    granular.SolverError if a fit does not converge or puts an orifice at
    or inside the empty annulus (D_o <= k d).
    """
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry = {geometry!r} is not one of {GEOMETRIES}")
    d = _positive("d", d, "m")
    rho_bulk = _positive("rho_bulk", rho_bulk, "kg/m^3")
    g = _positive("g", g, "m/s^2")
    fixed = exponent is not None
    if fixed and isinstance(exponent, bool):
        raise ValueError(f"exponent = {exponent!r} is not a number")
    n = _positive("exponent", exponent) if fixed else LAW_EXPONENTS[geometry]
    if fixed:
        D, Q = _data(orifice_sizes, rates, 3, "the fit of C and k")
    else:
        D, Q = _data(orifice_sizes, rates, 4, "the fit with a free exponent (give exponent= to fit C and k alone)")
    lnQ = np.log(Q)
    ln_scale = math.log(rho_bulk * math.sqrt(g))
    d_min = float(D.min())

    # -- C and k at the exponent n: for a fixed k, ln C is the mean of the rest.
    best = None
    for k in _k_grid(d_min, d):
        rest = lnQ - ln_scale - n * np.log(D - k * d)
        lnC = float(rest.mean())
        ssr = float(np.sum((rest - lnC) ** 2))
        if best is None or ssr < best[0]:
            best = (ssr, lnC, k)
    _, lnC0, k0 = best

    def law_residual(t):
        gap = D - t[1] * d
        with np.errstate(invalid="ignore", divide="ignore"):
            return t[0] + ln_scale + n * np.log(np.where(gap > 0, gap, np.nan)) - lnQ

    u, iterations = _solve(law_residual, [lnC0, k0], f"the fit at exponent {n:g}")
    lnC, k = float(u[0]), float(u[1])
    if _at_boundary(D, k, d):
        raise SolverError(
            f"fit_beverloo: the fit at exponent {n:g} gives k = {k:.6g}, so that the smallest orifice "
            f"D_o = {d_min:.6g} m is at or inside the empty annulus k d = {k * d:.6g} m (D_o <= k d)"
        )
    theta = np.array([lnC, k])
    cov_log, rel_rms = covariance(law_residual, theta)
    C = math.exp(lnC)
    # Covariance of (C, k) from that of (ln C, k): dC = C d(ln C).
    jac = np.diag([C, 1.0])
    cov = jac @ cov_log @ jac

    def se(c, i):
        return float(math.sqrt(c[i, i])) if np.isfinite(c[i, i]) and c[i, i] >= 0 else float("nan")

    fitted = C * rho_bulk * math.sqrt(g) * (D - k * d) ** n
    residual_rms = float(np.sqrt(np.mean((fitted - Q) ** 2)))

    # -- free exponent: Q = Q_ref ((D_o - k d) / D_ref)^n_free, with D_ref the
    # geometric mean size so that Q_ref and n_free are nearly independent.
    nf = nf_err = kf = kf_err = float("nan")
    if int(np.unique(D).size) >= 4:
        ln_ref = float(np.mean(np.log(D)))
        best = None
        for kk in _k_grid(d_min, d):
            x = np.log(D - kk * d) - ln_ref
            basis = np.column_stack([np.ones_like(x), x])
            coef, *_ = np.linalg.lstsq(basis, lnQ, rcond=None)
            ssr = float(np.sum((basis @ coef - lnQ) ** 2))
            if np.isfinite(ssr) and (best is None or ssr < best[0]):
                best = (ssr, float(coef[0]), float(coef[1]), kk)
        _, lnq0, nf0, kf0 = best

        def free_residual(t):
            gap = D - t[2] * d
            with np.errstate(invalid="ignore", divide="ignore"):
                return t[0] + t[1] * (np.log(np.where(gap > 0, gap, np.nan)) - ln_ref) - lnQ

        uf, _ = _solve(free_residual, [lnq0, nf0, kf0], "the fit with a free exponent")
        if _at_boundary(D, float(uf[2]), d):
            raise SolverError(
                f"fit_beverloo: the fit with a free exponent (n = {uf[1]:.6g}) gives k = {uf[2]:.6g}, so that the "
                f"smallest orifice D_o = {d_min:.6g} m is at or inside the empty annulus k d = {uf[2] * d:.6g} m "
                "(D_o <= k d)"
            )
        cov_free, _ = covariance(free_residual, np.asarray(uf, dtype=float))
        nf, kf = float(uf[1]), float(uf[2])
        nf_err, kf_err = se(cov_free, 1), se(cov_free, 2)

    return BeverlooFit(
        geometry=geometry,
        d=d,
        rho_bulk=rho_bulk,
        g=g,
        C=C,
        C_err=se(cov, 0),
        k=k,
        k_err=se(cov, 1),
        exponent=n,
        exponent_fixed=fixed,
        fitted_exponent=nf,
        fitted_exponent_err=nf_err,
        free_k=kf,
        free_k_err=kf_err,
        residual_rms=residual_rms,
        relative_residual_rms=rel_rms,
        n_points=int(D.size),
        iterations=iterations,
        covariance=cov,
    )


__all__ = ["fit_beverloo", "BeverlooFit"]
