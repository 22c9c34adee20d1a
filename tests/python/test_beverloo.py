"""Tests of granular.analysis.fit_beverloo: Beverloo's law of the discharge
rate of a silo against the orifice size, fitted for C, k and a free exponent.

The synthetic rates are made from Q = C rho_b sqrt(g) (D_o - k d)^n with
C = 0.58, k = 1.5, d = 1 mm, rho_b = 1500 kg/m^3 and D_o from 5 d to 30 d;
the standard errors are checked against SciPy's curve_fit on ln Q.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import optimize

import granular
from granular.analysis import BeverlooFit, fit_beverloo

C_TRUE, K_TRUE, D_GRAIN, RHO_B, G = 0.58, 1.5, 1e-3, 1500.0, 9.81
LAW = {"axisymmetric": 2.5, "planar": 1.5}


def sizes(n=15):
    return np.linspace(5 * D_GRAIN, 30 * D_GRAIN, n)


def beverloo_rate(D, n, C=C_TRUE, k=K_TRUE):
    return C * RHO_B * math.sqrt(G) * (D - k * D_GRAIN) ** n


def noisy_rates(D, n, seed=20240611):
    rng = np.random.default_rng(seed)
    return beverloo_rate(D, n) * (1.0 + 0.01 * rng.standard_normal(D.size))


@pytest.mark.parametrize("geometry", ["axisymmetric", "planar"])
def test_exact_data_recover_c_k_and_the_exponent(geometry):
    n = LAW[geometry]
    D = sizes()
    Q = beverloo_rate(D, n)
    fit = fit_beverloo(D, Q, D_GRAIN, RHO_B, geometry=geometry)
    assert isinstance(fit, BeverlooFit)
    assert fit.geometry == geometry and fit.n_points == D.size
    assert fit.exponent == n and not fit.exponent_fixed
    assert abs(fit.C - C_TRUE) < 1e-8
    assert abs(fit.k - K_TRUE) < 1e-8
    assert abs(fit.fitted_exponent - n) < 1e-8
    assert abs(fit.free_k - K_TRUE) < 1e-8
    assert fit.relative_residual_rms < 1e-10
    assert fit.residual_rms < 1e-10 * float(Q.max())
    np.testing.assert_allclose(fit(D), Q, rtol=1e-10)
    assert abs(fit.annulus_width - K_TRUE * D_GRAIN) < 1e-11
    # No orifice fits inside the empty annulus.
    assert np.isnan(fit.rate([K_TRUE * D_GRAIN * 0.5]))[0]


@pytest.mark.parametrize("geometry", ["axisymmetric", "planar"])
def test_noisy_data_hold_the_true_values_within_three_standard_errors(geometry):
    n = LAW[geometry]
    D = sizes(15)
    Q = noisy_rates(D, n)
    fit = fit_beverloo(D, Q, D_GRAIN, RHO_B, geometry=geometry)
    for value, err, true in (
        (fit.C, fit.C_err, C_TRUE),
        (fit.k, fit.k_err, K_TRUE),
        (fit.fitted_exponent, fit.fitted_exponent_err, n),
        (fit.free_k, fit.free_k_err, K_TRUE),
    ):
        assert 0 < err < 0.2 * abs(true)
        assert abs(value - true) < 3 * err, (value, err, true)
    # 1 % multiplicative noise: the relative residual is about 1 %.
    assert 0.004 < fit.relative_residual_rms < 0.02
    assert set(fit.stderr) == {"C", "k", "fitted_exponent", "free_k"}


@pytest.mark.parametrize("geometry", ["axisymmetric", "planar"])
def test_standard_errors_agree_with_curve_fit_on_log_rates(geometry):
    n = LAW[geometry]
    D = sizes(15)
    Q = noisy_rates(D, n, seed=7)
    fit = fit_beverloo(D, Q, D_GRAIN, RHO_B, geometry=geometry)

    def ln_law(x, C, k):
        return np.log(C * RHO_B * math.sqrt(G)) + n * np.log(x - k * D_GRAIN)

    p, cov = optimize.curve_fit(ln_law, D, np.log(Q), p0=[0.5, 1.0])
    assert fit.C == pytest.approx(p[0], rel=1e-6)
    assert fit.k == pytest.approx(p[1], rel=1e-6)
    assert fit.C_err == pytest.approx(math.sqrt(cov[0, 0]), rel=1e-4)
    assert fit.k_err == pytest.approx(math.sqrt(cov[1, 1]), rel=1e-4)
    np.testing.assert_allclose(fit.covariance, cov, rtol=1e-4)

    def ln_free(x, lnA, m, k):
        return lnA + m * np.log(x - k * D_GRAIN)

    pf, covf = optimize.curve_fit(ln_free, D, np.log(Q), p0=[0.0, n, 1.0])
    assert fit.fitted_exponent == pytest.approx(pf[1], rel=1e-6)
    assert fit.free_k == pytest.approx(pf[2], rel=1e-6)
    assert fit.fitted_exponent_err == pytest.approx(math.sqrt(covf[1, 1]), rel=1e-3)
    assert fit.free_k_err == pytest.approx(math.sqrt(covf[2, 2]), rel=1e-3)


def test_a_given_exponent_is_used_for_c_and_k():
    D = sizes()
    Q = beverloo_rate(D, 2.7)
    fit = fit_beverloo(D, Q, D_GRAIN, RHO_B, exponent=2.7)
    assert fit.exponent == 2.7 and fit.exponent_fixed
    assert abs(fit.C - C_TRUE) < 1e-8 and abs(fit.k - K_TRUE) < 1e-8
    assert abs(fit.fitted_exponent - 2.7) < 1e-8
    # At the law's exponent the same data do not fit exactly.
    law = fit_beverloo(D, Q, D_GRAIN, RHO_B)
    assert law.exponent == 2.5 and law.relative_residual_rms > 1e-4
    assert abs(law.C - C_TRUE) > 1e-3


def test_three_sizes_fit_c_and_k_only_at_a_given_exponent():
    D = sizes(3)
    Q = beverloo_rate(D, 1.5)
    fit = fit_beverloo(D, Q, D_GRAIN, RHO_B, geometry="planar", exponent=1.5)
    assert abs(fit.C - C_TRUE) < 1e-8 and abs(fit.k - K_TRUE) < 1e-8
    assert math.isnan(fit.fitted_exponent) and math.isnan(fit.fitted_exponent_err)
    with pytest.raises(ValueError, match=r"orifice_sizes holds 3 distinct sizes.*free exponent.*at least 4"):
        fit_beverloo(D, Q, D_GRAIN, RHO_B, geometry="planar")


GOOD = dict(orifice_sizes=sizes(), rates=beverloo_rate(sizes(), 2.5), d=D_GRAIN, rho_bulk=RHO_B)


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(geometry="conical"), r"geometry = 'conical' is not one of \('axisymmetric', 'planar'\)"),
        (dict(d=0.0), r"d = 0.0 is outside its valid range \(0, inf\) m"),
        (dict(d=-1e-3), r"d = -0.001 is outside its valid range"),
        (dict(d=float("nan")), r"d = nan is outside its valid range"),
        (dict(rho_bulk=-1500.0), r"rho_bulk = -1500.0 is outside its valid range \(0, inf\) kg/m\^3"),
        (dict(rho_bulk="dense"), r"rho_bulk = 'dense' is not a number"),
        (dict(g=0.0), r"g = 0.0 is outside its valid range \(0, inf\) m/s\^2"),
        (dict(exponent=0.0), r"exponent = 0.0 is outside its valid range \(0, inf\)"),
        (dict(exponent=-2.5), r"exponent = -2.5 is outside its valid range"),
        (dict(exponent=True), r"exponent = True is not a number"),
        (dict(orifice_sizes=-sizes()), r"orifice_sizes = .* is outside its valid range \(0, inf\)"),
        (dict(rates=np.r_[0.0, np.ones(14)]), r"rates = 0.0 at its least is outside its valid range \(0, inf\)"),
        (dict(rates=np.r_[np.nan, np.ones(14)]), r"rates contains non-finite values"),
        (dict(orifice_sizes=np.r_[np.inf, sizes()[1:]]), r"orifice_sizes contains non-finite values"),
        (dict(rates=np.ones(14)), r"same length, got shapes \(15,\) and \(14,\)"),
        (dict(rates=np.ones((15, 1))), r"1-D arrays of the same length"),
        (dict(orifice_sizes=sizes(2), rates=np.ones(2), exponent=2.5), r"orifice_sizes holds 2 distinct sizes"),
        (dict(orifice_sizes=np.full(5, 0.01), rates=np.ones(5), exponent=2.5), r"holds 1 distinct sizes"),
    ],
)
def test_bad_input_raises_naming_the_parameter(change, match):
    with pytest.raises(ValueError, match=match):
        fit_beverloo(**{**GOOD, **change})


def test_a_solution_inside_the_empty_annulus_raises_solver_error(monkeypatch):
    # The residual on ln Q grows without bound as k d nears the smallest
    # orifice, so the least squares do not end there on data; the check
    # behind it is exercised with a solver that does.
    import granular.analysis.beverloo as bev

    D = sizes()
    monkeypatch.setattr(bev, "least_squares", lambda fun, u0: (np.array([u0[0], D.min() / D_GRAIN]), 1))
    with pytest.raises(granular.SolverError, match=r"empty annulus .*\(D_o <= k d\)"):
        fit_beverloo(D, beverloo_rate(D, 2.5), D_GRAIN, RHO_B)


def test_a_solver_failure_raises_solver_error_naming_the_fit(monkeypatch):
    import granular.analysis.beverloo as bev

    def failing(fun, u0):
        raise granular.SolverError("least squares: no convergence in 1000 evaluations")

    monkeypatch.setattr(bev, "least_squares", failing)
    D = sizes()
    with pytest.raises(granular.SolverError, match=r"fit_beverloo: the fit at exponent 2.5 did not converge"):
        fit_beverloo(D, beverloo_rate(D, 2.5), D_GRAIN, RHO_B)
