"""Moving bed with countercurrent gas (MODELS 5): balances, Ergun at every
point, maldistribution against wall friction, fluidisation and controls."""

import numpy as np
import pytest

import granular

G = 9.81


def bed(wall=1.05, b=0.02, cells=200, **kw):
    return granular.MovingBed(half_width=b, wall=wall, cells=cells, **kw)


def trap(f, y):
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(y)))


def test_balances_and_ergun_everywhere():
    b = bed()
    r = b.solve(froude=0.5, pressure_gradient=2000.0)
    d, y = r.diagnostics, r["x"]
    m = b.material
    # Solids: the mass-weighted mean velocity is the imposed Froude number,
    # and the imposed flow rate is rho_s int phi w_s dA (slot: 2 int_0^b).
    assert d["froude"] == pytest.approx(0.5, rel=1e-10)
    assert d["solids_flow_rate"] == pytest.approx(2 * m.rho_p * trap(r["phi"] * r["solids_velocity"], y), rel=1e-4)
    # Momentum: the wall carries the weight less the gas, p = tau_w / mu_w.
    tau_w = trap(m.rho_p * r["phi"] * G - 2000.0, y)
    assert float(r["tau"][-1]) == pytest.approx(tau_w, rel=1e-4)
    assert d["pressure"] == pytest.approx(float(r["tau"][-1]) / 1.05, rel=1e-10)
    # Gas: Ergun holds at every point with the local porosity, and the
    # superficial velocity relative to the solids is eps (w_g + w_s).
    eps, U = r["porosity"], r["gas_relative_superficial_velocity"]
    np.testing.assert_allclose(b.gas.pressure_gradient(U, eps), 2000.0, rtol=1e-12)
    np.testing.assert_allclose(U, eps * (r["gas_interstitial_velocity"] + r["solids_velocity"]), rtol=1e-12)
    # The normalised flux averages to 1; the bypass is half its mean deviation.
    w = r["normalised_gas_flux"]
    assert trap(w, y) / y[-1] == pytest.approx(1.0, rel=1e-12)
    assert d["bypass_fraction"] == pytest.approx(0.5 * trap(np.abs(w - 1), y) / y[-1], rel=1e-12)
    # The dilated wall band carries more gas: the gas passes the wall faster.
    assert eps[-1] > eps[0] and w[-1] > 1 > w[0] and d["residence_time_ratio"] < 1
    assert d["effective_gravity"] == pytest.approx(G - 2000.0 / (m.rho_p * trap(r["phi"], y) / y[-1]), rel=1e-12)


def test_maldistribution_grows_with_wall_friction():
    bypass = [bed(wall=mw).solve(froude=0.5, pressure_gradient=2000.0).diagnostics["bypass_fraction"]
              for mw in (0.9, 1.02, 1.05, 1.1)]
    # Below mu_0 = 1 the bed slides as a plug: uniform porosity, no bypass.
    assert bypass[0] == pytest.approx(0.0, abs=1e-12)
    assert bypass[1] < bypass[2] < bypass[3]


def test_gas_flow_rate_control_round_trip():
    b = bed()
    r = b.solve(froude=0.5, pressure_gradient=2000.0)
    back = b.solve(froude=0.5, gas_flow_rate=r.diagnostics["gas_flow_rate"])
    assert back.diagnostics["pressure_gradient"] == pytest.approx(2000.0, rel=1e-8)


def test_reversal_and_fluidisation_are_reported():
    b = bed()
    # No gas pressure gradient: the descending solids drag the gas down.
    r = b.solve(froude=0.5, pressure_gradient=0.0)
    assert r.diagnostics["gas_reverses_at_centre"] and r.diagnostics["gas_flow_rate"] < 0
    # Towards fluidisation of the loosest packing: refused, never a profile.
    with pytest.raises(granular.SolverError, match="fluidis"):
        b.solve(froude=0.5, pressure_gradient=3500.0)


def test_bad_input():
    with pytest.raises(ValueError, match="froude"):
        bed().solve(froude=-1.0, pressure_gradient=1.0)
    with pytest.raises(ValueError, match="exactly one"):
        bed().solve(froude=0.5)
    with pytest.raises(ValueError, match="geometry"):
        granular.MovingBed(geometry="annulus")
    with pytest.raises(ValueError, match="wall"):
        granular.MovingBed(wall=-1.0)


def test_residence_time_distributions():
    from granular.scenes.moving_bed_rtd import fixed_bed_rtd, residence_time_distribution

    L = 1.0
    b = bed()
    r = b.solve(froude=0.5, pressure_gradient=2000.0)
    rtd = residence_time_distribution(r, L, points=20000)
    t, E = rtd["t"], rtd["E"]
    integral = float(np.sum(0.5 * (E[1:] + E[:-1]) * np.diff(t)))
    assert integral == pytest.approx(1.0, abs=1e-4)
    # The mean is the void volume over the gas flow (the streamtubes' L/w_g
    # weighted by their flux), computed independently from the fields.
    y, eps = r["x"], r["porosity"]
    void = 2 * trap(eps, y) * L
    assert rtd["void_time"] == pytest.approx(void / r.diagnostics["gas_flow_rate"], rel=1e-3)
    assert rtd["mean"] == pytest.approx(rtd["void_time"], rel=1e-3)
    # Fixed-bed limit: a plug (wall friction below mu_0, uniform porosity)
    # whose solids barely move has the fixed bed's RTD at the same gas flow.
    slow = bed(wall=0.9).solve(froude=1e-6, pressure_gradient=2000.0)
    moving = residence_time_distribution(slow, L, points=4000)
    fixed = fixed_bed_rtd(b, slow.diagnostics["gas_flow_rate"], L, moving["t"])
    np.testing.assert_allclose(moving["E"], fixed["E"], rtol=1e-4, atol=1e-6 * fixed["E"].max())
    # With the gas dragged down near the centre there is no RTD.
    with pytest.raises(ValueError, match="does not rise"):
        residence_time_distribution(b.solve(froude=0.5, pressure_gradient=0.0), L)


def test_pipe_balances():
    b = granular.MovingBed(geometry="pipe", half_width=0.02, wall=1.05, cells=200)
    r = b.solve(froude=0.5, pressure_gradient=2000.0)
    y, phi, u = r["x"], r["phi"], r["solids_velocity"]
    m = b.material
    assert r.diagnostics["froude"] == pytest.approx(0.5, rel=1e-10)
    # Mass: rho_s int phi w_s 2 pi r dr; momentum: R tau_w = int r (rho_s phi g - G) dr.
    assert r.diagnostics["solids_flow_rate"] == pytest.approx(2 * np.pi * m.rho_p * trap(phi * u * y, y), rel=1e-4)
    assert float(r["tau"][-1]) == pytest.approx(trap((m.rho_p * phi * G - 2000.0) * y, y) / y[-1], rel=1e-4)
    assert 0 < r.diagnostics["bypass_fraction"] < 1
