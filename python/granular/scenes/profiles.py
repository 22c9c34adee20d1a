"""Diagnostics of 1D velocity profiles."""

from __future__ import annotations

import numpy as np


def shear_band_width(distance_from_wall, u, level: float = 0.99) -> float:
    """Distance from the wall to where the scaled velocity
    ``(u - u_wall) / (u_max - u_wall)`` first reaches ``level``, by linear
    interpolation between profile points. ``distance_from_wall`` increases
    away from the wall (u[0] is the wall value). 0 for a rigid plug sliding
    as a whole (u_max == u_wall)."""
    if not 0.0 < level < 1.0:
        raise ValueError(f"level = {level} is outside its valid range (0, 1)")
    x = np.asarray(distance_from_wall, dtype=float)
    u = np.asarray(u, dtype=float)
    span = u.max() - u[0]
    if span <= 0.0:
        return 0.0
    s = (u - u[0]) / span
    k = int(np.argmax(s >= level))
    if k == 0:
        return 0.0
    t = (level - s[k - 1]) / (s[k] - s[k - 1])
    return float(x[k - 1] + t * (x[k] - x[k - 1]))


def wall_diagnostics(distance_from_wall, u, wall_shear_rate: float) -> dict:
    """shear_band_width (level 0.99) and shear_band_width_95 from the wall,
    slip_velocity (u at the wall, relative to it) and slip_length
    (slip_velocity / |wall_shear_rate|: 0 without slip, inf for a plug that
    slides without shearing). u[0] is the velocity of the layer at the wall,
    relative to the wall."""
    u = np.asarray(u, dtype=float)
    slip = float(u[0])
    gd = abs(float(wall_shear_rate))
    return {
        "shear_band_width": shear_band_width(distance_from_wall, u, 0.99),
        "shear_band_width_95": shear_band_width(distance_from_wall, u, 0.95),
        "slip_velocity": slip,
        "slip_length": 0.0 if slip == 0.0 else (slip / gd if gd > 0 else float("inf")),
    }


__all__ = ["shear_band_width", "wall_diagnostics"]
