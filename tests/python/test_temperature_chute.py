"""Vertical slot with the granular-temperature model (MODELS 2.5): energy
balance, cold core with a hot wall band, creep, slip, regularisation, and
the cases without a steady state."""

import numpy as np
import pytest

import granular
from granular import rheology as rh

B = 0.05
RHO, G, MU = 1000.0, 9.81, 0.3  # silo_hopper (thesis Table 3.1)
P = 0.95 * RHO * G * B / MU  # mu p just below the wall stress: a wall band


def chute(**kw):
    args = dict(half_width=B, model="granular_temperature", wall="no_slip", wall_temperature=1.0)
    args.update(kw)
    return granular.VerticalChute("silo_hopper", **args)


def test_energy_balance_converges_at_second_order():
    res = [abs(chute(cells=n).solve(pressure=P).diagnostics["energy_residual"]) for n in (100, 200, 400)]
    orders = np.log2(np.array(res[:-1]) / np.array(res[1:]))
    assert np.all(orders > 1.8), (res, orders)
    assert res[-1] < 1e-5


def test_hot_wall_band_cold_core_and_creep():
    r = chute().solve(pressure=P)
    d = r.diagnostics
    assert d["state"] == "cold"
    theta, u, gd, y = r["theta"], r["u"], r["shear_rate"], r["y"]
    assert theta.argmax() == theta.size - 1  # theta largest at the wall
    assert theta[0] < theta[-1]  # cooler core
    assert np.all(np.diff(u) <= 0) and u[-1] == 0.0  # no slip, monotone
    # Creep: the core is not rigid, but it shears far less than the band.
    core = y < 0.5 * B
    assert np.all(gd[core][1:] > 0) and gd[core].max() < 1e-2 * gd.max()
    assert 0 < d["shear_band_width"] < B


def test_slip_length_raises_the_plug_velocity():
    base = chute().solve(pressure=P).diagnostics
    prev = base["plug_velocity"]
    for k in (1.0, 5.0):
        r = chute(wall="navier", slip_length_factor=k).solve(pressure=P)
        d = r.diagnostics
        assert d["slip_velocity"] == pytest.approx(k * 3e-3 * r["shear_rate"][-1], rel=1e-12)
        assert d["plug_velocity"] > prev
        prev = d["plug_velocity"]


def test_results_converge_as_the_cap_stops_binding():
    hot = RHO * 9e-6
    u = {
        c: chute(regularization=rh.Regularization(eta_max=c * hot)).solve(pressure=P).diagnostics["plug_velocity"]
        for c in (1e6, 1e7, 1e9, 1e12)
    }
    assert abs(u[1e7] - u[1e12]) < abs(u[1e6] - u[1e12])
    assert u[1e9] == u[1e12]  # the cap no longer binds anywhere
    # Too soft a cap lets the creeping core cool without bound: no steady state.
    with pytest.raises(granular.SolverError, match="no steady state"):
        chute(regularization=rh.Regularization(eta_max=1e4 * hot)).solve(pressure=P)


def test_runaway_root_is_flagged():
    r = chute().solve(pressure=0.8 * RHO * G * B / MU)
    assert r.diagnostics["state"] == "hot_runaway"
    assert r.diagnostics["theta_max_over_wall"] > 10


def test_imposed_flow_rate_finds_the_pressure():
    # Fixed wall temperature: the bordered solve (p unknown) at the flow rate
    # of a pressure-imposed solve gives back that pressure.
    p = 1.2 * RHO * G * B / MU
    direct = chute(cells=100).solve(pressure=p)
    back = chute(cells=100).solve(flow_rate=direct.diagnostics["flow_rate"])
    assert back.diagnostics["pressure"] == pytest.approx(p, rel=1e-8)
    assert back.diagnostics["flow_rate"] == pytest.approx(direct.diagnostics["flow_rate"], rel=1e-10)
    assert back.diagnostics["state"] == "cold"
    # Beyond the cold branch only the runaway root carries the flow: refused.
    with pytest.raises(granular.SolverError, match="cold branch"):
        chute(cells=100).solve(flow_rate=1e3 * direct.diagnostics["flow_rate"])


def insulated(**kw):
    return chute(wall_temperature="insulated", cells=100, **kw)


