"""The 2D flow solver (granular.flow2d): closed forms (Poiseuille, Bingham
in a channel and a pipe), manufactured solutions on skewed grids with
strongly variable viscosity (observed orders), pressure modes, a large
viscosity contrast, bad input, and 1 vs N ranks."""

import numpy as np
import pytest
from mpi4py import MPI

import granular
from granular.flow2d import (
    Bingham,
    HerschelBulkley,
    Newtonian,
    NoSlip,
    StokesFlow2D,
    StressFree,
    StructuredGrid2D,
    Symmetry,
    Traction,
    Velocity,
)
from manufactured2d import Axisymmetric, Planar, skewed


def channel(ny, nx=10, height=1.0, grading=0.0, comm=None):
    return StructuredGrid2D.rectangle(
        0.5, height, nx, ny, grading_y=grading, cluster_y="both" if grading else "none", periodic_x=True
    )


def pipe_grid(nr, nz=10, R=1.0, length=0.5):
    """i along z (periodic), j from the wall (j = 0, r = R) to the axis
    (j = nr): counter-clockwise in (r, z)."""
    z = np.linspace(0.0, length, nz + 1)
    r = R * (1.0 - np.linspace(0.0, 1.0, nr + 1))
    Z, Rr = np.meshgrid(z, r)
    return StructuredGrid2D(np.stack([Rr, Z], axis=-1), axisymmetric=True, periodic_x=True)


def l2(err, volume):
    return float(np.sqrt(np.sum(volume * err**2) / np.sum(volume)))


def test_poiseuille_second_order():
    errors = []
    for ny in (16, 32, 64):
        f = StokesFlow2D(channel(ny), Newtonian(2.0), {"south": NoSlip(), "north": NoSlip()}, body_force=(3.0, 0.0))
        r = f.solve()
        y = r["y"]
        errors.append(l2(r["u"] - 3.0 / 4.0 * y * (1 - y), r["volume"]))
        assert np.abs(r["v"]).max() < 1e-12 and np.abs(r["p"]).max() < 1e-10
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert orders.min() > 1.9


def bingham_channel_exact(y, G, tau_y, eta_p, h=0.5):
    s = np.abs(y - h)
    yp = tau_y / G
    u = G / (2 * eta_p) * ((h - yp) ** 2 - (np.maximum(s, yp) - yp) ** 2)
    return u, yp


@pytest.mark.slow
def test_bingham_channel_against_closed_form():
    """Plug half-width tau_y / G and plug velocity G (h - y_p)^2 / (2 eta_p)
    recovered as the regularisation vanishes (continuation in gd_min)."""
    G, tau_y, eta_p = 4.0, 1.0, 1.0
    errs = []
    for gd_min in (1e-1, 1e-2, 1e-3):
        f = StokesFlow2D(
            channel(64, nx=4),
            Bingham(eta_p, tau_y, gd_min),
            {"south": NoSlip(), "north": NoSlip()},
            body_force=(G, 0.0),
        )
        r = f.solve(continuation=[1.0, 0.3, 0.1, 0.03, 0.01, 3e-3][: [1e-1, 1e-2, 1e-3].index(gd_min) * 2 + 2])
        u = r["u"][:, 0]
        y = r["y"][:, 0]
        exact, yp = bingham_channel_exact(y, G, tau_y, eta_p)
        errs.append(np.abs(u - exact).max() / exact.max())
        # The plug: where the local shear rate is below 1 % of the wall's.
        dudy = np.abs(np.gradient(u, y))
        plug = y[dudy < 0.01 * dudy.max()]
        width = plug.max() - plug.min() if plug.size else 0.0
    assert errs[0] > errs[1] > errs[2]
    assert errs[-1] < 3e-3
    assert u.max() == pytest.approx(G * (0.5 - yp) ** 2 / (2 * eta_p), rel=3e-3)
    assert width == pytest.approx(2 * yp, abs=2.5 / 64)


@pytest.mark.slow
def test_bingham_pipe_against_closed_form():
    """u(r) = G (R^2 - r^2) / (4 eta_p) - tau_y (R - r) / eta_p outside the
    plug r_p = 2 tau_y / G (axisymmetric, periodic along the axis)."""
    G, tau_y, eta_p, R = 4.0, 0.5, 1.0, 1.0
    f = StokesFlow2D(
        pipe_grid(64, nz=4), Bingham(eta_p, tau_y, 1e-3), {"south": NoSlip(), "north": Symmetry()}, body_force=(0.0, G)
    )
    r = f.solve(continuation=[1.0, 0.1, 0.01])
    rr, w = r["x"][:, 0], r["v"][:, 0]
    rp = 2 * tau_y / G
    rc = np.maximum(rr, rp)
    exact = G * (R**2 - rc**2) / (4 * eta_p) - tau_y * (R - rc) / eta_p
    assert np.abs(w - exact).max() / exact.max() < 3e-3
    assert np.abs(r["u"]).max() < 1e-10 * exact.max()


