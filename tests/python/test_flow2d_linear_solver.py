"""The 2D solver's block preconditioner (-<prefix>linear_solver fieldsplit:
FGMRES with a Schur factorisation of the saddle point, BoomerAMG on the
blocks) against MUMPS's LU: the same solutions to solver tolerance on
planar and axisymmetric grids, periodic channels, obstacles and the
granular-temperature silo; the fall-back to LU when its Krylov solve
fails; the option's validation. Runs serially and under mpirun -n 2 (the
preconditioner's splits and its Schur approximation are per rank)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import granular
from granular.flow2d import Bingham, Newtonian, NoSlip, StokesFlow2D, StructuredGrid2D, Velocity
from granular.flow2d.sequence import prolong

_count = itertools.count()


def _prefix(options: dict) -> str:
    """A fresh options prefix holding `options` (tests do not share any)."""
    prefix = f"t_ls{next(_count)}_"
    granular.set_options(options, prefix=prefix)
    return prefix


def _box(solver: str, n: int = 16, mask=None, **options):
    g = StructuredGrid2D.rectangle(1.0, 1.0, n, n)
    flow = StokesFlow2D(
        g,
        Newtonian(1.0),
        {"south": NoSlip(), "north": Velocity(1.0, 0.0), "west": NoSlip(), "east": NoSlip()},
        mask=mask,
        options_prefix=_prefix({"linear_solver": solver, **options}),
    )
    return flow, flow.solve()


def _velocity_difference(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a[..., :2] - b[..., :2])) / np.max(np.abs(a[..., :2])))


def test_lid_driven_box_same_as_lu():
    lu_flow, lu = _box("lu")
    fs_flow, fs = _box("fieldsplit")
    assert lu.meta["solver_statistics"]["linear_solver"] == "lu"
    assert fs.meta["solver_statistics"]["linear_solver"] == "fgmres-fieldsplit"
    # Krylov iterations: more than one a Newton step (it is iterative),
    # and few (the Schur approximation is spectrally equivalent for Stokes).
    newton, krylov = fs.diagnostics["newton_iterations"], fs.diagnostics["linear_iterations"]
    assert newton < krylov <= 40 * newton
    assert _velocity_difference(lu_flow.state(), fs_flow.state()) < 1e-7


def test_box_with_an_obstacle_same_as_lu():
    def obstacle(x, y):
        return (np.abs(x - 0.5) < 0.2) & (np.abs(y - 0.4) < 0.15)

    lu_flow, _ = _box("lu", mask=obstacle)
    fs_flow, fs = _box("fieldsplit", mask=obstacle)
    assert fs.meta["solver_statistics"]["linear_solver"] == "fgmres-fieldsplit"
    assert _velocity_difference(lu_flow.state(), fs_flow.state()) < 1e-7


def test_periodic_bingham_channel_matches_the_closed_form():
    # Walls at y = 0 and 1, plastic viscosity 1, driving gradient 1, yield
    # stress 0.1: a plug of half-width 0.1 (regularised at gd_min 1e-3).
    g = StructuredGrid2D.rectangle(0.5, 1.0, 5, 40, periodic_x=True)
    r = StokesFlow2D(
        g,
        Bingham(1.0, 0.1, 1e-3),
        {"south": NoSlip(), "north": NoSlip()},
        body_force=(1.0, 0.0),
        options_prefix=_prefix({"linear_solver": "fieldsplit"}),
    ).solve()
    assert r.meta["solver_statistics"]["linear_solver"] == "fgmres-fieldsplit"
    y = r["y"][:, 0]
    s, yp = np.abs(y - 0.5), 0.1
    exact = 0.5 * ((0.5 - yp) ** 2 - (np.maximum(s, yp) - yp) ** 2)
    assert np.max(np.abs(r["u"][:, 0] - exact)) < 2e-3 * exact.max()


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_temperature_silo_from_a_coarse_state_same_as_lu():
    # The silo of Table 3.1 (axisymmetric, granular temperature): Newton on
    # 16 x 40 from the prolongated 8 x 20 state, with either solver.
    coarse = granular.Silo(cells=(8, 20), options_prefix=_prefix({}))
    coarse.solve(progress=False)
    states, stats = {}, {}
    for solver in ("lu", "fieldsplit"):
        silo = granular.Silo(cells=(16, 40), options_prefix=_prefix({"linear_solver": solver}))
        silo.flow.set_boundary("south", Velocity(0.0, -silo.outlet_velocity))
        silo.flow.set_state(prolong(coarse.flow.state()))
        r = silo.flow.solve(pseudo_transient_steps=0)
        states[solver], stats[solver] = silo.flow.state(), r
    assert stats["fieldsplit"].meta["solver_statistics"]["linear_solver"] == "fgmres-fieldsplit"
    assert stats["fieldsplit"].diagnostics["newton_iterations"] <= stats["lu"].diagnostics["newton_iterations"] + 2
    assert _velocity_difference(states["lu"], states["fieldsplit"]) < 1e-6
    # ln theta too
    assert np.max(np.abs(states["lu"][..., 3] - states["fieldsplit"][..., 3])) < 1e-6


def test_failed_krylov_solve_falls_back_to_lu():
    lu_flow, _ = _box("lu")
    flow, r = _box("fieldsplit", ksp_max_it=2)
    assert r.meta["solver_statistics"]["linear_solver"] == "lu (after fgmres-fieldsplit failed)"
    assert _velocity_difference(lu_flow.state(), flow.state()) < 1e-9


@pytest.mark.parametrize(
    "options, match",
    [
        ({"linear_solver": "cg"}, "linear_solver = cg: auto, lu or fieldsplit"),
        ({"linear_solver": "fieldsplit", "jacobian": "fd"}, "needs the exact Jacobian"),
    ],
)
def test_bad_linear_solver_option_is_refused(options, match):
    g = StructuredGrid2D.rectangle(1.0, 1.0, 4, 4)
    with pytest.raises(ValueError, match=match):
        StokesFlow2D(
            g,
            Newtonian(1.0),
            {"south": NoSlip(), "north": Velocity(1.0, 0.0), "west": NoSlip(), "east": NoSlip()},
            options_prefix=_prefix(options),
        )
