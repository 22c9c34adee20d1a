"""Vertical chute with the compressible phi closure (MODELS 2.4): mass
conservation, the closure and momentum balance on the output, phi in range,
and the incompressible limit."""

import numpy as np
import pytest
from scipy import integrate

import granular

beads = granular.materials.get("glass_beads")  # phi_max 0.83, phi_min 0.75


def solve(wall="coulomb", geometry="slot", material=beads, Q=100.0, cells=800):
    kw = {"wall_friction": 0.53} if wall == "coulomb" else {}
    chute = granular.VerticalChute(
        material, half_width=0.02, geometry=geometry, model="phi_closure", wall=wall, cells=cells, **kw
    )
    return chute.solve(flow_rate=Q)


@pytest.mark.parametrize("wall", ["coulomb", "no_slip", "navier"])
@pytest.mark.parametrize("geometry", ["slot", "pipe"])
def test_mass_conservation_and_closure(wall, geometry):
    Q = 100.0 if geometry == "slot" else 3.0
    r = solve(wall, geometry, Q=Q)
    y, u, phi, tau, p = r["y"], r["u"], r["phi"], r["tau"], r.diagnostics["pressure"]
    rho = beads.rho_p * phi
    # Mass flux integrated independently from the output profile.
    if geometry == "slot":
        flux = 2 * integrate.simpson(rho * u, x=y)
    else:
        flux = 2 * np.pi * integrate.simpson(rho * u * y, x=y)
    assert flux == pytest.approx(Q, rel=1e-6)
    assert r.diagnostics["flow_rate"] == pytest.approx(Q, rel=1e-9)
    # phi within (phi_min, phi_max], phi_max in the plug, and phi = phi_max -
    # (phi_max - phi_min) I everywhere.
    assert np.all(phi > beads.phi_min) and np.all(phi <= beads.phi_max)
    assert np.all(phi[r["shear_rate"] == 0] == beads.phi_max)
    np.testing.assert_allclose(phi, beads.phi_max - (beads.phi_max - beads.phi_min) * r["I"], rtol=1e-12)
    # Momentum: the wall stress carries the weight of the column.
    weight = 9.81 * (integrate.simpson(rho, x=y) if geometry == "slot" else integrate.simpson(rho * y, x=y) / y[-1])
    assert tau[-1] == pytest.approx(weight, rel=1e-6)
    if wall == "coulomb":
        assert tau[-1] / p == pytest.approx(0.53, rel=1e-12)


def test_incompressible_limit():
    tight = beads.replace(phi_min=beads.phi_max - 1e-6)
    r = solve("coulomb", material=tight)
    ref = granular.VerticalChute(
        beads, half_width=0.02, wall="coulomb", wall_friction=0.53, solid_fraction=beads.phi_max, cells=800
    ).solve(flow_rate=100.0)
    assert r.diagnostics["pressure"] == pytest.approx(ref.diagnostics["pressure"], rel=1e-5)
    np.testing.assert_allclose(r["u"], ref["u"], rtol=1e-4)
    # Dilation near the wall lowers the weight there: slightly less pressure.
    loose = solve("coulomb")
    assert loose.diagnostics["pressure"] < ref.diagnostics["pressure"]
    assert loose["phi"][-1] < loose["phi"][0]


def test_closure_needs_dilatancy_constants():
    with pytest.raises(ValueError, match="phi_max, phi_min"):
        granular.VerticalChute(granular.materials.get("steel_grit").replace(mu_2=0.7, I_0=0.3), model="phi_closure")


def test_flow_rate_beyond_the_closure_is_refused():
    # A no-slip slot delivers at most what it carries when the wall layer
    # reaches phi_min (I = 1): larger flow rates are refused, not clipped.
    beads = granular.materials.get("glass_beads").replace(phi_max=0.64, phi_min=0.44)
    c = granular.VerticalChute(beads, half_width=0.02, wall="no_slip", model="phi_closure")
    ok = c.solve(flow_rate=100.0)
    assert ok.diagnostics["flow_rate"] == pytest.approx(100.0, rel=1e-10)
    with pytest.raises(granular.SolverError, match="out of reach.*phi_min") as err:
        c.solve(flow_rate=150.0)
    largest = float(str(err.value).split("comes is about ")[1].split()[0])
    assert 100.0 < largest < 150.0
    assert c.solve(flow_rate=0.999 * largest).diagnostics["I_max"] == pytest.approx(1.0, abs=0.02)
