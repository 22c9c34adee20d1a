"""granular.Silo: an axisymmetric cylinder over a converging hopper with the
granular-temperature model (MODELS 2.5, 7): mass balance, plug flow with a
wall band, and the wall normal stress (Janssen-like in the cylinder, a peak
at the transition, decay in the hopper)."""

import math

import numpy as np
import pytest

from granular.scenes.silo import Silo


@pytest.fixture(scope="module")
def solved(solved_silo):
    """The default silo on 8 x 40 cells (solved once, see conftest.py)."""
    silo, r, _ = solved_silo
    return silo, r


@pytest.mark.slow
def test_mass_balance(solved):
    """What leaves through the outlet enters through the free surface."""
    silo, r = solved
    top = silo.flow.wall_profile("north")
    mid, normal, area = silo.grid.side_geometry("north")
    inflow = -np.sum((top["u"] * normal[:, 0] + top["v"] * normal[:, 1]) * area)
    assert inflow == pytest.approx(silo.flow.side_flux("south"), rel=1e-6)
    assert r.diagnostics["discharge_rate"] == pytest.approx(1000 * 0.05 * math.pi * 0.02**2, rel=1e-12)


@pytest.mark.slow
def test_plug_flow_with_a_wall_band(solved):
    """Mid-cylinder: the core descends as a plug, the velocity falls in a
    band at the wall (Navier slip: not to zero) and theta is highest there."""
    silo, r = solved
    zc = silo.hopper_height + 0.5 * silo.cylinder_height
    j = int(np.argmin(np.abs(r["y"][:, 0] - zc)))
    w = -r["v"][j]
    rr = r["x"][j]
    core = rr < 0.5 * silo.radius
    assert w[core].max() - w[core].min() < 0.05 * w.max()
    assert w[-1] < 0.5 * w.max() and w[-1] > 0
    assert r["theta"][j, -1] > r["theta"][j, 0]
    # The descent is downward everywhere in the cylinder.
    assert (r["v"][r["y"] > silo.hopper_height] < 0).all()


@pytest.mark.slow
def test_wall_stress_janssen_switch_walker(solved):
    silo, r = solved
    z, s = r["wall_z"], r["wall_normal_stress"]
    d = r.diagnostics
    zt = silo.hopper_height
    # The peak sits at the transition (the "switch").
    assert abs(d["peak_wall_normal_stress_height"] - zt) < 2 * (z[1] - z[0]) + 0.05 * zt
    # Cylinder, below the surface layer: grows with depth, more slowly than
    # the weight (the walls carry part of it: Janssen).
    cyl = (z > zt + 0.05) & (z < silo.height - 0.05)
    order = np.argsort(-z[cyl])
    assert (np.diff(s[cyl][order]) > 0).all()
    gradient = np.polyfit(silo.height - z[cyl], s[cyl], 1)[0]
    assert gradient < 0.5 * 1000 * 9.81
    # Hopper: decays from the transition to the outlet.
    hop = (z < zt - 0.02) & (z > 0.02)
    assert (np.diff(s[hop]) > 0).all()
    # The fits ran and give angles in range.
    assert 0 < d["janssen_wall_friction_angle_deg"] < 45
    assert 0 < d["walker_wall_friction_angle_deg"] < 45


def test_bad_input():
    with pytest.raises(ValueError, match="outlet_radius"):
        Silo(outlet_radius=0.2)
    with pytest.raises(ValueError, match="hopper_half_angle_deg"):
        Silo(hopper_half_angle_deg=95)
    with pytest.raises(ValueError, match="granular-temperature"):
        Silo(material="glass_beads")
    with pytest.raises(ValueError, match="ramp"):
        Silo(cells=(4, 8)).solve(ramp=[0.5])