def test_herschel_bulkley_power_law_channel():
    """Power-law fluid (no yield stress), n = 0.5: u(s) = n/(n+1) (G/K)^(1/n)
    (h^(1+1/n) - s^(1+1/n)), s the distance from the centre."""
    K, n, G, h = 1.0, 0.5, 2.0, 0.5
    f = StokesFlow2D(
        channel(64, nx=4),
        HerschelBulkley(K, n, 0.0, 1e-6),
        {"south": NoSlip(), "north": NoSlip()},
        body_force=(G, 0.0),
    )
    r = f.solve(continuation=[1.0, 0.1, 0.01, 1e-3])
    s = np.abs(r["y"][:, 0] - h)
    exact = n / (n + 1) * (G / K) ** (1 / n) * (h ** (1 + 1 / n) - s ** (1 + 1 / n))
    assert np.abs(r["u"][:, 0] - exact).max() / exact.max() < 2e-3


def solve_manufactured(case, n, amplitude=0.05, comm=None):
    g = StructuredGrid2D.mapped(n, n, skewed(amplitude), axisymmetric=case.axisymmetric)
    vel = Velocity(lambda x, y: case.velocity(x, y)[0], lambda x, y: case.velocity(x, y)[1])
    tr = Traction(lambda x, y: case.traction_north(x, y)[0], lambda x, y: case.traction_north(x, y)[1])
    f = StokesFlow2D(
        g,
        Newtonian(case.eta0),
        {"west": Symmetry() if case.axisymmetric else vel, "east": vel, "south": vel, "north": tr},
        body_force=case.body_force,
        viscosity_factor=case.factor,
        comm=comm,
    )
    return f.solve()


def manufactured_errors(case, n):
    r = solve_manufactured(case, n)
    ue, ve = case.velocity(r["x"], r["y"])
    V = r["volume"]
    return (
        np.sqrt(np.sum(V * ((r["u"] - ue) ** 2 + (r["v"] - ve) ** 2)) / V.sum()),
        l2(r["p"] - case.pressure(r["x"], r["y"]), V),
    )


@pytest.mark.parametrize("case", [Planar(contrast=8.0), Axisymmetric(contrast=6.0)], ids=["planar", "axisymmetric"])
def test_manufactured_order_on_skewed_grid(case):
    """Skewed (non-orthogonal) grid, viscosity varying by e^8 (planar) or
    e^6 (axisymmetric): velocity second order (measured 1.79, 1.87 planar;
    1.80, 1.92 axisymmetric over 16-32-64), pressure at least first (1.0,
    1.2; 1.5, 1.5: the one-sided wall gradients are first order)."""
    errs = np.array([manufactured_errors(case, n) for n in (16, 32, 64)])
    orders = np.log2(errs[:-1] / errs[1:])
    assert (orders[:, 0] > 1.75).all() and orders[-1, 0] > 1.85, orders
    assert (orders[:, 1] > 0.9).all(), orders
    assert (np.diff(errs, axis=0) < 0).all()


def test_no_checkerboard_pressure():
    """The pressure of the manufactured flow has no odd-even mode: its
    difference from the mean of the four neighbours is as small as a smooth
    field's (second differences), not O(1)."""
    r = solve_manufactured(Planar(), 48, amplitude=0.0)
    p = r["p"]
    pe = Planar().pressure(r["x"], r["y"])
    inner = (slice(2, -2), slice(2, -2))

    def odd_even(q):
        return q[1:-1, 1:-1] - 0.25 * (q[2:, 1:-1] + q[:-2, 1:-1] + q[1:-1, 2:] + q[1:-1, :-2])

    assert np.abs(odd_even(p)[inner]).max() < 5 * np.abs(odd_even(pe)[inner]).max() + 1e-3


