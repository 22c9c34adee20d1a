"""Constitutive laws through the Python API: vectorisation, limits,
derivatives, inverses, well-posedness and validation, checked against the
independent implementations of reference_laws.py."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import rheology as rh
from reference_laws import indicator, mu_jop, well_posed_edges

MU_S, MU_2, I_0 = math.tan(math.radians(20.9)), math.tan(math.radians(32.76)), 0.279


@pytest.fixture
def jop():
    return rh.MuI(MU_S, MU_2, I_0)


def test_vectorised_shapes_and_scalars(jop):
    I = np.geomspace(1e-4, 10, 24).reshape(4, 6)
    assert jop.mu(I).shape == (4, 6)
    assert isinstance(jop.mu(0.1), float)
    assert jop.is_well_posed(I).dtype == bool
    assert isinstance(jop.is_well_posed(0.1), bool)
    # broadcasting of two inputs
    r = rh.InertialRheology(jop, 5e-4, 2500.0)
    out = r.viscosity(np.array([[100.0], [1000.0]]), np.array([1.0, 2.0, 3.0]))
    assert out.shape == (2, 3)
    np.testing.assert_allclose(jop.mu(I), mu_jop(I, MU_S, MU_2, I_0), rtol=1e-14)


def test_mui_entry_points(jop):
    I = np.geomspace(1e-6, 100, 50)
    mu = jop.mu(I)
    assert np.all(np.diff(mu) > 0)
    assert jop.mu(0.0) == pytest.approx(MU_S)
    np.testing.assert_allclose(jop.inertial_number(mu), I, rtol=1e-8)
    assert jop.inertial_number(0.9 * MU_S) == 0.0
    with pytest.raises(ValueError, match="mu_star"):
        jop.inertial_number(MU_2)


def test_jop_well_posed_window_matches_independent_criterion(jop):
    ((lo, hi),) = jop.well_posed_window()
    ref = well_posed_edges(lambda x: mu_jop(x, MU_S, MU_2, I_0))
    assert len(ref) == 2
    assert lo == pytest.approx(ref[0], rel=1e-6)
    assert hi == pytest.approx(ref[1], rel=1e-6)
    # The window brackets I_0 and is bounded on both sides.
    assert 0 < lo < I_0 < hi < math.inf
    I = np.geomspace(1e-5, 1e2, 400)
    np.testing.assert_array_equal(jop.is_well_posed(I), (I > lo) & (I < hi))
    np.testing.assert_allclose(
        jop.ill_posedness_indicator(I), indicator(lambda x: mu_jop(x, MU_S, MU_2, I_0), I), rtol=1e-6, atol=1e-9
    )


def test_partially_regularized_threshold_and_window():
    pr = rh.PartiallyRegularizedMuI(MU_S, MU_2, I_0)
    assert pr.alpha == 1.9 and pr.mu_inf == 0.05
    ext = lambda x: mu_jop(x, MU_S, MU_2, I_0, 0.05)  # noqa: E731
    assert pr.threshold == pytest.approx(well_posed_edges(ext)[0], rel=1e-6)
    # Continuous at the threshold; regularised branch below it.
    t = pr.threshold
    assert pr.mu(t * (1 - 1e-10)) == pytest.approx(pr.mu(t), rel=1e-8)
    I = np.geomspace(1e-10, 0.99 * t, 30)
    np.testing.assert_allclose(pr.mu(I), np.sqrt(1.9 / (pr.log_A - np.log(I))), rtol=1e-13)
    ((lo, hi),) = pr.well_posed_window()
    assert lo == 0.0 and hi > 10 * rh.MuI(MU_S, MU_2, I_0).well_posed_window()[0][1]
    assert np.all(pr.is_well_posed(np.geomspace(1e-12, 0.9 * hi, 200)))
    np.testing.assert_allclose(pr.inertial_number(pr.mu(I)), I, rtol=1e-9)


def fd(f, x, h=1e-6):
    return (f(x * (1 + h)) - f(x * (1 - h))) / (2 * h * x)


def test_inertial_rheology_against_formula(jop):
    r = rh.InertialRheology(jop, 5e-4, 2500.0)
    p, gd = np.array([50.0, 500.0, 5e4]), np.array([0.1, 3.0, 300.0])
    I = gd * 5e-4 / np.sqrt(p / 2500.0)
    np.testing.assert_allclose(r.inertial_number(p, gd), I, rtol=1e-14)
    np.testing.assert_allclose(r.viscosity(p, gd), mu_jop(I, MU_S, MU_2, I_0) * p / gd, rtol=1e-13)
    deta_dp, deta_dgd = r.viscosity_derivatives(p, gd)
    np.testing.assert_allclose(deta_dp, fd(lambda x: r.viscosity(x, gd), p), rtol=1e-6)
    np.testing.assert_allclose(deta_dgd, fd(lambda x: r.viscosity(p, x), gd), rtol=1e-6)
    np.testing.assert_allclose(r.shear_rate(r.shear_stress(p, gd), p), gd, rtol=1e-10)
    with pytest.raises(ValueError, match="shear_rate = 0"):
        r.viscosity(100.0, 0.0)


def test_regularised_results_converge_as_regularisation_vanishes(jop):
    exact = rh.InertialRheology(jop, 5e-4, 2500.0)
    p, gd = 1000.0, np.geomspace(1.0, 1e2, 9)
    errors = []
    for gmin in (1.0, 0.1, 0.01, 0.001):
        r = rh.InertialRheology(jop, 5e-4, 2500.0, rh.Regularization(gd_min=gmin, eta_max=1e12 / gmin))
        errors.append(np.max(np.abs(r.shear_stress(p, gd) / exact.shear_stress(p, gd) - 1)))
    assert all(b < a for a, b in zip(errors, errors[1:]))
    # Second order in gd_min once gd_min << gd: a decade in gd_min gains two.
    order = np.log10(errors[-2] / errors[-1])
    assert 1.9 < order < 2.1
    assert errors[-1] < 1e-6
    plug = rh.InertialRheology(jop, 5e-4, 2500.0, rh.Regularization(eta_max=1e4, cap_form="smooth"))
    assert plug.viscosity(1000.0, 0.0) == pytest.approx(1e4)


def test_dilatancy_and_closure(jop):
    dil = rh.LinearDilatancy(0.83, 0.75)
    I = np.linspace(0, 0.99, 12)
    np.testing.assert_allclose(dil.solid_fraction(I), 0.83 - 0.08 * I)
    np.testing.assert_allclose(dil.inertial_number(dil.solid_fraction(I)), I, atol=1e-14)
    bed = rh.LinearDilatancy.from_porosity(0.36, 5.0)
    assert bed.porosity(0.02) == pytest.approx(0.46)
    c = rh.PhiClosure(jop, 0.83, 0.75, 1e-3, 2500.0)
    phi, gd = np.linspace(0.75, 0.8299, 15), 7.0
    p = c.pressure(phi, gd)
    # I of the state equals F(phi) = phit, tau/p equals mu(I): mu(I) + dilatancy.
    phit = (0.83 - phi) / 0.08
    np.testing.assert_allclose(gd * 1e-3 / np.sqrt(p / 2500.0), phit, rtol=1e-12)
    np.testing.assert_allclose(c.viscosity(phi, gd) * gd / p, mu_jop(phit, MU_S, MU_2, I_0), rtol=1e-12)
    np.testing.assert_allclose(c.solid_fraction(p, gd), phi, rtol=1e-12)
    with pytest.raises(ValueError, match="phi"):
        c.pressure(0.83, 1.0)


def test_eyring_model():
    m = rh.EyringTemperatureModel()  # thesis Table 3.1
    hot = 1000.0 * 3e-3**2 * 1.0
    theta = np.array([5.0, 10.0, 50.0])
    np.testing.assert_allclose(m.viscosity(theta), hot * np.exp(10.0 / theta), rtol=1e-13)
    assert m.viscosity(1e-200) == pytest.approx(1e6 * hot)  # capped, no overflow
    assert np.isfinite(m.viscosity_derivatives(1e-200)[0])
    np.testing.assert_allclose(m.temperature(m.viscosity(theta)), theta, rtol=1e-10)
    gd, p = 2.0, 300.0
    q = m.energy_source(gd, p, theta)
    np.testing.assert_allclose(q, m.viscosity(theta) * gd**2 - 0.3 * p * gd, rtol=1e-13)
    dq = m.energy_source_derivatives(gd, p, theta)[2]
    np.testing.assert_allclose(dq, fd(lambda t: m.energy_source(gd, p, t), theta), rtol=1e-5)
    with pytest.raises(ValueError, match="eta_max"):
        rh.EyringTemperatureModel(regularization=rh.Regularization())


def test_yield_stress_model_and_pluggable_f():
    m = rh.YieldStressModel(d=1e-3, rho=2500.0)
    p, gd, T = 300.0, np.array([1.0, 10.0]), 1e-3
    f = 10.0 * (T / (9.81e-3)) ** -1.75
    np.testing.assert_allclose(m.shear_stress(p, gd, T), 0.37 * p + 2500.0 * 1e-6 * gd**2 * f, rtol=1e-13)
    np.testing.assert_allclose(m.shear_rate(m.shear_stress(p, gd, T), p, T), gd, rtol=1e-12)
    # A Python-defined f(T) plugs into the native model.
    custom = rh.CallableTemperatureFunction(lambda t: 1.0 + 1e-3 / t, lambda t: -1e-3 / t**2)
    mc = rh.YieldStressModel(d=1e-3, rho=2500.0, f=custom)
    np.testing.assert_allclose(mc.shear_stress(p, gd, T), 0.37 * p + 2500.0 * 1e-6 * gd**2 * 2.0, rtol=1e-13)
    assert custom(1e6) == pytest.approx(1.0, rel=1e-8)
    bag = rh.BagnoldTemperatureFunction(1e-3, 2.0)
    assert bag(1e9) == pytest.approx(1.0) and bag(1e-9) > 1e10
    with pytest.raises(ValueError, match="mu ="):
        rh.YieldStressModel(mu_y=0.4, mu=0.3)


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: rh.MuI(0.5, 0.4, 0.3), "mu_2"),
        (lambda: rh.MuI(0.5, 0.5, 0.3), "mu_2"),
        (lambda: rh.MuI(0.3, 0.5, -1.0), "I_0"),
        (lambda: rh.LinearMuI(1.0, -2.0), "b_mu"),
        (lambda: rh.InertialRheology(rh.MuI(0.3, 0.5, 0.3), 0.0, 2500.0), "d"),
        (lambda: rh.InertialRheology(rh.MuI(0.3, 0.5, 0.3), -1e-3, 2500.0), "d"),
        (lambda: rh.LinearDilatancy(0.6, 0.7), "phi_min"),
        (lambda: rh.LinearDilatancy(0.6, 0.6), "phi_min"),
        (lambda: rh.PhiClosure(rh.MuI(0.3, 0.5, 0.3), 0.6, 0.65, 1e-3, 2500.0), "phi_min"),
        (lambda: rh.Regularization(gd_min=-1.0), "gd_min"),
        (lambda: rh.Regularization(cap_form="soft"), "cap_form"),
        (lambda: rh.PartiallyRegularizedMuI(0.3, 0.5, 0.3, alpha=-1.0), "alpha"),
    ],
)
def test_invalid_parameters_named(make, name):
    with pytest.raises(ValueError, match=name):
        make()


def test_valid_range_is_stated():
    with pytest.raises(ValueError, match=r"\(mu_s, inf\)"):
        rh.MuI(0.5, 0.4, 0.3)


# -- property tests over random valid parameters ---------------------------
mu_s_st = st.floats(0.05, 1.5)
gap_st = st.floats(0.01, 1.0)
I0_st = st.floats(1e-3, 1.0)


@settings(max_examples=60, deadline=None)
@given(mu_s_st, gap_st, I0_st, st.floats(0.0, 0.2), st.floats(1e-5, 1e2))
def test_mui_properties(mu_s, gap, I0, mu_inf, I):
    law = rh.MuI(mu_s, mu_s + gap, I0, mu_inf)
    m = law.mu(I)
    assert mu_s <= m
    assert law.dmu_dI(I) > 0
    assert law.mu(I * 1.01) > m
    # inverse(forward) up to the conditioning of a flat mu(I)
    tol = 1e-12 * I + 1e-15 * m / law.dmu_dI(I) * 10
    assert abs(law.inertial_number(m) - I) <= tol
    assert law.dmu_dI(I) == pytest.approx(fd(law.mu, I), rel=1e-5, abs=1e-9 * m / I)


@settings(max_examples=40, deadline=None)
@given(mu_s_st, gap_st, I0_st, st.floats(-1.0, 0.0))
def test_mui_rejects_mu_2_not_above_mu_s(mu_s, gap, I0, shift):
    with pytest.raises(ValueError, match="mu_2"):
        rh.MuI(mu_s, mu_s + shift, I0)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.5, 0.95), st.floats(0.01, 0.3), st.floats(0.0, 0.999))
def test_closure_properties(phi_max, width, x):
    phi_min = phi_max - width
    c = rh.PhiClosure(rh.MuI(0.38, 0.64, 0.279), phi_max, phi_min, 1e-3, 2500.0)
    phi = phi_min + x * width
    p = c.pressure(phi, 5.0)
    assert p > 0
    assert c.solid_fraction(p, 5.0) == pytest.approx(phi, rel=1e-10)
    assert c.G(phi) == pytest.approx(c.viscosity(phi, 5.0) * 5.0 / p, rel=1e-10)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.05, 1.0), st.floats(0.05, 1.0), st.floats(0.01, 0.5))
def test_partially_regularized_properties(mu_s, gap, I0):
    try:
        pr = rh.PartiallyRegularizedMuI(mu_s, mu_s + gap, I0)
    except ValueError as e:
        # Only parameters with no well-posed window at all may be refused.
        assert "ill posed for every I" in str(e)
        assert rh.MuI(mu_s, mu_s + gap, I0, 0.05).well_posed_window() == []
        return
    t = pr.threshold
    assert pr.mu(t * (1 - 1e-9)) == pytest.approx(pr.mu(t), rel=1e-6)
    assert pr.is_well_posed(0.5 * t)
    assert abs(pr.ill_posedness_indicator(t * (1 + 1e-9))) < 1e-6
