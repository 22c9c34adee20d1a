"""Body-fitted, logically rectangular 2D grids.

Cells (i, j), i along the first logical direction (x, or r when
axisymmetric), j along the second; vertex (i, j) at ``vertices[j, i]``. A
coordinate mapping ``(xi, eta) -> (x, y)`` of the unit square makes a sloped
wall a grid line (a hopper), and grading clusters cells towards walls.
"""

from __future__ import annotations

import math
from typing import Callable, Optional, Tuple

import numpy as np

from granular import _cpp
from granular import _validate as _v

SIDES = ("west", "east", "south", "north")


def require_grid_memory(nx: int, ny: int) -> None:
    """Refuse (ValueError naming the cells) a grid of nx x ny cells whose
    geometry alone needs more memory than is available (a solve on it needs
    far more: StokesFlow2D checks that)."""
    _v.require_memory(
        "cells (nx, ny)", (nx, ny), nx * ny * _v.MEMORY_GRID_2D, f"a 2D grid of {nx} x {ny} = {nx * ny} cells"
    )


def graded_points(n: int, grading: float = 0.0, cluster: str = "none") -> np.ndarray:
    """n + 1 points on [0, 1], clustered by tanh stretching towards
    ``cluster`` ("none", "start", "end", "both"); grading 0 is uniform."""
    if n < 1:
        raise ValueError(f"n = {n} is outside its valid range [1, inf)")
    if not (grading >= 0 and math.isfinite(grading)):
        raise ValueError(f"grading = {grading!r} is outside its valid range [0, inf)")
    if cluster not in ("none", "start", "end", "both"):
        raise ValueError(f"cluster = {cluster!r} is not one of ('none', 'start', 'end', 'both')")
    s = np.linspace(0.0, 1.0, n + 1)
    if grading == 0.0 or cluster == "none":
        return s
    if cluster == "both":
        return 0.5 * (1.0 + np.tanh(grading * (2 * s - 1)) / math.tanh(grading))
    if cluster == "start":
        return 1.0 + np.tanh(grading * (s - 1.0)) / math.tanh(grading)
    return np.tanh(grading * s) / math.tanh(grading)