def test_viscosity_contrast_1e6_converges():
    """A stiff disc (viscosity 1e6 times the surrounding fluid) in simple
    shear: Newton converges, the disc moves rigidly (its strain rate is
    tiny) and turns at half the imposed vorticity, omega = -1/2."""
    n = 40
    g = StructuredGrid2D.rectangle(1.0, 1.0, n, n)
    disc = lambda x, y: np.where((x - 0.5) ** 2 + (y - 0.5) ** 2 < 0.2**2, 1e6, 1.0)  # noqa: E731
    shear = Velocity(lambda x, y: y - 0.5, 0.0)
    f = StokesFlow2D(
        g, Newtonian(1.0), {"west": shear, "east": shear, "south": shear, "north": shear}, viscosity_factor=disc
    )
    r = f.solve()
    # Finite-difference Jacobian entries of the unit-viscosity faces next to
    # the disc carry round-off of the 1e6 ones: Newton converges linearly.
    assert np.isfinite(r["u"]).all() and r.diagnostics["residual_norm"] < 1e-8
    x, y = r["x"], r["y"]
    h = 1.0 / n
    dudy, dudx = np.gradient(r["u"], h, h)
    dvdy, dvdx = np.gradient(r["v"], h, h)
    strain = np.sqrt(dudx**2 + dvdy**2 + 0.5 * (dudy + dvdx) ** 2)
    inside = (x - 0.5) ** 2 + (y - 0.5) ** 2 < 0.12**2
    assert strain[inside].max() < 0.02
    omega = 0.5 * (dvdx - dudy)
    assert np.mean(omega[inside]) == pytest.approx(-0.5, rel=0.02)


def test_traction_free_surface_hydrostatic():
    """A box of fluid at rest under gravity with a stress-free top: the
    pressure is hydrostatic, p = rho g (H - y), exactly."""
    g = StructuredGrid2D.mapped(12, 16, skewed(0.04))
    f = StokesFlow2D(
        g,
        Newtonian(1.0),
        {"west": NoSlip(), "east": NoSlip(), "south": NoSlip(), "north": StressFree()},
        body_force=(0.0, -9.81 * 1000),
    )
    r = f.solve()
    np.testing.assert_allclose(r["p"], 9810 * (1.0 - r["y"]), atol=1e-6 * 9810)
    assert np.abs(r["speed"]).max() < 1e-8


def test_bad_input():
    g = StructuredGrid2D.rectangle(1.0, 1.0, 4, 4)
    with pytest.raises(ValueError, match="boundary"):
        StokesFlow2D(g, Newtonian(1.0), {"west": NoSlip(), "east": NoSlip(), "south": NoSlip()})
    with pytest.raises(ValueError, match="viscosity"):
        Newtonian(-1.0)
    with pytest.raises(ValueError, match="slip_length"):
        granular.flow2d.NavierSlip(0.0)
    with pytest.raises(ValueError, match="shear_rate_min"):
        Bingham(1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="vertices"):
        StructuredGrid2D(np.zeros((3, 3, 2)))
    with pytest.raises(ValueError, match="periodic"):
        StokesFlow2D(channel(8), Newtonian(1.0), {"west": NoSlip(), "south": NoSlip(), "north": NoSlip()})


@pytest.mark.slow
def test_failure_keeps_last_good_state():
    """A solve that cannot converge (one Newton step allowed on a strongly
    nonlinear law) raises SolverError with the reason, and the state goes
    back to the last converged one."""
    granular.set_options({"snes_max_it": 1}, prefix="fail2d_")
    try:
        f = StokesFlow2D(
            channel(16, nx=4),
            Bingham(1.0, 1.0, 1e-4),
            {"south": NoSlip(), "north": NoSlip()},
            body_force=(4.0, 0.0),
            options_prefix="fail2d_",
        )
        before = f.state()
        with pytest.raises(granular.SolverError, match="did not converge") as err:
            f.solve()
        np.testing.assert_array_equal(f.state(), before)
        assert set(err.value.last_iterate) == {"u", "v", "p"}
    finally:
        granular.clear_options(["snes_max_it"], prefix="fail2d_")


def test_same_answer_on_all_ranks_and_alone():
    """Under mpirun the distributed solve equals the same solve on one rank
    (COMM_SELF) to solver tolerance; serially this compares a solve with
    itself through two solver objects."""
    world = solve_manufactured(Planar(), 24, comm=MPI.COMM_WORLD)
    alone = solve_manufactured(Planar(), 24, comm=MPI.COMM_SELF)
    for k in ("u", "v", "p"):
        np.testing.assert_allclose(world[k], alone[k], rtol=0, atol=1e-9 * np.abs(alone[k]).max())


