"""granular.SiloDischarge: the free discharge of a flat-bottomed silo through
its orifice with mu(I) and inertia (the rate predicted, not imposed): mass
balance, the free fall at the orifice, the rate against the orifice size
(Beverloo's exponents), the regularisation reported, and bad input."""

import math

import numpy as np
import pytest

import granular
from granular.scenes.silo_discharge import SiloDischarge

CELLS = (4, 6, 20)
CELLS_REFINED = [(2, 3, 10), (4, 6, 20), (8, 12, 40)]


@pytest.fixture(scope="module")
def planar():
    silo = SiloDischarge(cells=CELLS)
    return silo, silo.solve(progress=False)


@pytest.mark.slow
def test_mass_balance_and_steady(planar):
    """What leaves through the orifice enters through the free surface, and
    the rate has stopped changing."""
    silo, r = planar
    d = r.diagnostics
    assert d["discharge_rate"] > 0
    assert d["inflow_rate"] == pytest.approx(d["discharge_rate"], rel=1e-8)
    h = r["discharge_history"]
    assert h[-1] == pytest.approx(d["discharge_rate"], rel=1e-4)
    # The silo starts from rest: the rate grows from (nearly) nothing.
    assert h[0] < 0.2 * h[-1]
    # The rate is what the orifice profile integrates to (planar: both halves).
    b = silo.flow.wall_profile("south")
    _, _, area = silo.grid.side_geometry("south")
    at = b["x"] < silo.orifice_radius
    assert 2 * silo.bulk_density * np.sum(-b["v"][at] * area[at]) == pytest.approx(d["discharge_rate"], rel=1e-12)


@pytest.mark.slow
def test_free_fall_at_the_orifice(planar):
    """The grains leave downward everywhere over the orifice, fastest on
    the axis, at a speed of order sqrt(g D_o) (a free-fall arch of order the
    orifice size), and the pressure there is small against the head."""
    silo, r = planar
    d = r.diagnostics
    v = r["orifice_velocity"]
    assert (v > 0).all()
    assert v[0] == pytest.approx(v.max())
    D = 2 * silo.orifice_radius
    assert 0.3 < d["axis_orifice_velocity"] / math.sqrt(silo.g * D) < 3.0
    assert 0.1 < d["free_fall_arch_height"] / D < 3.0
    assert d["free_fall_arch_height"] == pytest.approx(d["axis_orifice_velocity"] ** 2 / (2 * silo.g))
    head = silo.bulk_density * silo.g * silo.height
    assert np.abs(r["orifice_pressure"]).max() < 0.05 * head
    # No tension anywhere, the orifice included.
    assert r["p"].min() > 0 and r["orifice_pressure"].min() > 0
    assert 0.3 < d["froude_number"] < 3.0


@pytest.mark.slow
def test_regularisation_reported(planar):
    silo, r = planar
    reg = r.meta["regularization"]
    assert reg == r.meta["scene"]["regularisation"]
    assert reg["viscosity_min"] == pytest.approx(silo.viscosity_min)
    assert reg["viscosity_max"] == pytest.approx(silo.viscosity_max)
    assert 0 < reg["viscosity_min"] < reg["viscosity_max"]
    assert np.isfinite(r["viscosity"]).all() and (r["viscosity"] >= reg["viscosity_min"] * (1 - 1e-12)).all()


@pytest.mark.slow
def test_rate_converges_under_refinement(planar):
    """Three nested grids: the rate's changes shrink and the last is below 1 %."""
    solved = {CELLS: planar[1]}  # the middle grid is the module's silo
    q = [
        (solved[c] if c in solved else SiloDischarge(cells=c).solve(progress=False)).diagnostics["discharge_rate"]
        for c in CELLS_REFINED
    ]
    assert abs(q[2] - q[1]) < 0.5 * abs(q[1] - q[0]), q
    assert abs(q[2] - q[1]) < 0.01 * q[2], q


@pytest.mark.slow
def test_rate_grows_with_the_orifice_as_beverloo():
    """Planar: Q ~ (D_o - k d)^{3/2}; the rates of four orifices fitted with
    a free exponent give one near 3/2, and the fitted C is of order one."""
    silo = SiloDischarge(cells=CELLS)
    d = silo.material.d
    r = silo.sweep_orifice([3 * d, 4 * d, 6 * d, 8 * d], progress=False)
    q = r["discharge_rates"]
    assert (np.diff(q) > 0).all()
    diag = r.diagnostics
    assert "beverloo_error" not in diag, diag.get("beverloo_error")
    assert 1.2 < diag["fitted_exponent"] < 2.0
    assert 0.3 < diag["beverloo_C"] < 3.0


