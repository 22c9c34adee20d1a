"""What the silo scenes (granular.Silo, granular.FlatBottomSilo) share in
their results: the Janssen fit of a cylinder wall, the boundaries' least
normal stress, the wall's shear band along the height, and the
continuation's solver statistics and metadata."""

from __future__ import annotations

import math
import warnings
from typing import List, Optional, Sequence, Tuple

import numpy as np

from granular.analysis import JanssenFit, fit_janssen
from granular.errors import SolverError, TensionWarning
from granular.flow2d.flow import with_levels
from granular.result import Result
from granular.scenes.profiles import shear_band_width


# What a failed fit raises: bad or unfittable data, a least-squares solve
# that does not converge, or arithmetic on a degenerate profile. A fit that
# fails is recorded in the diagnostics; it never loses a solved state.
FIT_ERRORS = (ValueError, SolverError, ArithmeticError, np.linalg.LinAlgError)


def mean_wall_friction(sigma: np.ndarray, tau: np.ndarray) -> float:
    """The wall's own mean |tau| / sigma_n over compressed wall points (NaN
    if there are none): what a fitted mu_w should be read against."""
    loaded = sigma > 0
    return float(np.mean(np.abs(tau[loaded]) / sigma[loaded])) if loaded.any() else math.nan


#: The silo scenes' geometries: Janssen's shape (analysis.fit_janssen),
#: Walker's hopper (analysis.fit_walker), and the factor from the solved
#: half (per radian axisymmetric, one side of the mid-plane planar) to the
#: whole silo (planar: per unit depth).
GEOMETRIES = ("axisymmetric", "planar")
JANSSEN_SHAPES = {"axisymmetric": "cylinder", "planar": "slot"}
WALKER_HOPPERS = {"axisymmetric": "cone", "planar": "wedge"}
WHOLE = {"axisymmetric": 2 * math.pi, "planar": 2.0}


#: Why the granular-temperature silos keep an imposed outlet (measured:
#: docs/scenes/silo_discharge.rst).
FREE_OUTLET_REFUSED = (
    "outlet = 'free': the granular-temperature model does not sustain a free discharge at these constants "
    "(opened from the imposed-velocity state, the Table 3.1 silo's rate falls from 0.061 to 0.010 kg/s over "
    "11 s with no sign of levelling off: the cold inflow sits at the viscosity cap); for a predicted discharge "
    "rate use granular.SiloDischarge (mu(I) with inertia, flat-bottomed or a hopper, planar or axisymmetric)"
)


def janssen_diagnostics(
    z: np.ndarray,
    sigma: np.ndarray,
    radius: float,
    rho: float,
    g: float,
    z_top: float,
    tau: Optional[np.ndarray] = None,
    geometry: str = "axisymmetric",
) -> Tuple[dict, Optional[JanssenFit]]:
    """fit_janssen on the compressed wall points given (a tensile top layer
    is left out), as janssen_* diagnostics: K and mu_w fitted together, and
    mu_w with K = 1 (janssen_k1_*: the continuum model has no normal-stress
    difference, so its wall and vertical stresses agree, and K fixed keeps K
    and mu_w from trading off); with the wall shear stresses tau,
    janssen_wall_mean_friction, the wall's own mean |tau| / sigma_n over the
    same points; ``geometry`` "axisymmetric" (a cylinder of that radius) or
    "planar" (a slot of that half-width). Returns the free fit too (None,
    with janssen_error saying why, when it failed)."""
    shape = JANSSEN_SHAPES[geometry]
    loaded = sigma > 0
    z, sigma = z[loaded], sigma[loaded]
    out: dict = {"janssen_points": int(z.size)}
    if tau is not None:
        out["janssen_wall_mean_friction"] = mean_wall_friction(sigma, tau[loaded])
    try:
        k1 = fit_janssen(z, sigma, radius, rho, g, z_top=z_top, geometry=shape, stress_ratio=1.0)
        out.update(janssen_k1_wall_friction=k1.wall_friction, janssen_k1_residual_rms=k1.residual_rms)
    except FIT_ERRORS as err:
        out["janssen_k1_error"] = str(err)
    try:
        jf = fit_janssen(z, sigma, radius, rho, g, z_top=z_top, geometry=shape)
    except FIT_ERRORS as err:
        out["janssen_error"] = str(err)
        return out, None
    out.update(
        {
            "janssen_wall_friction": jf.wall_friction,
            "janssen_stress_ratio": jf.stress_ratio,
            "janssen_wall_friction_angle_deg": jf.wall_friction_angle_deg,
            "janssen_internal_friction_angle_deg": jf.internal_friction_angle_deg,
            "janssen_asymptote": jf.asymptote,
            "janssen_residual_rms": jf.residual_rms,
        }
    )
    return out, jf