@pytest.mark.parametrize("theta_wall", [0.5, 1.0])
@pytest.mark.slow
def test_temperature_model_chute_matches_1d(theta_wall):
    """A vertical slot, periodic along the flow, with the granular-temperature
    model (MODELS 2.5), Navier walls at a fixed theta and the pressure
    imposed: the fully developed 2D state is the 1D solver's (independent
    code: banded Newton on the slot's ODEs), converging under refinement."""
    from granular.flow2d import GranularTemperatureModel, NavierSlip
    from granular.rheology import Regularization

    b, d, p0, eta_max = 0.02, 3e-3, 2000.0, 1e5
    chute = granular.VerticalChute(
        "silo_hopper",
        half_width=b,
        model="granular_temperature",
        wall="navier",
        slip_length_factor=1.0,
        wall_temperature=theta_wall,
        regularization=Regularization(eta_max=eta_max, cap_form="smooth"),
        cells=400,
    )
    ref = chute.solve(pressure=p0)
    errors = []
    for ny in (32, 64):
        g = StructuredGrid2D.rectangle(0.01, 2 * b, 5, ny, grading_y=1.5, cluster_y="both", periodic_x=True)
        model = GranularTemperatureModel(viscosity_max=eta_max, shear_rate_min=1e-9)
        f = StokesFlow2D(
            g,
            model,
            {"south": NavierSlip(d), "north": NavierSlip(d)},
            body_force=(-1000 * 9.81, 0.0),
            pressure_reference=p0,
            theta_boundary={"south": theta_wall, "north": theta_wall},
            initial_theta=theta_wall,
        )
        r = f.solve()
        s = np.abs(r["y"][:, 0] - b)
        u1 = np.interp(s, ref["y"], ref["u"])
        th1 = np.interp(s, ref["y"], ref["theta"])
        errors.append((np.abs(-r["u"][:, 0] - u1).max() / u1.max(), np.abs(r["theta"][:, 0] - th1).max() / th1.max()))
        np.testing.assert_allclose(r["p"], p0, rtol=1e-9)
    errors = np.array(errors)
    assert (errors[1] < errors[0]).all()
    assert errors[1, 0] < 0.02 and errors[1, 1] < 2e-3


def test_mu_i_chute_approaches_1d_as_regularisation_vanishes():
    """Plain mu(I) (glass beads, no-slip walls, the pressure imposed) in a
    periodic slot: the regularised 2D state approaches the exact 1D one as
    gd_min falls (the regularisation error dominates the grid's). Below
    about gd_min = 0.1 1/s Newton fails on finer grids: the plug's stress
    hardly depends on its shear rate (see the README)."""
    from granular.flow2d import MuIViscosity

    b, p0 = 0.02, 600.0
    m = granular.materials.get("glass_beads")
    ref = granular.VerticalChute(m, half_width=b, model="mu_i", wall="no_slip", cells=400).solve(pressure=p0)
    g = StructuredGrid2D.rectangle(0.01, 2 * b, 5, 32, grading_y=1.5, cluster_y="both", periodic_x=True)
    f = StokesFlow2D(
        g,
        MuIViscosity(m.mu_i(), m.d, m.rho_p, shear_rate_min=10.0),
        {"south": NoSlip(), "north": NoSlip()},
        body_force=(-m.rho_p * 0.6 * 9.81, 0.0),
        pressure_reference=p0,
        options_prefix="mu_i_chute_",
    )
    errors = []
    for gd in (10.0, 3.0, 1.0, 0.3, 0.1):
        f.viscosity = MuIViscosity(m.mu_i(), m.d, m.rho_p, shear_rate_min=gd)
        r = f.solve()
        s = np.abs(r["y"][:, 0] - b)
        exact = np.interp(s, ref["y"], ref["u"])
        errors.append(np.abs(-r["u"][:, 0] - exact).max() / exact.max())
    assert all(a > b_ for a, b_ in zip(errors[1:-1], errors[2:]))
    assert errors[-1] < 0.025


