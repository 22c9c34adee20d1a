"""Grid sequencing (nested iteration) for the 2D solver: the coarser grids
of a mapped grid, and the prolongation of a cell-centred state from one
grid to the next finer.

Coarser grids take every second vertex of the finer one in each
direction, so that the grids are nested (a coarse cell is the union of
2 x 2 fine cells) and follow the same mapping, grading and walls. The
prolongation is the cell-centred bilinear one in logical coordinates
(weights 9/16, 3/16, 3/16, 1/16 from the four coarse cells nearest a
fine one; constant beyond the boundary rows), applied to every unknown
as the solver holds it (u, v, p and ln theta).
"""

from __future__ import annotations

from typing import List

import numpy as np

from granular.flow2d.grid import StructuredGrid2D


def can_coarsen(grid: StructuredGrid2D, min_cells: tuple = (4, 4)) -> bool:
    """Whether the grid has even cell counts and a coarser grid would keep at
    least ``min_cells`` = (nx, ny) cells (and 5 across a periodic
    direction)."""
    nx, ny = grid.nx, grid.ny
    least_x = max(min_cells[0], 5 if grid.periodic_x else 2)
    return nx % 2 == 0 and ny % 2 == 0 and nx // 2 >= least_x and ny // 2 >= max(min_cells[1], 2)


def coarsened(grid: StructuredGrid2D) -> StructuredGrid2D:
    """The nested grid of every second vertex (nx / 2 x ny / 2 cells)."""
    if grid.nx % 2 or grid.ny % 2:
        raise ValueError(f"grid of {grid.nx} x {grid.ny} cells: coarsening needs even cell counts")
    return StructuredGrid2D(grid.vertices[::2, ::2], axisymmetric=grid.axisymmetric, periodic_x=grid.periodic_x)


def hierarchy(grid: StructuredGrid2D, levels: int, min_cells: tuple = (4, 4)) -> List[StructuredGrid2D]:
    """Up to ``levels`` nested grids, coarsest first, ending with ``grid``;
    fewer where the cell counts stop being even or would fall below
    ``min_cells``."""
    if int(levels) != levels or levels < 1:
        raise ValueError(f"levels = {levels!r} is outside its valid range: an integer >= 1")
    grids = [grid]
    while len(grids) < levels and can_coarsen(grids[0], min_cells):
        grids.insert(0, coarsened(grids[0]))
    return grids


def prolong(state: np.ndarray, periodic_x: bool = False) -> np.ndarray:
    """Cell-centred bilinear prolongation of a state (ny, nx, k) on a grid to
    (2 ny, 2 nx, k) on the nested finer grid."""
    s = np.asarray(state, float)
    if s.ndim != 3:
        raise ValueError(f"state must have shape (ny, nx, components), got {s.shape}")

    def along(a: np.ndarray, axis: int, periodic: bool) -> np.ndarray:
        # Each coarse cell gives two fine ones: 3/4 of itself and 1/4 of its
        # neighbour on that side.
        if periodic:
            lo, hi = np.roll(a, 1, axis=axis), np.roll(a, -1, axis=axis)
        else:
            idx = np.arange(a.shape[axis])
            lo = np.take(a, np.maximum(idx - 1, 0), axis=axis)
            hi = np.take(a, np.minimum(idx + 1, a.shape[axis] - 1), axis=axis)
        first, second = 0.75 * a + 0.25 * lo, 0.75 * a + 0.25 * hi
        out = np.stack([first, second], axis=axis + 1)
        shape = list(a.shape)
        shape[axis] *= 2
        return out.reshape(shape)

    return along(along(s, 0, False), 1, periodic_x)


__all__ = ["can_coarsen", "coarsened", "hierarchy", "prolong"]