def test_speed_map_log_scale():
    """The speed map (granular.io.plot.speed_map): a log colour scale over
    the decades of a discharge, a labelled colour bar, metres, equal aspect."""
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    from granular.io.plot import speed_map

    r, z = np.meshgrid(np.linspace(0.0, 0.1, 9), np.linspace(0.0, 0.6, 21))
    V = np.stack([r, z], axis=-1)
    rc, zc = 0.5 * (r[1:, 1:] + r[:-1, :-1]), 0.5 * (z[1:, 1:] + z[:-1, :-1])
    speed = 0.05 * np.exp(-30.0 * zc - 40.0 * rc)  # 0.05 m/s over the outlet, decades slower above
    speed[-1, -1] = 0.0  # a stagnant cell
    fig = Figure()
    ax = fig.subplots()
    mesh = speed_map(ax, V, speed)
    assert isinstance(mesh.norm, LogNorm)
    assert mesh.norm.vmax == pytest.approx(speed.max()) and mesh.norm.vmin == pytest.approx(1e-4 * speed.max())
    assert len(ax.collections) == 2  # and its mirror image, r < 0
    (cax,) = [a for a in fig.axes if a is not ax]
    assert cax.get_ylabel() == "speed [m/s], log scale"
    assert ax.get_xlabel() == "r [m]" and ax.get_ylabel() == "z [m]" and ax.get_aspect() == 1.0
    with pytest.raises(ValueError, match="floor"):
        speed_map(ax, V, speed, floor=1.0)
    with pytest.raises(ValueError, match="shape"):
        speed_map(ax, V, speed[:-1])


@pytest.mark.slow
def test_discharge_onset_transient():
    """The onset of discharge (backward Euler, outlet velocity ramped): at
    rest the wall carries the hydrostatic pressure (the pseudo-fluid holds
    no Janssen arch at rest: the peak is at the outlet); once discharging,
    the peak sits at the transition; on the way the cold, stiff material is
    pulled (negative wall normal stress), which the diagnostics report."""
    silo = Silo(cells=(6, 30))
    r = silo.discharge_onset(ramp_time=20.0, duration=30.0, steps=12, snapshots=4)
    z, S = r["wall_z"], r["onset_wall_normal_stress"]
    d = r.diagnostics
    cyl = (z > silo.hopper_height + 0.05) & (z < silo.height - 0.05)
    np.testing.assert_allclose(S[0][cyl], 1000 * 9.81 * (silo.height - z[cyl]), rtol=0.05)
    assert d["peak_height_start"] < 0.1 * silo.hopper_height
    assert abs(d["peak_height_end"] - silo.hopper_height) < 2 * (z[1] - z[0]) + 0.05 * silo.hopper_height
    assert d["least_wall_normal_stress"] < 0
    assert r["onset_outlet_velocity"][-1] == pytest.approx(silo.outlet_velocity)


@pytest.mark.slow
def test_planar_bin_over_a_wedge():
    """geometry="planar": a bin of half-width R over a wedge hopper, per unit
    depth: the discharge is rho V 2 R_o (both halves), the Janssen fit is the
    slot's (asymptote rho g b / mu_w), Walker's the wedge's. On 6 x 30 cells:
    a sixth of the time of 8 x 40, and the continuation to the full outlet
    velocity still takes over a hundred Newton iterations in one step."""
    silo = Silo(cells=(6, 30), geometry="planar")
    r = silo.solve(progress=False)
    d = r.diagnostics
    assert not silo.grid.axisymmetric and "planar" in r.meta["model_level"]
    assert r.meta["scene"]["geometry"] == "planar"
    assert d["discharge_rate"] == pytest.approx(1000.0 * silo.outlet_velocity * 2 * silo.outlet_radius, rel=1e-12)
    top = silo.flow.wall_profile("north")
    _, normal, area = silo.grid.side_geometry("north")
    inflow = -np.sum((top["u"] * normal[:, 0] + top["v"] * normal[:, 1]) * area)
    assert inflow == pytest.approx(silo.flow.side_flux("south"), rel=1e-6)
    assert d["janssen_asymptote"] == pytest.approx(1000.0 * silo.g * silo.radius / d["janssen_wall_friction"], rel=1e-9)
    assert np.isfinite(d["walker_wall_friction"]) and d["walker_wall_friction"] > 0
    with pytest.raises(ValueError, match="geometry"):
        Silo(cells=(8, 40), geometry="spherical")
