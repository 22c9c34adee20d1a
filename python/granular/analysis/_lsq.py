"""Nonlinear least squares for the fits of :mod:`granular.analysis`
(SciPy's ``least_squares``), the standard errors of their solution and of
quantities derived from it.

The fits have two or three parameters and at most a few thousand points,
so a dense central-difference Jacobian is enough; it serves both the
solver and the covariance. SciPy loads when a fit runs, not at
``import granular``.
"""

from __future__ import annotations

from typing import Callable, Sequence, Tuple

import numpy as np

from granular.errors import SolverError

Residual = Callable[[np.ndarray], np.ndarray]


def jacobian(fun: Residual, p: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian of ``fun`` at ``p`` (m x n)."""
    p = np.asarray(p, float)
    cols = []
    for k in range(p.size):
        # Step relative to the parameter, with a floor so that a parameter
        # at zero is still perturbed; cube root of eps balances truncation
        # and rounding errors of the central difference.
        h = np.cbrt(np.finfo(float).eps) * max(abs(p[k]), 1e-3)
        up, dn = p.copy(), p.copy()
        up[k] += h
        dn[k] -= h
        cols.append((fun(up) - fun(dn)) / (2 * h))
    return np.column_stack(cols)


def least_squares(
    fun: Residual, p0: Sequence[float], max_evaluations: int = 1000, tolerance: float = 1e-13
) -> Tuple[np.ndarray, int]:
    """Minimise ``sum(fun(p)**2)`` from ``p0``; return (p, iterations).

    SciPy's trust-region reflective solver (``scipy.optimize.least_squares``,
    method "trf") with the central-difference :func:`jacobian` and the
    parameters scaled by the Jacobian's columns (Marquardt's scaling: the
    steps do not depend on the units of the parameters); a trial point
    where the residual is not finite shrinks the trust region. The residual
    is expected to be scaled to order one (the fits divide it by the
    largest datum): the solver stops when a step changes the cost, the
    parameters or the scaled gradient by less than ``tolerance``
    (relative), and a residual already at rounding (RMS 1e-15) is returned
    at once. ``iterations`` counts the Jacobians evaluated. Raises
    SolverError if the residual is not finite at the start or the solver
    has not stopped within ``max_evaluations`` evaluations of the residual.
    """
    from scipy import optimize  # here, not at module level: scipy takes ~1 s to import

    p = np.array(p0, dtype=float)
    r = np.asarray(fun(p), dtype=float)
    if not np.isfinite(r).all():
        raise SolverError(f"least squares: the residual is not finite at the initial guess {p.tolist()}")
    if float(r @ r) <= 1e-30 * r.size:
        return p, 0
    try:
        sol = optimize.least_squares(
            fun,
            p,
            jac=lambda q: jacobian(fun, q),
            method="trf",
            x_scale="jac",
            ftol=tolerance,
            xtol=tolerance,
            gtol=tolerance,
            max_nfev=max_evaluations,
        )
    except (ValueError, np.linalg.LinAlgError) as err:
        # A Jacobian that is not finite (the iterate where the model overflows).
        raise SolverError(f"least squares: {err} (from the initial guess {p.tolist()})") from err
    if sol.status <= 0:
        raise SolverError(
            f"least squares: no convergence in {max_evaluations} evaluations "
            f"(last parameters {sol.x.tolist()}, cost {2 * sol.cost:.3g}): {sol.message}"
        )
    return sol.x, int(sol.njev)


def covariance(fun: Residual, p: np.ndarray) -> Tuple[np.ndarray, float]:
    """Covariance of the parameters at the solution ``p`` from the Jacobian,
    ``s^2 (J^T J)^-1`` with ``s^2 = SSR / (m - n)``; returns (covariance,
    residual RMS). The covariance is NaN when m == n or J^T J is singular
    (the data do not determine the parameters)."""
    r = fun(p)
    m, n = r.size, p.size
    rms = float(np.sqrt(np.mean(r**2)))
    cov = np.full((n, n), np.nan)
    if m > n:
        J = jacobian(fun, p)
        s2 = float(r @ r) / (m - n)
        try:
            # Through the SVD so that a rank-deficient J is detected rather
            # than inverted into noise.
            _, sv, vt = np.linalg.svd(J, full_matrices=False)
            if sv[-1] > sv[0] * 1e-12:
                cov = (vt.T / sv**2) @ vt * s2
        except np.linalg.LinAlgError:
            pass
    return cov, rms


def delta_stderr(fun: Callable[[np.ndarray], float], p: np.ndarray, cov: np.ndarray) -> float:
    """Standard error of a derived quantity ``fun(p)`` by the delta method."""
    if not np.isfinite(cov).all():
        return float("nan")
    f0 = fun(p)
    if not np.isfinite(f0):
        return float("nan")
    grad = np.empty(p.size)
    for k in range(p.size):
        h = np.cbrt(np.finfo(float).eps) * max(abs(p[k]), 1e-3)
        up, dn = p.copy(), p.copy()
        up[k] += h
        dn[k] -= h
        fu, fd = fun(up), fun(dn)
        if not (np.isfinite(fu) and np.isfinite(fd)):
            return float("nan")
        grad[k] = (fu - fd) / (2 * h)
    return float(np.sqrt(max(grad @ cov @ grad, 0.0)))
