"""Tests of granular.analysis: the Janssen and Walker fits of the wall stress
of a silo and the friction angles they report.

The synthetic profiles are made by integrating the slice force balances
numerically (SciPy), not from the closed forms the fits use, so that a wrong
closed form or a wrong derivation fails the recovery of the parameters.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, optimize

from granular.analysis import (
    fit_janssen,
    fit_walker,
    internal_friction_from_k,
    internal_friction_from_walker,
    k_from_internal_friction,
    walker_exponent,
    walker_wall_ratio,
)

RHO, G = 1500.0, 9.81


# -- reference profiles by integration of the slice balances ------------------------------------
def janssen_profile(h, radius, mu_w, K, q0=0.0, geometry="cylinder"):
    """Wall normal stress from d sigma_v/dh = rho g - (P/A) mu_w K sigma_v,
    sigma_v(0) = q0, integrated from the free surface down."""
    perimeter_over_area = 2.0 / radius if geometry == "cylinder" else 1.0 / radius
    sol = integrate.solve_ivp(
        lambda _, s: [RHO * G - perimeter_over_area * mu_w * K * s[0]],
        (0.0, float(np.max(h))),
        [q0],
        t_eval=np.sort(h),
        rtol=1e-12,
        atol=1e-9,
    )
    order = np.argsort(h)
    out = np.empty_like(h)
    out[order] = K * sol.y[0]
    return out


def walker_profile(x, alpha_deg, x_t, D, mu_w, sigma_t):
    """Wall normal stress from the vertical force balance of a conical slice,
    d(sigma_v A)/dx = -rho g A + 2 pi r (sigma_w tan alpha + tau_w) with
    r = x tan alpha, sigma_w = D sigma_v, tau_w = mu_w sigma_w, integrated for
    the force F = sigma_v A from the transition down towards the apex."""
    t = math.tan(math.radians(alpha_deg))

    def rhs(xx, F):
        r = xx * t
        area = math.pi * r * r
        sv = F[0] / area
        sw = D * sv
        return [-RHO * G * area + 2 * math.pi * r * (sw * t + mu_w * sw)]

    xs = np.sort(np.asarray(x, float))[::-1]
    sol = integrate.solve_ivp(
        rhs, (x_t, float(xs[-1])), [sigma_t * math.pi * (x_t * t) ** 2], t_eval=xs, rtol=1e-12, atol=1e-12
    )
    sv = sol.y[0] / (math.pi * (sol.t * t) ** 2)
    return np.interp(x, sol.t[::-1], (D * sv)[::-1])


def wedge_walker_profile(x, alpha_deg, x_t, D, mu_w, sigma_t):
    """The same balance for a slice of a wedge (a planar hopper, per unit
    depth): area A = 2 x tan alpha, two wall bands of length dx / cos alpha,
    d(sigma_v A)/dx = -rho g A + 2 (sigma_w tan alpha + tau_w)."""
    t = math.tan(math.radians(alpha_deg))

    def rhs(xx, F):
        area = 2 * xx * t
        sw = D * F[0] / area
        return [-RHO * G * area + 2 * (sw * t + mu_w * sw)]

    xs = np.sort(np.asarray(x, float))[::-1]
    sol = integrate.solve_ivp(rhs, (x_t, float(xs[-1])), [sigma_t * 2 * x_t * t], t_eval=xs, rtol=1e-12, atol=1e-12)
    sv = sol.y[0] / (2 * sol.t * t)
    return np.interp(x, sol.t[::-1], (D * sv)[::-1])


def mohr_passive_wall_ratio(phi_deg, alpha_deg, phiw_deg):
    """sigma_w / sigma_zz at a hopper wall of half-angle alpha for a Coulomb
    material at yield, from the stress tensor itself: find the orientation of
    the major principal stress for which the wall traction has
    tau/sigma = tan phi_w (friction up the wall), passive root (larger
    sigma_w)."""
    s = math.sin(math.radians(phi_deg))
    a = math.radians(alpha_deg)
    n = np.array([math.cos(a), -math.sin(a)])  # outward normal of the material at the wall
    t = np.array([math.sin(a), math.cos(a)])  # up the wall

    def tensor(theta):
        e1 = np.array([math.cos(theta), math.sin(theta)])
        e3 = np.array([-math.sin(theta), math.cos(theta)])
        return (1 + s) * np.outer(e1, e1) + (1 - s) * np.outer(e3, e3)  # p = 1, compressive positive

    def f(theta):
        S = tensor(theta)
        return -t @ S @ n - math.tan(math.radians(phiw_deg)) * (n @ S @ n)

    grid = np.linspace(-math.pi / 2, math.pi / 2, 2001)
    vals = np.array([f(th) for th in grid])
    roots = [
        optimize.brentq(f, grid[i], grid[i + 1], xtol=1e-15) for i in range(grid.size - 1) if vals[i] * vals[i + 1] < 0
    ]
    best = max(roots, key=lambda th: n @ tensor(th) @ n)
    S = tensor(best)
    return (n @ S @ n) / S[1, 1]


# -- Janssen --------------------------------------------------------------------------------
@pytest.mark.parametrize("geometry", ["cylinder", "slot"])
def test_janssen_recovers_integrated_profile(geometry):
    radius, mu_w, K, z_top = 0.4, 0.38, 0.42, 6.0
    z = np.linspace(0.0, 5.5, 80)
    sigma = janssen_profile(z_top - z, radius, mu_w, K, geometry=geometry)
    fit = fit_janssen(z, sigma, radius, RHO, z_top=z_top, geometry=geometry)
    assert fit.wall_friction == pytest.approx(mu_w, rel=1e-7)
    assert fit.stress_ratio == pytest.approx(K, rel=1e-7)
    rh = radius / 2 if geometry == "cylinder" else radius
    assert fit.asymptote == pytest.approx(RHO * G * rh / mu_w, rel=1e-7)
    assert fit.depth_scale == pytest.approx(rh / (mu_w * K), rel=1e-7)
    assert fit.wall_friction_angle_deg == pytest.approx(math.degrees(math.atan(mu_w)), rel=1e-7)
    assert fit.residual_rms < 1e-6 * sigma.max()
    # The fitted curve reproduces the profile, and sigma_v = sigma_w / K.
    np.testing.assert_allclose(fit(z), sigma, rtol=1e-7)
    np.testing.assert_allclose(fit.vertical_stress(z), sigma / K, rtol=1e-7)
    assert fit.stderr["wall_friction"] < 1e-6 and fit.stderr["stress_ratio"] < 1e-6


@pytest.mark.parametrize("q0", [0.0, 3000.0])
def test_janssen_with_the_stress_ratio_held(q0):
    """K given: mu_w (and the surcharge) alone are fitted, to the profile
    integrated with that K; a wrong K does not fit it."""
    radius, mu_w, K = 0.4, 0.38, 1.0
    z = np.linspace(0.0, 5.5, 80)
    sigma = janssen_profile(6.0 - z, radius, mu_w, K, q0=q0)
    fit = fit_janssen(z, sigma, radius, RHO, z_top=6.0, stress_ratio=K, surcharge="fit" if q0 else 0.0)
    assert fit.stress_ratio_fixed and fit.stress_ratio == K and fit.stderr["stress_ratio"] == 0.0
    assert fit.wall_friction == pytest.approx(mu_w, rel=1e-7)
    if q0:
        assert fit.surcharge == pytest.approx(q0, rel=1e-6)
    assert fit.residual_rms < 1e-6 * sigma.max()
    wrong = fit_janssen(z, sigma, radius, RHO, z_top=6.0, stress_ratio=0.5, surcharge="fit" if q0 else 0.0)
    assert wrong.residual_rms > 1e-3 * sigma.max()
    with pytest.raises(ValueError, match="stress_ratio"):
        fit_janssen(z, sigma, radius, RHO, stress_ratio=-1.0)


def test_janssen_of_a_profile_that_does_not_saturate():
    """A wall stress growing faster than linearly with depth has no Janssen
    asymptote: the fit goes to the hydrostatic limit mu_w -> 0 and returns
    finite numbers instead of dividing by zero."""
    z = np.linspace(0.0, 0.6, 40)
    fit = fit_janssen(z, 1000 * 9.81 * (0.6 - z) ** 1.2, 0.1, 1000.0, z_top=0.6)
    assert 0 <= fit.wall_friction < 1e-6
    assert np.isfinite(fit(z)).all() and fit.residual_rms > 0


def test_janssen_fits_a_surcharge_and_defaults_the_free_surface_to_the_top_point():
    radius, mu_w, K, q0 = 0.5, 0.3, 0.5, 4000.0
    z = np.linspace(0.0, 4.0, 50)
    sigma = janssen_profile(4.0 - z, radius, mu_w, K, q0=q0)
    fit = fit_janssen(z[::-1], sigma[::-1], radius, RHO, surcharge="fit")  # order does not matter
    assert fit.z_top == 4.0 and fit.surcharge_fitted
    assert fit.surcharge == pytest.approx(q0, rel=1e-6)
    assert fit.wall_friction == pytest.approx(mu_w, rel=1e-7)
    assert fit.stress_ratio == pytest.approx(K, rel=1e-7)
    assert fit.wall_stress(4.0) == pytest.approx(K * q0, rel=1e-6)
    # A known surcharge is used as given; ignoring it biases the fit.
    known = fit_janssen(z, sigma, radius, RHO, surcharge=q0)
    assert not known.surcharge_fitted and "surcharge" not in known.stderr
    assert known.stress_ratio == pytest.approx(K, rel=1e-7)
    wrong = fit_janssen(z, sigma, radius, RHO)
    assert abs(wrong.stress_ratio - K) > 1e-3


def test_janssen_with_noise_is_within_its_standard_errors_and_they_are_calibrated():
    radius, mu_w, K, z_top = 0.5, 0.4, 0.45, 5.0
    z = np.linspace(0.0, 5.0, 120)
    clean = janssen_profile(z_top - z, radius, mu_w, K)
    rng = np.random.default_rng(20240611)
    noise = 0.01 * clean.max()
    fits = [fit_janssen(z, clean + noise * rng.standard_normal(z.size), radius, RHO, z_top=z_top) for _ in range(60)]
    first = fits[0]
    assert abs(first.wall_friction - mu_w) < 4 * first.stderr["wall_friction"]
    assert abs(first.stress_ratio - K) < 4 * first.stderr["stress_ratio"]
    assert first.residual_rms == pytest.approx(noise, rel=0.2)
    # The reported standard errors match the scatter of repeated fits.
    for name in ("wall_friction", "stress_ratio"):
        scatter = np.std([getattr(f, name) for f in fits], ddof=1)
        reported = np.mean([f.stderr[name] for f in fits])
        assert 0.7 < scatter / reported < 1.4, (name, scatter, reported)
    angles = [f.internal_friction_angle_deg for f in fits]
    assert 0.6 < np.std(angles, ddof=1) / np.mean([f.stderr["internal_friction_angle_deg_active"] for f in fits]) < 1.6


def test_janssen_fit_is_the_least_squares_optimum():
    # Same minimum as SciPy's least squares from the true parameters.
    radius, mu_w, K = 0.3, 0.5, 0.35
    z = np.linspace(0.0, 3.0, 40)
    rng = np.random.default_rng(7)
    sigma = janssen_profile(3.0 - z, radius, mu_w, K) * (1 + 0.03 * rng.standard_normal(z.size))
    fit = fit_janssen(z, sigma, radius, RHO, z_top=3.0)

    def res(p):
        return RHO * G * radius / (2 * p[0]) * (1 - np.exp(-2 * p[0] * p[1] * (3.0 - z) / radius)) - sigma

    ref = optimize.least_squares(res, [mu_w, K], xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert fit.wall_friction == pytest.approx(ref.x[0], rel=1e-6)
    assert fit.stress_ratio == pytest.approx(ref.x[1], rel=1e-6)
    assert fit.residual_rms == pytest.approx(np.sqrt(np.mean(ref.fun**2)), rel=1e-9)


def test_internal_friction_from_k_both_readings():
    # phi = 30 deg: active Rankine K = 1/3, Jaky K = 1/2.
    assert k_from_internal_friction(30.0) == pytest.approx(1 / 3)
    assert k_from_internal_friction(30.0, "jaky") == pytest.approx(0.5)
    assert internal_friction_from_k(1 / 3) == pytest.approx(30.0)
    assert internal_friction_from_k(0.5, "jaky") == pytest.approx(30.0)
    assert internal_friction_from_k(0.5, "active") == pytest.approx(math.degrees(math.asin(1 / 3)))
    for phi in (5.0, 25.29, 35.22, 60.0):
        for reading in ("active", "jaky"):
            assert internal_friction_from_k(k_from_internal_friction(phi, reading), reading) == pytest.approx(phi)
    assert math.isnan(internal_friction_from_k(1.2))  # passive K: no active angle
    assert math.isnan(internal_friction_from_k(-0.1, "jaky"))
    with pytest.raises(ValueError, match="reading"):
        internal_friction_from_k(0.4, "rankine")

    # A fit reports both readings; "active" is the default, "jaky" on request.
    z = np.linspace(0.0, 4.0, 30)
    sigma = janssen_profile(4.0 - z, 0.5, 0.4, 1 / 3)
    fit = fit_janssen(z, sigma, 0.5, RHO)
    assert fit.reading == "active"
    assert fit.internal_friction_angle_deg == pytest.approx(30.0, rel=1e-6)
    assert fit.internal_friction_angles_deg["jaky"] == pytest.approx(math.degrees(math.asin(2 / 3)), rel=1e-6)
    jaky = fit_janssen(z, sigma, 0.5, RHO, reading="jaky")
    assert jaky.internal_friction_angle_deg == pytest.approx(math.degrees(math.asin(2 / 3)), rel=1e-6)
    assert "active" in str(fit) and "Janssen" in str(fit)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"radius": -1.0}, "radius"),
        ({"radius": float("inf")}, "radius"),
        ({"rho": 0.0}, "rho"),
        ({"g": float("nan")}, "g ="),
        ({"geometry": "cone"}, "geometry"),
        ({"reading": "passive"}, "reading"),
        ({"surcharge": "guess"}, "surcharge"),
        ({"surcharge": -5.0}, "surcharge"),
        ({"z_top": 1.0}, "z_top"),
        ({"z": np.linspace(0, 1, 5)}, "same length"),
        ({"z": np.zeros((4, 5))}, "1-D"),
        ({"sigma_n": np.full(10, np.nan)}, "sigma_n"),
        ({"sigma_n": -np.ones(10)}, "compressive"),
        ({"z": np.array([0.0, 0.0, 1.0] * 3 + [1.0]), "sigma_n": np.ones(10)}, "distinct"),
    ],
)
def test_janssen_bad_input(kwargs, match):
    args = {"z": np.linspace(0, 2, 10), "sigma_n": np.linspace(1e4, 0, 10), "radius": 0.5, "rho": RHO}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        fit_janssen(**args)


# -- Walker ---------------------------------------------------------------------------------
@pytest.mark.parametrize("alpha, D, mu_w", [(20.0, 1.3, 0.35), (10.0, 1.1, 0.5), (35.0, 1.6, 0.2)])
def test_walker_recovers_integrated_profile(alpha, D, mu_w):
    x_t, sigma_t = 1.2, 9000.0
    x = np.linspace(0.08, x_t, 60)
    sigma = walker_profile(x, alpha, x_t, D, mu_w, sigma_t)
    fit = fit_walker(x, sigma, alpha, x_t, sigma_t, RHO)
    assert fit.stress_ratio == pytest.approx(D, rel=1e-7)
    assert fit.wall_friction == pytest.approx(mu_w, rel=1e-7)
    assert fit.exponent == pytest.approx(2 * (D * (1 + mu_w / math.tan(math.radians(alpha))) - 1), rel=1e-7)
    assert fit.wall_friction_angle_deg == pytest.approx(math.degrees(math.atan(mu_w)), rel=1e-7)
    np.testing.assert_allclose(fit(x), sigma, rtol=1e-7)
    np.testing.assert_allclose(fit.vertical_stress(x), sigma / D, rtol=1e-7)
    assert fit.vertical_stress(x_t) == pytest.approx(sigma_t)
    # The transition stress can be fitted too.
    free = fit_walker(x, sigma, alpha, x_t, None, RHO)
    assert free.transition_stress_fitted
    assert free.transition_stress == pytest.approx(sigma_t, rel=1e-6)
    assert free.stress_ratio == pytest.approx(D, rel=1e-6)
    assert free.wall_friction == pytest.approx(mu_w, rel=1e-6)


@pytest.mark.parametrize("alpha, D, mu_w", [(20.0, 1.3, 0.35), (35.0, 1.6, 0.2)])
def test_walker_wedge_recovers_integrated_profile(alpha, D, mu_w):
    """A planar (wedge) hopper: the exponent n = D (1 + mu_w cot alpha) - 1,
    half the cone's plus a half, recovered from the slice balance."""
    x_t, sigma_t = 1.2, 9000.0
    x = np.linspace(0.08, x_t, 60)
    sigma = wedge_walker_profile(x, alpha, x_t, D, mu_w, sigma_t)
    fit = fit_walker(x, sigma, alpha, x_t, sigma_t, RHO, hopper="wedge")
    assert fit.hopper == "wedge"
    assert fit.stress_ratio == pytest.approx(D, rel=1e-7)
    assert fit.wall_friction == pytest.approx(mu_w, rel=1e-7)
    assert fit.exponent == pytest.approx(D * (1 + mu_w / math.tan(math.radians(alpha))) - 1, rel=1e-7)
    np.testing.assert_allclose(fit(x), sigma, rtol=1e-7)
    free = fit_walker(x, sigma, alpha, x_t, None, RHO, hopper="wedge")
    assert free.wall_friction == pytest.approx(mu_w, rel=1e-6)
    # The cone's law does not fit a wedge's profile with the wedge's constants.
    cone = fit_walker(x, sigma, alpha, x_t, sigma_t, RHO)
    assert abs(cone.wall_friction - mu_w) > 0.05
    with pytest.raises(ValueError, match="hopper"):
        fit_walker(x, sigma, alpha, x_t, sigma_t, RHO, hopper="pyramid")


