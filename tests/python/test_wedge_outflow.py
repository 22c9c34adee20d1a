"""Verification of outflow through traction boundaries in a converging
planar hopper: creeping (Stokes) flow into the apex of a wedge of half-angle
alpha between no-slip walls, the Jeffery-Hamel flow at vanishing Reynolds
number, whose closed form is

    u_r = F (cos 2 theta - cos 2 alpha) / r,   u_theta = 0,
    p = p_0 + 2 mu F cos 2 theta / r^2,
    F = -Q / (sin 2 alpha - 2 alpha cos 2 alpha)

(Q the flux into the apex per unit depth, theta from the axis). The inflow
arc and the outflow arc (the hopper's orifice) carry the closed form's
traction sigma.n; the axis is a symmetry line. The 2D solver must give the
closed form's velocity at second order and its flux through the orifice."""

import math

import numpy as np
import pytest

from granular.flow2d import Newtonian, NoSlip, StokesFlow2D, StructuredGrid2D, Symmetry, Traction

ALPHA, R0, R1, MU, Q, P0 = math.radians(30.0), 0.2, 1.0, 1.0, 1.0, 3.0
F = -Q / (math.sin(2 * ALPHA) - 2 * ALPHA * math.cos(2 * ALPHA))


def exact(x, y):
    """(u_x, u_y, p) of the closed form at Cartesian points."""
    r, th = np.hypot(x, y), np.arctan2(x, y)
    ur = F * (np.cos(2 * th) - math.cos(2 * ALPHA)) / r
    p = P0 + 2 * MU * F * np.cos(2 * th) / r**2
    return ur * np.sin(th), ur * np.cos(th), p


def traction(x, y, outward_sign):
    """sigma.n of the closed form on an arc face centred at (x, y), whose
    normal is radial (outward_sign +1 on the inflow arc, -1 on the
    orifice)."""
    r, th = np.hypot(x, y), np.arctan2(x, y)
    f = F * (np.cos(2 * th) - math.cos(2 * ALPHA))
    df = -2 * F * np.sin(2 * th)
    p = P0 + 2 * MU * F * np.cos(2 * th) / r**2
    s_rr, s_rt = -p - 2 * MU * f / r**2, MU * df / r**2
    er = np.stack([np.sin(th), np.cos(th)])
    et = np.stack([np.cos(th), -np.sin(th)])
    # n = outward_sign e_r: t = outward_sign (s_rr e_r + s_rt e_theta).
    t = outward_sign * (s_rr * er + s_rt * et)
    return t[0], t[1]


def solve(n_theta, n_r):
    grid = StructuredGrid2D.mapped(
        n_theta,
        n_r,
        lambda xi, eta: (
            (R0 + (R1 - R0) * eta) * np.sin(ALPHA * xi),
            (R0 + (R1 - R0) * eta) * np.cos(ALPHA * xi),
        ),
    )
    boundary = {
        "west": Symmetry(),
        "east": NoSlip(),
        "south": Traction(lambda x, y: traction(x, y, -1)[0], lambda x, y: traction(x, y, -1)[1]),
        "north": Traction(lambda x, y: traction(x, y, +1)[0], lambda x, y: traction(x, y, +1)[1]),
    }
    flow = StokesFlow2D(grid, Newtonian(MU), boundary, options_prefix=f"wedge{n_theta}_")
    return flow, flow.solve(progress=False)


def test_wedge_outflow_second_order_and_flux():
    errors, fluxes = [], []
    for n in (8, 16, 32):
        flow, r = solve(n, 2 * n)
        ux, uy, _ = exact(r["x"], r["y"])
        scale = np.abs(np.hypot(ux, uy)).max()
        errors.append(max(np.abs(r["u"] - ux).max(), np.abs(r["v"] - uy).max()) / scale)
        # Half the wedge is solved: the orifice passes Q / 2.
        fluxes.append(flow.side_flux("south"))
        assert flow.side_flux("north") == pytest.approx(-fluxes[-1], rel=1e-9)
    orders = [math.log(errors[k] / errors[k + 1], 2) for k in range(2)]
    assert min(orders) > 1.7, (errors, orders)
    assert errors[-1] < 2e-3, errors
    assert abs(fluxes[-1] - Q / 2) < abs(fluxes[0] - Q / 2) or abs(fluxes[-1] - Q / 2) < 1e-4
    assert fluxes[-1] == pytest.approx(Q / 2, rel=2e-3), fluxes