class StructuredGrid2D:
    """A mapped grid of nx x ny quadrilateral cells.

    Parameters
    ----------
    vertices: array (ny + 1, nx + 1, 2), counter-clockwise cells (i to the
        right, j up).
    axisymmetric: x is the radius r >= 0 and y the axis z; volumes and face
        areas carry the weight r (per radian).
    periodic_x: periodic in the logical i direction (vertex (nx, j) is
        vertex (0, j) shifted by the same period for every j).
    """

    def __init__(self, vertices: np.ndarray, axisymmetric: bool = False, periodic_x: bool = False):
        v = np.ascontiguousarray(vertices, dtype=float)
        if v.ndim != 3 or v.shape[2] != 2 or v.shape[0] < 3 or v.shape[1] < 3:
            raise ValueError(f"vertices must have shape (ny + 1, nx + 1, 2) with nx, ny >= 2, got {v.shape}")
        require_grid_memory(v.shape[1] - 1, v.shape[0] - 1)
        if not np.isfinite(v).all():
            raise ValueError("vertices contain non-finite values")
        self.vertices = v
        self.axisymmetric = bool(axisymmetric)
        self.periodic_x = bool(periodic_x)
        self._cpp = _cpp.fv.MappedGrid2D(v, self.axisymmetric, self.periodic_x)
        self.nx, self.ny = self._cpp.nx, self._cpp.ny
        self.centroids = self._cpp.centroids()
        self.volumes = self._cpp.volumes()
        self.areas = self._cpp.areas()

    # -- constructors -----------------------------------------------------------
    @classmethod
    def mapped(
        cls,
        nx: int,
        ny: int,
        mapping: Callable[[np.ndarray, np.ndarray], Tuple[np.ndarray, np.ndarray]],
        grading_x: float = 0.0,
        cluster_x: str = "none",
        grading_y: float = 0.0,
        cluster_y: str = "none",
        axisymmetric: bool = False,
        periodic_x: bool = False,
    ) -> "StructuredGrid2D":
        """The image of the (graded) unit square under ``mapping(xi, eta) ->
        (x, y)``, evaluated at the vertices."""
        for name, n in (("nx", nx), ("ny", ny)):
            if int(n) != n or n < 2:
                raise ValueError(f"{name} = {n!r} is outside its valid range [2, inf) (an integer)")
        require_grid_memory(int(nx), int(ny))  # before any array of the grid
        xi = graded_points(int(nx), grading_x, cluster_x)
        eta = graded_points(int(ny), grading_y, cluster_y)
        XI, ETA = np.meshgrid(xi, eta)
        X, Y = mapping(XI, ETA)
        return cls(np.stack([np.asarray(X, float), np.asarray(Y, float)], axis=-1), axisymmetric, periodic_x)

    @classmethod
    def rectangle(
        cls,
        width: float,
        height: float,
        nx: int,
        ny: int,
        origin: Tuple[float, float] = (0.0, 0.0),
        grading_x: float = 0.0,
        cluster_x: str = "none",
        grading_y: float = 0.0,
        cluster_y: str = "none",
        axisymmetric: bool = False,
        periodic_x: bool = False,
    ) -> "StructuredGrid2D":
        """[x0, x0 + width] x [y0, y0 + height]."""
        for name, v in (("width", width), ("height", height)):
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"{name} = {v!r} is outside its valid range (0, inf) m")
        x0, y0 = origin
        return cls.mapped(
            nx,
            ny,
            lambda s, t: (x0 + width * s, y0 + height * t),
            grading_x,
            cluster_x,
            grading_y,
            cluster_y,
            axisymmetric,
            periodic_x,
        )

    # -- geometry -----------------------------------------------------------------
    def side_geometry(self, side: str) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Face midpoints (n, 2), outward unit normals (n, 2) and (weighted)
        areas (n,) along one side: "west" (i = 0), "east", "south" (j = 0),
        "north"."""
        if side not in SIDES:
            raise ValueError(f"side = {side!r} is not one of {SIDES}")
        return self._cpp.face_geometry(side)

    def face_midpoints(self) -> Tuple[np.ndarray, np.ndarray]:
        """Midpoints of the i-faces (ny, nx + 1, 2) and j-faces (ny + 1, nx, 2)."""
        return self._cpp.interior_face_midpoints()

    def cell_sizes(self) -> np.ndarray:
        """sqrt(area) per cell (ny, nx)."""
        return np.sqrt(self.areas)

    def describe(self) -> dict:
        return {
            "nx": self.nx,
            "ny": self.ny,
            "axisymmetric": self.axisymmetric,
            "periodic_x": self.periodic_x,
            "extent": [
                float(self.vertices[..., 0].min()),
                float(self.vertices[..., 0].max()),
                float(self.vertices[..., 1].min()),
                float(self.vertices[..., 1].max()),
            ],
        }


def hopper_mapping(
    radius: float,
    cylinder_height: float,
    hopper_half_angle_deg: float,
    outlet_radius: float,
    hopper_fraction: Optional[float] = None,
):
    """Mapping of the unit square onto a cylinder over a converging conical
    (or wedge) hopper, axis at x = 0: eta in [0, f] spans the hopper from
    the outlet up to the transition, eta in [f, 1] the cylinder; xi runs from
    the axis to the wall, which is the grid line xi = 1. Returns (mapping,
    hopper height, f)."""
    if not (0 < outlet_radius < radius):
        raise ValueError(f"outlet_radius = {outlet_radius!r} is outside its valid range (0, radius = {radius})")
    if not (0 < hopper_half_angle_deg < 90):
        raise ValueError(f"hopper_half_angle_deg = {hopper_half_angle_deg!r} is outside its valid range (0, 90)")
    h_hop = (radius - outlet_radius) / math.tan(math.radians(hopper_half_angle_deg))
    total = h_hop + cylinder_height
    f = h_hop / total if hopper_fraction is None else hopper_fraction

    def mapping(xi, eta):
        # z is piecewise linear in eta, with the transition at eta = f.
        z = np.where(eta <= f, eta / f * h_hop, h_hop + (eta - f) / (1 - f) * cylinder_height)
        R = np.where(z <= h_hop, outlet_radius + (radius - outlet_radius) * z / h_hop, radius)
        return xi * R, z

    return mapping, h_hop, f
