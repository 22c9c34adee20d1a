"""Free discharge of a flat-bottomed silo through its orifice: the discharge
rate predicted, not imposed (MODELS 2.1 and 2.7; Beverloo's law).

The grains follow the incompressible mu(I) rheology (MODELS 2.1) with
momentum inertia, at the bulk density phi rho_p. The orifice in the bottom
is traction free (the grains leave under gravity and accelerate through a
free-fall arch), the rest of the bottom and the wall are walls (no slip, or
Coulomb friction mu_w), the axis (axisymmetric) or the mid-plane (planar, a
bin per unit depth) a symmetry line, and the top a stress-free surface kept
full: material enters there at whatever rate the orifice passes, so that a
steady discharge exists.

mu(I)'s viscosity mu(I) p / |gd| vanishes with the pressure, as it must in
the free fall under the orifice, and grows without bound in the stagnant
zones: it is regularised by a floor viscosity_min (added), a cap
viscosity_max and gd_min (MODELS 2.7), each reported in the result.

The steady state is reached the way a silo reaches it: from the filled silo
at rest with the orifice closed, the orifice is opened and the flow
followed in time (backward Euler, steps growing by 1.5 after each success
and halved after a failure) until the discharge rate stops changing; a
steady Newton solve from there ends it.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Optional, Tuple, Union

import numpy as np

from granular import _validate as _v
from granular import materials as _materials
from granular._collective import require_all_same
from granular._progress import progress_bar
from granular.errors import JammedWarning, SolverError
from granular.flow2d.grid import hopper_mapping
from granular.flow2d import (
    FrictionWall,
    MuIViscosity,
    NoSlip,
    StokesFlow2D,
    StressFree,
    StructuredGrid2D,
    Symmetry,
)
from granular.result import Result
from granular.rheology import MuI
from granular.scenes.flat_bottom_silo import _radial_vertices
from granular.scenes.silo_results import WHOLE

GEOMETRIES = ("planar", "axisymmetric")  # the order the example sweeps them
#: The largest viscosity over the orifice, relative to the cap, above which
#: a discharge is reported jammed (measured: flowing discharges 1e-4 to
#: 1e-3, cap-limited ones 0.25 to 0.35).
JAMMED_VISCOSITY_RATIO = 0.05


class SiloDischarge:
    """A flat-bottomed silo (axisymmetric: a cylinder of radius R; planar: a
    bin of half-width R, per unit depth) of height H, emptying through a
    central orifice of radius (half-width) R_o under gravity, kept full at
    the top.

    Parameters
    ----------
    material: name or Material with mu(I) constants mu_s, mu_2, I_0, the grain
        size d and density rho_p (default "glass_beads").
    geometry: "planar" (default; Beverloo's 3/2 law) or "axisymmetric" (5/2).
    radius, height: R and H [m] (default 30 d and 90 d).
    orifice_radius: R_o [m] (default 5 d, an orifice of 10 d); at least 2 d
        (a narrower one jams) and below R.
    hopper_half_angle_deg: None (default) for a flat bottom with the orifice
        in its middle; an angle (0, 90) deg for a hopper (cone, or wedge when
        planar) below the height H converging from R to the orifice, which
        is then the whole bottom.
    solid_fraction: phi of the bulk density rho_b = phi rho_p (default 0.6).
    wall_friction: mu_w of Coulomb-friction walls (wall and bottom); None
        (default): rough, no-slip walls.
    viscosity_min, viscosity_max: the floor and the cap of mu(I)'s
        viscosity [Pa s]; default 0.01 and 1e4 times rho_b d sqrt(g D_o)
        (D_o = 2 R_o), the viscosity of a dense flow at I ~ 0.1 under the
        orifice's head within a factor of a few.
    shear_rate_min: gd_min of |gd| -> sqrt(|gd|^2 + gd_min^2) [1/s]; default
        1e-3 sqrt(g / d).
    pressure_smoothing: the scale [Pa] over which the pressure's positive
        part in mu(I) is smoothed (default rho_b g d, one grain layer's
        weight): its kink where the free fall meets the dense flow stalls
        Newton.
    cells: (orifice, outer radial, vertical) cells: over the orifice, over the
        solid bottom to the wall, over the height (default (6, 12, 36)); with a
        hopper the first two add up to the cells across (all over the orifice
        at the bottom) and the vertical ones span hopper and bin.
    grading, grading_z: tanh clustering radially towards the orifice edge and
        the wall, vertically towards the bottom (default 1.5 and 1.0).
    g: gravity [m/s^2]; comm, options_prefix: MPI communicator, PETSc
        options prefix of the solver (default "discharge_").
    """

    def __init__(
        self,
        material: Union[str, "_materials.Material"] = "glass_beads",
        geometry: str = "planar",
        radius: Optional[float] = None,
        height: Optional[float] = None,
        orifice_radius: Optional[float] = None,
        hopper_half_angle_deg: Optional[float] = None,
        solid_fraction: float = 0.6,
        wall_friction: Optional[float] = None,
        viscosity_min: Optional[float] = None,
        viscosity_max: Optional[float] = None,
        shear_rate_min: Optional[float] = None,
        pressure_smoothing: Optional[float] = None,
        cells: Tuple[int, int, int] = (6, 12, 36),
        grading: float = 1.5,
        grading_z: float = 1.0,
        g: float = 9.81,
        comm=None,
        options_prefix: str = "discharge_",
    ):
        a = _v.arguments(
            _v.SCENES["SiloDischarge"],
            dict(
                material=material,
                geometry=geometry,
                radius=radius,
                height=height,
                orifice_radius=orifice_radius,
                hopper_half_angle_deg=hopper_half_angle_deg,
                solid_fraction=solid_fraction,
                wall_friction=wall_friction,
                viscosity_min=viscosity_min,
                viscosity_max=viscosity_max,
                shear_rate_min=shear_rate_min,
                pressure_smoothing=pressure_smoothing,
                cells=cells,
                grading=grading,
                grading_z=grading_z,
                g=g,
                options_prefix=options_prefix,
            ),
        )
        self._arguments = dict(a, comm=comm)
        m = _v.material(a["material"])
        for name in ("d", "rho_p", "mu_s", "mu_2", "I_0"):
            m._need(name)
        d = m.d
        R = a["radius"] if a["radius"] is not None else 30 * d
        H = a["height"] if a["height"] is not None else 90 * d
        Ro = a["orifice_radius"] if a["orifice_radius"] is not None else 5 * d
        if not Ro < R:
            raise ValueError(f"orifice_radius = {Ro!r} is outside its valid range (0, radius = {R})")
        _v.grains("orifice_radius", Ro, d, "the orifice's width 2 orifice_radius", factor=2.0)
        _v.grains("radius", R, d, "the silo's width 2 radius", factor=2.0)
        _v.grains("height", H, d, "the silo's height")
        require_all_same(comm, {**a, "material": m.as_dict()})
        n_o, n_w, n_z = a["cells"]
        _v.require_memory_2d("cells", (n_o + n_w, n_z), (n_o + n_w) * n_z, 3, comm)
        self.material, self.geometry, self.g = m, a["geometry"], float(a["g"])
        self.radius, self.height, self.orifice_radius = float(R), float(H), float(Ro)
        self.solid_fraction = float(a["solid_fraction"])
        self.bulk_density = self.solid_fraction * m.rho_p
        self.wall_friction = a["wall_friction"]
        scale = self.bulk_density * d * math.sqrt(self.g * 2 * Ro)
        self.viscosity_min = a["viscosity_min"] if a["viscosity_min"] is not None else 0.01 * scale
        self.viscosity_max = a["viscosity_max"] if a["viscosity_max"] is not None else 1e4 * scale
        if not self.viscosity_min < self.viscosity_max:
            raise ValueError(
                f"viscosity_min = {self.viscosity_min!r} is outside its valid range "
                f"(0, viscosity_max = {self.viscosity_max!r}) Pa s"
            )
        self.shear_rate_min = a["shear_rate_min"] if a["shear_rate_min"] is not None else 1e-3 * math.sqrt(self.g / d)
        self.pressure_smoothing = (
            a["pressure_smoothing"] if a["pressure_smoothing"] is not None else self.bulk_density * self.g * d
        )
        self.cells, self.grading, self.grading_z = (int(n_o), int(n_w), int(n_z)), float(grading), float(grading_z)
        # mu(I) at the bulk density: I = |gd| d / sqrt(p / rho_b).
        self.viscosity = MuIViscosity(
            MuI(m.mu_s, m.mu_2, m.I_0),
            d,
            self.bulk_density,
            shear_rate_min=self.shear_rate_min,
            viscosity_max=self.viscosity_max,
            viscosity_min=self.viscosity_min,
            pressure_smoothing=self.pressure_smoothing,
        )
        axi = self.geometry == "axisymmetric"
        self.hopper_half_angle_deg = a["hopper_half_angle_deg"]
        if self.hopper_half_angle_deg is None:
            self.hopper_height = 0.0
            r_nodes = _radial_vertices(R, Ro, n_o, n_w, self.grading)
            xi_nodes = np.linspace(0.0, 1.0, len(r_nodes))
            self.grid = StructuredGrid2D.mapped(
                n_o + n_w,
                n_z,
                lambda xi, eta: (np.interp(xi, xi_nodes, r_nodes), H * eta),
                grading_y=self.grading_z,
                cluster_y="start",
                axisymmetric=axi,
            )
        else:
            mapping, self.hopper_height, _ = hopper_mapping(R, H, self.hopper_half_angle_deg, Ro)
            self.grid = StructuredGrid2D.mapped(
                n_o + n_w, n_z, mapping, grading_x=self.grading, cluster_x="end", axisymmetric=axi
            )
        self.top = self.hopper_height + self.height
        self.comm, self.options_prefix = comm, options_prefix
        self.flow = self._make_flow(open_orifice=True)

    # -- set-up -------------------------------------------------------------------
    def _wall(self):
        if self.wall_friction is None:
            return NoSlip()
        return FrictionWall(friction=self.wall_friction)

    def _make_flow(self, open_orifice: bool) -> StokesFlow2D:
        Ro = self.orifice_radius
        if not open_orifice:
            bottom = self._wall()
        elif self.hopper_half_angle_deg is None:
            bottom = [StressFree(where=lambda x, y: x < Ro), self._wall()]
        else:
            bottom = StressFree()
        rho = self.bulk_density
        return StokesFlow2D(
            self.grid,
            self.viscosity,
            {"west": Symmetry(), "east": self._wall(), "south": bottom, "north": StressFree()},
            body_force=(0.0, -rho * self.g),
            density=rho,
            inertia=True,
            initial_pressure=0.5 * rho * self.g * self.top,
            comm=self.comm,
            options_prefix=self.options_prefix + ("" if open_orifice else "closed_"),
        )

    def _at_rest(self) -> np.ndarray:
        """The filled silo at rest with the orifice closed: the hydrostatic
        pressure relaxed to the steady state of the closed silo."""
        closed = self._make_flow(open_orifice=False)
        y = self.grid.centroids[..., 1]
        start = np.zeros((self.grid.ny, self.grid.nx, 3))
        start[..., 2] = self.bulk_density * self.g * (self.top - y)
        closed.set_state(start)
        closed.solve(progress=False)
        return closed.state()

    def describe(self) -> dict:
        return {
            "scene": "SiloDischarge",
            "material": self.material.as_dict(),
            "geometry": self.geometry,
            "radius": self.radius,
            "height": self.height,
            "orifice_radius": self.orifice_radius,
            "hopper_half_angle_deg": self.hopper_half_angle_deg,
            "hopper_height": self.hopper_height,
            "solid_fraction": self.solid_fraction,
            "bulk_density": self.bulk_density,
            "wall_friction": self.wall_friction,
            "cells": list(self.cells),
            "grading": self.grading,
            "grading_z": self.grading_z,
            "regularisation": {
                "viscosity_min": self.viscosity_min,
                "viscosity_max": self.viscosity_max,
                "shear_rate_min": self.shear_rate_min,
                "pressure_smoothing": self.pressure_smoothing,
            },
        }

    # -- the discharge ------------------------------------------------------------
    def discharge_rate(self) -> float:
        """The mass flow rate out through the orifice of the current state
        [kg/s axisymmetric, kg/(m s) planar]: the whole orifice (2 pi per
        radian; both halves of the planar bin)."""
        flux = self.flow.side_flux("south")
        return self.bulk_density * flux * WHOLE[self.geometry]

    def solve(
        self,
        first_step: Optional[float] = None,
        max_steps: int = 400,
        tolerance: float = 1e-6,
        progress: bool = True,
    ) -> Result:
        """The steady discharge: the orifice opened on the filled silo at
        rest and the flow followed in time until the discharge rate changes
        by less than ``tolerance`` (relative) over a step at least 2 sqrt(D_o /
        g) long (``max_steps`` steps at most, the first ``first_step`` long,
        default 1e-3 sqrt(D_o / g)); then a steady Newton solve from there.
        ``progress``: a bar over the steps (stderr, rank 0, a terminal only).

        Returns a Result with the fields u, v, p, speed, viscosity on the
        cells, the orifice profile orifice_x, orifice_velocity (downward),
        orifice_pressure (of the cells on the orifice), and discharge_history_t, discharge_history (the
        rate after each step from the opening); diagnostics discharge_rate
        [kg/s axisymmetric, kg/(m s) planar], inflow_rate (through the top:
        equal to it at a steady state), mean_orifice_velocity,
        axis_orifice_velocity and free_fall_arch_height = v_axis^2 / (2 g)
        (the height from which a grain falling freely reaches the axis speed
        at the orifice), froude_number = Q / (rho_b sqrt(g) D_o^{3/2}) planar
        (D_o^{5/2} axisymmetric), orifice_viscosity_ratio (the largest
        viscosity over the orifice over the cap) and jammed (above
        JAMMED_VISCOSITY_RATIO: the rate is a creep the cap sets, warned as
        a granular.errors.JammedWarning), time_to_steady [s], steps."""
        a = _v.arguments(
            _v.SOLVE["SiloDischarge"],
            dict(first_step=first_step, max_steps=max_steps, tolerance=tolerance, progress=progress),
        )
        require_all_same(self.flow.comm, {k: v for k, v in a.items() if k != "progress"})
        t0 = time.perf_counter()
        D = 2 * self.orifice_radius
        t_scale = math.sqrt(D / self.g)
        dt = a["first_step"] if a["first_step"] is not None else 1e-3 * t_scale
        dt_max = 2.0 * t_scale
        self.flow.set_state(self._at_rest())
        history_t, history, t, steps, newton, failures = [], [], 0.0, 0, 0, 0
        q_prev = 0.0
        bar = progress_bar(a["max_steps"], "silo discharge", enabled=a["progress"], comm=self.flow.comm)
        try:
            while True:
                if steps >= a["max_steps"]:
                    change = (
                        f"the rate still changed by {abs(history[-1] - history[-2]) / abs(history[-1]):.3g} "
                        "over the last step"
                        if len(history) >= 2 and history[-1] != 0.0
                        else f"the steps had not yet grown to {dt_max:.3g} s"
                    )
                    raise SolverError(
                        f"silo discharge: no steady discharge after {steps} steps (t = {t:.4g} s): {change} "
                        f"(tolerance {a['tolerance']:g}); the state is the last step's"
                    )
                saved = self.flow.snapshot()
                try:
                    rep = self.flow.step(dt)
                except SolverError as err:
                    self.flow.restore(saved)
                    failures += 1
                    if dt < 1e-8 * t_scale:
                        raise SolverError(
                            f"silo discharge: the step at t = {t:.4g} s failed down to dt = {dt:.3g} s: {err}"
                        ) from err
                    dt *= 0.5
                    continue
                t += dt
                steps += 1
                newton += rep["newton_iterations"]
                q = self.discharge_rate()
                history_t.append(t), history.append(q)
                bar.set_postfix(t=f"{t:.3g} s", rate=f"{q:.4g}", refresh=False)
                bar.update()
                if dt >= dt_max and q != 0.0 and abs(q - q_prev) <= a["tolerance"] * abs(q):
                    break
                q_prev = q
                dt = min(1.5 * dt, dt_max)
        finally:
            bar.close()
        r = self.flow.solve(progress=False)
        return self._result(r, history_t, history, t, steps, newton, failures, time.perf_counter() - t0)

    def sweep_orifice(self, orifice_radii, progress: bool = True) -> Result:
        """The steady discharge rate against the orifice size: this silo
        (every parameter but the orifice kept, the same cells over the
        orifice, so that it is resolved alike) solved at each of
        ``orifice_radii`` [m], and Beverloo's law fitted to the rates
        (granular.analysis.fit_beverloo: C and k at the law's exponent, 3/2
        planar or 5/2 axisymmetric, and the exponent fitted free with at
        least 4 sizes). ``progress``: a bar over the sizes.

        Returns a Result with the fields orifice_sizes D_o = 2 R_o [m],
        discharge_rates, froude_numbers, free_fall_arch_heights, jammed (the
        sizes whose rate the viscosity cap sets: left out of the fit, with a
        JammedWarning); diagnostics jammed_sizes,
        beverloo_C, beverloo_C_err, beverloo_k, beverloo_k_err,
        beverloo_exponent (the law's), fitted_exponent, fitted_exponent_err,
        relative_residual_rms; meta the scene and each size's solver
        statistics. A fit that fails leaves the rates and says why
        (``beverloo_error``)."""
        from granular.analysis import fit_beverloo

        radii = [float(r) for r in np.atleast_1d(np.asarray(orifice_radii, dtype=float))]
        if len(radii) < 3 or len(set(radii)) != len(radii):
            raise ValueError(f"orifice_radii = {orifice_radii!r}: at least 3 distinct sizes are needed")
        if not isinstance(progress, bool):
            raise _v.wrong_type("progress", progress, "True or False")
        rates, froude, arches, stats, jammed = [], [], [], [], []
        bar = progress_bar(len(radii), "orifice sweep", unit="size", enabled=progress, comm=self.flow.comm)
        try:
            for R_o in radii:
                scene = SiloDischarge(**{**self._arguments, "orifice_radius": R_o})
                with warnings.catch_warnings():
                    # Reported once for the sweep below, not per size.
                    warnings.simplefilter("ignore", JammedWarning)
                    r = scene.solve(progress=False)
                jammed.append(bool(r.diagnostics["jammed"]))
                rates.append(r.diagnostics["discharge_rate"])
                froude.append(r.diagnostics["froude_number"])
                arches.append(r.diagnostics["free_fall_arch_height"])
                stats.append({k: r.diagnostics[k] for k in ("steps", "newton_iterations", "solve_time")})
                bar.set_postfix(D_o=f"{2 * R_o:.3g} m", rate=f"{rates[-1]:.4g}", refresh=False)
                bar.update()
        finally:
            bar.close()
        sizes = 2.0 * np.array(radii)
        flowing = ~np.array(jammed)
        diag: dict = {"jammed_sizes": int(np.count_nonzero(~flowing))}
        if not flowing.all():
            warnings.warn(
                f"silo discharge: jammed at D_o = {', '.join(f'{x:.3g}' for x in sizes[~flowing])} m (rates set "
                "by the viscosity cap): left out of the Beverloo fit",
                JammedWarning,
                stacklevel=2,
            )
        try:
            fit = fit_beverloo(
                sizes[flowing], np.array(rates)[flowing], self.material.d, self.bulk_density, self.geometry, self.g
            )
            diag.update(
                beverloo_C=fit.C,
                beverloo_C_err=fit.C_err,
                beverloo_k=fit.k,
                beverloo_k_err=fit.k_err,
                beverloo_exponent=fit.exponent,
                fitted_exponent=fit.fitted_exponent,
                fitted_exponent_err=fit.fitted_exponent_err,
                relative_residual_rms=fit.relative_residual_rms,
            )
        except (ValueError, SolverError) as err:
            diag["beverloo_error"] = str(err)
        return Result(
            fields={
                "orifice_sizes": sizes,
                "discharge_rates": np.array(rates),
                "froude_numbers": np.array(froude),
                "free_fall_arch_heights": np.array(arches),
                "jammed": np.array(jammed),
            },
            diagnostics=diag,
            meta={"scene": self.describe(), "solver_statistics": {"sizes": stats}},
        )

    def _result(self, r: Result, history_t, history, t, steps, newton, failures, elapsed) -> Result:
        rho, g, D = self.bulk_density, self.g, 2 * self.orifice_radius
        axi = self.geometry == "axisymmetric"
        b = self.flow.wall_profile("south")
        at = b["x"] < self.orifice_radius
        # The pressure of the cells on the orifice (the face value is an
        # extrapolation; the normal stress there is zero, imposed).
        x, v_down, p = b["x"][at], -b["v"][at], np.asarray(r["p"])[0, : int(np.count_nonzero(at))]
        q = self.discharge_rate()
        q_in = -self.bulk_density * self.flow.side_flux("north") * WHOLE[self.geometry]
        area = math.pi * self.orifice_radius**2 if axi else D
        v_axis = float(v_down[0])
        # Jammed: the cells on the orifice at the viscosity cap (a flowing
        # discharge has them below 1e-3 of it, a cap-limited creep near it).
        eta_ratio = float(np.max(np.asarray(r["viscosity"])[0, : len(x)]) / self.viscosity_max)
        jammed = eta_ratio > JAMMED_VISCOSITY_RATIO
        if jammed:
            warnings.warn(
                f"silo discharge: jammed: the material over the orifice is at {eta_ratio:.2g} of the viscosity "
                f"cap {self.viscosity_max:.3g} Pa s, so the rate {q:.3g} is a creep set by the regularisation "
                "(it falls as viscosity_max is raised), not a flow mu(I) predicts",
                JammedWarning,
                stacklevel=3,
            )
        fields = dict(r.fields)
        fields.update(
            orifice_x=x,
            orifice_velocity=v_down,
            orifice_pressure=p,
            discharge_history_t=np.array(history_t),
            discharge_history=np.array(history),
        )
        diag = dict(r.diagnostics)
        newton_steady = diag.get("newton_iterations", 0)
        diag.update(
            discharge_rate=q,
            inflow_rate=q_in,
            mean_orifice_velocity=q / (rho * area),
            axis_orifice_velocity=v_axis,
            free_fall_arch_height=v_axis**2 / (2 * g),
            froude_number=q / (rho * math.sqrt(g) * D ** (2.5 if axi else 1.5)),
            orifice_viscosity_ratio=eta_ratio,
            jammed=jammed,
            time_to_steady=t,
            steps=steps,
            failed_steps=failures,
            newton_iterations=newton + newton_steady,
            solve_time=elapsed,
        )
        meta = dict(r.meta)
        meta.update(
            scene=self.describe(),
            model_level="2D " + self.geometry + " incompressible mu(I) with inertia, free outlet",
            regularization=self.describe()["regularisation"],
        )
        return Result(fields=fields, grid=r.grid, diagnostics=diag, meta=meta)


__all__ = ["SiloDischarge", "GEOMETRIES"]
