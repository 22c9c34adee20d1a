"""Shear-cell regimes read from where the shear is, and the decay length
fitted over the decaying part of the profile only (MODELS 7, J-A3).

The load is given as M = P / (rho g H), the top pressure over the weight of
the layer (rho = rho_p phi, phi = 0.6); the sidewall friction mu_pw as the
saturating law mu_w = mu_pw v / (c + v) (granular.rheology.SaturatingWallFriction
with mu_inf = mu_pw, zeta = 1)."""

import math

import numpy as np
import pytest

import granular
from granular import rheology as rh
from granular.scenes.shear_cell import DECAY_FLOOR, classify, decay_fit, shear_fractions

BEADS = granular.materials.get("glass_beads_shear_cell").replace(mu_s=0.38, mu_2=0.64, I_0=0.279)
D = BEADS.d
RHO = BEADS.rho_p * 0.6


def solve(height, load, sidewall, velocity=0.1, gap=10 * D, pressure=None):
    P = load * RHO * 9.81 * height if pressure is None else pressure
    return granular.ShearCellProfile(
        BEADS, height=height, gap=gap, velocity=velocity, pressure=P, sidewall=sidewall
    ).solve()


def fractions_from_the_profile(r, H):
    """The parts of the velocity difference in the thirds and the bottom
    half, read off the profile by interpolation (independent of the scene)."""
    z, u = r["z"], r["u"]
    at = lambda h: np.interp(h, z, u)  # noqa: E731
    total = u[0] - u[-1]
    return [(at(a * H) - at(b * H)) / total for a, b in ((0, 1 / 3), (1 / 3, 2 / 3), (2 / 3, 1), (0, 0.5))]


def check_decay_from_the_bottom(r, H):
    """The fit starts at the moving wall, stays inside the decaying layer
    (below the plug, where the shear rate is under DECAY_FLOOR of its peak),
    and its slope is that of log(shear rate) over the range it reports."""
    g, z, gd = r.diagnostics, r["z"], r["shear_rate"]
    ell = g["decay_length"]
    assert g["decay_fit_from"] == pytest.approx(0.0, abs=1e-12)
    plug = z[np.argmax(gd <= DECAY_FLOOR * gd[0])]  # first point of the plug above the bottom layer
    assert 0 < plug < 0.5 * H
    assert g["decay_fit_from"] < g["decay_fit_to"] < plug
    assert g["decay_fit_points"] >= 10 and 0 <= g["decay_fit_rms"] <= 0.05
    assert 0.5 * D < ell < 5 * D and ell < plug
    rng = (z >= g["decay_fit_from"]) & (z <= g["decay_fit_to"])
    assert rng.sum() == g["decay_fit_points"]
    slope = np.polyfit(z[rng], np.log(gd[rng]), 1)[0]
    assert -1.0 / slope == pytest.approx(ell, rel=0.05)


def test_light_sidewall_friction_and_a_moderate_load_shear_the_bottom():
    # M = 2, mu_pw = 0.1: the stress ratio is nearly uniform (relative spread
    # under 10 %), but the shear is in the bottom third: regime A.
    H = 45 * D
    r = solve(H, 2.0, rh.SaturatingWallFriction(0.1, 0.01, 1.0))
    g = r.diagnostics
    ratio = r["mu_star"]
    assert (ratio.max() - ratio.min()) / ratio.max() < 0.1
    bottom, middle, top, half = fractions_from_the_profile(r, H)
    assert bottom > 0.95
    for name, value in zip(("bottom_third", "middle_third", "top_third", "bottom_half"), (bottom, middle, top, half)):
        assert g[f"shear_fraction_{name}"] == pytest.approx(value, abs=1e-12)
    assert g["regime"] == "A" and g["shear_peak_height"] == 0.0
    check_decay_from_the_bottom(r, H)


# The thin layer under a lightly loaded top reaches I > 1 (CalibrationWarning).
@pytest.mark.filterwarnings("ignore::granular.errors.CalibrationWarning")
def test_dem_like_cell_with_a_plug_is_regime_a_with_a_short_decay():
    # H = 25 d, W = 10 d, light load M = 0.05, mu_pw = 0.3: the velocity falls
    # from the moving wall to a plug creeping at a few % of V, and a thin layer
    # shears under the lightly loaded top, where the shear rate peaks.
    H = 25 * D
    r = solve(H, 0.05, rh.SaturatingWallFriction(0.3, 0.1, 1.0), velocity=0.5)
    g, z, u = r.diagnostics, r["z"], r["u"]
    half = fractions_from_the_profile(r, H)[3]
    assert 0.8 < half < 0.95 and g["shear_fraction_bottom_half"] == pytest.approx(half, abs=1e-12)
    assert g["shear_peak_height"] > 0.9 * H and g["shear_peak_height_bottom_half"] == 0.0
    assert g["regime"] == "A"
    check_decay_from_the_bottom(r, H)
    # The plug moves at a few % of V: a fit of log(u/V) that runs into it
    # finds a length of the order of the cell, not of the decaying layer.
    plug_velocity = np.interp(0.5 * H, z, u) / 0.5
    assert 0.02 < plug_velocity < 0.2
    s = u / 0.5
    ok = (s > 0.02) & (s < 0.98)
    assert -1.0 / np.polyfit(z[ok], np.log(s[ok]), 1)[0] > 5 * g["decay_length"]


