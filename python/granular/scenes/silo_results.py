"""What the silo scenes (granular.Silo, granular.FlatBottomSilo) share in
their results: the Janssen fit of a cylinder wall as diagnostics, and the
continuation's solver statistics and metadata."""

from __future__ import annotations

from typing import List, Optional, Tuple

import numpy as np

from granular.analysis import JanssenFit, fit_janssen
from granular.errors import SolverError
from granular.flow2d.flow import with_levels
from granular.result import Result


def janssen_diagnostics(z: np.ndarray, sigma: np.ndarray, radius: float, rho: float, g: float,
                        z_top: float) -> Tuple[dict, Optional[JanssenFit]]:
    """fit_janssen on the wall points given, as janssen_* diagnostics (the
    fit too, or None with janssen_error saying why it failed)."""
    try:
        jf = fit_janssen(z, sigma, radius, rho, g, z_top=z_top)
    except (ValueError, SolverError) as err:
        return {"janssen_error": str(err)}, None
    return {"janssen_wall_friction": jf.wall_friction, "janssen_stress_ratio": jf.stress_ratio,
            "janssen_wall_friction_angle_deg": jf.wall_friction_angle_deg,
            "janssen_internal_friction_angle_deg": jf.internal_friction_angle_deg,
            "janssen_asymptote": jf.asymptote, "janssen_residual_rms": jf.residual_rms}, jf


def continuation_result(r: Result, fields: dict, diag: dict, steps: List[dict], elapsed: float,
                        scene: dict) -> Result:
    """The Result of a continuation: the last step's fields and diagnostics
    with the totals over the steps (continuation_steps, newton_iterations,
    linear_iterations, solve_time) and the steps themselves in
    meta["solver_statistics"]["ramp"], with its "levels" (one: the grid's)
    and "linear_solver"."""
    diag = dict(diag)
    diag["continuation_steps"] = len(steps)
    diag["newton_iterations"] = int(sum(st["newton_iterations"] for st in steps))
    diag["linear_iterations"] = int(sum(st["linear_iterations"] for st in steps))
    diag["solve_time"] = elapsed
    meta = dict(r.meta)
    meta["scene"] = scene
    meta["model_level"] = "2D axisymmetric incompressible granular-temperature model (MODELS 2.5)"
    meta["solver_statistics"] = with_levels({"ramp": steps, "time": elapsed}, r)
    return Result(fields=fields, grid=r.grid, diagnostics=diag, meta=meta)


__all__ = ["janssen_diagnostics", "continuation_result"]