def test_friction_walls_coulomb_sticks_and_a_wall_law_sets_the_slip():
    """Newtonian channel, periodic along the flow, the pressure imposed:
    the wall shear is G H / 2 whatever the wall. A Coulomb wall whose
    friction exceeds tau_w / p sticks (the no-slip profile); with a wall law
    mu_w(v') the slip is the v' at which mu_w = tau_w / p, v_s = v'
    sqrt(p / rho_p), and the profile is Poiseuille plus that slip."""
    from granular.flow2d import FrictionWall
    from granular.rheology import SaturatingWallFriction

    G, eta, p0, rho_p = 4.0, 1.0, 10.0, 1000.0
    grid = channel(32)
    y = grid.centroids[:, 0, 1]
    parabola = G / (2 * eta) * y * (1 - y)
    stick = StokesFlow2D(
        grid,
        Newtonian(eta),
        {"south": FrictionWall(0.5), "north": FrictionWall(0.5)},
        body_force=(G, 0.0),
        pressure_reference=p0,
        options_prefix="coulomb2d_",
    ).solve()
    noslip = StokesFlow2D(
        grid, Newtonian(eta), {"south": NoSlip(), "north": NoSlip()}, body_force=(G, 0.0), pressure_reference=p0
    ).solve()
    np.testing.assert_allclose(stick["u"], noslip["u"], atol=1e-5 * parabola.max())
    law = SaturatingWallFriction(0.5, 1.0, 1.0)
    walls = FrictionWall(law=law, rho_p=rho_p)
    f = StokesFlow2D(
        grid,
        Newtonian(eta),
        {"south": walls, "north": walls},
        body_force=(G, 0.0),
        pressure_reference=p0,
        options_prefix="walllaw2d_",
    )
    r = f.solve()
    q = (G * 0.5 / p0) / 0.5  # mu_w / mu_inf = v' / (1 + v')
    slip = q / (1 - q) * np.sqrt(p0 / rho_p)
    assert f.wall_profile("south")["slip_velocity"] == pytest.approx(np.full(10, slip), rel=1e-6)
    np.testing.assert_allclose(r["u"][:, 0], slip + parabola, rtol=0, atol=2e-3 * parabola.max())


def test_theta_from_the_wall_law():
    """The granular-temperature slot at friction walls under a stochastic
    law that gives a wall temperature, theta_w = (sigma_n / rho_p) c_2
    v'^beta_t (MODELS 3, T4.8), theta_boundary "wall_law". In the periodic
    slot the wall shear is rho g b and the normal stress the imposed
    pressure whatever the flow, so mu_w(v') = rho g b / p fixes the slip v'
    and the wall theta in closed form; and the state is the one with theta
    fixed at that value on the same walls."""
    from granular.flow2d import FrictionWall, GranularTemperatureModel, NavierSlip
    from granular.rheology import SaturatingWallFriction

    b, p0, rho, rho_p, g0 = 0.02, 2000.0, 1000.0, 1000.0, 9.81
    c, c_2, beta_t = 0.1, 20.0, 1.0
    law = SaturatingWallFriction(0.5, c, 1.0, c_2=c_2, beta_t=beta_t)
    grid = StructuredGrid2D.rectangle(0.01, 2 * b, 5, 24, grading_y=1.5, cluster_y="both", periodic_x=True)
    model = GranularTemperatureModel(viscosity_max=1e5, shear_rate_min=1e-9)
    walls = FrictionWall(law=law, rho_p=rho_p)

    def slot(theta_wall, prefix, wall=walls):
        return StokesFlow2D(
            grid,
            model,
            {"south": wall, "north": wall},
            body_force=(-rho * g0, 0.0),
            pressure_reference=p0,
            theta_boundary={"south": theta_wall, "north": theta_wall},
            initial_theta=1.0,
            options_prefix=prefix,
        )

    # Both start from the Navier-wall slot at theta 1 (from rest Newton
    # does not find the cold friction-wall state).
    navier = slot(1.0, "theta_law_navier_", NavierSlip(3e-3))
    navier.solve()
    f = slot("wall_law", "theta_law_")
    f.set_state(navier.state())
    r = f.solve()
    q = rho * g0 * b / p0 / 0.5  # mu_w / mu_inf = v' / (c + v')
    v = c * q / (1 - q)
    theta_w = p0 / rho_p * c_2 * v**beta_t
    w = f.wall_profile("south")
    np.testing.assert_allclose(np.abs(w["slip_velocity"]), v * np.sqrt(p0 / rho_p), rtol=1e-6)
    np.testing.assert_allclose(w["theta"], theta_w, rtol=1e-6)
    g = slot(theta_w, "theta_law_fixed_")
    g.set_state(navier.state())
    fixed = g.solve()
    for k in ("u", "theta", "p"):
        np.testing.assert_allclose(r[k], fixed[k], rtol=1e-6, atol=1e-9 * np.abs(fixed[k]).max())
    # Colder than the wall inside: the plug does not shear.
    assert r["theta"].min() < theta_w
    from granular.flow2d import NoSlip as _NoSlip

    with pytest.raises(ValueError, match="wall law"):
        StokesFlow2D(
            grid,
            model,
            {"south": _NoSlip(), "north": walls},
            body_force=(-rho * g0, 0.0),
            pressure_reference=p0,
            theta_boundary={"south": "wall_law"},
        )
    plain = FrictionWall(law=SaturatingWallFriction(0.5, 1.0, 1.0), rho_p=rho_p)
    with pytest.raises(ValueError, match="no wall temperature"):
        StokesFlow2D(
            grid,
            model,
            {"south": plain, "north": plain},
            body_force=(-rho * g0, 0.0),
            pressure_reference=p0,
            theta_boundary={"south": "wall_law"},
        )
    with pytest.raises(ValueError, match="theta_boundary"):
        slot("hot", "theta_law_bad_")


