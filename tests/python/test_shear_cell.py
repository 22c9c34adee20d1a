"""Shear-cell depth profile (MODELS 7, J-A3): balances, boundary values and
the three localisation regimes."""

import numpy as np
import pytest

import granular
from granular import rheology as rh

beads = granular.materials.get("glass_beads_shear_cell").replace(mu_s=0.38, mu_2=0.64, I_0=0.279)
d = beads.d
H, W, V = 45 * d, 10 * d, 0.1


def cell(P, sidewall):
    return granular.ShearCellProfile(beads, height=H, gap=W, velocity=V, pressure=P, sidewall=sidewall).solve()


@pytest.mark.parametrize("P, sidewall", [(500.0, rh.SaturatingWallFriction(0.5, 0.01, 1.0)), (50.0, None), (1e5, None)])
def test_balances_and_boundary_values(P, sidewall):
    r = cell(P, sidewall)
    z, szx, szz = r["z"], r["sigma_zx"], r["sigma_zz"]
    rho = beads.rho_p * 0.6
    np.testing.assert_allclose(szz, P + rho * 9.81 * (H - z), rtol=1e-14)
    # d sigma_zx / dz = -(2/W) sigma_yx^W, checked on the output profile.
    dszx = np.gradient(szx, z)
    # (second-order differences of the RK4 output: compare where smooth)
    scale = np.abs(szx).max() / H
    err = np.abs(dszx + 2.0 / W * r["sidewall_shear"])
    assert np.median(err) < 1e-3 * scale
    assert r["u"][0] == pytest.approx(V, rel=1e-12)
    assert abs(r["u"][-1]) < 1e-8 * V
    assert np.all(np.diff(r["u"]) <= 1e-12)
    # Sheared exactly where the stress ratio exceeds mu_s.
    np.testing.assert_array_equal(r["shear_rate"] > 0, r["mu_star"] > beads.mu_s)


def test_three_regimes():
    a = cell(500.0, rh.SaturatingWallFriction(0.5, 0.01, 1.0)).diagnostics
    b = cell(50.0, None).diagnostics
    c = cell(1e5, None).diagnostics
    # A: strong sidewall friction, the ratio falls with height, shear at the bottom.
    assert a["regime"] == "A" and a["stress_ratio_slope"] < 0 and a["shear_peak_height"] < 0.1 * H
    # B: no sidewall friction, light load: the ratio rises, shear at the top.
    assert b["regime"] == "B" and b["stress_ratio_slope"] > 0 and b["shear_peak_height"] > 0.9 * H
    # Heavy load: nearly uniform ratio, the shear spreads over more depth but
    # stays in the top quarter: by where the shear is, B (uniform shear, C:
    # test_shear_cell_regimes.py).
    assert c["regime"] == "B" and c["sheared_fraction"] > 5 * b["sheared_fraction"]
    assert c["stress_ratio_slope"] < b["stress_ratio_slope"] and c["shear_fraction_top_third"] > 0.99
    # The decay away from the shear peak: a wider band under the heavy load;
    # under the light top the shear rate is singular, not exponential.
    assert c["decay_length"] > a["decay_length"] > 0 and b["decay_length"] == float("inf")


def test_frictionless_sidewalls_keep_the_shear_stress():
    r = cell(200.0, None)
    np.testing.assert_allclose(r["sigma_zx"], r.diagnostics["bottom_shear_stress"], rtol=1e-14)


def test_bad_input():
    with pytest.raises(ValueError, match="gap"):
        granular.ShearCellProfile(beads, gap=-1.0).solve()
    with pytest.raises(ValueError, match="sidewall"):
        granular.ShearCellProfile(beads, sidewall="rough")
    with pytest.raises(ValueError, match="mu_2, I_0"):
        granular.ShearCellProfile("glass_beads_shear_cell")


def test_phi_closure_profile():
    from granular import rheology

    beads = granular.materials.get("glass_beads_shear_cell").replace(
        mu_s=0.38, mu_2=0.64, I_0=0.279, phi_max=0.62, phi_min=0.55
    )
    d = beads.d
    cell = dict(
        height=45 * d,
        gap=10 * d,
        velocity=0.1,
        pressure=500.0,
        sidewall=rheology.SaturatingWallFriction(0.5, 0.01, 1.0),
        cells=800,
    )
    r = granular.ShearCellProfile(beads, model="phi_closure", **cell).solve()
    z, phi, szz = r["z"], r["phi"], r["sigma_zz"]
    assert r.diagnostics["closure_iterations"] > 1
    assert np.all((phi >= beads.phi_min) & (phi <= beads.phi_max)) and phi.min() < beads.phi_max
    # sigma_zz carries the weight of phi: d sigma_zz/dz = -rho_p phi g (second order).
    slope = np.diff(szz) / np.diff(z)
    np.testing.assert_allclose(slope, -beads.rho_p * 9.81 * 0.5 * (phi[1:] + phi[:-1]), rtol=1e-10)
    assert szz[-1] == pytest.approx(500.0)
    # Vanishing dilatancy: the incompressible profile at phi_max.
    stiff = beads.replace(phi_min=beads.phi_max - 1e-9)
    near = granular.ShearCellProfile(stiff, model="phi_closure", **cell).solve()
    dense = granular.ShearCellProfile(beads, solid_fraction=beads.phi_max, **cell).solve()
    np.testing.assert_allclose(near["u"], dense["u"], rtol=1e-6, atol=1e-9)
    # A light load without sidewall friction shears the top past phi_min.
    light = dict(cell, pressure=50.0, sidewall=None)
    with pytest.raises(granular.SolverError, match="closure does not hold"):
        granular.ShearCellProfile(beads, model="phi_closure", **light).solve()
