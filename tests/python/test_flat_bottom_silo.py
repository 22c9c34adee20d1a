"""granular.FlatBottomSilo: an axisymmetric flat-bottomed silo with a central
orifice and the granular-temperature model (MODELS 2.5, 7; thesis 3.6):
mass and force balance, the stagnant corner, theta, and the Janssen-like
wall stress."""

import math

import numpy as np
import pytest

from granular.scenes.flat_bottom_silo import FlatBottomSilo

RHO, G, MU = 1000.0, 9.81, 0.3


@pytest.fixture(scope="module")
def solved(solved_flat_bottom_silo):
    """The default flat-bottomed silo on (3, 6, 40) cells (solved once, see
    conftest.py)."""
    silo, r, _ = solved_flat_bottom_silo
    return silo, r


def test_geometry_defaults():
    silo = FlatBottomSilo(cells=(2, 4, 8))
    d = silo.material.d
    assert (silo.radius, silo.height, silo.orifice_radius) == pytest.approx((50 * d, 800 * d, 5 * d), rel=1e-12)
    # A vertex sits on the orifice edge, so the imposed velocity covers r < R_o exactly.
    assert np.min(np.abs(silo.grid.vertices[0, :, 0] - silo.orifice_radius)) < 1e-15


@pytest.mark.slow
def test_mass_balance(solved):
    """What leaves through the orifice enters through the free surface."""
    silo, r = solved
    top = silo.flow.wall_profile("north")
    _, normal, area = silo.grid.side_geometry("north")
    inflow = -np.sum((top["u"] * normal[:, 0] + top["v"] * normal[:, 1]) * area)
    assert inflow == pytest.approx(silo.flow.side_flux("south"), rel=1e-6)
    assert r.diagnostics["discharge_rate"] == pytest.approx(RHO * 0.05 * math.pi * silo.orifice_radius**2, rel=1e-12)
    # The material descends everywhere above the bottom layers.
    assert (r["v"][r["y"] > 0.2 * silo.height] < 0).all()


@pytest.mark.slow
def test_force_balance_and_wall_load(solved):
    """The weight is carried by the wall friction and the bottom; in a tall
    silo the walls carry most of it (Janssen), and the mean bottom stress is
    far below the hydrostatic rho g H."""
    silo, r = solved
    d = r.diagnostics
    assert d["wall_load_fraction"] + d["bottom_load_fraction"] == pytest.approx(1.0, abs=1e-6)
    assert d["weight"] == pytest.approx(RHO * G * math.pi * silo.radius**2 * silo.height, rel=1e-9)
    assert d["wall_load_fraction"] > 0.7
    assert d["bottom_mean_normal_stress"] < 0.25 * RHO * G * silo.height


@pytest.mark.slow
def test_stagnant_corner(solved):
    """The bottom corner at the wall barely moves: far slower than the flow
    above the orifice, a zone between the orifice and the wall."""
    silo, r = solved
    d = r.diagnostics
    assert d["corner_speed"] < 1e-3 * d["orifice_speed"]
    assert d["corner_speed"] < d["stagnant_speed_limit"]
    assert d["stagnant_corner_height"] > 0
    assert silo.orifice_radius < d["stagnant_bottom_inner_radius"] < silo.radius
    assert 40 < d["stagnant_corner_angle_deg"] < 75
    assert 0 < d["stagnant_volume_fraction"] < 0.05
    # 5 grains from the wall the zone is lower than at the wall, where it
    # follows the no-slip wall's slow boundary layer (on this coarse grid it
    # does not reach that far in; see test_grid_sequencing).
    assert 0 <= d["stagnant_height_off_wall"] <= d["stagnant_corner_height"]
    # The zone's cells are slow; the cell above the orifice moves at about V.
    assert r["speed"][0, -1] < 0.01 * d["mean_descent_velocity"]
    assert r["speed"][0, 0] > 0.5 * silo.orifice_velocity


@pytest.mark.slow
def test_theta_hot_above_the_orifice(solved):
    """Shear heats the converging flow above the orifice; the stagnant
    corner stays cold (near the inflow theta)."""
    silo, r = solved
    d = r.diagnostics
    assert d["orifice_theta"] > 1.5 * d["corner_theta"]
    assert d["orifice_theta"] == pytest.approx(r["theta"].max(), rel=0.05)
    assert 0.8 * silo.inflow_theta < d["corner_theta"] < 1.5 * silo.inflow_theta