def test_masked_cells_are_walls():
    """Masking the top quarter of a channel gives, cell for cell, the
    channel of three quarters the height (an obstacle face is a wall face);
    a masked disc in the flow conserves mass through every column."""
    full = StokesFlow2D(
        channel(32),
        Newtonian(2.0),
        {"south": NoSlip(), "north": NoSlip()},
        body_force=(3.0, 0.0),
        mask=lambda x, y: y > 0.75,
    ).solve()
    short = StokesFlow2D(
        StructuredGrid2D.rectangle(0.5, 0.75, 10, 24, periodic_x=True),
        Newtonian(2.0),
        {"south": NoSlip(), "north": NoSlip()},
        body_force=(3.0, 0.0),
    ).solve()
    np.testing.assert_allclose(full["u"][:24], short["u"], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(full["p"][:24], short["p"], atol=1e-10)
    assert (full["u"][24:] == 0).all() and full["mask"][24:].all()
    # A disc: the flux through each column of cells is the same.
    g = StructuredGrid2D.rectangle(2.0, 1.0, 40, 20, periodic_x=True)
    r = StokesFlow2D(
        g,
        Newtonian(1.0),
        {"south": NoSlip(), "north": NoSlip()},
        body_force=(1.0, 0.0),
        mask=lambda x, y: (x - 1.0) ** 2 + (y - 0.5) ** 2 < 0.2**2,
    ).solve()
    flux = np.sum(r["u"] * (1.0 / 20), axis=0)
    np.testing.assert_allclose(flux, flux.mean(), rtol=2e-2)
    assert flux.mean() < 1.0 / 12 * 0.95  # the disc obstructs the Poiseuille flux G H^3 / (12 eta)


def startup_exact(y, t, G, eta, rho, H=1.0, terms=200):
    """Channel flow started from rest by a body force G at t = 0."""
    nu = eta / rho
    u = G / (2 * eta) * y * (H - y)
    for n in range(1, 2 * terms, 2):
        u -= (
            4
            * G
            * H**2
            / (eta * np.pi**3 * n**3)
            * np.sin(n * np.pi * y / H)
            * np.exp(-((n * np.pi / H) ** 2) * nu * t)
        )
    return u


def startup_flow(cells=64, prefix="startup_"):
    # The flow is uniform along the (periodic) channel: 4 cells along it
    # give the same profile as more, at a fraction of the cost per step.
    return StokesFlow2D(
        channel(cells, nx=4),
        Newtonian(1.0),
        {"south": NoSlip(), "north": NoSlip()},
        body_force=(4.0, 0.0),
        density=1.0,
        options_prefix=prefix,
    )


@pytest.mark.slow
def test_transient_startup_first_order_in_time():
    """Backward-Euler steps (step(dt), PETSc TS) of the channel started from
    rest by a body force: against the series solution, first order in dt
    (grid error kept small by 64 cells); the clock follows the steps."""
    G, eta, rho = 4.0, 1.0, 1.0
    t_end = 0.05
    errors = []
    for n_steps in (10, 20, 40):
        f = startup_flow()
        for _ in range(n_steps):
            rep = f.step(t_end / n_steps)
        assert rep["time_steps"] == 1 and f.time == pytest.approx(t_end, rel=1e-12)
        s = f.state()
        y = f.grid.centroids[:, 0, 1]
        errors.append(np.abs(s[:, 0, 0] - startup_exact(y, t_end, G, eta, rho)).max())
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert (orders > 0.85).all() and (orders < 1.2).all(), orders
    with pytest.raises(ValueError, match="density"):
        StokesFlow2D(channel(8), Newtonian(1.0), {"south": NoSlip(), "north": NoSlip()}).step(0.1)


def test_transient_reports_each_step_and_stops_on_the_callers_error():
    """advance()'s on_step sees every accepted step (times rising to the end,
    counts 1..n, as on the progress bar); an exception from it stops the
    run, propagates, and leaves the state and the clock where they were."""
    f = startup_flow(8, prefix="on_step_")
    seen = []
    rep = f.advance(0.01, 0.002, on_step=lambda t, n: seen.append((t, n)))
    assert [n for _, n in seen] == list(range(1, rep["time_steps"] + 1)) and rep["time_steps"] == 5
    np.testing.assert_allclose([t for t, _ in seen], 0.002 * np.arange(1, 6), rtol=1e-12)
    before, clock = f.state(), f.time

    class Stop(Exception):
        pass

    def stop(t, n):
        if n == 2:
            raise Stop(f"stopped at step {n}")

    with pytest.raises(Stop, match="step 2"):
        f.advance(0.01, 0.002, on_step=stop)
    np.testing.assert_array_equal(f.state(), before)
    assert f.time == clock
    # And the next run goes on normally from there.
    assert f.advance(0.004, 0.002)["time_steps"] == 2
    with pytest.raises(ValueError, match="on_step"):
        f.advance(0.01, 0.002, on_step="every step")


@pytest.mark.slow
def test_transient_bdf2_second_order_in_time():
    """advance(..., "bdf2") (PETSc TSBDF): the time error against a run of 320
    steps on the same grid (its own time error 64 times below that of the
    finest run measured) falls as dt^2; backward Euler's as dt; the
    semi-discrete solution is the series solution to the grid error."""
    t_end = 0.05

    def run(method, n):
        f = startup_flow(32)
        rep = f.advance(t_end, t_end / n, method)
        assert rep["time_steps"] == n and rep["rejected_steps"] == 0 and f.time == pytest.approx(t_end)
        return f.state()[:, 0, 0]

    ref = run("bdf2", 320)
    y = startup_flow(32).grid.centroids[:, 0, 1]
    assert np.abs(ref - startup_exact(y, t_end, 4.0, 1.0, 1.0)).max() < 5e-4
    for method, expected in (("bdf2", 2.0), ("beuler", 1.0)):
        errors = [np.abs(run(method, n) - ref).max() for n in (10, 20, 40)]
        orders = np.log2(np.array(errors[:-1]) / errors[1:])
        assert (np.abs(orders - expected) < 0.25).all(), (method, orders)
    # The steady solver is untouched by the transient's (they share the
    # grid): Newton after advance() finds the Poiseuille state, and the
    # transient after it goes on from there.
    f = startup_flow(8)
    f.advance(0.01, 0.005)
    steady = f.solve()["u"][:, 0]
    y = f.grid.centroids[:, 0, 1]
    np.testing.assert_allclose(steady, 4.0 / 2 * y * (1 - y), atol=0.01)
    f.advance(0.01, 0.005)
    np.testing.assert_allclose(f.state()[:, 0, 0], steady, rtol=1e-8)
    with pytest.raises(ValueError, match="method"):
        f.advance(0.1, 0.01, "rk4")
    with pytest.raises(ValueError, match="duration"):
        f.advance(-0.1, 0.01)


@pytest.mark.slow
def test_transient_temperature_model_reaches_the_steady_state():
    """The granular-temperature slot of test_temperature_model_chute_matches_1d
    started from rest at the wall theta, integrated by adaptive BDF2 (PETSc
    TS options under the solver's prefix): it settles on the state Newton
    finds for the steady equations, to the adaptor's accuracy; the early
    flow is far from it."""
    from granular.flow2d import GranularTemperatureModel, NavierSlip

    b, d, p0, th = 0.02, 3e-3, 2000.0, 1.0
    g = StructuredGrid2D.rectangle(0.01, 2 * b, 5, 24, grading_y=1.5, cluster_y="both", periodic_x=True)
    model = GranularTemperatureModel(viscosity_max=1e5, shear_rate_min=1e-9)

    def slot(prefix):
        return StokesFlow2D(
            g,
            model,
            {"south": NavierSlip(d), "north": NavierSlip(d)},
            body_force=(-1000 * 9.81, 0.0),
            pressure_reference=p0,
            theta_boundary={"south": th, "north": th},
            initial_theta=th,
            options_prefix=prefix,
        )

    steady = slot("slot_steady_").solve()
    granular.set_options({"ts_adapt_type": "basic", "ts_rtol": 1e-3, "ts_atol": 1e-6}, prefix="slot_transient_")
    try:
        f = slot("slot_transient_")
        early = f.advance(1.0, 1e-3)
        s = f.state()
        assert np.abs(s[..., 0] - steady["u"]).max() > 0.2 * np.abs(steady["u"]).max()
        late = f.advance(999.0, 1e-3)
    finally:
        granular.clear_options(["ts_adapt_type", "ts_rtol", "ts_atol"], prefix="slot_transient_")
    s = f.state()
    assert early["time_steps"] > 10 and late["time_steps"] < 200
    assert f.time == pytest.approx(1000.0)
    np.testing.assert_allclose(s[..., 0], steady["u"], atol=1e-6 * np.abs(steady["u"]).max())
    np.testing.assert_allclose(np.exp(s[..., 3]), steady["theta"], rtol=1e-6)
    assert late["residual_norm"] < 1e-6 * early["residual_norm"]


def test_solvers_may_be_freed_at_different_times_on_different_ranks():
    """Python may free a solver on one rank long before another (a
    reference cycle kept by a caught exception on one rank only is
    enough). Every solve and step drops its LU factors on more than one
    rank, so that freeing a solver has nothing collective left to do: here
    rank 0 keeps its solver while the others free theirs, and all go on to
    a new solve (before, MUMPS's clean-up on one rank waited for the
    others and the run hung)."""
    import gc

    comm = MPI.COMM_WORLD
    f = startup_flow(8, prefix="uneven_")
    f.solve()
    f.step(0.01)
    kept = [f] if comm.rank == 0 else []
    del f
    gc.collect()
    g = startup_flow(8, prefix="uneven_")
    r = g.solve()
    comm.Barrier()
    kept.clear()
    gc.collect()
    y = g.grid.centroids[:, 0, 1]
    np.testing.assert_allclose(r["u"][:, 0], 4.0 / 2 * y * (1 - y), atol=0.01)


# Ghia, Ghia & Shin (1982), lid-driven cavity at Re = 100: u along the
# vertical centre line x = 1/2 (lid velocity 1 at y = 1).
GHIA_RE100 = [
    (0.9766, 0.84123),
    (0.9531, 0.68717),
    (0.8516, 0.23151),
    (0.7344, 0.00332),
    (0.6172, -0.13641),
    (0.5000, -0.20581),
    (0.4531, -0.21090),
    (0.2813, -0.15662),
    (0.1719, -0.10150),
    (0.1016, -0.06434),
    (0.0547, -0.03717),
]


@pytest.mark.slow
def test_inertia_lid_driven_cavity_against_ghia():
    """Navier-Stokes (inertia on) in the lid-driven cavity at Re = 100
    against the benchmark of Ghia, Ghia & Shin (their 129^2 grid's values
    are good to about 3e-3): within that from 32^2 cells on, much further on
    16^2; without inertia the flow is the Stokes one (symmetric about
    x = 1/2)."""
    errors = []
    for n in (16, 32, 64):
        g = StructuredGrid2D.rectangle(1.0, 1.0, n, n)
        walls = {"south": NoSlip(), "west": NoSlip(), "east": NoSlip(), "north": Velocity(1.0, 0.0)}
        r = StokesFlow2D(g, Newtonian(0.01), walls, density=1.0, inertia=True, options_prefix=f"ghia{n}_").solve()
        y = r["y"][:, 0]
        centre = 0.5 * (r["u"][:, n // 2 - 1] + r["u"][:, n // 2])
        errors.append(max(abs(np.interp(yy, y, centre) - uu) for yy, uu in GHIA_RE100))
        assert "with inertia" in r.meta["model_level"]
    assert errors[0] > 2 * errors[1] and max(errors[1:]) < 6e-3, errors
    stokes = StokesFlow2D(StructuredGrid2D.rectangle(1.0, 1.0, 32, 32), Newtonian(0.01), walls).solve()
    np.testing.assert_allclose(stokes["v"], -stokes["v"][:, ::-1], atol=1e-10)
    with pytest.raises(ValueError, match="density"):
        StokesFlow2D(g, Newtonian(0.01), walls, inertia=True)
