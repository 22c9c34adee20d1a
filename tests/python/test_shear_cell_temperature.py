"""Shear-cell depth profile with the granular-temperature model (MODELS 2.5,
7): against an independent BVP solution, balances, convergence, creep."""

import numpy as np
import pytest
from scipy.integrate import solve_bvp

import granular
from granular import rheology

D = 4e-3
TEMPERATURE = {"rho": 1500.0, "eta_0": 1.0, "k_0": 1.0, "theta_star": 10.0, "mu": 0.4}
BEADS = granular.materials.get("glass_beads_shear_cell").replace(
    mu_s=0.38, mu_2=0.64, I_0=0.279, temperature=TEMPERATURE
)
SIDEWALL = rheology.SaturatingWallFriction(0.5, 0.01, 1.0)
H, W, V = 45 * D, 10 * D, 0.1


def cell(pressure=500.0, sidewall=SIDEWALL, cells=200, **kw):
    return granular.ShearCellProfile(
        BEADS,
        height=H,
        gap=W,
        velocity=V,
        pressure=pressure,
        sidewall=sidewall,
        model="granular_temperature",
        cells=cells,
        **kw,
    )


def test_frictionless_sidewalls_against_an_independent_bvp():
    r = cell(sidewall=None, cells=400).solve()
    tau = r.diagnostics["bottom_shear_stress"]
    # No sidewall friction: sigma_zx is uniform.
    np.testing.assert_allclose(r["sigma_zx"], tau, rtol=1e-12)
    ey = BEADS.eyring(granular.rheology.Regularization(eta_max=1e12 * 1500.0 * D**2))
    k = float(ey.conductivity())
    rho, mu, P = TEMPERATURE["rho"], TEMPERATURE["mu"], 500.0

    def rhs(z, y, p):
        theta, q, u = y
        gd = p[0] / ey.viscosity(np.maximum(theta, 1e-6))
        szz = P + rho * 9.81 * (H - z)
        return np.vstack([q / k, -gd * (p[0] - mu * szz), -gd])

    def bc(ya, yb, p):
        return np.array([ya[0] - 1.0, yb[1], ya[2] - V, yb[2]])

    z = r["z"]
    theta = r["theta"]
    guess = np.vstack([theta, k * np.gradient(theta, z), r["u"]])
    sol = solve_bvp(rhs, bc, z, guess, p=[tau], tol=1e-8, max_nodes=100000)
    assert sol.success, sol.message
    assert tau == pytest.approx(sol.p[0], rel=1e-4)
    np.testing.assert_allclose(r["u"], sol.sol(z)[2], atol=2e-4 * V)
    np.testing.assert_allclose(r["theta"], sol.sol(z)[0], rtol=1e-3)


def test_balances_hold():
    r = cell().solve()
    d = r.diagnostics
    z = r["z"]
    # Insulated top; heat enters at the bottom and is dissipated inside.
    assert d["top_heat_flux"] == 0.0
    assert abs(d["energy_residual"]) < 1e-9
    assert d["bottom_heat_flux"] == pytest.approx(-d["source_integral"], rel=1e-9)
    # Stress balance: the sidewalls carry the drop of sigma_zx.
    drop = d["bottom_shear_stress"] - d["top_shear_stress"]
    ws = r["sidewall_shear"]
    carried = (2 / W) * float(np.sum(0.5 * (ws[1:] + ws[:-1]) * np.diff(z)))
    assert drop == pytest.approx(carried, rel=2e-2)
    assert r["u"][0] == V and r["u"][-1] == 0.0


def test_second_order_convergence():
    tau = [cell(cells=n).solve().diagnostics["bottom_shear_stress"] for n in (100, 200, 400, 800)]
    e = np.abs(np.diff(tau))
    order = np.log2(e[:-1] / e[1:])
    assert (order > 1.8).all(), (tau, order)


def test_creep_and_decay_from_the_moving_wall():
    r = cell().solve()
    d = r.diagnostics
    u = r["u"]
    # The velocity falls monotonically from the moving wall, fast near it
    # (decay length about a grain) and creeps everywhere above (no rigid zone:
    # theta diffuses, the viscosity stays finite).
    assert np.all(np.diff(u) <= 0)
    assert 0.2 * D < d["decay_length"] < 3 * D
    assert d["creep_velocity"] > 1e-3 * V
    assert np.all(r["shear_rate"][1:-1] > 0)
    assert d["shear_peak_height"] < 0.05 * H
    # Without sidewall friction the shear leaves the bottom.
    free = cell(sidewall=None).solve().diagnostics
    assert free["shear_peak_height"] > 0.5 * H and free["creep_velocity"] > 0.9 * V


def test_bad_input():
    with pytest.raises(ValueError, match="temperature constants"):
        granular.ShearCellProfile("glass_beads", model="granular_temperature")
    with pytest.raises(ValueError, match="top_temperature"):
        cell(top_temperature="warm")
    with pytest.raises(ValueError, match="bottom_temperature"):
        cell(bottom_temperature=-1.0)
