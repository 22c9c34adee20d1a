"""Vertical chute (slot and pipe) with incompressible mu(I), against the
closed form of the quasi-static slot (thesis T2.27, T2.31-2.32)."""

import math

import numpy as np
import pytest
from mpi4py import MPI
from scipy import integrate

import granular
from granular import rheology as rh

beads = granular.materials.get("glass_beads")
MU_S, MU_2, I0 = beads.mu_s, beads.mu_2, beads.I_0
D, RHO_P, PHI, G = beads.d, beads.rho_p, 0.6, 9.81
MU_W = math.tan(math.radians(30.0))


def closed_form_slot(b, mu_w, Q):
    """u(y), u_w from the closed form: mu*(y) = (y/b) mu_w, plug below
    y_s = b mu_s/mu_w, gd = I(mu*) sqrt(p/rho_p)/d with I(mu) = I0 (mu -
    mu_s)/(mu_2 - mu), integrated analytically."""
    rho = RHO_P * PHI
    p = rho * G * b / mu_w
    a, K = mu_w / b, MU_2 - MU_S
    scale = I0 * math.sqrt(p / RHO_P) / D
    y_s = b * MU_S / mu_w

    def F1(s):  # int I(a s) ds / I0
        return -s - K / a * np.log(MU_2 - a * s)

    def F2(s):  # int s I(a s) ds / I0
        return -(s**2) / 2 + K * (-s / a - MU_2 / a**2 * np.log(MU_2 - a * s))

    def u_shear(y):  # int_y^b gd
        lo = np.maximum(y, y_s)
        return scale * (F1(b) - F1(lo))

    B = scale * (F2(b) - F2(y_s))
    u_w = (Q / (2 * rho) - B) / b
    return (lambda y: u_w + u_shear(np.asarray(y))), u_w, p, y_s


def test_quasi_static_slot_matches_closed_form():
    b, Q = 0.02, 200.0
    chute = granular.VerticalChute(beads, half_width=b, wall="coulomb", wall_friction=MU_W, cells=200)
    r = chute.solve(flow_rate=Q)
    u_exact, u_w, p, y_s = closed_form_slot(b, MU_W, Q)
    assert r.diagnostics["pressure"] == pytest.approx(p, rel=1e-14)
    assert r.diagnostics["slip_velocity"] == pytest.approx(u_w, rel=1e-6)
    np.testing.assert_allclose(r["u"], u_exact(r["y"]), rtol=1e-6)
    assert r.diagnostics["plug_edge"] == pytest.approx(y_s, rel=1e-14)
    assert r.diagnostics["flow_rate"] == pytest.approx(Q, rel=1e-12)
    # mu*(y) = (y/b) tan(delta); rigid plug where mu* < mu_s.
    np.testing.assert_allclose(r["mu_star"], r["y"] / b * MU_W, rtol=1e-13)
    assert np.all(r["shear_rate"][r["y"] < y_s] == 0.0)


def test_closed_form_converges_with_grid():
    b, Q = 0.02, 200.0
    u_exact, u_w, _, _ = closed_form_slot(b, MU_W, Q)
    errs = []
    for n in (8, 16, 32):
        r = granular.VerticalChute(beads, half_width=b, wall="coulomb", wall_friction=MU_W, cells=n).solve(flow_rate=Q)
        errs.append(np.max(np.abs(r["u"] / u_exact(r["y"]) - 1)))
    assert errs[-1] < errs[0] and errs[-1] < 1e-6


def test_pipe_against_independent_quadrature():
    R, Q = 0.03, 20.0
    r = granular.VerticalChute(beads, half_width=R, geometry="pipe", wall="coulomb", wall_friction=MU_W).solve(
        flow_rate=Q
    )
    rho = RHO_P * PHI
    p = rho * G * R / (2 * MU_W)
    law = rh.MuI(MU_S, MU_2, I0)
    gd = lambda s: law.inertial_number(rho * G * s / 2 / p) * math.sqrt(p / RHO_P) / D  # noqa: E731
    shear_flux = 2 * math.pi * rho * integrate.quad(lambda s: 0.5 * s * s * gd(s), 0, R, limit=200)[0]
    u_w = (Q - shear_flux) / (math.pi * rho * R**2)
    assert r.diagnostics["slip_velocity"] == pytest.approx(u_w, rel=1e-8)
    assert r["u"][0] == pytest.approx(u_w + integrate.quad(gd, 0, R, limit=200)[0], rel=1e-8)


