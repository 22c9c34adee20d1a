"""Inclined chute with mu(I): Bagnold profile under grid refinement, static
and accelerating limits, surface plug with z0, Navier base."""

import math

import numpy as np
import pytest

import granular

beads = granular.materials.get("glass_beads")
PHI, G = 0.6, 9.81


def bagnold(z, H, angle_deg):
    t = math.tan(math.radians(angle_deg))
    I = beads.mu_i().inertial_number(t)
    return 2.0 / 3.0 * I / beads.d * math.sqrt(PHI * G * math.cos(math.radians(angle_deg))) * (H**1.5 - (H - z) ** 1.5)


def test_bagnold_profile_and_observed_order():
    H, angle = 0.01, 25.0
    errors, cells = [], (4, 8, 16, 32, 64)
    for n in cells:
        r = granular.InclinedChute(beads, depth=H, angle=angle, cells=n, grading=0.0).solve()
        errors.append(np.max(np.abs(r["u"] - bagnold(r["z"], H, angle))) / r.diagnostics["surface_velocity"])
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # The shear rate ~ sqrt(H - z) is singular in its derivative at the
    # surface: Gauss-Legendre on a uniform grid converges at order 1.5 there.
    assert np.all(orders > 1.4), orders
    fine = granular.InclinedChute(beads, depth=H, angle=angle, cells=400).solve()
    np.testing.assert_allclose(fine["u"][1:], bagnold(fine["z"][1:], H, angle), rtol=1e-6)
    I_theta = beads.mu_i().inertial_number(math.tan(math.radians(angle)))
    np.testing.assert_allclose(fine["I"][:-1], I_theta, rtol=1e-12)


def test_static_and_accelerating_limits():
    assert granular.InclinedChute(beads, angle=20.0).solve().diagnostics["static"]
    r = granular.InclinedChute(beads, angle=20.0).solve()
    assert np.all(r["u"] == 0.0)
    with pytest.raises(granular.SolverError, match="accelerates"):
        granular.InclinedChute(beads, angle=33.0).solve()
    with pytest.raises(ValueError, match="angle"):
        granular.InclinedChute(beads, angle=95.0)
    with pytest.raises(ValueError, match="depth"):
        granular.InclinedChute(beads, depth=0.0)


def test_surface_plug_with_z0_and_navier_base():
    H, angle, z0 = 0.01, 24.0, beads.d
    t = math.tan(math.radians(angle))
    r = granular.InclinedChute(beads, depth=H, angle=angle, z0=z0).solve()
    assert H - r.diagnostics["plug_edge"] == pytest.approx(beads.mu_s * z0 / (t - beads.mu_s), rel=1e-12)
    assert np.all(r["shear_rate"][r["z"] > r.diagnostics["plug_edge"]] == 0.0)
    nav = granular.InclinedChute(beads, depth=H, angle=25.0, base="navier", slip_length_factor=1.5).solve()
    assert nav.diagnostics["slip_velocity"] == pytest.approx(1.5 * beads.d * nav["shear_rate"][0], rel=1e-12)
    noslip = granular.InclinedChute(beads, depth=H, angle=25.0).solve()
    assert nav.diagnostics["surface_velocity"] == pytest.approx(
        noslip.diagnostics["surface_velocity"] + nav.diagnostics["slip_velocity"], rel=1e-12
    )


def test_phi_closure_uniform_without_surface_shift():
    # z0 = 0: tau/p = tan(theta) everywhere, so phi is uniform at
    # phi(I_theta) and the profile is Bagnold's at that solid fraction.
    beads = granular.materials.get("glass_beads")
    H, angle = 0.01, 25.0
    r = granular.InclinedChute(beads, model="phi_closure", depth=H, angle=angle, cells=400).solve()
    th = math.radians(angle)
    I = float(beads.mu_i().inertial_number(math.tan(th)))
    phi = beads.phi_max - (beads.phi_max - beads.phi_min) * I
    np.testing.assert_allclose(r["phi"], phi, rtol=1e-13)
    z = r["z"]
    u = 2.0 / 3.0 * I / beads.d * math.sqrt(phi * 9.81 * math.cos(th)) * (H**1.5 - (H - z) ** 1.5)
    np.testing.assert_allclose(r["u"], u, rtol=1e-6, atol=1e-9 * u.max())
    assert r.meta["model_level"].endswith("compressible phi closure (mu(I) + linear dilatancy)")


def test_phi_closure_balances_with_surface_shift():
    beads = granular.materials.get("glass_beads")
    H, angle, z0 = 0.01, 25.0, 1e-3
    r = granular.InclinedChute(beads, model="phi_closure", depth=H, angle=angle, z0=z0, cells=800).solve()
    z, phi, u = r["z"], r["phi"], r["u"]
    assert np.all((phi >= beads.phi_min) & (phi <= beads.phi_max))
    # Dense plug at the surface, looser near the base where tau/p is largest.
    assert phi[-1] == beads.phi_max and phi[0] < phi[-1]
    th = math.radians(angle)
    trap = lambda f: float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(z)))  # noqa: E731
    weight = beads.rho_p * trap(phi)
    assert r["tau"][0] == pytest.approx(9.81 * math.sin(th) * weight, rel=1e-5)
    assert r["p"][0] == pytest.approx(9.81 * math.cos(th) * (weight + beads.rho_p * beads.phi_max * z0), rel=1e-5)
    # Mass flux: the flow rate is rho_p int phi u dz.
    assert r.diagnostics["flow_rate"] == pytest.approx(beads.rho_p * trap(phi * u), rel=1e-5)
    # Vanishing dilatancy: the incompressible layer at phi_max.
    stiff = beads.replace(phi_min=beads.phi_max - 1e-7)
    near = granular.InclinedChute(stiff, model="phi_closure", depth=H, angle=angle, z0=z0, cells=800).solve()
    dense = granular.InclinedChute(beads, depth=H, angle=angle, z0=z0, solid_fraction=beads.phi_max, cells=800).solve()
    np.testing.assert_allclose(near["u"], dense["u"], rtol=1e-5, atol=1e-9)