def test_insulated_family_two_roots_and_a_window():
    from granular.scenes.temperature_slot import insulated_family

    fam = insulated_family(insulated())
    alpha = np.array([s["alpha"] for s in fam])
    q = np.array([s["flow_rate"] for s in fam])
    # Zero wall flux: the discrete energy balance closes exactly and the
    # quadrature one to the discretisation error.
    assert all(s["wall_heat_flux"] == 0.0 for s in fam)
    assert max(abs(s["energy_residual"]) for s in fam) < 1e-2
    # alpha rises from the uniform state's 2/3 to a maximum below 1 and falls:
    # one flow rate per state (monotone), two states per pressure below the max.
    assert alpha[0] == pytest.approx(2.0 / 3.0, abs=0.01)
    k = int(np.argmax(alpha))
    assert 0 < k < len(alpha) - 1 and 2.0 / 3.0 < alpha[k] < 1.0
    assert np.all(np.diff(q) > 0)
    # A pressure with both roots on the traced family.
    target = 0.5 * (max(alpha[0], alpha[-1]) + alpha[k])
    cold = insulated().solve(pressure=target * RHO * G * B / MU)
    hot = insulated(temperature_root="hot").solve(pressure=target * RHO * G * B / MU)
    for r in (cold, hot):
        assert r.diagnostics["alpha"] == pytest.approx(target, rel=1e-9)
    assert cold.diagnostics["state"] == "cold" and hot.diagnostics["state"] == "hot_runaway"
    assert hot.diagnostics["flow_rate"] > 10 * cold.diagnostics["flow_rate"]
    assert hot["theta"].max() > cold["theta"].max()
    # The wall is the hottest place, the core creeps.
    th = cold["theta"]
    assert th[-1] == pytest.approx(th.max()) and th[0] < th[-1]
    assert cold["u"][0] > 0
    # Above the family's maximum: no steady state, said so.
    with pytest.raises(granular.SolverError, match="above the family's maximum"):
        insulated().solve(pressure=1.01 * alpha[k] * RHO * G * B / MU)
    with pytest.raises(granular.SolverError, match="cold end"):
        insulated().solve(pressure=0.6 * RHO * G * B / MU)


def test_insulated_imposed_flow_rate():
    r = insulated().solve(flow_rate=50.0)
    d = r.diagnostics
    assert d["flow_rate"] == pytest.approx(50.0, rel=1e-9)
    assert d["wall_heat_flux"] == 0.0
    # The integrated (quadrature) energy balance closes at second order.
    finer = chute(wall_temperature="insulated", cells=200).solve(flow_rate=50.0).diagnostics
    assert abs(finer["energy_residual"]) < abs(d["energy_residual"]) / 3
    # Same state back from its pressure, on its root.
    again = insulated(temperature_root="cold" if d["state"] == "cold" else "hot").solve(pressure=d["pressure"])
    assert again.diagnostics["flow_rate"] == pytest.approx(50.0, rel=1e-6)
    # Not a uniform section: the spurious state of a flat guess has no wall band.
    assert d["theta_contrast"] > 1.5


def test_bad_input():
    with pytest.raises(ValueError, match="plug_velocity"):
        chute().solve(plug_velocity=1.0)
    with pytest.raises(ValueError, match="temperature_root"):
        chute(temperature_root="warm")
    with pytest.raises(ValueError, match="temperature constants"):
        granular.VerticalChute("glass_beads", model="granular_temperature")
    with pytest.raises(ValueError, match="no_slip' or 'navier"):
        chute(wall="coulomb")
    with pytest.raises(ValueError, match="wall_temperature"):
        chute(wall_temperature=-1.0)
    with pytest.raises(ValueError, match="insulated"):
        chute(wall_temperature="adiabatic")


def test_newton_failure_carries_the_last_iterate():
    from granular import _cpp

    c = chute(cells=50)
    # Plain Newton (no continuation) from the wall value at a low load fails;
    # the error names the reason and carries where it stopped.
    with pytest.raises(granular.SolverError, match="no continuation allowed") as err:
        P = _cpp.fv.TemperatureChuteProblem
        problem = P()
        problem.geometry, problem.half_width, problem.model, problem.g = P.Geometry.slot, B, c.eyring._cpp, G
        problem.pressure, problem.wall_temperature, problem.theta_wall = (
            0.5 * RHO * G * B / MU,
            P.WallTemperature.fixed,
            1.0,
        )
        problem.cells, problem.grading = 50, 2.0
        problem.newton.max_continuation_steps = 0
        _cpp.fv.solve_temperature_chute(problem)
    last = err.value.last_iterate
    assert set(last) == {"y_centres", "theta"}
    assert last["theta"].shape == (50,) and np.all(np.isfinite(last["theta"])) and np.all(last["theta"] > 0)
    assert np.all(np.diff(last["y_centres"]) > 0) and last["y_centres"][-1] < B
    # Errors raised in Python have the attribute too (empty).
    assert granular.SolverError("x").last_iterate == {}
