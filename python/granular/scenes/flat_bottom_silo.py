"""Axisymmetric flat-bottomed silo with a central orifice (MODELS 7; thesis
3.6), discharged at an imposed orifice velocity.

The material is the fluctuating-energy pseudo-fluid of MODELS 2.5 with the
constants of thesis Table 3.2 (material "silo_flat_bottom"): no-slip walls
and insulated theta. The domain is the rectangle r in [0, R], z in [0, H]
(R = 50 d, H = 800 d by default): the axis a symmetry line, the side wall
and the solid part of the bottom no-slip, the orifice r < R_o in the bottom
a uniform downward velocity (a feeder's discharge rate), the top a
stress-free surface kept full, where material enters at the inflow theta.

The steady state is reached by continuation in the orifice velocity, as in
granular.Silo, but along a different path (FlatBottomSilo.solve says why):
the slow steps at a raised viscosity cap, each step started from the last
state with its velocity scaled to the new orifice velocity.
"""

from __future__ import annotations

import copy
import math
import time
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np

from granular import _validate as _v
from granular import materials as _materials
from granular._collective import require_all_same
from granular._progress import extend, progress_bar
from granular.errors import SolverError
from granular.options import get_option, set_options
from granular.flow2d import (
    GranularTemperatureModel,
    NoSlip,
    StokesFlow2D,
    StressFree,
    StructuredGrid2D,
    Symmetry,
    Velocity,
)
from granular.flow2d.grid import graded_points
from granular.result import Result
from granular.scenes.silo_results import (
    FREE_OUTLET_REFUSED,
    WHOLE,
    boundary_stress_diagnostics,
    continuation_result,
    finite_fit_diagnostics,
    janssen_diagnostics,
    pressure_diagnostics,
    shear_band_profiles,
)


