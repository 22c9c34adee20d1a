"""A vertical chute of finite height in 2D (planar slot): material enters at
the top at a uniform velocity and leaves at the bottom, and the flow
develops into the fully developed state of the 1D solver (MODELS 2.5, 7).

The material is the granular-temperature pseudo-fluid of MODELS 2.5 (the
1D counterpart: granular.VerticalChute(model="granular_temperature")),
walls Navier slip at a fixed theta, the inlet a uniform descent at the wall
theta, the outlet a traction of the fully developed pressure. That pressure
comes from the 1D solver at the same flow rate: in a fully developed slot
the walls carry the weight and the pressure is uniform, set by the flow
rate through the energy balance, so an outlet at any other pressure would
keep the flow from developing.
"""

from __future__ import annotations

import time
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from granular import _validate as _v
from granular import materials as _materials
from granular._collective import require_all_same
from granular._progress import progress_bar
from granular.errors import SolverError
from granular.flow2d import GranularTemperatureModel, NavierSlip, StokesFlow2D, StructuredGrid2D, Traction, Velocity
from granular.flow2d.flow import with_levels
from granular.result import Result
from granular.rheology import Regularization


class VerticalChute2D:
    """A slot of width 2 b and height H, flow downward (y up).

    Parameters
    ----------
    material: a Material with granular-temperature constants (default
        "silo_hopper", thesis Table 3.1).
    half_width: b [m]; height: H [m] (default 20 b).
    slip_length_factor: Navier slip length lambda = k d.
    wall_temperature: theta at the walls (and of the inflow) [m^2/s^2].
    viscosity_max: cap of the Eyring viscosity [Pa s].
    cells: (across, along); grading: clustering towards the walls.
    """

    def __init__(
        self,
        material: Union[str, "_materials.Material"] = "silo_hopper",
        half_width: float = 0.02,
        height: Optional[float] = None,
        slip_length_factor: float = 1.0,
        wall_temperature: float = 0.5,
        viscosity_max: float = 1e5,
        cells: Tuple[int, int] = (24, 40),
        grading: float = 1.5,
        g: float = 9.81,
        comm=None,
        options_prefix: str = "chute2d_",
    ):
        a = _v.arguments(
            _v.SCENES["VerticalChute2D"],
            dict(
                material=material,
                half_width=half_width,
                height=height,
                slip_length_factor=slip_length_factor,
                wall_temperature=wall_temperature,
                viscosity_max=viscosity_max,
                cells=cells,
                grading=grading,
                g=g,
                options_prefix=options_prefix,
            ),
        )
        m = _v.material(material)
        if not m.temperature:
            raise ValueError(f"material {m.name!r} has no granular-temperature constants (MODELS 2.5)")
        m._need("d")
        half_width = a["half_width"]
        height = 20 * half_width if a["height"] is None else a["height"]
        _v.grains("half_width", half_width, m.d, "the slot's width 2 half_width", factor=2.0)
        _v.grains("height", height, m.d, "the slot's height")
        slip_length_factor, wall_temperature, viscosity_max = (
            a["slip_length_factor"],
            a["wall_temperature"],
            a["viscosity_max"],
        )
        grading, g = a["grading"], a["g"]
        nx, ny = a["cells"]
        # Collective: ranks given different parameters would build different
        # grids and wait for each other forever, or mix their inputs.
        require_all_same(
            comm,
            {
                "material": m.as_dict(),
                "half_width": half_width,
                "height": height,
                "slip_length_factor": slip_length_factor,
                "wall_temperature": wall_temperature,
                "viscosity_max": viscosity_max,
                "cells": (nx, ny),
                "grading": grading,
                "g": g,
                "options_prefix": options_prefix,
            },
        )
        # Refused before the grid is built (collective, as the solver is).
        _v.require_memory_2d("cells", (nx, ny), nx * ny, 4, comm)
        self.material, self.half_width, self.height = m, float(half_width), float(height)
        self.wall_temperature, self.g = float(wall_temperature), float(g)
        self.slip_length = float(slip_length_factor) * m.d
        t = m.temperature
        self.rho = t["rho"]
        self.model = GranularTemperatureModel(
            rho=t["rho"],
            d=m.d,
            eta_0=t["eta_0"],
            k_0=t["k_0"],
            theta_star=t["theta_star"],
            friction=t["mu"],
            viscosity_max=viscosity_max,
            shear_rate_min=1e-9,
        )
        # The fully developed counterpart, with the same smooth viscosity cap.
        from granular.scenes.vertical_chute import VerticalChute

        self.reference = VerticalChute(
            m,
            half_width=self.half_width,
            model="granular_temperature",
            wall="navier",
            slip_length_factor=slip_length_factor,
            wall_temperature=self.wall_temperature,
            regularization=Regularization(eta_max=viscosity_max, cap_form="smooth"),
            cells=400,
            g=self.g,
        )
        self.grid = StructuredGrid2D.rectangle(
            2 * self.half_width, self.height, int(nx), int(ny), grading_x=grading, cluster_x="both"
        )
        self.cells = (int(nx), int(ny))
        theta = {"west": self.wall_temperature, "east": self.wall_temperature, "north": self.wall_temperature}
        self.flow = StokesFlow2D(
            self.grid,
            self.model,
            self._boundary(1e-9, 0.0),
            body_force=(0.0, -self.rho * self.g),
            theta_boundary=theta,
            initial_theta=self.wall_temperature,
            comm=comm,
            options_prefix=options_prefix,
        )

    def _boundary(self, inlet_velocity: float, outlet_pressure: float) -> dict:
        wall = NavierSlip(self.slip_length)
        # The outlet traction sigma.n with n = (0, -1): -p n = (0, p).
        return {
            "west": wall,
            "east": wall,
            "north": Velocity(0.0, -inlet_velocity),
            "south": Traction(0.0, outlet_pressure),
        }

    def describe(self) -> dict:
        return {
            "scene": "VerticalChute2D",
            "material": self.material.as_dict(),
            "half_width": self.half_width,
            "height": self.height,
            "slip_length": self.slip_length,
            "wall_temperature": self.wall_temperature,
            "cells": list(self.cells),
            "model": self.model.describe(),
        }

    def solve(self, pressure: float, ramp: Optional[Sequence[float]] = None, progress: bool = True) -> Result:
        """The developing flow whose fully developed state has the pressure
        ``pressure`` [Pa]: the 1D solver gives that state's flow rate, which
        enters at the top as a uniform descent, and the outlet holds the
        pressure. Reached by continuation in the inlet velocity (``ramp``:
        fractions, default 1e-3 up to 1; the outlet pressure held). Fields
        as StokesFlow2D's plus the 1D reference (reference_distance from
        the centre plane, reference_velocity, reference_theta);
        diagnostics: flow_rate, outlet_pressure, development_length (from
        the inlet to the last point above the lowest quarter where the
        centre-line velocity is more than 1 % off its value there),
        developed_velocity_error and developed_theta_error (largest
        deviation from the 1D profile over the middle half of the height,
        relative to its maximum). ``progress``: a bar over the ramp's steps
        (stderr, rank 0, a terminal only; granular._progress)."""
        a = _v.arguments(_v.SOLVE["VerticalChute2D"], {"pressure": pressure, "ramp": ramp, "progress": progress})
        pressure = a["pressure"]
        fractions = a["ramp"] if ramp is not None else [1e-3, 1e-2, 0.1, 0.3, 1.0]
        require_all_same(self.flow.comm, {"pressure": pressure, "ramp": fractions})
        t0 = time.perf_counter()
        ref = self.reference.solve(pressure=pressure)
        Q = float(ref.diagnostics["flow_rate"])
        U = Q / (self.rho * 2 * self.half_width)
        self.flow.set_boundary("south", self._boundary(U, pressure)["south"])
        steps = []
        bar = progress_bar(len(fractions), "2D chute", enabled=progress, comm=self.flow.comm)
        try:
            for f in fractions:
                self.flow.set_boundary("north", self._boundary(f * U, pressure)["north"])
                try:
                    r = self.flow.solve()
                except SolverError as err:
                    raise SolverError(
                        f"2D chute: inlet velocity {f * U:.4g} m/s (ramp step {len(steps) + 1} of "
                        f"{len(fractions)}) did not converge: {err}"
                    ) from err
                steps.append(
                    {
                        "inlet_velocity": f * U,
                        "newton_iterations": r.diagnostics["newton_iterations"],
                        "linear_iterations": r.diagnostics["linear_iterations"],
                    }
                )
                bar.set_postfix(inlet=f"{f * U:.3g} m/s", newton=r.diagnostics["newton_iterations"], refresh=False)
                bar.update()
        finally:
            bar.close()
        out = self._result(r, ref, steps, time.perf_counter() - t0)
        out.diagnostics["flow_rate"] = Q
        return out

    def _result(self, r: Result, ref: Result, steps, elapsed) -> Result:
        b = self.half_width
        x, y = r["x"], r["y"]
        s = np.abs(x[0] - b)  # distance from the centre plane, per column
        u1 = np.interp(s, ref["y"], ref["u"])
        th1 = np.interp(s, ref["y"], ref["theta"])
        descent = -r["v"]
        # The developed region: the middle half of the height, clear of the
        # inlet's rearrangement and of the outlet's disturbance.
        rows = (y[:, 0] > 0.25 * self.height) & (y[:, 0] < 0.75 * self.height)
        diag = dict(r.diagnostics)
        diag["outlet_pressure"] = float(ref.diagnostics["pressure"])
        diag["developed_velocity_error"] = float(np.abs(descent[rows] - u1).max() / u1.max())
        diag["developed_theta_error"] = float(np.abs(r["theta"][rows] - th1).max() / th1.max())
        # Centre-line velocity against its developed value (the 2D's own,
        # a quarter of the height above the outlet, so that the measure is
        # free of the discretisation error against the 1D), from the inlet down.
        centre = descent[:, int(np.argmin(s))]
        developed = float(np.interp(0.25 * self.height, y[:, 0], centre))
        above = y[:, 0] >= 0.25 * self.height
        order = np.argsort(-y[above, 0])  # from the top down to a quarter above the outlet
        dist = self.height - y[above, 0][order]
        far = np.where(np.abs(centre[above][order] / developed - 1.0) > 0.01)[0]
        diag["development_length"] = 0.0 if not far.size else float(dist[far[-1]])
        diag["newton_iterations"] = int(sum(st["newton_iterations"] for st in steps))
        diag["solve_time"] = elapsed
        fields = dict(r.fields)
        fields.update(reference_distance=ref["y"], reference_velocity=ref["u"], reference_theta=ref["theta"])
        meta = dict(r.meta)
        meta["scene"] = self.describe()
        meta["solver_statistics"] = with_levels({"ramp": steps, "time": elapsed}, r)
        return Result(fields=fields, grid=r.grid, diagnostics=diag, meta=meta)


__all__ = ["VerticalChute2D"]
