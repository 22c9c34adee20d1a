"""Where the solvers fail (granular.study.solver_maps): each map checked
against the theory that exists for it, at small sizes."""

import math

import numpy as np
import pytest

from granular.study import solver_maps as sm

RHO, G, K = 1000.0, 9.81, 1000.0 * (3e-3) ** 2  # silo_hopper: k = rho d^2 k_0


@pytest.fixture(scope="module")
def chute_map():
    return sm.chute_newton_map(
        half_width=0.06, cells=50, contrasts=(1e5, 1e6, 1e8, 1e12), alphas=(0.6, 0.8, 0.917, 1.0, 1.5, 2.0)
    )


def test_newton_map_same_root_and_theory(chute_map):
    m, checks = chute_map, chute_map["checks"]
    assert checks["both_converged"] > 0
    assert checks["max_flow_rate_difference"] <= 1e-8
    # alpha >= 1: cold (theta <= theta_wall) and only above the existence bound.
    assert checks["theory_violations"] == []
    a = np.array(m["alphas"])
    for meth in ("plain", "continuation"):
        ok = np.array(m[meth]["converged"])
        ratio = np.asarray(m[meth]["theta_max_over_wall"])
        assert np.all(ratio[:, a >= 1][ok[:, a >= 1]] <= 1.0 + 1e-9)
        for i, c in enumerate(m["contrasts"]):
            for j in np.flatnonzero(a >= 1):
                if c < m["critical_contrast"][j]:
                    assert not ok[i, j]
    # Plain Newton never converges where continuation does not.
    assert checks["plain_only"] == 0


def test_continuation_rescues_only_the_hot_root(chute_map):
    m, checks = chute_map, chute_map["checks"]
    rescued = checks["rescued_by_continuation"]
    assert rescued and checks["rescued_states"] == ["hot_runaway"]
    assert all(r["alpha"] < 1.0 and r["continuation_steps"] > 0 for r in rescued)
    # At alpha = 0.8 with the default cap: plain Newton fails, continuation
    # finds the runaway root (the section far hotter than its wall).
    i, j = m["contrasts"].index(1e12), m["alphas"].index(0.8)
    assert not m["plain"]["converged"][i][j] and m["continuation"]["converged"][i][j]
    assert m["continuation"]["theta_max_over_wall"][i][j] > sm.HOT_RUNAWAY
    # The cold branch, followed down in alpha, ends between 0.8 and 1.
    ends = [e for e in m["cold_branch_end"] if math.isfinite(e)]
    assert ends and all(0.8 < e < 1.0 for e in ends)


@pytest.mark.parametrize("alpha", [1.0, 1.5])
def test_existence_bound_is_sharp_where_the_cap_binds_everywhere(alpha):
    # A narrow slot (4 d) with a cap below eta(theta_wall): eta = eta_max
    # everywhere, the balance is linear, theta(0) = theta_w (1 - c_crit/c),
    # and the closed form holds: steady states exist exactly above c_crit.
    b = 0.012
    crit = sm.critical_contrast(sm.temperature_chute(b, 80), alpha)
    assert 10.0 / math.log(crit) > 1.0  # theta_cap above theta_wall: the cap binds everywhere
    for factor in (0.98, 1.02, 1.25):
        ch = sm.temperature_chute(b, 80, factor * crit)
        p = sm.pressure_of(ch, alpha)
        s = sm.solve_point(ch, p, continuation=True)
        assert s["converged"] == (factor > 1.0), factor
        if s["converged"]:
            y = sm.SlotBalance(ch, p).centres
            eta = factor * crit * sm.hot_viscosity(ch)
            exact = 1.0 + (RHO * G) ** 2 / (K * eta) * ((b**4 - y**4) / 12 - alpha * b * (b**3 - y**3) / 6)
            np.testing.assert_allclose(s["theta_centres"], exact, atol=1e-3)
            assert s["theta_centres"][0] == pytest.approx(1.0 - 1.0 / factor, abs=1e-3)


def test_incline_flows_only_above_theta_start():
    m = sm.incline_newton_map(cells=40)
    c = m["checks"]
    assert c["flowing_angles"], "no flowing steady state found"
    # Insulated base and surface: int gd (tau - mu p) dz = 0 needs tau > mu p
    # somewhere, i.e. an angle above theta_start.
    assert c["flowing_below_theta_start"] == []
    assert c["lowest_flowing_angle"] > m["theta_start"]
    # The same flowing state from either guess or method.
    assert c["max_flow_rate_spread"] < 1e-8
    # Beyond the branch no steady state: the layer accelerates.
    assert c["above_branch_transient"]["outcome"] == "accelerating"
    # The jammed roots the steady solver finds above theta_start are unstable:
    # from rest the layer does not stay jammed.
    if c["jammed_roots_above_theta_start"]:
        assert c["jammed_root_transient_from_rest"]["outcome"] in ("steady", "accelerating")
    # Continuation reaches flowing states plain Newton misses from T = 0.1 g d.
    plain = m["runs"]["plain, default"]["state"]
    cont = m["runs"]["continuation, default"]["state"]
    assert any(p == "failed" and q == "flowing" for p, q in zip(plain, cont))


