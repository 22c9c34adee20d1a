"""Fits of the stochastic wall model's curves (MODELS 4, T4.7-4.8):
``T' = (V'/(V' + c_1))^gamma`` and ``theta' = c_2 V'^beta_t``."""

from __future__ import annotations

import numpy as np

from granular.result import Result


def _ci(value: float, err: float, dof: int) -> tuple:
    from scipy import stats  # here, not at module level: scipy takes ~1 s to import

    t = float(stats.t.ppf(0.975, max(dof, 1)))
    return (float(value - t * err), float(value + t * err))


def fit_wall_laws(result: Result) -> dict:
    """Fit the friction law and the wall-temperature law to a run of
    :meth:`StochasticWall.run`.

    Friction: the inverse form ``V' = c_1 T^(1/gamma) / (1 - T^(1/gamma))``
    is fitted to V_mean(T') in logarithms, weighted by the standard errors
    (T' is exact, V' carries the noise). Temperature: ``ln V_var = ln c_2 +
    beta ln V_mean``, weighted least squares. Returns c1, gamma, c2, beta,
    each with "<name>_err" (standard error, scaled by sqrt(chi2_reduced)
    where the law misses the data by more than their errors) and
    "<name>_ci95" (95 % interval, Student t), plus "chi2_reduced_friction",
    "chi2_reduced_temperature" and "points".
    """
    from scipy import optimize  # here, not at module level: scipy takes ~1 s to import

    T = np.asarray(result.grid["T_prime"], dtype=float)
    V = np.asarray(result.fields["V_mean"], dtype=float)
    Ve = np.asarray(result.fields["V_mean_err"], dtype=float)
    th = np.asarray(result.fields["V_var"], dtype=float)
    the = np.asarray(result.fields["V_var_err"], dtype=float)
    ok = (V > 0) & (Ve > 0) & (th > 0) & (the > 0)
    if ok.sum() < 3:
        raise ValueError(
            f"fit_wall_laws needs at least 3 values of T' with positive V_mean, V_var and errors; got {int(ok.sum())}"
        )
    T, V, Ve, th, the = T[ok], V[ok], Ve[ok], th[ok], the[ok]

    def log_V(T, c1, gamma):
        x = T ** (1.0 / gamma)
        return np.log(c1) + np.log(x) - np.log1p(-x)

    # Start from the two-point solution through the ends of the curve.
    p0 = (1.0, 2.0)
    try:
        popt, pcov = optimize.curve_fit(
            log_V,
            T,
            np.log(V),
            p0=p0,
            sigma=Ve / V,
            absolute_sigma=True,
            bounds=([1e-8, 1e-3], [1e6, 1e3]),
            maxfev=20000,
        )
    except RuntimeError as e:
        raise ValueError(f"fit of T' = (V'/(V'+c1))^gamma did not converge: {e}") from None
    c1, gamma = popt
    resid = (np.log(V) - log_V(T, *popt)) / (Ve / V)
    dof = T.size - 2
    chi2_f = float(resid @ resid / max(dof, 1))
    # Where the form misses the data by more than their errors (chi2 > 1),
    # the parameter errors are scaled by sqrt(chi2): they then describe the
    # law's misfit, not only the statistical noise.
    c1_err, gamma_err = np.sqrt(np.diag(pcov) * max(1.0, chi2_f))

    # Weighted linear fit of ln theta' against ln V', with effective
    # variances: the noise of ln V' enters through the slope beta.
    X = np.column_stack([np.ones_like(V), np.log(V)])
    beta_guess = 0.0
    for _ in range(3):
        w = 1.0 / ((the / th) ** 2 + (beta_guess * Ve / V) ** 2)
        A = X.T @ (w[:, None] * X)
        coef = np.linalg.solve(A, X.T @ (w * np.log(th)))
        beta_guess = coef[1]
    cov = np.linalg.inv(A)
    ln_c2, beta = coef
    r2 = np.log(th) - X @ coef
    chi2_t = float((w * r2**2).sum() / max(dof, 1))
    ln_c2_err, beta_err = np.sqrt(np.diag(cov) * max(1.0, chi2_t))
    c2, c2_err = float(np.exp(ln_c2)), float(np.exp(ln_c2) * ln_c2_err)

    out = {
        "c1": float(c1),
        "c1_err": float(c1_err),
        "gamma": float(gamma),
        "gamma_err": float(gamma_err),
        "c2": c2,
        "c2_err": c2_err,
        "beta": float(beta),
        "beta_err": float(beta_err),
        "chi2_reduced_friction": chi2_f,
        "chi2_reduced_temperature": chi2_t,
        "points": int(T.size),
    }
    for k in ("c1", "gamma", "beta"):
        out[f"{k}_ci95"] = _ci(out[k], out[f"{k}_err"], dof)
    lo, hi = _ci(float(ln_c2), float(ln_c2_err), dof)
    out["c2_ci95"] = (float(np.exp(lo)), float(np.exp(hi)))
    return out


def fitted_T_prime(V, c1: float, gamma: float):
    """T'(V') of the fitted friction law."""
    V = np.asarray(V, dtype=float)
    return (V / (V + c1)) ** gamma


__all__ = ["fit_wall_laws", "fitted_T_prime"]