DEFAULT_RAMP = (1e-5, 1e-4, 1e-3, 3e-3, 0.01, 0.03, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
SWITCH_FRACTION = 0.1


def _radial_vertices(radius: float, orifice_radius: float, n_orifice: int, n_outer: int, grading: float) -> np.ndarray:
    """Radial vertex positions with one exactly at the orifice edge (so the
    imposed velocity covers exactly r < R_o): n_orifice cells over the
    orifice, clustered towards its edge, and n_outer over the solid bottom,
    clustered towards both the edge (the velocity jumps there) and the wall
    (the no-slip shear band)."""
    inner = orifice_radius * graded_points(n_orifice, 0.5 * grading, "end")
    outer = orifice_radius + (radius - orifice_radius) * graded_points(n_outer, grading, "both")
    return np.concatenate([inner, outer[1:]])


class FlatBottomSilo:
    """A flat-bottomed cylinder of radius R and height H with a central
    orifice of radius R_o in the bottom.

    Parameters
    ----------
    material: name or Material with granular-temperature constants
        (default "silo_flat_bottom", thesis Table 3.2: theta_star 10, eta_0 =
        k_0 = 1 1/s, rho 1000 kg/m^3; d 3 mm and mu 0.3 as Table 3.1).
    radius, height: the cylinder [m]; default 50 d and 800 d (0.15 m and
        2.4 m with d = 3 mm), thesis 3.6.
    orifice_radius: R_o [m]; default 5 d, which the source does not print
        (at least 2 d: a narrower orifice jams).
        An outlet of 10 d is above the arching limit of coarse grains
        (outlets below about 6 d jam; Beverloo's empty annulus is ~ 1.5 d
        wide) and small against the silo (R/R_o = 10), so the flow
        converges strongly above the orifice and leaves stagnant corners,
        the regime of a flat-bottomed silo.
    orifice_velocity: V, the uniform downward velocity imposed over the
        orifice [m/s] (default 0.05, the outlet velocity of Table 3.1,
        whose operating point Table 3.2 keeps).
    inflow_theta: theta of the material entering at the top [m^2/s^2]
        (default 0.5, as granular.Silo).
    viscosity_max: cap of the Eyring viscosity in jammed zones [Pa s]
        (MODELS 2.7; default 1e6, as granular.Silo).
    ramp_viscosity_max: the raised cap of the slow continuation steps
        [Pa s] (default 1e8; see :meth:`solve`).
    cells: (orifice, outer radial, vertical) cells: over the orifice
        radius, over the solid bottom from the orifice edge to the wall, and
        over the height; default (5, 15, 100), about a minute.
    grading, grading_z: tanh clustering radially towards the orifice edge
        (where the imposed velocity jumps to zero) and the wall (the
        no-slip shear band), and vertically towards the bottom (the
        stagnant corner and the converging flow); default 1.5 each.
    stagnant_fraction: a cell is stagnant where its speed is below this
        fraction of the mean descent velocity of the cylinder, U = V
        (R_o/R)^2 (default 0.01; see :meth:`solve`).
    outlet: "imposed" (default, the only one this model takes: "free" is
        refused with the evidence; granular.SiloDischarge predicts the rate
        of a free discharge with mu(I)).
    geometry: "axisymmetric" (default: a cylinder) or "planar" (a bin of
        half-width R with a slot orifice of half-width R_o, per unit depth:
        rates in kg/(m s), the mean descent V R_o / R, Janssen's slot).
    g: gravity [m/s^2]; comm, options_prefix: MPI communicator, PETSc
        options prefix of the solver (default "flat_silo_").
    """

    def __init__(
        self,
        material: Union[str, "_materials.Material"] = "silo_flat_bottom",
        radius: Optional[float] = None,
        height: Optional[float] = None,
        orifice_radius: Optional[float] = None,
        orifice_velocity: float = 0.05,
        inflow_theta: float = 0.5,
        viscosity_max: float = 1e6,
        ramp_viscosity_max: float = 1e8,
        cells: Tuple[int, int, int] = (5, 15, 100),
        grading: float = 1.5,
        grading_z: float = 1.5,
        stagnant_fraction: float = 0.01,
        g: float = 9.81,
        geometry: str = "axisymmetric",
        outlet: str = "imposed",
        comm=None,
        options_prefix: str = "flat_silo_",
    ):
        a = _v.arguments(
            _v.SCENES["FlatBottomSilo"],
            dict(
                material=material,
                radius=radius,
                height=height,
                orifice_radius=orifice_radius,
                orifice_velocity=orifice_velocity,
                inflow_theta=inflow_theta,
                viscosity_max=viscosity_max,
                ramp_viscosity_max=ramp_viscosity_max,
                cells=cells,
                grading=grading,
                grading_z=grading_z,
                stagnant_fraction=stagnant_fraction,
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
        d = m.d
        radius = 50 * d if a["radius"] is None else a["radius"]
        height = 800 * d if a["height"] is None else a["height"]
        orifice_radius = 5 * d if a["orifice_radius"] is None else a["orifice_radius"]
        if not orifice_radius < radius:
            raise ValueError(f"orifice_radius = {orifice_radius!r} is outside its valid range (0, radius = {radius})")
        _v.grains("orifice_radius", orifice_radius, d, "the orifice's diameter 2 orifice_radius", factor=2.0)
        _v.grains("radius", radius, d, "the silo's diameter 2 radius", factor=2.0)
        _v.grains("height", height, d, "the silo's height")
        # Collective: ranks given different parameters would build different
        # grids and wait for each other forever, or mix their inputs.
        require_all_same(
            comm, {**a, "material": m.as_dict(), "radius": radius, "height": height, "orifice_radius": orifice_radius}
        )
        # Refused before the grid is built (collective, as the solver is).
        n_o, n_w, n_z = a["cells"]
        _v.require_memory_2d("cells", a["cells"], (n_o + n_w) * n_z, 4, comm)
        orifice_velocity, inflow_theta, stagnant_fraction, g = (
            a["orifice_velocity"],
            a["inflow_theta"],
            a["stagnant_fraction"],
            a["g"],
        )
        viscosity_max, ramp_viscosity_max = a["viscosity_max"], a["ramp_viscosity_max"]
        grading, grading_z = a["grading"], a["grading_z"]
        n_o, n_w, n_z = a["cells"]
        self.material, self.g, self.geometry = m, float(g), a["geometry"]
        self.radius, self.height, self.orifice_radius = float(radius), float(height), float(orifice_radius)
        self.orifice_velocity, self.inflow_theta = float(orifice_velocity), float(inflow_theta)
        self.stagnant_fraction = float(stagnant_fraction)
        self.viscosity_max, self.ramp_viscosity_max = float(viscosity_max), float(ramp_viscosity_max)
        t = m.temperature
        self.model = GranularTemperatureModel(
            rho=t["rho"],
            d=d,
            eta_0=t["eta_0"],
            k_0=t["k_0"],
            theta_star=t["theta_star"],
            friction=t["mu"],
            viscosity_max=viscosity_max,
        )
        self.cells, self.grading, self.grading_z = (int(n_o), int(n_w), int(n_z)), float(grading), float(grading_z)
        r_nodes = _radial_vertices(self.radius, self.orifice_radius, int(n_o), int(n_w), self.grading)
        xi_nodes = np.linspace(0.0, 1.0, len(r_nodes))
        H = self.height
        # xi is evaluated at the uniform points xi_nodes (no grading_x), so
        # np.interp returns r_nodes exactly.
        self.grid = StructuredGrid2D.mapped(
            int(n_o + n_w),
            int(n_z),
            lambda xi, eta: (np.interp(xi, xi_nodes, r_nodes), H * eta),
            grading_y=self.grading_z,
            cluster_y="start",
            axisymmetric=self.geometry == "axisymmetric",
        )
        # MUMPS's null-pivot detection: without it a Newton iterate with
        # a near-singular Jacobian ends the factorisation with an error
        # that every later solve of this solver repeats.
        if get_option("mat_mumps_icntl_24", prefix=options_prefix) is None:
            set_options({"mat_mumps_icntl_24": 1}, prefix=options_prefix)
        self.flow = self._make_flow(self.grid, comm, options_prefix)

    def _make_flow(self, grid: StructuredGrid2D, comm, options_prefix: str) -> StokesFlow2D:
        return StokesFlow2D(
            grid,
            self.model,
            self._boundary(self.orifice_velocity),
            body_force=(0.0, -self.model._params["rho"] * self.g),
            theta_boundary={"north": self.inflow_theta},
            initial_theta=self.inflow_theta,
            comm=comm,
            options_prefix=options_prefix,
        )

    #: Where the stagnant zone's height is also read: this many grains from
    #: the wall (stagnant_height_off_wall).
    OFF_WALL = 5

    #: The coarsest grid a sequence starts from: (orifice, outer radial,
    #: vertical) cells at least.
    COARSEST = (2, 6, 40)

    def _levels(self, levels: Union[int, str]) -> List[Tuple[int, int, int]]:
        """The cell counts of the grid sequence, coarsest first: halved while
        all three stay even (the orifice edge stays a vertex) and at least
        COARSEST; at most ``levels`` ("auto": as many as that allows)."""
        levels = _v.SOLVE["FlatBottomSilo"]["levels"].check("levels", levels)
        if levels == "auto":
            levels = 64
        counts = [self.cells]
        while len(counts) < levels and all(n % 2 == 0 and n // 2 >= m for n, m in zip(counts[0], self.COARSEST)):
            counts.insert(0, tuple(n // 2 for n in counts[0]))
        return counts

    def _on_grid(self, cells: Tuple[int, int, int]) -> "FlatBottomSilo":
        """The same silo on the nested grid of ``cells`` (every 2^k-th vertex
        of this one): a level of the grid sequence."""
        level = copy.copy(self)
        k = self.cells[0] // cells[0]
        level.grid = StructuredGrid2D(self.grid.vertices[::k, ::k], axisymmetric=self.grid.axisymmetric)
        level.cells = tuple(cells)
        level.flow = self._make_flow(level.grid, self.flow.comm, self.flow.options_prefix)
        return level

    def _bottom(self, V: float) -> list:
        Ro = self.orifice_radius
        return [Velocity(0.0, -V, where=lambda x, y: x < Ro), NoSlip()]

    def _boundary(self, V: float) -> dict:
        return {"west": Symmetry(), "east": NoSlip(), "south": self._bottom(V), "north": StressFree()}

    def describe(self) -> dict:
        return {
            "scene": "FlatBottomSilo",
            "geometry": self.geometry,
            "material": self.material.as_dict(),
            "radius": self.radius,
            "height": self.height,
            "orifice_radius": self.orifice_radius,
            "orifice_velocity": self.orifice_velocity,
            "inflow_theta": self.inflow_theta,
            "walls": "no slip, insulated theta",
            "viscosity_max": self.viscosity_max,
            "ramp_viscosity_max": self.ramp_viscosity_max,
            "cells": list(self.cells),
            "grading": self.grading,
            "grading_z": self.grading_z,
            "stagnant_fraction": self.stagnant_fraction,
            "model": self.model.describe(),
        }

    # -- solve ------------------------------------------------------------------
    def continuation_plan(self, ramp: Optional[Sequence[float]] = None) -> List[Tuple[float, float]]:
        """The (orifice velocity fraction, viscosity cap) steps solve()
        takes: the fractions of ``ramp`` below SWITCH_FRACTION at the raised
        cap ramp_viscosity_max, then at the first fraction from there the
        cap lowered a decade at a time to viscosity_max, then the rest."""
        fractions = _v.SOLVE["FlatBottomSilo"]["ramp"].check("ramp", ramp) if ramp is not None else list(DEFAULT_RAMP)
        cap, high = self.viscosity_max, max(self.ramp_viscosity_max, self.viscosity_max)
        plan, lowered = [], high == cap
        for f in fractions:
            if lowered:
                plan.append((f, cap))
                continue
            plan.append((f, high))
            if f >= SWITCH_FRACTION or f == fractions[-1]:
                c = high
                while c > cap * (1 + 1e-12):
                    c = max(c / 10.0, cap)
                    plan.append((f, c))
                lowered = True
        return plan

    def solve(
        self, ramp: Optional[Sequence[float]] = None, progress: bool = True, levels: Union[int, str] = "auto"
    ) -> Result:
        """The steady discharge, by continuation in the orifice velocity.

        ``levels``: grid sequencing. The continuation runs on the coarsest
        of the nested grids (cell counts halved while all three stay even
        and at least COARSEST), then Newton on each finer grid from the
        prolongated state (the continuation there too if it fails); 1: the
        continuation on this grid only. The default cells (5, 15, 100) have
        one level. ``progress``: a bar over the solves (the continuation's
        steps, then one per finer grid) on stderr, rank 0, a terminal only
        (granular._progress).

        ``ramp``: the increasing fractions of orifice_velocity solved in
        turn, ending at 1 (default 1e-5, 1e-4, 1e-3, 3e-3, 0.01, 0.03, then
        0.1 to 1 in tenths). Below SWITCH_FRACTION (0.1) the viscosity cap
        is raised to ramp_viscosity_max; at the first fraction from there
        it is lowered a decade at a time to viscosity_max
        (:meth:`continuation_plan` lists the steps). Why: the material
        enters at theta 0.5, where its Eyring viscosity (4.4e6 Pa s) is
        above the cap of 1e6. Capped, the slowly sheared material cools by
        friction without stiffening, and nothing balances the cooling: at
        orifice velocities of about 0.1 to 1 % of V Newton drives theta in
        the bottom corner towards zero and does not converge, so with the
        cap of 1e6 there is no path of steady states from a creeping to
        the full discharge. Under the raised cap the cooling material
        stiffens until its shear heating balances the friction, and the
        path is smooth; once the flow above the orifice is hot the cap
        acts only in the stagnant corner and can be lowered. Each step
        starts from the last state with its velocity scaled to the new
        orifice velocity, which satisfies continuity and the velocity
        boundaries exactly. A step that fails raises SolverError naming
        it.

        Returns a Result: fields u (radial), v (vertical), p, theta,
        viscosity and speed on the cells; the side-wall profile wall_z,
        wall_normal_stress, wall_shear_stress (the upward friction on the
        material), wall_theta (from the bottom up); the bottom profile
        bottom_r, bottom_normal_stress, bottom_shear_stress, bottom_theta
        (from the axis out; over the orifice the normal stress is the one
        the imposed outflow exerts, negative where it pulls).

        Diagnostics:

        - discharge_rate [kg/s]: rho times the imposed orifice flux (2 pi
          per radian), rho V pi R_o^2 to round-off;
          mean_descent_velocity U = V (R_o/R)^2.
        - The stagnant zone: the cells whose speed is below
          stagnant_fraction * U (material at least 100 times slower than
          the mean descent by default) connected to the bottom corner cell
          at the wall; its stagnant_volume [m^3] and
          stagnant_volume_fraction of the silo, its height at the wall
          (stagnant_corner_height: the top of its highest cell in the
          column next to the wall), its inner edge on the bottom
          (stagnant_bottom_inner_radius: the inner face of its innermost
          cell in the bottom row) and stagnant_corner_angle_deg, the slope
          from the horizontal of the line joining the two; zero height and
          angle (inner radius R) when the corner cell moves faster. The
          height at the wall and the inner edge on the bottom move under
          refinement (the cells next to the no-slip walls get slower as
          they get thinner, and the zone follows the walls' boundary
          layers; 16, 24, 39 d at 16 x 80, 32 x 160, 64 x 320 cells):
          stagnant_height_off_wall, its height OFF_WALL = 5 grains from
          the wall (6.2, 6.2, 5.4 d), and the volume fraction (within 5 %)
          are the measures that settle.
        - orifice_speed, orifice_theta (the bottom cell on the axis) and
          corner_speed, corner_theta (the bottom cell at the wall).
        - The vertical force balance: weight [N] of the fill,
          wall_load_fraction (carried by the side-wall friction) and
          bottom_load_fraction (by the bottom's normal stress, orifice
          included); they add up to 1 in a converged state.
          bottom_mean_normal_stress over the solid bottom against the
          hydrostatic rho g H (hydrostatic_bottom_stress).
        - wall_normal_stress_max and the Janssen fit of the side wall
          (granular.analysis.fit_janssen, the lowest tenth and the top 2 %
          of the height left out: the corner and the surface):
          janssen_wall_friction, janssen_stress_ratio, the angles,
          janssen_asymptote rho g R/(2 mu_w), janssen_residual_rms; or
          janssen_error (an angle no Coulomb state gives is left out,
          ``<name>_reason`` saying why).
        - min_pressure over the cells, where (min_pressure_r,
          min_pressure_z) and tension (it is negative: the pseudo-fluid
          pulls, which grains cannot; a TensionWarning names it).
        - Solver statistics: continuation_steps, newton_iterations and
          linear_iterations over all steps, solve_time; per step in
          meta["solver_statistics"]["ramp"], per grid in ["levels"].
        """
        _v.SOLVE["FlatBottomSilo"]["progress"].check("progress", progress)
        plan = self.continuation_plan(ramp)
        counts = self._levels(levels)
        require_all_same(self.flow.comm, {"ramp": plan, "levels": levels})  # levels: checked by _levels
        t0 = time.perf_counter()
        steps: list = []
        levels_done: list = []
        # The continuation on the coarsest grid and one Newton solve on each finer one.
        bar = progress_bar(
            len(plan) + len(counts) - 1, "flat-bottomed silo", unit="solve", enabled=progress, comm=self.flow.comm
        )
        try:
            r = self._sequence(counts, plan, steps, levels_done, bar)
        finally:
            bar.close()
        out = self._result(r, steps, time.perf_counter() - t0)
        out.meta["solver_statistics"]["levels"] = levels_done
        return out

    def _sequence(self, counts, plan: List[Tuple[float, float]], steps: list, levels_done: list, bar) -> Result:
        """The continuation on the first (coarsest) of the cell counts
        ``counts``, then Newton on each finer grid from the prolongated
        state; the last level's Result."""
        coarser = None  # the previous level's flow (its state stays distributed)
        for cells in counts:
            silo = self if cells == self.cells else self._on_grid(cells)
            t_level, first = time.perf_counter(), len(steps)
            ramped = coarser is None
            if coarser is not None:
                silo.flow.prolong_from(coarser)
                try:
                    r = silo.flow.solve(pseudo_transient_steps=8)
                    steps.append(
                        {
                            "orifice_velocity": self.orifice_velocity,
                            "viscosity_max": self.viscosity_max,
                            "cells": list(cells),
                            **{k: r.diagnostics[k] for k in ("newton_iterations", "linear_iterations")},
                        }
                    )
                    bar.set_postfix(
                        grid=f"{silo.grid.nx}x{silo.grid.ny}", newton=r.diagnostics["newton_iterations"], refresh=False
                    )
                except SolverError:
                    ramped = True  # the continuation on this grid instead, from rest
                    start = np.zeros((silo.grid.ny, silo.grid.nx, 4))
                    start[..., 3] = math.log(self.inflow_theta)
                    silo.flow.set_state(start)
                    extend(bar, len(plan))
                bar.update()
            if ramped:
                r = silo._continuation(plan, steps, bar)
            mine = steps[first:]
            levels_done.append(
                {
                    "cells": [silo.grid.nx, silo.grid.ny],
                    "ramp": ramped,
                    "time_s": time.perf_counter() - t_level,
                    "newton_iterations": int(sum(st["newton_iterations"] for st in mine)),
                    "linear_iterations": int(sum(st["linear_iterations"] for st in mine)),
                }
            )
            coarser = silo.flow
        return r

    def _continuation(self, plan: List[Tuple[float, float]], steps: list, bar) -> Result:
        """The continuation of ``plan`` (continuation_plan) on this silo's
        grid, from its current state; ``bar`` (granular._progress) advances
        by one per step."""
        V_last = None
        for f, cap in plan:
            V = f * self.orifice_velocity
            if V_last is not None and V != V_last:
                # Continuity and the velocity boundaries are linear in the
                # velocity: the last state scaled to the new orifice
                # velocity satisfies them exactly, so Newton (and its
                # pseudo-transient fallback, which holds the velocity
                # near its start) only has momentum and energy to correct.
                self.flow.scale_velocity(V / V_last)
            self.flow.viscosity = self.model.with_regularisation(cap)
            self.flow.set_boundary("south", self._bottom(V))
            try:
                r = self.flow.solve()
            except SolverError as err:
                raise SolverError(
                    f"flat-bottomed silo: the discharge at orifice velocity {V:.4g} m/s with the "
                    f"viscosity cap {cap:.3g} Pa s (step {len(steps) + 1} of {len(plan)} of the "
                    f"continuation) did not converge: {err}"
                ) from err
            finally:
                self.flow.viscosity = self.model
            V_last = V
            steps.append(
                {
                    "orifice_velocity": V,
                    "viscosity_max": cap,
                    **{k: r.diagnostics[k] for k in ("newton_iterations", "linear_iterations")},
                }
            )
            bar.set_postfix(
                grid=f"{self.grid.nx}x{self.grid.ny}",
                orifice=f"{V:.3g} m/s",
                cap=f"{cap:.3g} Pa s",
                newton=r.diagnostics["newton_iterations"],
                theta=f"{r['theta'].min():.3g}..{r['theta'].max():.3g}",
                refresh=False,
            )
            bar.update()
        return r

    def _result(self, r: Result, steps, elapsed) -> Result:
        w = self.flow.wall_profile("east")
        b = self.flow.wall_profile("south")
        z = w["y"]
        fields = dict(r.fields)
        fields.update(
            wall_z=z,
            wall_normal_stress=w["normal_stress"],
            wall_shear_stress=w["shear_stress"],
            wall_theta=w["theta"],
            bottom_r=b["x"],
            bottom_normal_stress=b["normal_stress"],
            bottom_shear_stress=b["shear_stress"],
            bottom_theta=b["theta"],
        )
        rho = self.model._params["rho"]
        diag = dict(r.diagnostics)
        diag["discharge_rate"] = WHOLE[self.geometry] * rho * self.flow.side_flux("south")
        diag.update(self._stagnant(r))
        diag.update(self._loads(w, b, rho))
        diag["wall_normal_stress_max"] = float(np.max(w["normal_stress"]))
        diag.update(finite_fit_diagnostics(self._fits(w, rho)))
        diag.update(boundary_stress_diagnostics(self.flow, ("south", "east", "north"), "flat-bottomed silo"))
        diag.update(pressure_diagnostics(r["p"], self.grid.centroids, self.flow.comm, "flat-bottomed silo"))
        fields.update(shear_band_profiles(r["speed"], self.grid.centroids[..., 0], w, self.model._params["d"]))
        return continuation_result(r, fields, diag, steps, elapsed, self.describe())

    def _stagnant(self, r: Result) -> dict:
        speed, vol = r["speed"], r.grid["volume"]
        # The mean descent: the orifice flux over the cross-section.
        exponent = 2 if self.geometry == "axisymmetric" else 1
        U = self.orifice_velocity * (self.orifice_radius / self.radius) ** exponent
        limit = self.stagnant_fraction * U
        still = speed < limit
        # The zone: the slow cells connected (through faces) to the corner
        # cell; slow cells elsewhere (next to the wall higher up, on a fine
        # grid) are the wall's shear band, not the dead zone.
        zone = np.zeros_like(still)
        zone[0, -1] = still[0, -1]
        while zone.any():
            grown = zone.copy()
            grown[1:] |= zone[:-1]
            grown[:-1] |= zone[1:]
            grown[:, 1:] |= zone[:, :-1]
            grown[:, :-1] |= zone[:, 1:]
            grown &= still
            if (grown == zone).all():
                break
            zone = grown
        V = self.grid.vertices
        out = {
            "mean_descent_velocity": U,
            "stagnant_speed_limit": limit,
            "stagnant_volume": WHOLE[self.geometry] * float(np.sum(vol[zone])),
            "stagnant_volume_fraction": float(np.sum(vol[zone]) / np.sum(vol)),
        }
        wall_rows = np.nonzero(zone[:, -1])[0]
        bottom_cols = np.nonzero(zone[0])[0]
        h = float(V[wall_rows.max() + 1, -1, 1]) if wall_rows.size else 0.0
        inner = float(V[0, bottom_cols.min(), 0]) if bottom_cols.size else self.radius
        out.update(
            stagnant_corner_height=h,
            stagnant_bottom_inner_radius=inner,
            stagnant_corner_angle_deg=math.degrees(math.atan2(h, self.radius - inner)) if h > 0 else 0.0,
        )
        # The height at the wall is the top of the zone in the column next
        # to the no-slip wall, whose cells get slower as they get thinner: it
        # climbs the wall's boundary layer under refinement (and the inner
        # edge creeps along the no-slip bottom likewise). Its height
        # OFF_WALL grains from the wall, where the speed is resolved, does
        # not; nor does the zone's volume.
        r_off = self.radius - self.OFF_WALL * self.material.d
        k = int(np.clip(np.searchsorted(V[0, :, 0], r_off) - 1, 0, zone.shape[1] - 1))
        rows = np.nonzero(zone[:, k])[0]
        h_off = float(V[rows.max() + 1, k, 1]) if rows.size else 0.0
        out["stagnant_height_off_wall"] = h_off
        out.update(
            orifice_speed=float(speed[0, 0]),
            corner_speed=float(speed[0, -1]),
            orifice_theta=float(r["theta"][0, 0]),
            corner_theta=float(r["theta"][0, -1]),
        )
        return out

    def _loads(self, w: dict, b: dict, rho: float) -> dict:
        """Who carries the weight: the side wall's friction and the
        bottom's normal stress (the top is free, the flow inertia-free)."""
        _, _, wall_area = self.grid.side_geometry("east")
        _, _, bottom_area = self.grid.side_geometry("south")
        weight = rho * self.g * float(np.sum(self.grid.volumes))
        wall = float(np.sum(w["shear_stress"] * wall_area))
        bottom = float(np.sum(b["normal_stress"] * bottom_area))
        solid = b["x"] > self.orifice_radius
        return {
            "weight": WHOLE[self.geometry] * weight,
            "wall_load_fraction": wall / weight,
            "bottom_load_fraction": bottom / weight,
            "bottom_mean_normal_stress": float(
                np.sum((b["normal_stress"] * bottom_area)[solid]) / np.sum(bottom_area[solid])
            ),
            "hydrostatic_bottom_stress": rho * self.g * self.height,
        }

    def _fits(self, w: dict, rho: float) -> dict:
        """Janssen on the side wall, the lowest tenth (the stagnant corner)
        and the top 2 % (the surface layer) of the height left out, on its
        compressed points, with the wall's own mean |tau| / sigma_n."""
        H = self.height
        z = w["y"]
        part = (z > 0.1 * H) & (z < 0.98 * H)
        return janssen_diagnostics(
            z[part],
            w["normal_stress"][part],
            self.radius,
            rho,
            self.g,
            H,
            tau=w["shear_stress"][part],
            geometry=self.geometry,
        )[0]


__all__ = ["FlatBottomSilo"]