def test_slot_balance_is_the_native_discretisation():
    ch = sm.temperature_chute(0.06, 60)
    p = sm.pressure_of(ch, 1.2)
    s = sm.solve_point(ch, p, continuation=False)
    slot = sm.SlotBalance(ch, p)
    th = s["theta_centres"]
    # Newton's root is a root of the NumPy residual.
    assert np.abs(slot.residual(th)).max() < 1e-9 * slot.scale
    # The tridiagonal Jacobian against finite differences.
    d, e = slot.jacobian(th)
    J = np.diag(d) + np.diag(e, 1) + np.diag(e, -1)
    fd = np.empty_like(J)
    for j in range(th.size):
        step = 1e-6 * th[j]
        x = th.copy()
        x[j] += step
        fd[:, j] = (slot.residual(x) - slot.residual(th)) / step
    np.testing.assert_allclose(J, fd, rtol=1e-4, atol=1e-6 * np.abs(J).max())


@pytest.fixture(scope="module")
def steps():
    return sm.time_step_map(cells=(25, 50, 100), march_cells=25, history_cells=50)


@pytest.mark.slow
def test_explicit_step_scales_like_h_squared_near_the_bound(steps):
    m = steps
    assert 1.9 < m["slope_dt_vs_h_min"] < 2.2
    for g, r_vn, r_lin in zip(m["grids"], m["ratio_to_von_neumann"], m["ratio_to_linear_bound"]):
        assert g["stable_steady_state"] and g["residual_check"] < 1e-10
        assert 0.5 < r_vn < 2.0  # within a factor 2 of von Neumann
        assert abs(r_lin - 1.0) < 5e-3  # and on the linearised operator's bound
        # The source (cooling: dQ/dtheta < 0) can only lower the bound.
        assert g["linear_bound"] <= g["linear_bound_diffusion"] * (1 + 1e-12)


@pytest.mark.slow
def test_beyond_the_step_grid_scale_growth(steps):
    h = steps["history"]
    assert h["stable_history"][-1] < 1.0 < h["unstable_history"][-1]
    assert h["growth_per_step"] > 1.05
    # The growing mode alternates in sign from cell to cell.
    assert h["sign_change_fraction"] > 0.8


@pytest.mark.slow
def test_explicit_and_implicit_reach_newtons_state(steps):
    mr = steps["march"]
    assert mr["explicit_converged"] and mr["explicit_steps"] > 1e4
    # Backward Euler: bounded and converging at any step, up to 1e6 diffusion times.
    for be in mr["backward_euler"]:
        assert be["converged"], be
        assert be["dt_over_explicit_limit"] > 100
        assert be["steps"] < mr["explicit_steps"] / 100
    assert max(be["dt_over_diffusion_time"] for be in mr["backward_euler"]) >= 1e6
    # The same physical time needs ~4x the explicit steps per grid halving.
    counts = [mr["explicit_steps_same_time"][n] for n in (25, 50, 100)]
    assert all(3.0 < b / a < 5.0 for a, b in zip(counts, counts[1:]))
    # The package's continuation from a far guess: plain Newton fails, the
    # continuation reaches the same steady state.
    c = steps["continuation"]
    assert not c["plain_converged"] and c["continuation_converged"]
    assert c["flow_rate_difference"] < 1e-8
    # IDA (adaptive BDF) needs far fewer steps than an explicit march.
    ida = steps["ida"]
    assert ida["outcome"] == "steady"
    assert ida["ida_steps"] * 10 < ida["explicit_steps_estimate"]
    assert ida["transient_surface_velocity"] == pytest.approx(ida["steady_surface_velocity"], rel=1e-3)


def test_regularisation_error_vanishes_at_the_largest_viscosity():
    m = sm.regularisation_map(cells=50, contrasts=np.geomspace(1e7, 1e14, 8), approach=np.geomspace(0.01, 1.0, 5))
    c = m["checks"]
    # The reference (largest cap) is cap-free: the unregularised solution.
    assert m["reference_binding_cells"] == 0
    # From eta* (the reference's largest viscosity) on, the cap changes nothing.
    assert c["binding_above_threshold"] == 0
    assert c["max_error_at_or_above_threshold"] <= 1e-12
    # Below it the error falls monotonically, like D^(5/3) as D = ln(eta*/eta_max) -> 0.
    assert c["error_monotone_below_threshold"]
    assert abs(c["order_near_threshold"] - 5.0 / 3.0) < 0.1
    # No steady state below the existence bound; the smallest converging cap above it.
    assert c["smallest_converged_contrast"] > m["critical_contrast"]
    failed = [r["contrast"] for r in m["rows"] if not r["converged"]]
    assert failed and max(failed) < c["smallest_converged_contrast"]
    ok = [r for r in m["rows"] if r["converged"]]
    # The viscosity ratio grows with the cap until it stops binding.
    below = [r["viscosity_ratio"] for r in ok if r["contrast"] < m["threshold_contrast"]]
    assert np.all(np.diff(below) > 0)


def test_save_json(tmp_path, chute_map):
    import json

    path = sm.save_json({"newton": chute_map}, tmp_path / "maps.json")
    back = json.loads(path.read_text())
    assert back["newton"]["alphas"] == pytest.approx(chute_map["alphas"])
    assert back["newton"]["critical_contrast"][0] is None  # NaN below alpha = 1
