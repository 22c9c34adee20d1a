"""Ergun's law, its limits, fluidisation and Wen & Fan dispersion (MODELS 5)."""

import math

import numpy as np
import pytest

from granular import rheology as rh

AIR = dict(eta_g=1.8e-5, rho_g=1.2)


def test_worked_value():
    # A 1 mm bed at porosity 0.4 with air at U = 0.1 m/s, by hand:
    # A = 150 * 1.8e-5 * 0.36 / (0.064 * 1e-6) = 15187.5 Pa s/m^2,
    # B = 1.75 * 1.2 * 0.6 / (0.064 * 1e-3) = 19687.5 kg/m^4,
    # G = A U + B U^2 = 1518.75 + 196.875 = 1715.625 Pa/m.
    law = rh.ErgunLaw(d=1e-3, **AIR)
    assert float(law.viscous_coefficient(0.4)) == pytest.approx(15187.5, rel=1e-14)
    assert float(law.inertial_coefficient(0.4)) == pytest.approx(19687.5, rel=1e-14)
    assert float(law.pressure_gradient(0.1, 0.4)) == pytest.approx(1715.625, rel=1e-14)
    assert float(law.superficial_velocity(1715.625, 0.4)) == pytest.approx(0.1, rel=1e-14)
    # Dimensionless form (T5.7): DP' = 150 Re (1-eps)^2/eps^3 + 1.75 Re^2 (1-eps)/eps^3.
    Re = float(law.reynolds(0.1))
    assert Re == pytest.approx(1.2 * 0.1 * 1e-3 / 1.8e-5)
    expected = 150 * Re * 0.36 / 0.064 + 1.75 * Re**2 * 0.6 / 0.064
    assert float(law.dimensionless_gradient(1715.625)) == pytest.approx(expected, rel=1e-13)


def test_limits():
    eps = np.linspace(0.3, 0.6, 7)
    darcy = rh.ErgunLaw(rho_g=0.0, eta_g=1.8e-5, d=1e-3)
    G = 1e3
    # Darcy (rho_g = 0): U = G / A exactly; the viscous limit of Ergun.
    U = darcy.superficial_velocity(G, eps)
    np.testing.assert_allclose(U, G * (1e-3) ** 2 * eps**3 / (150 * 1.8e-5 * (1 - eps) ** 2), rtol=1e-14)
    law = rh.ErgunLaw(d=1e-3, **AIR)
    small = law.superficial_velocity(1e-6, eps)  # tiny gradient: viscous
    np.testing.assert_allclose(small, 1e-6 / law.viscous_coefficient(eps), rtol=1e-9)
    assert set(np.atleast_1d(law.regime(small, eps))) == {"viscous"}
    # Huge gradient: inertial, U -> sqrt(G / B).
    big = law.superficial_velocity(1e12, eps)
    np.testing.assert_allclose(big, np.sqrt(1e12 / law.inertial_coefficient(eps)), rtol=1e-2)
    assert set(np.atleast_1d(law.regime(big, eps))) == {"inertial"}
    # Odd in the gradient (gas may flow down).
    np.testing.assert_allclose(law.superficial_velocity(-G, eps), -law.superficial_velocity(G, eps), rtol=1e-15)


def test_derivatives_by_finite_differences():
    law = rh.ErgunLaw(d=2e-3, **AIR)
    U, eps, h = 0.3, 0.42, 1e-6
    dU, deps = law.pressure_gradient_derivatives(U, eps)
    assert float(dU) == pytest.approx(
        float(law.pressure_gradient(U + h, eps) - law.pressure_gradient(U - h, eps)) / (2 * h), rel=1e-7
    )
    assert float(deps) == pytest.approx(
        float(law.pressure_gradient(U, eps + h) - law.pressure_gradient(U, eps - h)) / (2 * h), rel=1e-6
    )
    G = float(law.pressure_gradient(U, eps))
    dG, de = law.superficial_velocity_derivatives(G, eps)
    assert float(dG) == pytest.approx(
        float(law.superficial_velocity(G * (1 + h), eps) - law.superficial_velocity(G * (1 - h), eps)) / (2 * h * G),
        rel=1e-6,
    )
    assert float(de) == pytest.approx(
        float(law.superficial_velocity(G, eps + h) - law.superficial_velocity(G, eps - h)) / (2 * h), rel=1e-6
    )


def test_fluidisation_and_dispersion():
    # Thesis Table 5.1 solids and gas: rho_s 1000, rho_g 1.
    assert rh.fluidisation_gradient(1000.0, 1.0, 0.36, 9.81) == pytest.approx(999 * 0.64 * 9.81)
    # Wen & Fan: 1/Pe = 0.3/x + 0.5/(1 + 3.8/x), x = Sc Re; large x -> Pe = 2.
    x = 7.0
    assert rh.wen_fan_peclet(x / 0.7, 0.7) == pytest.approx(1 / (0.3 / x + 0.5 / (1 + 3.8 / x)), rel=1e-14)
    assert rh.wen_fan_peclet(1e9, 1.0) == pytest.approx(2.0, rel=1e-6)


def test_bad_input():
    with pytest.raises(ValueError, match="eta_g"):
        rh.ErgunLaw(eta_g=0.0)
    with pytest.raises(ValueError, match="rho_g"):
        rh.ErgunLaw(rho_g=-1.0)
    law = rh.ErgunLaw()
    with pytest.raises(ValueError, match="eps"):
        law.pressure_gradient(0.1, 1.0)
    with pytest.raises(ValueError, match="rho_s"):
        rh.fluidisation_gradient(1.0, 1.2, 0.4)
    with pytest.raises(ValueError, match="Re_p"):
        rh.wen_fan_peclet(0.0, 1.0)
    assert math.isfinite(float(law.pressure_gradient(0.0, 0.5)))
