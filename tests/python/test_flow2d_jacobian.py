"""The exact Jacobian of the 2D solver (forward-mode differentiation of the
residual, cpp/fv/flow2d_jacobian.cpp) against coloured finite differences
of the same residual, for every viscosity model and boundary kind, masked
cells, planar and axisymmetric grids; and the transient's shifted Jacobian
through Newton's counts on a linear problem."""

import numpy as np
import pytest

from granular.flow2d import (
    Bingham,
    FrictionWall,
    GranularTemperatureModel,
    HerschelBulkley,
    MuIViscosity,
    NavierSlip,
    Newtonian,
    NoSlip,
    StokesFlow2D,
    StressFree,
    StructuredGrid2D,
    Symmetry,
    Traction,
    Velocity,
)

# Finite differences carry errors of about sqrt(machine epsilon) relative to
# the row; a wrong derivative anywhere shows as O(1e-3) or more.
TOL = 2e-5


def skewed_box(nx=10, ny=8, axisymmetric=False):
    def mapping(xi, eta):
        x = xi + 0.08 * np.sin(np.pi * xi) * np.sin(2 * np.pi * eta)
        y = eta + 0.06 * np.sin(2 * np.pi * xi) * np.sin(np.pi * eta)
        return (0.2 + x if axisymmetric else x), y

    return StructuredGrid2D.mapped(nx, ny, mapping, axisymmetric=axisymmetric)


def smooth_state(flow, p0=50.0, theta0=None):
    """A state with flow through every face in one direction (so that no
    upwind choice sits on its switch) and a positive pressure."""
    x, y = flow.grid.centroids[..., 0], flow.grid.centroids[..., 1]
    s = np.zeros((flow.grid.ny, flow.grid.nx, 4 if flow.thermal else 3))
    s[..., 0] = 1.0 + 0.3 * np.sin(2.1 * x + 0.4) * np.cos(1.7 * y)
    s[..., 1] = 0.6 + 0.25 * np.cos(1.3 * x) * np.sin(2.3 * y + 0.2)
    s[..., 2] = p0 * (1.0 + 0.2 * np.sin(1.1 * x + 0.7 * y))
    if flow.thermal:
        s[..., 3] = np.log(theta0 * (1.0 + 0.3 * np.cos(1.9 * x - 0.8 * y)))
    flow.set_state(s)
    return flow


def box_flow(viscosity, south, north=None, west=None, east=None, axisymmetric=False, **kw):
    boundary = {
        "south": south,
        "north": north or StressFree(),
        "west": west or (Symmetry() if axisymmetric else Velocity(1.0, 0.5)),
        "east": east or StressFree(),
    }
    return StokesFlow2D(skewed_box(axisymmetric=axisymmetric), viscosity, boundary, body_force=(0.3, -2.0), **kw)


@pytest.mark.parametrize(
    "name, viscosity",
    [
        ("newtonian", Newtonian(2.0)),
        ("bingham", Bingham(1.0, 0.5, 0.05)),
        ("herschel_bulkley", HerschelBulkley(1.5, 0.6, 0.3, 0.05)),
        ("mu_i", None),
    ],
)
@pytest.mark.parametrize("axisymmetric", [False, True])
def test_exact_jacobian_every_viscosity(name, viscosity, axisymmetric):
    if viscosity is None:
        from granular.rheology import MuI

        viscosity = MuIViscosity(MuI(0.38, 0.64, 0.28), 1e-3, 2500.0, shear_rate_min=0.5, viscosity_max=1e3)
    flow = smooth_state(
        box_flow(viscosity, NoSlip(), axisymmetric=axisymmetric, options_prefix=f"jac_{name}_{int(axisymmetric)}_")
    )
    assert flow._solver.exact_jacobian
    assert flow.check_jacobian() < TOL


@pytest.mark.parametrize("wall", ["navier", "coulomb", "wall_law", "wall_law_I", "symmetry", "traction", "moving"])
def test_exact_jacobian_every_boundary(wall):
    from granular.rheology import SaturatingWallFriction

    law = SaturatingWallFriction(0.5, 0.3, 1.0)
    south = {
        "navier": NavierSlip(0.05, u=0.2),
        "coulomb": FrictionWall(0.05),
        "wall_law": FrictionWall(law=law, rho_p=2500.0),
        "wall_law_I": FrictionWall(law=law, rho_p=2500.0, d=1e-3),
        "symmetry": Symmetry(),
        "traction": Traction(0.5, -3.0),
        "moving": Velocity(0.4, 0.1),
    }[wall]
    flow = smooth_state(
        box_flow(Bingham(1.0, 0.3, 0.1), south, north=NavierSlip(0.1), options_prefix=f"jac_wall_{wall}_")
    )
    assert flow.check_jacobian() < TOL


@pytest.mark.parametrize("theta_wall", ["fixed", "insulated", "wall_law"])
def test_exact_jacobian_temperature_model(theta_wall):
    from granular.rheology import SaturatingWallFriction

    law = SaturatingWallFriction(0.5, 0.1, 1.0, c_2=20.0, beta_t=1.0)
    model = GranularTemperatureModel(d=3e-3, viscosity_max=1e4, shear_rate_min=1e-2)
    south = FrictionWall(law=law, rho_p=1000.0) if theta_wall == "wall_law" else NavierSlip(3e-3)
    theta = {"fixed": {"south": 0.5}, "insulated": {}, "wall_law": {"south": "wall_law"}}[theta_wall]
    flow = smooth_state(
        box_flow(model, south, theta_boundary=theta, options_prefix=f"jac_theta_{theta_wall}_"), p0=500.0, theta0=0.8
    )
    assert flow.check_jacobian() < TOL


