"""Axisymmetric silo: a cylinder over a converging conical hopper, discharged
at an imposed outlet velocity (MODELS 7; thesis 3.5).

The material is the fluctuating-energy pseudo-fluid of MODELS 2.5 (thesis
Table 3.1 by default), solved on a body-fitted grid whose outer radial line
is the cylinder and hopper wall (granular.flow2d). Walls are Navier slip
(lambda = 1 d), the axis a symmetry line, the top a stress-free surface kept
full (material flows in there at the inflow theta), the outlet a uniform
downward velocity (a screw feeder's discharge rate).

The steady state is reached by continuation in the outlet velocity, from a
creeping discharge up to the one asked for: the jammed, nearly rigid start
makes Newton from rest at full discharge diverge.
"""

from __future__ import annotations

import copy
import math
import time
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from granular import _validate as _v
from granular import materials as _materials
from granular._collective import require_all_same
from granular._progress import extend, progress_bar
from granular.analysis import fit_walker
from granular.errors import SolverError
from granular.flow2d import (
    GranularTemperatureModel,
    NavierSlip,
    StokesFlow2D,
    StressFree,
    StructuredGrid2D,
    Symmetry,
    Velocity,
)
from granular.flow2d.grid import hopper_mapping
from granular.flow2d.sequence import hierarchy
from granular.result import Result
from granular.scenes.silo_results import (
    FREE_OUTLET_REFUSED,
    FIT_ERRORS,
    WALKER_HOPPERS,
    WHOLE,
    boundary_stress_diagnostics,
    continuation_result,
    finite_fit_diagnostics,
    janssen_diagnostics,
    mean_wall_friction,
    pressure_diagnostics,
    shear_band_profiles,
)