def test_shear_band_width_independent_of_flow_rate():
    chute = granular.VerticalChute(beads, half_width=0.02, wall="coulomb", wall_friction=MU_W)
    widths = [chute.solve(flow_rate=Q).diagnostics["shear_band_width"] for Q in (100.0, 200.0, 400.0)]
    assert max(widths) - min(widths) < 1e-12
    assert 0 < widths[0] < 0.02
    # Wider slots and rougher walls widen the band (in grain diameters it grows with b).
    wide = granular.VerticalChute(beads, half_width=0.04, wall="coulomb", wall_friction=MU_W).solve(flow_rate=800.0)
    assert wide.diagnostics["shear_band_width"] > widths[0]


def test_no_slip_and_navier_walls_fix_the_pressure_from_the_flow_rate():
    for wall in ("no_slip", "navier"):
        chute = granular.VerticalChute(beads, half_width=0.02, wall=wall, slip_length_factor=2.0)
        r = chute.solve(flow_rate=20.0)
        assert r.diagnostics["flow_rate"] == pytest.approx(20.0, rel=1e-10)
        back = chute.solve(pressure=r.diagnostics["pressure"])
        assert back.diagnostics["flow_rate"] == pytest.approx(20.0, rel=1e-8)
        if wall == "no_slip":
            assert r.diagnostics["slip_velocity"] == 0.0
        else:
            lam = 2.0 * D
            assert r.diagnostics["slip_velocity"] == pytest.approx(lam * r["shear_rate"][-1], rel=1e-12)
            assert r.diagnostics["slip_length"] == pytest.approx(lam, rel=1e-12)
    pv = granular.VerticalChute(beads, half_width=0.02, wall="no_slip").solve(plug_velocity=0.05)
    assert pv["u"][0] == pytest.approx(0.05, rel=1e-10)


def test_wall_law_object():
    law = rh.SaturatingWallFriction(mu_inf=0.55, c=0.2, zeta=0.5)
    r = granular.VerticalChute(beads, half_width=0.02, wall=law).solve(flow_rate=30.0)
    p = r.diagnostics["pressure"]
    v = r.diagnostics["slip_velocity"] / math.sqrt(p / RHO_P)
    assert law.friction(v) == pytest.approx(r.diagnostics["wall_shear_stress"] / p, rel=1e-9)
    assert r.diagnostics["flow_rate"] == pytest.approx(30.0, rel=1e-9)


def test_bad_input_gives_clear_errors():
    with pytest.raises(ValueError, match="half_width"):
        granular.VerticalChute(beads, half_width=-0.01)
    chute = granular.VerticalChute(beads, half_width=0.02, wall="coulomb", wall_friction=MU_W)
    with pytest.raises(ValueError, match="negative slip velocity"):
        chute.solve(flow_rate=1.0)
    with pytest.raises(ValueError, match="Coulomb wall"):
        chute.solve(pressure=500.0)
    with pytest.raises(ValueError, match="exactly one"):
        chute.solve(flow_rate=1.0, pressure=2.0)
    with pytest.raises(ValueError, match="perfect_slip"):
        granular.VerticalChute(beads, wall="perfect_slip")
    with pytest.raises(granular.SolverError, match="no steady"):
        granular.VerticalChute(beads, wall="coulomb", wall_friction=0.7).solve(flow_rate=100.0)
    with pytest.raises(ValueError, match="model"):
        granular.VerticalChute(beads, model="kinetic")
    with pytest.raises(ValueError, match="mu_2, I_0"):
        granular.VerticalChute("steel_grit")


def test_same_answer_on_every_rank(tmp_path_factory):
    r = granular.VerticalChute(beads, half_width=0.02, wall="no_slip").solve(flow_rate=20.0)
    comm = MPI.COMM_WORLD
    digest = (r.diagnostics["pressure"], float(r["u"].sum()))
    assert comm.allgather(digest) == [digest] * comm.Get_size()
    path = comm.bcast(str(tmp_path_factory.mktemp("chute") / "chute.h5") if comm.rank == 0 else None)
    r.save(path, comm=comm)
    back = granular.load(path)
    np.testing.assert_array_equal(back["u"], r["u"])
    assert back.meta["scene"]["scene"] == "VerticalChute"


def test_shear_flow_rate_is_the_coulomb_minimum():
    chute = granular.VerticalChute(beads, half_width=0.02, wall="coulomb", wall_friction=MU_W)
    q_min = chute.solve(flow_rate=500.0).diagnostics["shear_flow_rate"]
    at_min = chute.solve(flow_rate=q_min * (1 + 1e-12))
    assert at_min.diagnostics["slip_velocity"] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError, match="negative slip velocity"):
        chute.solve(flow_rate=q_min * (1 - 1e-6))
