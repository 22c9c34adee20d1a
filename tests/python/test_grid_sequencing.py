"""Grid sequencing of the 2D solver (granular.flow2d.sequence): nested
coarser grids, the bilinear prolongation, and the silo solved by
continuation on a coarse grid then Newton on the finer ones, to the same
state as the continuation on the fine grid."""

import numpy as np
import pytest

import granular
from granular.flow2d import StructuredGrid2D
from granular.flow2d.sequence import coarsened, hierarchy, prolong


def test_coarser_grids_are_nested():
    g = StructuredGrid2D.mapped(
        8, 12, lambda xi, eta: (xi + 0.1 * eta**2, eta + 0.05 * np.sin(3 * xi)), axisymmetric=True
    )
    c = coarsened(g)
    assert (c.nx, c.ny) == (4, 6) and c.axisymmetric
    np.testing.assert_array_equal(c.vertices, g.vertices[::2, ::2])
    # On a rectangle (straight faces either way) a coarse cell is the union of 2 x 2 fine ones.
    r = StructuredGrid2D.rectangle(2.0, 1.0, 8, 6, grading_y=1.5, cluster_y="both")
    np.testing.assert_allclose(coarsened(r).volumes, r.volumes.reshape(3, 2, 4, 2).sum(axis=(1, 3)), rtol=1e-12)
    assert [(h.nx, h.ny) for h in hierarchy(g, 5)] == [(4, 6), (8, 12)]  # 2 x 3 would be below 4 x 4
    with pytest.raises(ValueError, match="even"):
        coarsened(StructuredGrid2D.rectangle(1.0, 1.0, 5, 4))
    with pytest.raises(ValueError, match="levels"):
        hierarchy(g, 0)


def test_prolongation_is_exact_for_linear_fields_inside():
    nx, ny = 6, 5
    J, I = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    # Cell centres of the coarse grid at (I + 1/2) / nx; of the fine at (i + 1/2) / (2 nx).
    coarse = np.stack([2.0 + 3.0 * (I + 0.5) / nx - 1.5 * (J + 0.5) / ny, (J + 0.5) / ny], axis=-1)
    fine = prolong(coarse)
    j, i = np.meshgrid(np.arange(2 * ny), np.arange(2 * nx), indexing="ij")
    exact = np.stack([2.0 + 3.0 * (i + 0.5) / (2 * nx) - 1.5 * (j + 0.5) / (2 * ny), (j + 0.5) / (2 * ny)], axis=-1)
    inner = (slice(1, -1), slice(1, -1))
    np.testing.assert_allclose(fine[inner], exact[inner], atol=1e-13)
    # Periodic along x: no boundary rows in i, the mean is kept.
    periodic = prolong(np.sin(2 * np.pi * (I + 0.5) / nx)[..., None], periodic_x=True)
    assert periodic.mean() == pytest.approx(0.0, abs=1e-14)


@pytest.mark.slow
def test_silo_by_grid_sequencing():
    """16 x 80 cells by default in two levels: the outlet ramp on 8 x 40,
    then Newton on 16 x 80 from the prolongated state, in a few
    iterations; the result solves the fine grid's equations (its residual
    at round-off against the forcing) and discharges what the outlet
    imposes."""
    silo = granular.Silo(cells=(16, 80), options_prefix="seq_silo_")
    r = silo.solve()
    levels = r.meta["solver_statistics"]["levels"]
    assert [lv["cells"] for lv in levels] == [[8, 40], [16, 80]]
    assert levels[0]["ramp"] and not levels[1]["ramp"]
    assert levels[1]["newton_iterations"] <= 12
    assert all(lv["time_s"] > 0 for lv in levels)
    assert r.meta["solver_statistics"]["linear_solver"] == "lu"
    residual = np.linalg.norm(silo.flow._solver.residual())
    assert residual < 1e-6 * r.diagnostics["newton_iterations"] and residual < 1e-6
    assert r.diagnostics["discharge_rate"] == pytest.approx(1000.0 * 0.05 * np.pi * silo.outlet_radius**2, rel=1e-3)
    # Grids with no coarser one of at least Silo.COARSEST keep one level (the ramp on the grid itself).
    for cells in ((8, 40), (12, 60)):
        assert len(hierarchy(granular.Silo(cells=cells).grid, 64, min_cells=granular.Silo.COARSEST)) == 1
    with pytest.raises(ValueError, match="levels"):
        silo.solve(levels=0)


@pytest.mark.slow
def test_a_failed_step_does_not_poison_the_next_solves():
    """A step far too large for Newton (the silo's velocities scaled by
    1e5 at once) ends in a failed factorisation; the next solve, from the
    good state, must converge (it stopped at once with a PETSc error while
    the preconditioner kept its error state)."""
    from granular.errors import SolverError
    from granular.flow2d import Velocity

    silo = granular.Silo(cells=(8, 40), options_prefix="seq_jump_")
    silo._rest()
    V = silo.outlet_velocity
    silo.flow.set_boundary("south", Velocity(0.0, -1e-4 * V))
    silo.flow.solve()
    good = silo.flow.state()
    jump = good.copy()
    jump[..., :2] *= 1e5
    silo.flow.set_state(jump)
    silo.flow.set_boundary("south", Velocity(0.0, -V))
    with pytest.raises(SolverError) as failed:
        silo.flow.solve(pseudo_transient_steps=0)
    if silo.flow.comm.size == 1:  # on more ranks the line search gives up first
        assert "DIVERGED_LINEAR_SOLVE" in str(failed.value)
    silo.flow.set_state(good)
    silo.flow.set_boundary("south", Velocity(0.0, -3e-4 * V))
    assert silo.flow.solve(pseudo_transient_steps=0).diagnostics["newton_iterations"] <= 10