def test_heavy_fast_flow_without_sidewall_friction_shears_uniformly():
    # Heavy load: the ratio varies by rho g H / P = 3e-3 over the height,
    # small against mu(I) - mu_s at V = 10 m/s: a nearly linear profile.
    H = 45 * D
    r = solve(H, None, None, velocity=10.0, pressure=1e6)
    g = r.diagnostics
    thirds = fractions_from_the_profile(r, H)[:3]
    assert all(abs(f - 1 / 3) < 0.05 for f in thirds)
    np.testing.assert_allclose(r["u"], 10.0 * (1 - r["z"] / H), atol=0.05 * 10.0)
    assert g["regime"] == "C" and g["sheared_fraction"] == 1.0
    # No decay over the cell: the e-folding length, if any, exceeds the height.
    assert g["decay_length"] > 5 * H


@pytest.mark.filterwarnings("ignore::granular.errors.CalibrationWarning")  # I > 1 under the light top
@pytest.mark.parametrize("pressure", [50.0, 1e5])
def test_frictionless_sidewalls_shear_the_top(pressure):
    # Without sidewall friction the ratio rises towards the top wall and the
    # shear goes there: regime B at a light and at a heavy load.
    H = 45 * D
    r = solve(H, None, None, pressure=pressure)
    g, z = r.diagnostics, r["z"]
    top = fractions_from_the_profile(r, H)[2]
    assert top > 0.99 and g["shear_fraction_top_third"] == pytest.approx(top, abs=1e-12)
    assert g["shear_peak_height"] == pytest.approx(H) and g["regime"] == "B"
    if pressure == 50.0:
        # Under the lightly loaded top the shear rate is singular (I grows
        # without bound), not exponential: no fit.
        assert g["I_max"] > 10
        assert g["decay_length"] == math.inf and g["decay_fit_points"] == 0
        assert g["decay_fit_from"] == g["decay_fit_to"] == pytest.approx(H)
    else:
        # A band a quarter of the height deep: fitted downward from the top.
        assert g["decay_fit_from"] == pytest.approx(H) and g["decay_fit_to"] < g["decay_fit_from"]
        assert z[np.argmax(r["shear_rate"] > 0)] < g["decay_fit_to"]
        assert 2 * D < g["decay_length"] < 20 * D


def test_fit_recovers_an_exponential_beside_a_plug_on_a_graded_grid():
    # u = u_p + (V - u_p) exp(-z/l) up to a plug at u_p, then a layer under
    # the top wall that brings u_p to rest; grid clustered at both walls.
    H, V, u_p, ell = 0.1, 0.2, 0.01, 0.004
    s = np.linspace(0.0, 1.0, 2001)
    z = H * (s - 0.15 * np.sin(2 * np.pi * s) / (2 * np.pi))
    band = ell * math.log(1e4)  # where the exponential part has decayed by 1e4
    top = 0.97 * H
    u = np.where(z < band, u_p + (V - u_p) * np.exp(-z / ell), u_p)
    u = np.where(z > top, u_p * (H - z) / (H - top), u)
    gd = np.where(z < band, (V - u_p) / ell * np.exp(-z / ell), 0.0) + np.where(z > top, u_p / (H - top), 0.0)
    fit = decay_fit(z, u, V, gd)
    assert fit["length"] == pytest.approx(ell, rel=1e-9)
    assert fit["fit_from"] == 0.0 and fit["fit_to"] == pytest.approx(ell * math.log(1 / DECAY_FLOOR), abs=H / 1000)
    assert fit["rms"] < 1e-6 and fit["points"] > 100
    # From the velocity alone (shear rate by differences): the same within
    # the differencing error.
    assert decay_fit(z, u, V)["length"] == pytest.approx(ell, rel=0.02)
    f = shear_fractions(z, u)
    assert f["shear_fraction_bottom_third"] == pytest.approx((V - u_p) * (1 - math.exp(-H / 3 / ell)) / V, rel=1e-6)
    assert f["shear_fraction_top_third"] == pytest.approx(u_p / V, rel=1e-6)
    assert classify(f, 0.0, 0.0, H) == "A"


def test_classification_boundaries():
    def fractions(bottom, middle, top, half):
        return {
            "shear_fraction_bottom_third": bottom,
            "shear_fraction_middle_third": middle,
            "shear_fraction_top_third": top,
            "shear_fraction_bottom_half": half,
        }

    H = 1.0
    assert classify(fractions(0.4, 0.33, 0.27, 0.55), 0.0, 0.0, H) == "C"
    # An exponential decay over the whole height (l = H) is A, not uniform.
    thirds = np.diff(1 - np.exp(-np.array([0, 1 / 3, 2 / 3, 1]))) / (1 - math.exp(-1))
    half = (1 - math.exp(-0.5)) / (1 - math.exp(-1))
    assert classify(fractions(*thirds, half), 0.0, 0.0, H) == "A"
    # Most of the shear at the bottom, but in a band away from the wall: B.
    assert classify(fractions(0.5, 0.45, 0.05, 0.8), 0.4, 0.0, H) == "B"
    # Most of it at the top: B, wherever the bottom half's peak is.
    assert classify(fractions(0.1, 0.1, 0.8, 0.15), 0.0, 0.0, H) == "B"
