"""The 2D solver's state kept distributed: prolongation from the nested
coarser grid (each rank fetching only what its cells need) equal to
granular.flow2d.sequence.prolong on the whole state, snapshots and their
restore, the velocity scaled in place; their errors. Serially and under
mpirun (the partitions of the coarse and the fine grid differ)."""

from __future__ import annotations

import numpy as np
import pytest

from granular.flow2d import Newtonian, NoSlip, StokesFlow2D, StructuredGrid2D, Velocity
from granular.flow2d.sequence import coarsened, prolong


def _flow(grid: StructuredGrid2D, prefix: str) -> StokesFlow2D:
    sides = {"south": NoSlip(), "north": Velocity(1.0, 0.0)}
    if not grid.periodic_x:
        sides.update(west=NoSlip(), east=NoSlip())
    return StokesFlow2D(grid, Newtonian(1.0), sides, options_prefix=prefix)


@pytest.mark.parametrize(
    "grid",
    [
        StructuredGrid2D.rectangle(1.0, 1.0, 20, 12),
        StructuredGrid2D.rectangle(1.0, 1.0, 20, 14, periodic_x=True),
        StructuredGrid2D.rectangle(0.5, 2.0, 8, 30, axisymmetric=True),
    ],
    ids=["planar", "periodic", "axisymmetric"],
)
def test_prolong_from_equals_the_prolongation_of_the_whole_state(grid):
    coarse = _flow(coarsened(grid), "t_state_coarse_")
    state = np.random.default_rng(7).standard_normal((coarse.grid.ny, coarse.grid.nx, 3))
    coarse.set_state(state)
    fine = _flow(grid, "t_state_fine_")
    fine.prolong_from(coarse)
    # The same arithmetic in the same order: equal to the last bit.
    assert np.array_equal(fine.state(), prolong(state, periodic_x=grid.periodic_x))


def test_prolong_from_refuses_grids_that_are_not_nested():
    coarse = _flow(StructuredGrid2D.rectangle(1.0, 1.0, 10, 5), "t_state_c2_")
    fine = _flow(StructuredGrid2D.rectangle(1.0, 1.0, 20, 12), "t_state_f2_")
    with pytest.raises(ValueError, match="nested grid half as fine"):
        fine.prolong_from(coarse)
    with pytest.raises(ValueError, match="coarse must be a StokesFlow2D"):
        fine.prolong_from(np.zeros((5, 10, 3)))


def test_snapshot_restore_and_scale_velocity():
    flow = _flow(StructuredGrid2D.rectangle(1.0, 1.0, 8, 6), "t_state_s_")
    state = np.random.default_rng(3).standard_normal((6, 8, 3))
    flow.set_state(state)
    flow.time = 2.5
    saved = flow.snapshot()
    assert saved.time == 2.5
    flow.scale_velocity(-0.5)
    scaled = flow.state()
    assert np.array_equal(scaled[..., :2], -0.5 * state[..., :2])
    assert np.array_equal(scaled[..., 2], state[..., 2])
    flow.set_state(np.zeros_like(state))
    flow.time = 7.0
    flow.restore(saved)
    assert np.array_equal(flow.state(), state) and flow.time == 2.5
    other = _flow(StructuredGrid2D.rectangle(1.0, 1.0, 4, 6), "t_state_o_")
    with pytest.raises(ValueError, match="a snapshot of another solver"):
        other.restore(saved)
    with pytest.raises(ValueError, match="snapshot must come from"):
        flow.restore(state)
    with pytest.raises(ValueError, match="factor"):
        flow.scale_velocity(float("nan"))
