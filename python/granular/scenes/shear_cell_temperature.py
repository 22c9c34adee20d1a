"""The shear-cell depth profile with the granular-temperature model (MODELS
2.5, 7), for :class:`~granular.ShearCellProfile` with
``model="granular_temperature"``."""

from __future__ import annotations

import math
import time
from typing import Optional, Union

import numpy as np

from granular import _cpp, _native
from granular.result import Result
from granular.rheology import Regularization

#: Default viscosity cap over the hot limit rho d^2 eta_0 (as the chute's).
TEMPERATURE_CONTRAST = 1e12


class TemperatureShearCell:
    """Native solve and Result of one cell (held by the scene)."""

    def __init__(
        self,
        cell,
        bottom_temperature: Optional[float],
        top_temperature: Union[str, float],
        regularization: Optional[Regularization],
    ):
        m = cell.material
        if not m.temperature:
            raise ValueError(
                f"model = 'granular_temperature' needs the material's temperature constants; "
                f"{m.name!r} has none (material.replace(temperature={{'rho': ..., 'eta_0': ..., "
                "'k_0': ..., 'theta_star': ..., 'mu': ...}))"
            )
        if regularization is None:
            hot = m.temperature["rho"] * m.d**2 * m.temperature["eta_0"]
            regularization = Regularization(eta_max=TEMPERATURE_CONTRAST * hot)
        self.cell, self.eyring = cell, m.eyring(regularization)
        self.bottom = 1.0 if bottom_temperature is None else bottom_temperature
        if not (isinstance(self.bottom, (int, float)) and self.bottom > 0 and math.isfinite(self.bottom)):
            raise ValueError(f"bottom_temperature = {bottom_temperature!r} is outside its valid range (0, inf) m^2/s^2")
        if top_temperature != "insulated" and not (
            isinstance(top_temperature, (int, float)) and top_temperature > 0 and math.isfinite(top_temperature)
        ):
            raise ValueError(
                f"top_temperature = {top_temperature!r} is outside its valid range: (0, inf) m^2/s^2 or 'insulated'"
            )
        self.top = top_temperature

    def describe(self) -> dict:
        return {"bottom_temperature": self.bottom, "top_temperature": self.top, "eyring": self.eyring.as_dict()}

    def solve(self) -> Result:
        from granular.scenes.shear_cell import profile_diagnostics

        c, m = self.cell, self.cell.material
        fixed_top = self.top != "insulated"
        t0 = time.perf_counter()
        P = _cpp.fv.TemperatureShearCellProblem
        problem = _native.problem(
            P,
            height=c.height,
            gap=c.gap,
            velocity=c.velocity,
            pressure=c.pressure,
            lateral_ratio=c.lateral_ratio,
            model=self.eyring._cpp,
            sidewall=None if c.sidewall is None else c.sidewall._cpp,
            d=m.d,
            rho_p=m.rho_p,
            g=c.g,
            bottom=P.Boundary.fixed,
            theta_bottom=float(self.bottom),
            top=P.Boundary.fixed if fixed_top else P.Boundary.insulated,
            theta_top=float(self.top) if fixed_top else 0.0,
            cells=c.cells,
            grading=c.grading,
        )
        s = _cpp.fv.solve_temperature_shear_cell(problem)
        elapsed = time.perf_counter() - t0
        z, gd = s["z"], s["shear_rate"]
        ratio = s["sigma_zx"] / s["sigma_zz"]
        I = np.abs(gd) * m.d / np.sqrt(s["sigma_zz"] / m.rho_p)
        diag = dict(
            profile_diagnostics(
                z, ratio, gd, s["u"], c.velocity, c.height, s["sigma_zx"], s["sigma_zz"], I, self.eyring.rho
            ),
            bottom_shear_stress=s["bottom_shear_stress"],
            top_shear_stress=s["top_shear_stress"],
            creep_velocity=float(np.interp(0.5 * c.height, z, s["u"])),
            theta_max=float(s["theta"].max()),
            theta_min=float(s["theta"].min()),
            bottom_heat_flux=s["bottom_heat_flux"],
            top_heat_flux=s["top_heat_flux"],
            source_integral=s["source_integral"],
            energy_residual=s["energy_residual"],
            newton_iterations=s["newton_iterations"],
            continuation_steps=s["continuation_steps"],
            solve_time=elapsed,
        )
        # A creeping layer shears everywhere: "sheared" means more than 1 % of
        # the largest shear rate here.
        diag["sheared_fraction"] = float(np.mean(gd > 1e-2 * gd.max()))
        fields = {
            "u": s["u"],
            "sigma_zx": s["sigma_zx"],
            "sigma_zz": s["sigma_zz"],
            "mu_star": ratio,
            "I": I,
            "shear_rate": gd,
            "sidewall_shear": s["sidewall_shear"],
            "theta": s["theta"],
            "viscosity": s["sigma_zx"] / np.where(gd != 0, gd, np.inf),
        }
        return Result(
            fields=fields,
            grid={"z": z},
            diagnostics=diag,
            history={"z_centres": s["z_centres"], "theta_centres": s["theta_centres"]},
            meta={
                "scene": c.describe(),
                "model_level": "1D depth profile, granular temperature (Eyring)",
                "regularization": self.eyring.regularization.as_dict(),
                "solver_statistics": {
                    "newton_iterations": s["newton_iterations"],
                    "residual_evaluations": s["residual_evaluations"],
                    "continuation_steps": s["continuation_steps"],
                    "time": elapsed,
                },
            },
        )


__all__ = ["TemperatureShearCell", "TEMPERATURE_CONTRAST"]