def boundary_stress_diagnostics(flow, sides: Sequence[str], scene: str) -> dict:
    """min_boundary_normal_stress_<side> for each side (compressive
    positive), and min_boundary_normal_stress / _side over them; a warning
    when any is tensile: a granular material cannot pull on a boundary, the
    incompressible pseudo-fluid can (an imposed outlet velocity draws
    material out faster than it would fall)."""
    out: dict = {}
    worst, where = math.inf, ""
    for side in sides:
        sn = flow.wall_profile(side)["normal_stress"]
        m = float(np.min(sn)) if sn.size else math.inf
        out[f"min_boundary_normal_stress_{side}"] = m
        if m < worst:
            worst, where = m, side
    out["min_boundary_normal_stress"] = worst
    out["min_boundary_normal_stress_side"] = where
    if worst < 0 and flow.comm.rank == 0:
        warnings.warn(
            f"{scene}: tension on the {where} boundary (normal stress down to {worst:.4g} Pa): "
            "the material pulls there, which grains cannot",
            RuntimeWarning,
            stacklevel=3,
        )
    return out


def finite_fit_diagnostics(fits: dict) -> dict:
    """The fits' diagnostics with every number finite: an entry that is NaN
    or infinite (a friction angle no Coulomb state gives, a mean over no
    compressed points) is left out and ``<name>_reason`` says why."""
    out: dict = {}
    for name, value in fits.items():
        if isinstance(value, float) and not math.isfinite(value):
            out[f"{name}_reason"] = _reason(name, fits)
        else:
            out[name] = value
    return out


def _reason(name: str, fits: dict) -> str:
    prefix = name.split("_")[0]  # janssen or walker
    if name.endswith("internal_friction_angle_deg"):
        if prefix == "janssen":
            K = fits.get("janssen_stress_ratio", math.nan)
            return (
                f"the fitted stress ratio K = {K:.4g} is outside (0, 1]: no active Coulomb state of a "
                "cohesionless material gives it (the continuum model has no normal-stress difference)"
            )
        return (
            f"no internal friction angle between the wall's ({fits.get('walker_wall_friction_angle_deg', math.nan):.4g}"
            f" deg) and 90 deg gives the fitted Walker stress ratio "
            f"{fits.get('walker_stress_ratio', math.nan):.4g} (passive Coulomb state)"
        )
    if name.endswith("wall_mean_friction"):
        return "no compressed wall points to average over"
    return "the fit gave no finite value"


def pressure_diagnostics(p: np.ndarray, centroids: np.ndarray, comm, scene: str) -> dict:
    """min_pressure [Pa] over the cells and where it is (min_pressure_r,
    min_pressure_z: the cell centre [m]), and tension (bool: the least
    pressure is negative), the same on every rank; a TensionWarning (rank
    0) naming the least pressure and where: the incompressible pseudo-fluid
    can pull (an imposed outlet velocity draws the material out faster than
    it would fall), a granular material cannot."""
    p = np.asarray(p, dtype=float)
    k = np.unravel_index(int(np.argmin(p)), p.shape)
    least = float(p[k])
    r, z = (float(centroids[k][0]), float(centroids[k][1]))
    out = {"min_pressure": least, "min_pressure_r": r, "min_pressure_z": z, "tension": bool(least < 0.0)}
    if least < 0.0 and comm.rank == 0:
        warnings.warn(
            f"{scene}: tension in the material: the pressure falls to {least:.4g} Pa at r = {r:.4g} m, "
            f"z = {z:.4g} m (the pseudo-fluid pulls there, which grains cannot)",
            TensionWarning,
            stacklevel=3,
        )
    return out


def shear_band_profiles(speed: np.ndarray, centres_x: np.ndarray, wall: dict, d: float) -> dict:
    """Per cell row (along the height, at the wall face's z): the distance
    from the east wall in grains d where the speed, from its value at the
    wall (the slip) to its largest across the row, reaches 95 % and 99 %
    (scenes.shear_band_width, as the 1D scenes report): arrays band_z,
    shear_band_width_95, shear_band_width_99."""
    ny = speed.shape[0]
    w95, w99 = np.empty(ny), np.empty(ny)
    for j in range(ny):
        dist = np.concatenate([[0.0], wall["x"][j] - centres_x[j, ::-1]])
        u = np.concatenate([[abs(wall["slip_velocity"][j])], speed[j, ::-1]])
        w95[j] = shear_band_width(dist, u, 0.95) / d
        w99[j] = shear_band_width(dist, u, 0.99) / d
    return {"band_z": np.asarray(wall["y"], dtype=float).copy(), "shear_band_width_95": w95, "shear_band_width_99": w99}


def continuation_result(r: Result, fields: dict, diag: dict, steps: List[dict], elapsed: float, scene: dict) -> Result:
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
    meta["model_level"] = (
        f"2D {scene.get('geometry', 'axisymmetric')} incompressible granular-temperature model (MODELS 2.5)"
    )
    meta["solver_statistics"] = with_levels({"ramp": steps, "time": elapsed}, r)
    return Result(fields=fields, grid=r.grid, diagnostics=diag, meta=meta)


__all__ = [
    "FREE_OUTLET_REFUSED",
    "GEOMETRIES",
    "JANSSEN_SHAPES",
    "WALKER_HOPPERS",
    "WHOLE",
    "janssen_diagnostics",
    "continuation_result",
    "boundary_stress_diagnostics",
    "shear_band_profiles",
    "mean_wall_friction",
    "finite_fit_diagnostics",
    "pressure_diagnostics",
    "FIT_ERRORS",
]