@pytest.mark.slow
def test_wall_stress_saturates_like_janssen(solved):
    """The wall normal stress grows with depth below the surface and
    saturates: over the upper half it rises monotonically, over the lower
    half (above the corner) it is flat, with a gradient far below rho g;
    the Janssen fit's asymptote matches it, and the wall friction it finds
    is the internal friction mu (the no-slip wall's shear band sits at
    tau = mu p)."""
    silo, r = solved
    z, s, tau = r["wall_z"], r["wall_normal_stress"], r["wall_shear_stress"]
    H = silo.height
    d = r.diagnostics
    upper = z > 0.5 * H
    order = np.argsort(-z[upper])
    assert (np.diff(s[upper][order]) > 0).all()
    lower = (z > 0.1 * H) & (z < 0.5 * H)
    gradient = np.polyfit(H - z[lower], s[lower], 1)[0]
    assert abs(gradient) < 0.01 * RHO * G
    assert s[lower].max() - s[lower].min() < 0.02 * s[lower].mean()
    assert d["janssen_asymptote"] == pytest.approx(s[lower].mean(), rel=0.03)
    assert d["janssen_wall_friction"] == pytest.approx(MU, abs=0.05)
    assert 0.5 < d["janssen_stress_ratio"] < 1.0
    assert np.mean(tau[lower] / s[lower]) == pytest.approx(d["janssen_wall_friction"], abs=0.02)


def test_continuation_plan():
    silo = FlatBottomSilo(cells=(2, 4, 8))
    plan = silo.continuation_plan()
    assert plan[-1] == (1.0, 1e6)
    assert all(cap == 1e8 for f, cap in plan if f < 0.1)
    assert [cap for f, cap in plan if f == 0.1] == [1e8, 1e7, 1e6]
    assert all(cap == 1e6 for f, cap in plan if f > 0.1)
    assert FlatBottomSilo(cells=(2, 4, 8), ramp_viscosity_max=1e5).continuation_plan([0.5, 1.0]) == [
        (0.5, 1e6),
        (1.0, 1e6),
    ]


def test_bad_input():
    with pytest.raises(ValueError, match="orifice_radius"):
        FlatBottomSilo(orifice_radius=0.2)
    with pytest.raises(ValueError, match="orifice_velocity"):
        FlatBottomSilo(orifice_velocity=-0.05)
    with pytest.raises(ValueError, match="height"):
        FlatBottomSilo(height=0.0)
    with pytest.raises(ValueError, match="cells"):
        FlatBottomSilo(cells=(1, 4, 8))
    with pytest.raises(ValueError, match="cells"):
        FlatBottomSilo(cells=(4, 8))
    with pytest.raises(ValueError, match="stagnant_fraction"):
        FlatBottomSilo(stagnant_fraction=1.5)
    with pytest.raises(ValueError, match="granular-temperature"):
        FlatBottomSilo(material="glass_beads")
    silo = FlatBottomSilo(cells=(2, 4, 8))
    with pytest.raises(ValueError, match="ramp"):
        silo.solve(ramp=[0.5])
    with pytest.raises(ValueError, match="ramp"):
        silo.solve(ramp=[0.5, 0.1, 1.0])


@pytest.mark.slow
def test_grid_sequencing():
    """With even cell counts the continuation runs on the nested coarser grid
    and Newton finishes on the fine one from its prolongation, in a few
    iterations; the fine state solves the fine grid's equations and
    balances the forces."""
    silo = FlatBottomSilo(cells=(4, 12, 80))
    assert silo._levels("auto") == [(2, 6, 40), (4, 12, 80)] and silo._levels(1) == [(4, 12, 80)]
    r = silo.solve()
    levels = r.meta["solver_statistics"]["levels"]
    assert [lv["cells"] for lv in levels] == [[8, 40], [16, 80]]
    assert levels[0]["ramp"] and not levels[1]["ramp"]
    assert levels[1]["newton_iterations"] <= 12
    d = r.diagnostics
    assert d["wall_load_fraction"] + d["bottom_load_fraction"] == pytest.approx(1.0, abs=1e-6)
    assert np.linalg.norm(silo.flow._solver.residual()) < 1e-6
    assert 0 < d["stagnant_height_off_wall"] < d["stagnant_corner_height"]
    with pytest.raises(ValueError, match="levels"):
        silo.solve(levels=0)


@pytest.mark.slow
def test_planar_flat_bottomed_bin():
    """geometry="planar": per unit depth, the discharge rho V 2 R_o, the mean
    descent V R_o / R, the weight carried by wall and bottom together, the
    slot's Janssen asymptote: identities, which 4 cells over the solid bottom
    check as well as 6 at a quarter of the time (the 40 over the height are
    for the Janssen fit)."""
    silo = FlatBottomSilo(cells=(2, 4, 40), geometry="planar")
    r = silo.solve(progress=False)
    d = r.diagnostics
    assert not silo.grid.axisymmetric and r.meta["scene"]["geometry"] == "planar"
    assert d["discharge_rate"] == pytest.approx(RHO * 0.05 * 2 * silo.orifice_radius, rel=1e-12)
    assert d["mean_descent_velocity"] == pytest.approx(0.05 * silo.orifice_radius / silo.radius, rel=1e-12)
    assert d["wall_load_fraction"] + d["bottom_load_fraction"] == pytest.approx(1.0, abs=1e-6)
    assert d["weight"] == pytest.approx(RHO * G * 2 * silo.radius * silo.height, rel=1e-9)
    assert d["janssen_asymptote"] == pytest.approx(RHO * G * silo.radius / d["janssen_wall_friction"], rel=1e-9)