def test_walker_through_n_equal_one():
    # D (1 + mu_w cot alpha) = 3/2 makes n = 1, where the solution has a log.
    alpha, mu_w, x_t, sigma_t = 30.0, 0.2, 1.0, 5000.0
    D = 1.5 / (1 + mu_w / math.tan(math.radians(alpha)))
    assert walker_exponent(D, mu_w, alpha) == pytest.approx(1.0)
    x = np.linspace(0.05, x_t, 40)
    sigma = walker_profile(x, alpha, x_t, D, mu_w, sigma_t)
    np.testing.assert_allclose(sigma, D * (RHO * G * x * np.log(x_t / x) + sigma_t * x / x_t), rtol=1e-8)
    fit = fit_walker(x, sigma, alpha, x_t, sigma_t, RHO)
    assert fit.stress_ratio == pytest.approx(D, rel=1e-7)
    assert fit.wall_friction == pytest.approx(mu_w, rel=1e-7)


def test_walker_with_noise_is_within_its_standard_errors_and_they_are_calibrated():
    alpha, D, mu_w, x_t, sigma_t = 20.0, 1.3, 0.35, 1.2, 9000.0
    x = np.linspace(0.05, x_t, 100)
    clean = walker_profile(x, alpha, x_t, D, mu_w, sigma_t)
    rng = np.random.default_rng(99)
    noise = 0.01 * clean.max()
    fits = [fit_walker(x, clean + noise * rng.standard_normal(x.size), alpha, x_t, sigma_t, RHO) for _ in range(60)]
    first = fits[0]
    assert abs(first.stress_ratio - D) < 4 * first.stderr["stress_ratio"]
    assert abs(first.wall_friction - mu_w) < 4 * first.stderr["wall_friction"]
    for name in ("stress_ratio", "wall_friction"):
        scatter = np.std([getattr(f, name) for f in fits], ddof=1)
        reported = np.mean([f.stderr[name] for f in fits])
        assert 0.7 < scatter / reported < 1.4, (name, scatter, reported)