def test_exact_jacobian_masked_cells_and_periodic_grid():
    # nx = 12 is not a multiple of the stencil's five colours: the
    # comparison colours the matrix graph instead of the DMDA.
    g = StructuredGrid2D.rectangle(2.0, 1.0, 12, 10, periodic_x=True)
    flow = StokesFlow2D(
        g,
        Bingham(1.0, 0.2, 0.1),
        {"south": NoSlip(), "north": FrictionWall(0.3)},
        body_force=(1.0, 0.0),
        mask=lambda x, y: (x - 1.0) ** 2 + (y - 0.5) ** 2 < 0.25**2,
        pressure_reference=20.0,
        options_prefix="jac_mask_",
    )
    smooth_state(flow, p0=20.0)
    s = flow.state()
    s[flow.mask] = 0.0
    flow.set_state(s)
    assert flow.check_jacobian() < TOL


def test_exact_jacobian_gives_one_newton_step_on_linear_problems():
    """Newtonian Stokes flow is linear: with the exact Jacobian Newton
    converges in one step, steady and in each step of the transient (whose
    Jacobian carries the integrator's shift); coloured differences take
    two."""
    import granular

    g = StructuredGrid2D.rectangle(0.5, 1.0, 10, 16, periodic_x=True)
    counts = {}
    for kind in ("exact", "fd"):
        granular.set_options({"jacobian": kind}, prefix=f"jac_linear_{kind}_")
        flow = StokesFlow2D(
            g,
            Newtonian(1.0),
            {"south": NoSlip(), "north": NoSlip()},
            body_force=(4.0, 0.0),
            density=1.0,
            options_prefix=f"jac_linear_{kind}_",
        )
        steps = [flow.step(0.01)["newton_iterations"] for _ in range(3)]
        counts[kind] = steps + [flow.solve().diagnostics["newton_iterations"]]
    assert counts["exact"] == [1, 1, 1, 1]
    assert sum(counts["fd"]) > sum(counts["exact"])


@pytest.mark.parametrize("thermal", [False, True])
def test_exact_jacobian_with_inertia(thermal):
    if thermal:
        model = GranularTemperatureModel(d=3e-3, viscosity_max=1e4, shear_rate_min=1e-2)
        flow = box_flow(
            model, NavierSlip(3e-3), theta_boundary={"south": 0.5}, inertia=True, options_prefix="jac_inertia_theta_"
        )
        smooth_state(flow, p0=500.0, theta0=0.8)
    else:
        flow = smooth_state(
            box_flow(Newtonian(0.05), NoSlip(), density=2.0, inertia=True, options_prefix="jac_inertia_")
        )
    assert flow.check_jacobian() < TOL


def test_exact_jacobian_mu_i_floor_inertia_free_outlet():
    """mu(I) with its viscosity floor and inertia, a free outlet over part
    of the bottom (SiloDischarge's equations), pressures of both signs (the
    smoothed positive part of p) and the inertial Rhie-Chow coefficient."""
    from granular.rheology import MuI

    mu_i = MuIViscosity(
        MuI(0.38, 0.64, 0.28), 1e-3, 1500.0, 0.1, viscosity_max=50.0, viscosity_min=0.02, pressure_smoothing=2.0
    )
    flow = box_flow(
        mu_i,
        [StressFree(where=lambda x, y: x < 0.4), NoSlip()],
        density=1500.0,
        inertia=True,
        options_prefix="jac_discharge_",
    )
    smooth_state(flow, p0=50.0)
    s = flow.state()
    s[:2, :3, 2] = -5.0  # cells at zero-pressure (free-fall) conditions
    flow.set_state(s)
    assert flow.check_jacobian() < TOL


def test_merged_directions_fewer_than_the_box_colouring():
    # Directions no equation couples together are merged (fewer derivatives
    # per pass); the comparisons above then check the merged assembly. How
    # many merge depends on the farthest reach of any row (traction sides,
    # which extrapolate with cell gradients, reach further): never more
    # than the box colouring's 25 per unknown, and for the silo (walls,
    # axis, inflow and outlet) two thirds of them.
    import granular

    flow = box_flow(Bingham(1.0, 0.3, 0.1), NoSlip(), options_prefix="jac_merged_")
    assert flow.jacobian_directions <= 75
    # The same matrix as the box colouring's: the same Newton path.
    granular.set_options({"jacobian_merge_directions": 0}, prefix="jac_unmerged_silo_")
    runs = []
    for prefix in ("jac_merged_silo_", "jac_unmerged_silo_"):
        silo = granular.Silo(cells=(6, 30), options_prefix=prefix)
        runs.append((silo.flow.jacobian_directions, silo.solve()))
    (merged, a), (unmerged, b) = runs
    assert merged <= 70 and unmerged == 100
    assert [lv["newton_iterations"] for lv in a.meta["solver_statistics"]["levels"]] == [
        lv["newton_iterations"] for lv in b.meta["solver_statistics"]["levels"]
    ]
    for name in ("u", "v", "p"):
        scale = np.abs(b[name]).max()
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("nx", [2, 3, 7])
def test_exact_jacobian_periodic_grid_narrower_or_off_the_periods(nx):
    # The seeds repeat with periods of 3 to 5 cells; a periodic direction of
    # nx cells that none divides, or narrower than the stencil (cells
    # reached both ways round), must still give every entry.
    g = StructuredGrid2D.rectangle(0.5 * nx, 1.0, nx, 6, periodic_x=True)
    flow = StokesFlow2D(
        g,
        Bingham(1.0, 0.2, 0.1),
        {"south": NoSlip(), "north": FrictionWall(0.3)},
        body_force=(1.0, -0.5),
        pressure_reference=20.0,
        options_prefix=f"jac_periodic_{nx}_",
    )
    smooth_state(flow, p0=20.0)
    assert flow.check_jacobian() < TOL