@pytest.mark.slow
def test_axisymmetric_discharge():
    """Axisymmetric: the rate through the circular orifice (2 pi per radian)
    balances the inflow, and its Froude number Q / (rho_b sqrt(g) D^{5/2})
    is of order one."""
    silo = SiloDischarge(geometry="axisymmetric", cells=CELLS)
    r = silo.solve(progress=False)
    d = r.diagnostics
    assert d["inflow_rate"] == pytest.approx(d["discharge_rate"], rel=1e-8)
    assert 0.1 < d["froude_number"] < 3.0
    assert d["mean_orifice_velocity"] == pytest.approx(
        d["discharge_rate"] / (silo.bulk_density * math.pi * silo.orifice_radius**2)
    )


@pytest.mark.slow
def test_steep_hopper_flows_shallow_rough_hopper_jams():
    """A hopper of half-angle 10 deg with rough walls discharges (mass
    balance, the orifice cells far below the viscosity cap); one of 30 deg
    jams in this regularised mu(I) (the rate a creep that the cap sets: a
    ten times higher cap, a rate less than half), which the result says and
    warns about."""
    steep = SiloDischarge(cells=CELLS, hopper_half_angle_deg=10.0)
    r = steep.solve(progress=False)
    d = r.diagnostics
    assert steep.hopper_height == pytest.approx((steep.radius - steep.orifice_radius) / math.tan(math.radians(10)))
    assert d["inflow_rate"] == pytest.approx(d["discharge_rate"], rel=1e-8)
    assert not d["jammed"] and d["orifice_viscosity_ratio"] < 1e-2
    assert 0.1 < d["froude_number"] < 3.0
    # The whole bottom is the orifice.
    assert len(r["orifice_x"]) == steep.grid.nx
    rates = []
    for factor in (1.0, 10.0):
        wide = SiloDischarge(cells=CELLS, hopper_half_angle_deg=30.0)
        wide = SiloDischarge(cells=CELLS, hopper_half_angle_deg=30.0, viscosity_max=factor * wide.viscosity_max)
        with pytest.warns(granular.errors.JammedWarning, match="jammed"):
            rj = wide.solve(progress=False)
        assert rj.diagnostics["jammed"] and rj.diagnostics["orifice_viscosity_ratio"] > 0.05
        rates.append(rj.diagnostics["discharge_rate"])
    assert rates[1] < 0.5 * rates[0], rates


def test_bad_input_named():
    with pytest.raises(ValueError, match="geometry"):
        SiloDischarge(geometry="spherical", cells=CELLS)
    with pytest.raises(ValueError, match="orifice_radius"):
        SiloDischarge(radius=0.01, orifice_radius=0.01, cells=CELLS)
    with pytest.raises(ValueError, match="orifice_radius"):
        SiloDischarge(orifice_radius=0.5e-3, cells=CELLS)  # 2 grains wide
    with pytest.raises(ValueError, match="viscosity_min"):
        SiloDischarge(viscosity_min=10.0, viscosity_max=1.0, cells=CELLS)
    with pytest.raises(ValueError, match="cells"):
        SiloDischarge(cells=(4, 6))
    with pytest.raises(ValueError, match="hopper_half_angle_deg"):
        SiloDischarge(hopper_half_angle_deg=90.0, cells=CELLS)
    with pytest.raises(ValueError, match="mu_s|mu\\(I\\)"):
        SiloDischarge(material="silo_hopper", cells=CELLS)
    silo = SiloDischarge(cells=CELLS)
    with pytest.raises(ValueError, match="orifice_radii"):
        silo.sweep_orifice([0.001, 0.002])
    with pytest.raises(ValueError, match="max_steps"):
        silo.solve(max_steps=0)
    # Too few steps to reach the steady state: the solver says so.
    with pytest.raises(granular.SolverError, match="no steady discharge after 1 steps"):
        silo.solve(max_steps=1, progress=False)


def test_exported():
    assert granular.SiloDischarge is SiloDischarge


def test_temperature_silos_refuse_a_free_outlet_and_name_the_scene_that_has_one():
    for scene in (granular.Silo, granular.FlatBottomSilo):
        with pytest.raises(ValueError, match="SiloDischarge") as info:
            scene(cells=(8, 40) if scene is granular.Silo else (2, 6, 40), outlet="free")
        assert "does not sustain a free discharge" in str(info.value)
        with pytest.raises(ValueError, match="outlet"):
            scene(outlet="open")
