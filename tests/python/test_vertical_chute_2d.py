"""granular.VerticalChute2D: a slot of finite height with the
granular-temperature model develops into the 1D solver's fully developed
state (independent code), the difference falling at second order."""

import numpy as np
import pytest

import granular


@pytest.fixture(scope="module")
def runs():
    out = {}
    for nx in (16, 32):
        chute = granular.VerticalChute2D(wall_temperature=0.5, cells=(nx, 40))
        out[nx] = chute.solve(pressure=2000.0)
    return out


@pytest.mark.slow
def test_develops_into_the_1d_state(runs):
    coarse, fine = runs[16].diagnostics, runs[32].diagnostics
    assert fine["developed_velocity_error"] < 1e-3 and fine["developed_theta_error"] < 1e-4
    # Second order across the slot: the error falls about fourfold.
    assert coarse["developed_velocity_error"] / fine["developed_velocity_error"] > 3.0
    # The uniform inflow rearranges within about a width of the inlet.
    assert fine["development_length"] < 2 * 0.04


@pytest.mark.slow
def test_mass_and_pressure(runs):
    r = runs[32]
    d = r.diagnostics
    # Every row carries the inlet's flow rate (rho int -v dx).
    x = r["x"][0]
    widths = np.diff(r.grid["vertices"][0, :, 0])
    flux = 1000 * np.sum(-r["v"] * widths, axis=1)
    np.testing.assert_allclose(flux[5:-5], d["flow_rate"], rtol=2e-3)
    # The walls carry the weight: the pressure is nearly uniform along the
    # developed region (a gradient well below rho g).
    j = int(np.argmin(np.abs(x - 0.02)))
    y, p = r["y"][:, j], r["p"][:, j]
    mid = (y > 0.1) & (y < 0.3)
    assert abs(np.polyfit(y[mid], p[mid], 1)[0]) < 0.01 * 1000 * 9.81


def test_bad_input():
    with pytest.raises(ValueError, match="half_width"):
        granular.VerticalChute2D(half_width=-1.0)
    with pytest.raises(ValueError, match="granular-temperature"):
        granular.VerticalChute2D(material="glass_beads")
    with pytest.raises(ValueError, match="pressure"):
        granular.VerticalChute2D(cells=(4, 4)).solve(pressure=-1.0)