@pytest.mark.parametrize(
    "phi, alpha, phiw", [(30, 20, 15), (40, 10, 25), (35, 30, 0), (45, 25, 20), (25.29, 15, 17.75)]
)
def test_walker_wall_ratio_is_the_passive_mohr_state(phi, alpha, phiw):
    assert walker_wall_ratio(phi, alpha, phiw) == pytest.approx(mohr_passive_wall_ratio(phi, alpha, phiw), rel=1e-9)
    assert internal_friction_from_walker(walker_wall_ratio(phi, alpha, phiw), alpha, phiw) == pytest.approx(phi)


def test_walker_internal_friction_of_a_fit():
    # A profile whose D is the passive wall ratio of phi = 35 deg gives back 35 deg;
    # with a wall-to-mean vertical stress ratio the same D means another phi.
    alpha, phi, phiw, x_t = 20.0, 35.0, 18.0, 1.0
    mu_w = math.tan(math.radians(phiw))
    D = walker_wall_ratio(phi, alpha, phiw)
    x = np.linspace(0.1, x_t, 30)
    fit = fit_walker(x, walker_profile(x, alpha, x_t, D, mu_w, 6000.0), alpha, x_t, 6000.0, RHO)
    assert fit.internal_friction_angle_deg == pytest.approx(phi, rel=1e-6)
    assert np.isfinite(fit.stderr["internal_friction_angle_deg"])
    ratio = 0.95
    other = fit_walker(
        x, walker_profile(x, alpha, x_t, D, mu_w, 6000.0), alpha, x_t, 6000.0, RHO, wall_vertical_ratio=ratio
    )
    assert other.internal_friction_angle_deg == pytest.approx(
        internal_friction_from_walker(D / ratio, alpha, phiw), rel=1e-6
    )
    assert other.internal_friction_angle_deg > phi
    # A ratio no Coulomb state reaches (below the phi -> phi_w limit) has no angle.
    assert math.isnan(internal_friction_from_walker(0.5, alpha, phiw))
    assert math.isnan(internal_friction_from_walker(1.5, alpha, -5.0))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"half_angle_deg": 0.0}, "half_angle_deg"),
        ({"half_angle_deg": 90.0}, "half_angle_deg"),
        ({"x_transition": 0.0}, "x_transition"),
        ({"x_transition": 0.5}, "x_transition"),
        ({"transition_stress": -1.0}, "transition_stress"),
        ({"transition_stress": "high"}, "transition_stress"),
        ({"rho": -1.0}, "rho"),
        ({"g": 0.0}, "g ="),
        ({"wall_vertical_ratio": 0.0}, "wall_vertical_ratio"),
        ({"x": np.linspace(-0.1, 1.0, 10)}, "positive"),
        ({"x": np.linspace(0.1, 1.0, 9)}, "same length"),
        ({"sigma_n": np.full(10, np.inf)}, "sigma_n"),
        ({"x": np.array([0.5, 0.5, 1.0, 1.0, 0.5, 1.0, 0.5, 1.0, 0.5, 1.0])}, "distinct"),
    ],
)
def test_walker_bad_input(kwargs, match):
    args = {
        "x": np.linspace(0.1, 1.0, 10),
        "sigma_n": np.linspace(1e3, 1e4, 10),
        "half_angle_deg": 20.0,
        "x_transition": 1.0,
        "transition_stress": 5000.0,
        "rho": RHO,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        fit_walker(**args)


def test_public_names():
    import granular
    from granular import analysis

    assert granular.analysis is analysis and "analysis" in granular.__all__
    assert {"fit_janssen", "fit_walker", "JanssenFit", "WalkerFit"} <= set(analysis.__all__)