class Silo:
    """A cylinder of radius R and height H_c over a conical hopper of
    half-angle alpha down to an outlet of radius R_o (mass-flow geometry by
    default: a steep hopper, alpha = 20 deg).

    Parameters
    ----------
    material: name or Material with granular-temperature constants
        (default "silo_hopper", thesis Table 3.1: mu 0.3, theta_star 10,
        eta_0 = k_0 = 1 1/s, rho 1000 kg/m^3, d 3 mm).
    radius, cylinder_height, hopper_half_angle_deg, outlet_radius: the
        geometry [m, deg] (defaults 0.1 m, 0.6 m, 20 deg, 0.02 m); the
        outlet's diameter at least 4 grains (a narrower one jams).
    outlet_velocity: the imposed discharge velocity [m/s] (default 0.05,
        Table 3.1).
    slip_length_factor: Navier slip length lambda = k d at the wall (1).
    inflow_theta: theta of the material entering at the top [m^2/s^2].
    viscosity_max: cap of the Eyring viscosity in jammed zones [Pa s].
    cells: (radial, vertical) cells; grading: clustering towards the wall.
    outlet: "imposed" (default, the only one this model takes: "free" is
        refused with the evidence; granular.SiloDischarge predicts the rate
        of a free discharge with mu(I)).
    geometry: "axisymmetric" (default: a cylinder over a cone) or "planar"
        (a bin of half-width R over a wedge hopper, per unit depth: rates in
        kg/(m s), Janssen's slot and Walker's wedge in the fits).
    comm, options_prefix: MPI communicator, PETSc options prefix.
    """

    def __init__(
        self,
        material: Union[str, "_materials.Material"] = "silo_hopper",
        radius: float = 0.1,
        cylinder_height: float = 0.6,
        hopper_half_angle_deg: float = 20.0,
        outlet_radius: float = 0.02,
        outlet_velocity: float = 0.05,
        slip_length_factor: float = 1.0,
        inflow_theta: float = 0.5,
        viscosity_max: float = 1e6,
        cells: Tuple[int, int] = (12, 60),
        grading: float = 1.5,
        g: float = 9.81,
        geometry: str = "axisymmetric",
        outlet: str = "imposed",
        comm=None,
        options_prefix: str = "silo_",
    ):
        a = _v.arguments(
            _v.SCENES["Silo"],
            dict(
                material=material,
                radius=radius,
                cylinder_height=cylinder_height,
                hopper_half_angle_deg=hopper_half_angle_deg,
                outlet_radius=outlet_radius,
                outlet_velocity=outlet_velocity,
                slip_length_factor=slip_length_factor,
                inflow_theta=inflow_theta,
                viscosity_max=viscosity_max,
                cells=cells,
                grading=grading,
                g=g,
                geometry=geometry,
                outlet=outlet,
                options_prefix=options_prefix,
            ),
        )
        if a["outlet"] == "free":
            raise ValueError(FREE_OUTLET_REFUSED)
        m = _v.material(material)
        if not m.temperature:
            raise ValueError(f"material {m.name!r} has no granular-temperature constants (MODELS 2.5)")
        m._need("d")
        radius, cylinder_height, outlet_radius = a["radius"], a["cylinder_height"], a["outlet_radius"]
        if not outlet_radius < radius:
            raise ValueError(f"outlet_radius = {outlet_radius!r} is outside its valid range (0, radius = {radius})")
        _v.grains("outlet_radius", outlet_radius, m.d, "the outlet's diameter 2 outlet_radius", factor=2.0)
        _v.grains("radius", radius, m.d, "the cylinder's diameter 2 radius", factor=2.0)
        _v.grains("cylinder_height", cylinder_height, m.d, "the cylinder's height")
        # Collective: ranks given different parameters would build different
        # grids and wait for each other forever, or mix their inputs.
        require_all_same(comm, {**a, "material": m.as_dict()})
        # Refused before the grid is built (collective, as the solver is).
        _v.require_memory_2d("cells", a["cells"], a["cells"][0] * a["cells"][1], 4, comm)
        hopper_half_angle_deg, outlet_velocity, inflow_theta = (
            a["hopper_half_angle_deg"],
            a["outlet_velocity"],
            a["inflow_theta"],
        )
        slip_length_factor, viscosity_max, grading, g = (
            a["slip_length_factor"],
            a["viscosity_max"],
            a["grading"],
            a["g"],
        )
        nr, nz = a["cells"]
        self.material, self.g, self.geometry = m, float(g), a["geometry"]
        self.radius, self.cylinder_height = float(radius), float(cylinder_height)
        self.hopper_half_angle_deg, self.outlet_radius = float(hopper_half_angle_deg), float(outlet_radius)
        self.outlet_velocity, self.inflow_theta = float(outlet_velocity), float(inflow_theta)
        self.slip_length = float(slip_length_factor) * m.d
        t = m.temperature
        self.model = GranularTemperatureModel(
            rho=t["rho"],
            d=m.d,
            eta_0=t["eta_0"],
            k_0=t["k_0"],
            theta_star=t["theta_star"],
            friction=t["mu"],
            viscosity_max=viscosity_max,
        )
        mapping, self.hopper_height, _ = hopper_mapping(
            self.radius, self.cylinder_height, self.hopper_half_angle_deg, self.outlet_radius
        )
        self.height = self.hopper_height + self.cylinder_height
        # Vertical cells in proportion to the two parts' heights.
        self.grid = StructuredGrid2D.mapped(
            int(nr),
            int(nz),
            mapping,
            grading_x=grading,
            cluster_x="end",
            axisymmetric=self.geometry == "axisymmetric",
        )
        self.cells, self.grading = (int(nr), int(nz)), float(grading)
        self.flow = self._make_flow(self.grid, comm, options_prefix)

    def _make_flow(self, grid: StructuredGrid2D, comm, options_prefix: str) -> StokesFlow2D:
        return StokesFlow2D(
            grid,
            self.model,
            self._boundary(self.outlet_velocity),
            body_force=(0.0, -self.model._params["rho"] * self.g),
            theta_boundary={"north": self.inflow_theta},
            initial_theta=self.inflow_theta,
            comm=comm,
            options_prefix=options_prefix,
        )

    def _on_grid(self, grid: StructuredGrid2D) -> "Silo":
        """The same silo on another (nested, coarser) grid: a level of the
        grid sequence."""
        level = copy.copy(self)
        level.grid, level.cells = grid, (grid.nx, grid.ny)
        level.flow = self._make_flow(grid, self.flow.comm, self.flow.options_prefix)
        return level

    def _boundary(self, V: float) -> dict:
        return {
            "west": Symmetry(),
            "east": NavierSlip(self.slip_length),
            "south": Velocity(0.0, -V),
            "north": StressFree(),
        }

    def describe(self) -> dict:
        return {
            "scene": "Silo",
            "geometry": self.geometry,
            "material": self.material.as_dict(),
            "radius": self.radius,
            "cylinder_height": self.cylinder_height,
            "hopper_half_angle_deg": self.hopper_half_angle_deg,
            "outlet_radius": self.outlet_radius,
            "outlet_velocity": self.outlet_velocity,
            "slip_length": self.slip_length,
            "inflow_theta": self.inflow_theta,
            "cells": list(self.cells),
            "grading": self.grading,
            "model": self.model.describe(),
        }

    # -- solve ------------------------------------------------------------------
    #: The coarsest grid a sequence starts from (radial, vertical cells):
    #: Newton from the prolongated state of a coarser one fails (measured).
    COARSEST = (8, 40)

    def solve(
        self, ramp: Optional[Sequence[float]] = None, progress: bool = True, levels: Union[int, str] = "auto"
    ) -> Result:
        """The steady discharge, by continuation in the outlet velocity
        (``ramp``: the fractions of it solved in turn, default 1e-4 up to 1
        in nine steps; each from the last with the velocities scaled, a
        failed increment halved). ``levels``: grid sequencing, the
        continuation on the coarsest of ``levels`` nested grids (every
        second vertex of the next), then one Newton solve on each finer
        grid from the prolongated state (the ramp there too if it fails);
        "auto" (default): as many levels as keep the coarsest grid at
        least COARSEST cells (fewer where the counts stop being even), 1:
        the continuation on this grid only. ``progress``: a bar over the
        solves (the ramp's steps, then one per finer grid) on stderr, rank 0,
        a terminal only (granular._progress).
        Returns a Result: fields u (radial), v (vertical),
        p, theta, viscosity, speed on the cells, and the wall profile
        wall_z, wall_r, wall_normal_stress, wall_shear_stress,
        wall_slip_velocity, wall_theta (from the outlet up); diagnostics
        discharge_rate [kg/s], the transition height, the peak wall normal
        stress and its height, the Janssen fit of the cylinder wall and the
        Walker fit of the hopper wall with their friction angles (an angle
        no Coulomb state gives is left out, ``<name>_reason`` saying why);
        min_pressure with min_pressure_r, min_pressure_z (where) and tension
        (a negative least pressure: the pseudo-fluid pulls, which grains
        cannot; a TensionWarning names it);
        meta["solver_statistics"]["levels"] one entry per grid (cells,
        newton_iterations, linear_iterations, time_s), coarsest first."""
        a = _v.arguments(_v.SOLVE["Silo"], {"ramp": ramp, "progress": progress, "levels": levels})
        fractions = a["ramp"] if ramp is not None else [1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 0.6, 1.0]
        require_all_same(self.flow.comm, {"ramp": fractions, "levels": a["levels"]})
        t0 = time.perf_counter()
        levels = 64 if a["levels"] == "auto" else a["levels"]
        grids = hierarchy(self.grid, levels, min_cells=self.COARSEST)
        steps: list = []
        levels_done: list = []
        # The ramp on the coarsest grid and one Newton solve on each finer one.
        bar = progress_bar(len(fractions) + len(grids) - 1, "silo", unit="solve", enabled=progress, comm=self.flow.comm)
        try:
            out = self._sequence(grids, fractions, steps, levels_done, bar)
        finally:
            bar.close()
        out = self._result(out, steps, time.perf_counter() - t0)
        out.meta["solver_statistics"]["levels"] = levels_done
        return out

    def _sequence(self, grids, fractions: Sequence[float], steps: list, levels_done: list, bar) -> Result:
        """The ramp on the first (coarsest) of ``grids``, then Newton on
        each finer one from the prolongated state; the last level's Result."""
        coarser = None  # the previous level's flow (its state stays distributed)
        for k, grid in enumerate(grids):
            silo = self if grid is self.grid else self._on_grid(grid)
            t_level, first = time.perf_counter(), len(steps)
            ramped = coarser is None
            if coarser is not None:
                silo.flow.set_boundary("south", Velocity(0.0, -self.outlet_velocity))
                silo.flow.prolong_from(coarser)
                try:
                    # A few pseudo-transient steps at most: from a good guess
                    # Newton converges, and the ramp is the cheaper fallback.
                    r = silo.flow.solve(pseudo_transient_steps=8)
                    steps.append(
                        {
                            "outlet_velocity": self.outlet_velocity,
                            "cells": [grid.nx, grid.ny],
                            **{key: r.diagnostics[key] for key in ("newton_iterations", "linear_iterations")},
                        }
                    )
                    bar.set_postfix(
                        grid=f"{grid.nx}x{grid.ny}", newton=r.diagnostics["newton_iterations"], refresh=False
                    )
                except SolverError:
                    ramped = True  # from rest on this grid instead
                    extend(bar, len(fractions))
                bar.update()
            if ramped:
                r = silo._continuation(fractions, steps, bar)
            mine = steps[first:]
            levels_done.append(
                {
                    "cells": [grid.nx, grid.ny],
                    "ramp": ramped,
                    "time_s": time.perf_counter() - t_level,
                    "newton_iterations": int(sum(st["newton_iterations"] for st in mine)),
                    "linear_iterations": int(sum(st["linear_iterations"] for st in mine)),
                }
            )
            coarser = silo.flow
        return r

    def _continuation(self, fractions: Sequence[float], steps: list, bar) -> Result:
        """The ramp in the outlet velocity from rest on this silo's grid;
        ``bar`` (granular._progress) advances by one per fraction."""
        self._rest()
        V_prev = 0.0
        for f in fractions:
            r = self._ramp(V_prev, f * self.outlet_velocity, steps, len(fractions), depth=0)
            V_prev = f * self.outlet_velocity
            bar.set_postfix(
                grid=f"{self.grid.nx}x{self.grid.ny}",
                outlet=f"{V_prev:.3g} m/s",
                newton=r.diagnostics["newton_iterations"],
                theta=f"{r['theta'].min():.3g}..{r['theta'].max():.3g}",
                refresh=False,
            )
            bar.update()
        return r

    def _ramp(self, V_from: float, V_to: float, steps: list, total: int, depth: int) -> Result:
        """Solve at outlet velocity V_to from the converged state at V_from:
        the velocities scaled by V_to / V_from first (the new outlet flux
        met from the start; otherwise the whole correction sits in the
        outlet cells and Newton fails as the grid is refined), and the
        increment halved where Newton still fails (down to 1/16)."""
        saved = self.flow.snapshot()
        if V_from > 0.0:
            self.flow.scale_velocity(V_to / V_from)
        self.flow.set_boundary("south", Velocity(0.0, -V_to))
        try:
            r = self.flow.solve()
        except SolverError as err:
            self.flow.restore(saved)
            if depth >= 4 or V_from <= 0.0:
                raise SolverError(
                    f"silo: the discharge at outlet velocity {V_to:.4g} m/s (step {len(steps) + 1} of "
                    f"about {total} of the ramp) did not converge: {err}"
                ) from err
            mid = 0.5 * (V_from + V_to)
            self._ramp(V_from, mid, steps, total, depth + 1)
            return self._ramp(mid, V_to, steps, total, depth + 1)
        steps.append(
            {"outlet_velocity": V_to, **{k: r.diagnostics[k] for k in ("newton_iterations", "linear_iterations")}}
        )
        return r

    def discharge_onset(
        self, ramp_time: float = 1.0, duration: float = 2.0, steps: int = 40, snapshots: int = 9, progress: bool = True
    ) -> Result:
        """The onset of discharge as a transient: from the filled silo at
        rest (hydrostatic, theta = inflow theta), the outlet velocity ramps
        linearly to its value over ``ramp_time`` [s] and is held; backward
        Euler steps (StokesFlow2D.step) over ``duration``. Returns a Result
        with the wall profile wall_z and, at ``snapshots`` times
        (onset_times), onset_wall_normal_stress (snapshots x wall faces) and
        onset_outlet_velocity; diagnostics peak_height_history (the height
        of the wall normal stress peak at each snapshot), its first and last
        values, and least_wall_normal_stress (negative: the incompressible
        pseudo-fluid pulls on the wall while the cold, stiff material is set
        moving, which a granular material cannot). Steps where Newton fails
        are taken in sub-steps (down to 1/64 of a step). The silo's state is the final one
        afterwards. ``progress``: a bar over the time steps (stderr, rank 0, a
        terminal only; granular._progress)."""
        a = _v.arguments(
            _v.SOLVE["Silo.discharge_onset"],
            dict(ramp_time=ramp_time, duration=duration, steps=steps, snapshots=snapshots, progress=progress),
        )
        if not a["snapshots"] <= a["steps"] + 1:
            raise ValueError(
                f"snapshots = {snapshots!r} is outside its valid range [2, steps + 1] = [2, {a['steps'] + 1}]"
            )
        require_all_same(self.flow.comm, {k: v for k, v in a.items() if k != "progress"})
        ramp_time, duration, steps, snapshots = a["ramp_time"], a["duration"], a["steps"], a["snapshots"]
        t0 = time.perf_counter()
        # The filled silo at rest.
        self._rest()
        self.flow.set_boundary("south", Velocity(0.0, 0.0))
        self.flow.solve()
        dt = duration / steps
        keep = set(np.round(np.linspace(0, steps, snapshots)).astype(int))
        # The outlet's start and the ramp's end are kinks in the boundary
        # data: sub-steps start small there (dt / 64 from rest, dt / 8 at the
        # ramp's end) and grow back rather than fail at full size first.
        times, stresses, outlet, newton, substep = [], [], [], 0, dt / 64
        z = self.flow.wall_profile("east")["y"]
        bar = progress_bar(steps, "silo onset", enabled=progress, comm=self.flow.comm)
        try:
            for k in range(steps + 1):
                t = k * dt
                if k > 0 and t - dt <= ramp_time < t:
                    substep = min(substep, dt / 8)
                if k > 0:
                    n, substep = self._advance(t - dt, dt, substep, ramp_time, label=f"step {k} of {steps}")
                    newton += n
                if k in keep:
                    w = self.flow.wall_profile("east")
                    times.append(t)
                    stresses.append(w["normal_stress"])
                    outlet.append(self.outlet_velocity * min(t / ramp_time, 1.0))
                    j = int(np.argmax(w["normal_stress"]))
                    bar.set_postfix(
                        t=f"{t:.3g} s", peak=f"{w['normal_stress'][j]:.4g} Pa", peak_z=f"{z[j]:.3g} m", refresh=False
                    )
                if k > 0:
                    bar.update()
        finally:
            bar.close()
        S = np.array(stresses)
        peaks = z[np.argmax(S, axis=1)]
        # The incompressible pseudo-fluid can pull: tension (negative wall
        # normal stress) while the cold material is set moving.
        diag_tension = float(S.min())
        diag = {
            "peak_height_history": peaks,
            "peak_height_start": float(peaks[0]),
            "least_wall_normal_stress": diag_tension,
            "peak_height_end": float(peaks[-1]),
            "transition_height": self.hopper_height,
            "newton_iterations": newton,
            "steps": int(steps),
            "dt": dt,
            "solve_time": time.perf_counter() - t0,
        }
        return Result(
            fields={
                "wall_z": z,
                "onset_times": np.array(times),
                "onset_wall_normal_stress": S,
                "onset_outlet_velocity": np.array(outlet),
            },
            diagnostics=diag,
            meta={
                "scene": self.describe(),
                "model_level": f"2D {self.geometry} transient, backward-Euler steps (PETSc TS)",
                "parameters": {"ramp_time": ramp_time, "duration": duration, "steps": steps},
            },
        )

    def _rest(self) -> None:
        """Back to the silo at rest, theta the inflow theta: where the
        continuation and the onset start."""
        start = np.zeros((self.grid.ny, self.grid.nx, 4))
        start[..., 3] = math.log(self.inflow_theta)
        self.flow.set_state(start)

    def _advance(self, t: float, dt: float, substep: float, ramp_time: float, label: str) -> tuple[int, float]:
        """From t to t + dt in sub-steps, the outlet velocity at the end of
        each: the first as long as the one that last worked (``substep``),
        halved where Newton fails (down to dt / 64), doubled again after two
        in a row succeed (the ramp's start and end are kinks that need small
        steps, the rest does not). Returns the Newton iterations and the
        sub-step to start the next step with."""
        end, h, newton, streak = t + dt, min(substep, dt), 0, 0
        while t < end - 1e-9 * dt:
            h = min(h, end - t)
            V = self.outlet_velocity * min((t + h) / ramp_time, 1.0)
            self.flow.set_boundary("south", Velocity(0.0, -V))
            try:
                newton += self.flow.step(h)["newton_iterations"]
            except SolverError as err:
                if h <= dt / 64 * (1 + 1e-9):
                    raise SolverError(
                        f"silo onset: {label} (t = {t + h:.4g} s) failed with sub-steps down to "
                        f"dt / 64 = {h:.3g} s: {err}"
                    ) from err
                h, streak = 0.5 * h, 0
                continue
            t += h
            streak += 1
            if streak == 2:
                h, streak = min(2.0 * h, dt), 0
        return newton, h

    def _result(self, r: Result, steps, elapsed) -> Result:
        w = self.flow.wall_profile("east")
        z = w["y"]
        fields = dict(r.fields)
        fields.update(
            wall_z=z,
            wall_r=w["x"],
            wall_normal_stress=w["normal_stress"],
            wall_shear_stress=w["shear_stress"],
            wall_slip_velocity=w["slip_velocity"],
            wall_theta=w["theta"],
        )
        rho = self.model._params["rho"]
        diag = dict(r.diagnostics)
        # Discharge: the imposed outlet flux (2 pi per radian, or both halves
        # of a planar bin), times rho.
        diag["discharge_rate"] = WHOLE[self.geometry] * rho * self.flow.side_flux("south")
        diag["transition_height"] = self.hopper_height
        k = int(np.argmax(w["normal_stress"]))
        diag["peak_wall_normal_stress"] = float(w["normal_stress"][k])
        diag["peak_wall_normal_stress_height"] = float(z[k])
        diag.update(finite_fit_diagnostics(self._fits(w, rho)))
        diag.update(boundary_stress_diagnostics(self.flow, ("south", "east", "north"), "silo"))
        diag.update(pressure_diagnostics(r["p"], self.grid.centroids, self.flow.comm, "silo"))
        fields.update(shear_band_profiles(r["speed"], self.grid.centroids[..., 0], w, self.model._params["d"]))
        return continuation_result(r, fields, diag, steps, elapsed, self.describe())

    def _fits(self, w: dict, rho: float) -> dict:
        """Janssen on the cylinder wall away from the transition and the top
        (the first and last tenth of its height left out: the switch and the
        surface), Walker on the hopper wall away from the outlet; both on
        compressed wall points only, each with the wall's own mean
        |tau| / sigma_n over its points."""
        z, sigma, tau = w["y"], w["normal_stress"], w["shear_stress"]
        out = {}
        zt = self.hopper_height
        top = self.height
        cyl = (z > zt + 0.1 * self.cylinder_height) & (z < top - 0.02 * self.cylinder_height)
        janssen, jf = janssen_diagnostics(
            z[cyl], sigma[cyl], self.radius, rho, self.g, top, tau=tau[cyl], geometry=self.geometry
        )
        out.update(janssen)
        # Hopper: distance from the (virtual) apex along the axis.
        apex = -self.outlet_radius / math.tan(math.radians(self.hopper_half_angle_deg))
        hop = (z < zt) & (z > 0.25 * zt) & (sigma > 0)
        out["walker_wall_mean_friction"] = mean_wall_friction(sigma[hop], tau[hop])
        try:
            k_t = int(np.argmin(np.abs(z - zt)))
            # The mean vertical stress entering the hopper: Janssen's at the
            # transition when the cylinder fit holds, else fitted too.
            sigma_t = None if jf is None else float(jf.vertical_stress(np.array([zt]))[0])
            wf = fit_walker(
                z[hop] - apex,
                sigma[hop],
                self.hopper_half_angle_deg,
                zt - apex,
                sigma_t,
                rho,
                self.g,
                hopper=WALKER_HOPPERS[self.geometry],
            )
            out.update(
                walker_stress_ratio=wf.stress_ratio,
                walker_wall_friction=wf.wall_friction,
                walker_wall_friction_angle_deg=wf.wall_friction_angle_deg,
                walker_internal_friction_angle_deg=wf.internal_friction_angle_deg,
                walker_residual_rms=wf.residual_rms,
                walker_transition_wall_stress=float(sigma[k_t]),
            )
        except FIT_ERRORS as err:
            out["walker_error"] = str(err)
        return out


__all__ = ["Silo"]
