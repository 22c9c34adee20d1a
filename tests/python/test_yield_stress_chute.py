"""Yield-stress variant on an incline (MODELS 2.6, 7): steady states,
transients, and the thresholds the model itself implies."""

import math

import numpy as np
import pytest

import granular
from granular.scenes.hysteresis import flow_thresholds

D, G = 1e-3, 9.81
H, Z0 = 20 * D, 1 * D


def chute(angle=25.5, cells=60, **kw):
    return granular.InclinedChute(
        "dem_yield_stress", depth=H, angle=angle, z0=Z0, model="yield_stress", cells=cells, **kw
    )


def test_thresholds_closed_form():
    stop, start = chute().thresholds()
    assert stop == pytest.approx(math.degrees(math.atan(0.37 * 21 / 20)), rel=1e-14)
    assert start == pytest.approx(math.degrees(math.atan(0.45 * 21 / 20)), rel=1e-14)


def test_steady_flow_balances_energy_and_stresses():
    r = chute().solve()
    d = r.diagnostics
    assert d["state"] == "flowing"
    # Insulated base and surface: the shear heating is all dissipated inside.
    assert d["base_heat_flux"] == 0.0 and d["surface_heat_flux"] == 0.0
    assert abs(d["energy_residual"]) < 1e-8
    # Momentum balance: tau and p as the closed forms, tau/p largest at the base.
    z = r["z"]
    rho = 2500 * 0.6
    assert np.allclose(r["p"], rho * G * math.cos(math.radians(25.5)) * (H - z + Z0), rtol=1e-13)
    # Sheared only where tau > mu_y p (below the yield height), plug above.
    above = z > d["yield_height"] + 2 * D
    assert r["shear_rate"][above].max() < 1e-3 * r["shear_rate"].max()
    # Heating zone under the cooling band: tau > mu p below heating_height.
    assert 0 < d["heating_height"] < d["yield_height"] < H


def test_steady_state_is_where_the_transient_goes():
    c = chute(25.5)
    steady = c.solve()
    t = c.transient(2000.0)
    assert t.diagnostics["outcome"] == "steady"
    assert t.diagnostics["surface_velocity"] == pytest.approx(steady.diagnostics["surface_velocity"], rel=1e-3)


def test_grid_convergence_of_surface_velocity():
    u = [chute(25.5, cells=n).solve().diagnostics["surface_velocity"] for n in (40, 80, 160, 320)]
    e = np.abs(np.diff(u))
    order = np.log2(e[:-1] / e[1:])
    assert (order > 1.5).all(), (u, order)


@pytest.mark.parametrize("boundary", [dict(), dict(base_energy="fixed", base_temperature=1e-2 * G * D)])
def test_no_flow_below_theta_stop(boundary):
    # tau < mu_y p everywhere: a hot flowing layer must stop, whatever the
    # energy boundaries.
    c = chute(25.5, **boundary)
    flowing = c.solve()
    stop, _ = c.thresholds()
    r = c.with_angle(stop - 0.2).transient(2000.0, initial=flowing)
    assert r.diagnostics["outcome"] == "stopped"


def test_jammed_state_unstable_only_above_theta_start():
    c = chute()
    _, start = c.thresholds()
    assert c.with_angle(start - 0.1).transient(2000.0).diagnostics["outcome"] == "stopped"
    assert c.with_angle(start + 0.1).transient(2000.0).diagnostics["outcome"] in ("steady", "accelerating")


def test_insulated_thresholds_match_theory_no_hysteresis():
    r = flow_thresholds(chute(cells=40), tolerance=0.02)
    assert abs(r["start_angle"] - r["theta_start"]) < 0.05
    # Insulated: the integrated balance int gd (tau - mu p) dz = 0 forbids
    # steady flow unless tau > mu p somewhere, i.e. above theta_start.
    assert r["branch_low_end"] >= r["theta_start"] - 0.02
    assert r["stop_angle"] >= r["theta_start"] - 0.05
    assert not r["hysteresis"]
    # Above the branch the layer runs away (T grows without bound).
    assert r["acceleration_angle"] is not None and r["acceleration_angle"] > r["start_angle"]
    assert r["branch_high_end"] <= r["acceleration_angle"] + 0.05


def test_accelerating_layer_reported():
    c = chute(28.0)
    r = c.transient(2000.0)
    assert r.diagnostics["outcome"] == "accelerating"
    with pytest.raises(granular.SolverError, match="accelerates"):
        c.solve()


def test_bad_input():
    with pytest.raises(ValueError, match="base_energy"):
        chute(base_energy="adiabatic")
    with pytest.raises(ValueError, match="T_base"):
        chute(base_energy="fixed").solve()
    with pytest.raises(ValueError, match="yield_stress"):
        granular.InclinedChute("glass_beads", model="mu_i").transient(1.0)
    with pytest.raises(ValueError, match="yield-stress constants"):
        granular.InclinedChute("glass_beads", model="yield_stress")
    with pytest.raises(ValueError, match="t_end"):
        chute().transient(-1.0)
    with pytest.raises(ValueError, match="shape"):
        chute().solve(initial=np.ones(3))


def test_result_saves(shared_dir):
    r = chute().solve()
    path = r.save(shared_dir / "ys.h5")
    back = granular.load(path)
    assert np.array_equal(back["u"], r["u"])
    assert back.diagnostics["state"] == "flowing"
