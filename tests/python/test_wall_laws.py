"""Wall laws and the laws built from the stochastic model: fits, tabulated
law, Navier reading."""

import numpy as np
import pytest

from granular import dem, materials
from granular import rheology as rh


def fd(f, x, h=1e-6):
    return (f(x * (1 + h)) - f(x * (1 - h))) / (2 * h * x)


def synthetic_run(T, c1, gamma, c2, beta, rel_err=0.01, seed=0):
    """A Result shaped like StochasticWall.run, from the closed-form laws,
    with Gaussian noise of the stated size."""
    from granular.result import Result

    rng = np.random.default_rng(seed)
    x = T ** (1 / gamma)
    V = c1 * x / (1 - x)
    th = c2 * V**beta
    Vn = V * (1 + rel_err * rng.standard_normal(T.size))
    thn = th * (1 + rel_err * rng.standard_normal(T.size))
    return Result(
        fields={"V_mean": Vn, "V_mean_err": rel_err * V, "V_var": thn, "V_var_err": rel_err * th}, grid={"T_prime": T}
    )


def test_fit_recovers_known_parameters():
    T = np.linspace(0.05, 0.95, 19)
    hits = 0
    for seed in range(10):
        fit = dem.fit_wall_laws(synthetic_run(T, 0.9, 0.3, 1.6, 1.5, seed=seed))
        for name, true in (("c1", 0.9), ("gamma", 0.3), ("c2", 1.6), ("beta", 1.5)):
            lo, hi = fit[f"{name}_ci95"]
            hits += lo <= true <= hi
    assert hits >= 34  # 95 % intervals: ~38 of 40 expected
    assert fit["chi2_reduced_friction"] < 3 and fit["chi2_reduced_temperature"] < 3


def test_fit_on_model_run_and_wall_law_from_it():
    run = dem.StochasticWall(seed=2).run(np.linspace(0.1, 0.9, 9), duration=3000, grains=32)
    fit = dem.fit_wall_laws(run)
    for k in ("c1", "gamma", "c2", "beta"):
        assert np.isfinite(fit[k]) and fit[k] > 0 and fit[f"{k}_err"] < fit[k]
    # The fitted curve passes within a few percent of the data.
    T_fit = dem.fitted_T_prime(run["V_mean"], fit["c1"], fit["gamma"])
    assert np.max(np.abs(T_fit / run["T_prime"] - 1)) < 0.1

    law = dem.StochasticWallLaw.from_run(run, mu_pw=0.5)
    np.testing.assert_allclose(law.friction(run["V_mean"]), 0.5 * run["T_prime"], rtol=1e-12)
    np.testing.assert_allclose(law.temperature(run["V_mean"]), run["V_var"], rtol=1e-12)
    v = np.geomspace(1e-4, 10, 400)
    mu = law.friction(v)
    assert np.all(np.diff(mu) >= 0) and law.friction(0.0) == 0.0
    d_mu = law.friction_derivatives(v[50:300])[0]
    np.testing.assert_allclose(d_mu, fd(law.friction, v[50:300]), rtol=1e-4, atol=1e-9)

    fitted = dem.StochasticWallLaw.from_fit(fit, mu_pw=0.5)
    np.testing.assert_allclose(fitted.friction(run["V_mean"]), 0.5 * T_fit, rtol=1e-12)
    assert fitted.has_temperature


def test_navier_slip_factor_recovers_k_lambda():
    beads = materials.get("glass_beads")
    law = beads.mu_i()
    mu_pw = 0.6
    T = np.linspace(0.1, 0.95, 18)
    V = dem.navier_curve(T, law, mu_pw, k_lambda=2.5)
    assert np.all(V[T * mu_pw <= law.mu_s] == 0.0)  # yield-stress-like
    from granular.result import Result

    fake = Result(fields={"V_mean": V + 1e-12, "V_mean_err": 0.01 * V + 1e-9}, grid={"T_prime": T})
    assert dem.navier_slip_factor(fake, beads, mu_pw=mu_pw) == pytest.approx(2.5, rel=1e-6)
    with pytest.raises(ValueError, match="no wall friction"):
        dem.navier_slip_factor(fake, beads)  # glass beads carry no wall friction
    with pytest.raises(ValueError, match="no T'"):
        dem.navier_slip_factor(fake, law, mu_pw=0.1)


def test_wall_law_objects():
    c = rh.ConstantWallFriction(0.35)
    assert c.friction([0.0, 5.0]).tolist() == [0.35, 0.35]
    s = rh.SaturatingWallFriction(3.0, 1.0, 5.0)  # thesis Table 5.1 values
    assert s.friction(1.0) == pytest.approx(3.0 / 32)
    v = np.geomspace(1e-3, 1e2, 20)
    np.testing.assert_allclose(s.friction_derivatives(v)[0], fd(s.friction, v), rtol=1e-6)
    g = rh.GeneralizedWallLaw(mu_pw=0.5, c_I=2.0)
    x, I = np.array([0.1, 0.5, 0.9]), np.array([0.01, 0.1, 1.0])
    np.testing.assert_allclose(g.friction(g.slip_velocity(x, I), I), 0.5 * x, rtol=1e-12)
    with pytest.raises(ValueError, match="gives no wall temperature"):
        c.temperature(1.0)
    with pytest.raises(ValueError, match="mu_w"):
        rh.ConstantWallFriction(-1.0)
