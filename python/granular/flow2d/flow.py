"""Steady incompressible generalised-Newtonian flow on a 2D mapped grid.

The native solver (cpp/fv/flow2d) holds u, v, p at the cell centroids of a
PETSc DMDA and solves the finite-volume equations by Newton (PETSc SNES with
a line search; the exact Jacobian, by forward-mode differentiation of the
residual, or coloured finite differences with ``-<prefix>jacobian fd``;
direct LU by MUMPS).
Its options prefix (default ``granular_flow_``) lets users tune it, e.g.
``granular.set_options({"snes_monitor": None}, prefix="granular_flow_")``
before the flow is made.
"""

from __future__ import annotations

import math
import time
from typing import Callable, Dict, Mapping, Optional, Sequence, Union

import numpy as np
from mpi4py import MPI

from granular import _cpp, _runtime
from granular import _validate as _v
from granular._collective import require_all_same
from granular._progress import progress_bar
from granular.errors import SolverError
from granular.flow2d.boundary import BoundaryCondition, FrictionWall, SideSpec, Traction, side_arrays
from granular.flow2d.grid import SIDES, StructuredGrid2D
from granular.flow2d.viscosity import GranularTemperatureModel, Viscosity
from granular.result import Result

BodyForce = Union[None, Sequence[float], Callable, np.ndarray]


def grid_level(grid: StructuredGrid2D, newton_iterations: int, linear_iterations: int, time_s: float) -> dict:
    """One entry of meta["solver_statistics"]["levels"]: the work on one
    grid of a sequence (a single one without grid sequencing)."""
    return {
        "cells": [grid.nx, grid.ny],
        "newton_iterations": int(newton_iterations),
        "linear_iterations": int(linear_iterations),
        "time_s": float(time_s),
    }


def with_levels(statistics: dict, result: Result) -> dict:
    """A scene's solver statistics with the levels and the linear solver:
    the one grid of ``result``, with the totals its steps ("ramp") record."""
    out = dict(statistics)
    inner = result.meta["solver_statistics"]
    steps = out.get("ramp", [])
    out["levels"] = [
        dict(
            inner["levels"][-1],
            newton_iterations=int(sum(st["newton_iterations"] for st in steps)),
            linear_iterations=int(sum(st.get("linear_iterations", 0) for st in steps)),
            time_s=float(out.get("time", 0.0)),
        )
    ]
    out["linear_solver"] = inner["linear_solver"]
    return out


class StokesFlow2D:
    """A steady 2D flow problem: grid, viscosity, boundary conditions, body
    force.

    Parameters
    ----------
    grid: a StructuredGrid2D (planar, or axisymmetric with x = r).
    viscosity: a granular.flow2d viscosity (Newtonian, Bingham, ...).
    boundary: {"west": condition, "east": ..., "south": ..., "north": ...};
        each a condition or a list of conditions with ``where``. A grid
        periodic in x takes no west/east entries.
    body_force: force per unit volume [N/m^3]: (f_x, f_y), a function
        f(x, y) -> (f_x, f_y) of the cell centroids, or an array (ny, nx, 2).
    viscosity_factor: a function m(x, y) multiplying the viscosity
        (inclusions, manufactured solutions).
    pressure_reference: the pressure of cell (0, 0) when no boundary fixes
        the pressure level (no traction boundary); default 0.
    pressure_stabilisation: the Rhie-Chow coefficient (default 0.25).
    comm: an mpi4py communicator (default COMM_WORLD).
    options_prefix: PETSc options prefix of the solver.
    theta_boundary: with a GranularTemperatureModel, per side None
        (insulated: no conducted flux; inflow brings the cell's theta) or a
        value of theta fixed there (also the theta of material flowing in),
        or "wall_law" on a side of FrictionWall(law=...) faces whose law
        gives a wall temperature (MODELS 3, the stochastic law): theta_w =
        (sigma_n / rho_p) theta_w'(v') at the face's slip and normal
        stress; default insulated everywhere.
    initial_theta: the uniform theta Newton starts from [m^2/s^2].
    mask: internal obstacles: a function solid(x, y) of the cell centroids,
        or a boolean array (ny, nx); masked cells hold no material.
    mask_boundary: the wall condition on the obstacles' faces (default
        NoSlip(); a velocity, Navier or friction wall; theta insulated).
    density: the density of the inertia in transients (step()) and with
        ``inertia`` [kg/m^3]; the temperature model brings its own.
    inertia: momentum inertia rho (v . grad) v in the steady equations and
        in transients (Navier-Stokes; the convective flux through each face
        with the face velocity by distance weights, second order);
        default off (the Stokes limit).
    initial_pressure: the uniform pressure Newton starts from [Pa] (default
        the pressure_reference, else 0); a pressure-dependent viscosity
        (mu(I)) vanishes at zero pressure, so it needs one.
    """

    def __init__(
        self,
        grid: StructuredGrid2D,
        viscosity: Viscosity,
        boundary: Mapping[str, SideSpec],
        body_force: BodyForce = None,
        viscosity_factor: Optional[Callable] = None,
        pressure_reference: Optional[float] = None,
        pressure_stabilisation: float = 0.25,
        comm=None,
        options_prefix: str = "granular_flow_",
        theta_boundary: Optional[Mapping[str, Union[None, float, str]]] = None,
        initial_theta: float = 1.0,
        initial_pressure: Optional[float] = None,
        mask: Union[None, Callable, np.ndarray] = None,
        mask_boundary: Optional[SideSpec] = None,
        density: Optional[float] = None,
        inertia: bool = False,
    ):
        if not isinstance(grid, StructuredGrid2D):
            raise ValueError(f"grid must be a StructuredGrid2D, got {type(grid).__name__}")
        if not isinstance(viscosity, Viscosity):
            raise ValueError(f"viscosity must be a granular.flow2d viscosity, got {type(viscosity).__name__}")
        # Refused before anything is allocated: the Jacobian and its LU
        # factors need far more than the grid (collective: every rank).
        _v.require_memory_2d(
            "cells",
            (grid.nx, grid.ny),
            grid.nx * grid.ny,
            4 if isinstance(viscosity, GranularTemperatureModel) else 3,
            MPI.COMM_WORLD if comm is None else comm,
        )
        needed = ("south", "north") if grid.periodic_x else SIDES
        unknown = set(boundary) - set(SIDES)
        if unknown:
            raise ValueError(f"boundary: unknown sides {sorted(unknown)}; sides are {SIDES}")
        missing = [s for s in needed if s not in boundary]
        if missing:
            raise ValueError(f"boundary: no condition for the sides {missing}")
        if grid.periodic_x and ({"west", "east"} & set(boundary)):
            raise ValueError("boundary: a grid periodic in x has no west or east boundary")
        if not (pressure_stabilisation > 0 and math.isfinite(pressure_stabilisation)):
            raise ValueError(f"pressure_stabilisation = {pressure_stabilisation!r} is outside its valid range (0, inf)")
        if not isinstance(options_prefix, str) or options_prefix.startswith("-"):
            raise ValueError(f"options_prefix = {options_prefix!r} must be a string not starting with '-'")
        if not isinstance(inertia, bool):
            raise ValueError(f"inertia must be True or False, got {inertia!r}")
        if inertia and density is None and not isinstance(viscosity, GranularTemperatureModel):
            raise ValueError("density: inertia needs the density (kg/m^3) unless the temperature model gives it")
        self.inertia = inertia
        self.grid, self.viscosity = grid, viscosity
        self.comm = MPI.COMM_WORLD if comm is None else comm
        self.options_prefix = options_prefix
        # The command line's options for this solver (-<prefix>...) reach PETSc now.
        _runtime.claim_options(options_prefix)
        self.boundary_spec = dict(boundary)
        self.thermal = isinstance(viscosity, GranularTemperatureModel)
        theta_boundary = dict(theta_boundary or {})
        if theta_boundary and not self.thermal:
            raise ValueError("theta_boundary: only with a GranularTemperatureModel")
        if set(theta_boundary) - set(needed):
            raise ValueError(f"theta_boundary: unknown sides {sorted(set(theta_boundary) - set(needed))}")
        if not (initial_theta > 0 and math.isfinite(initial_theta)):
            raise ValueError(f"initial_theta = {initial_theta!r} is outside its valid range (0, inf) m^2/s^2")
        self.theta_boundary = theta_boundary
        sides, self._side_data, has_traction = [], {}, False
        for s in SIDES:
            if s not in needed:
                sides.append(None)
                continue
            mid, normal, area = grid.side_geometry(s)
            kinds, fields, conds = side_arrays(boundary[s], mid, normal, s)
            has_traction |= bool((kinds == Traction.kind).any())
            self._side_data[s] = {"kinds": kinds, "normal": normal, "area": area, "mid": mid}
            sides.append(self._side_entry(s, kinds, fields))
        if pressure_reference is not None and has_traction:
            raise ValueError("pressure_reference: a traction boundary fixes the pressure already")
        self.pin_pressure = not has_traction
        self.pressure_reference = 0.0 if pressure_reference is None else float(pressure_reference)
        self.body_force = self._body_force(body_force)
        factors = self._factors(viscosity_factor)
        self.pressure_stabilisation = float(pressure_stabilisation)
        laws = {
            id(c.law): c.law
            for spec in boundary.values()
            for c in ([spec] if not isinstance(spec, (list, tuple)) else spec)
            if isinstance(c, FrictionWall) and c.law is not None
        }
        if len(laws) > 1:
            raise ValueError("boundary: all friction walls with a wall law must share one law object")
        self.wall_law = next(iter(laws.values()), None)
        self.mask = self._mask(mask)
        mask_entry = None
        if self.mask is not None:
            from granular.flow2d.boundary import NoSlip

            cond = NoSlip() if mask_boundary is None else mask_boundary
            if not isinstance(cond, BoundaryCondition) or cond.where is not None:
                raise ValueError("mask_boundary must be one boundary condition (without where)")
            kinds, fields, _ = side_arrays(cond, np.zeros((1, 2)), np.array([[1.0, 0.0]]), "mask")
            mask_entry = {"kind": kinds, **fields}
            if self.thermal:
                mask_entry.update(theta_kind=np.zeros(1, np.int32), theta=np.zeros(1))
        elif mask_boundary is not None:
            raise ValueError("mask_boundary: only with a mask")
        # Every rank must build the same solver: differing grids hang in
        # PETSc's collectives, differing data mix into one answer.
        require_all_same(
            self.comm,
            {
                "grid": (grid.nx, grid.ny, grid.axisymmetric, grid.periodic_x, grid.vertices),
                "viscosity": viscosity.describe(),
                "boundary": tuple(sides),
                "mask_boundary": mask_entry,
                "body_force": self.body_force,
                "viscosity_factor": factors,
                "pressure_reference": self.pressure_reference,
                "pressure_stabilisation": self.pressure_stabilisation,
                "pin_pressure": self.pin_pressure,
                "initial_theta": initial_theta,
                "initial_pressure": initial_pressure,
                "mask": self.mask,
                "density": density,
                "inertia": inertia,
                "options_prefix": options_prefix,
            },
        )
        newtonian = _cpp.fv.GeneralizedNewtonian("newtonian", viscosity=1.0)
        factor_cells, factor_i, factor_j = factors
        self._solver = _cpp.fv.FlowSolver2D(
            comm=self.comm.py2f(),
            grid=grid._cpp,
            viscosity=newtonian if self.thermal else viscosity._cpp,
            body_force=self.body_force.ravel(),
            viscosity_factor_cells=factor_cells,
            viscosity_factor_i_faces=factor_i,
            viscosity_factor_j_faces=factor_j,
            boundary=tuple(None if e is None else _cpp.fv.BoundarySide(**e) for e in sides),
            pin_pressure=self.pin_pressure,
            pressure_reference=self.pressure_reference,
            pressure_stabilisation=self.pressure_stabilisation,
            reference_viscosity=float(viscosity.reference_viscosity),
            prefix=options_prefix,
            temperature=viscosity._cpp if self.thermal else None,
            wall_law=None if self.wall_law is None else self.wall_law._cpp,
            mask=None if self.mask is None else self.mask.astype(np.int32).ravel(),
            mask_boundary=None if mask_entry is None else _cpp.fv.BoundarySide(**mask_entry),
            density=self._density(density, viscosity),
            inertia=inertia,
        )
        start = np.zeros((grid.ny, grid.nx, self._solver.dof))
        p_start = initial_pressure if initial_pressure is not None else self.pressure_reference
        if not math.isfinite(p_start):
            raise ValueError(f"initial_pressure = {initial_pressure!r} is not finite")
        start[..., 2] = p_start
        if self.thermal:
            start[..., 3] = math.log(initial_theta)
        self._solver.set_state(start)
        self._has_solution = False

    def _side_entry(self, side, kinds, fields) -> dict:
        """The named arrays of one side for the native BoundarySide: kinds,
        the FIELDS and, with the temperature model, the theta conditions."""
        entry = {"kind": kinds, **fields}
        if self.thermal:
            th = self.theta_boundary.get(side)
            n = len(kinds)
            if th == "wall_law":
                entry.update(
                    theta_kind=np.full(n, int(_cpp.fv.ThetaBoundaryKind.wall_law), dtype=np.int32), theta=np.zeros(n)
                )
                return entry
            if th is not None and (isinstance(th, str) or not (th > 0 and math.isfinite(th))):
                raise ValueError(
                    f"theta_boundary[{side!r}] = {th!r} is outside its valid range: None, a theta "
                    'in (0, inf) m^2/s^2 or "wall_law"'
                )
            kind = _cpp.fv.ThetaBoundaryKind.insulated if th is None else _cpp.fv.ThetaBoundaryKind.fixed
            entry.update(theta_kind=np.full(n, int(kind), dtype=np.int32), theta=np.full(n, 0.0 if th is None else th))
        return entry

    def set_boundary(self, side: str, spec: SideSpec) -> None:
        """Replace the conditions on one side (e.g. a new outlet velocity for
        continuation), keeping the state; a traction side stays one."""
        if side not in self._side_data:
            raise ValueError(f"side = {side!r} is not a boundary of this grid ({sorted(self._side_data)})")
        mid, normal, area = self.grid.side_geometry(side)
        kinds, fields, _ = side_arrays(spec, mid, normal, side)
        entry = self._side_entry(side, kinds, fields)
        require_all_same(self.comm, {"side": side, "boundary": entry})  # e.g. one outlet velocity on all ranks
        self._solver.set_boundary(side, _cpp.fv.BoundarySide(**entry))
        self._side_data[side].update(kinds=kinds)
        self.boundary_spec[side] = spec

    # -- inputs ---------------------------------------------------------------------
    def _body_force(self, body_force) -> np.ndarray:
        g = self.grid
        if body_force is None:
            return np.zeros((g.ny, g.nx, 2))
        if callable(body_force):
            fx, fy = body_force(g.centroids[..., 0], g.centroids[..., 1])
            f = np.stack([np.broadcast_to(fx, (g.ny, g.nx)), np.broadcast_to(fy, (g.ny, g.nx))], axis=-1)
        else:
            arr = np.asarray(body_force, float)
            if arr.shape == (2,):
                f = np.broadcast_to(arr, (g.ny, g.nx, 2))
            elif arr.shape == (g.ny, g.nx, 2):
                f = arr
            else:
                raise ValueError(
                    f"body_force must be (f_x, f_y), a function or an array {(g.ny, g.nx, 2)}, got shape {arr.shape}"
                )
        f = np.ascontiguousarray(f, dtype=float)
        if not np.isfinite(f).all():
            raise ValueError("body_force is not finite in every cell")
        return f

    @staticmethod
    def _density(density, viscosity) -> float:
        if density is None:
            return float(viscosity._params["rho"]) if isinstance(viscosity, GranularTemperatureModel) else 0.0
        if not (density > 0 and math.isfinite(density)):
            raise ValueError(f"density = {density!r} is outside its valid range (0, inf) kg/m^3")
        return float(density)

    #: Time integrators of advance(): name -> PETSc TS type.
    TIME_METHODS = {"beuler": "beuler", "bdf2": "bdf"}

    def step(self, dt: float) -> dict:
        """One backward-Euler step of dt [s] of the transient equations
        (inertia rho du/dt, (3/2) rho dtheta/dt; continuity a constraint)
        from the current state, through PETSc TS: advance(dt, dt,
        "beuler"). Boundaries may change between steps (set_boundary). A
        failed step raises SolverError and leaves the state at the step's
        start."""
        return self.advance(dt, dt, "beuler")

    def advance(
        self,
        duration: float,
        dt: float,
        method: str = "bdf2",
        progress: bool = True,
        on_step: Optional[Callable[[float, int], None]] = None,
    ) -> dict:
        """Integrates the transient equations over ``duration`` [s] from the
        current state with PETSc TS, in steps of ``dt`` (the last one ends
        on the end time).

        ``method``: "bdf2" (second-order backward differences, PETSc TSBDF;
        the first step is backward Euler) or "beuler" (first order).
        Options under the solver's prefix override: ``-<prefix>ts_type``,
        ``-<prefix>ts_adapt_type basic`` for adaptive steps (dt is then the
        first step), ``-<prefix>ts_monitor``; the Newton iterations inside
        take the same ``-<prefix>snes_*``, ``-<prefix>pc_*`` options as
        solve(). Multistep methods restart at each call, so boundaries
        may change between calls. Returns time_steps, rejected_steps,
        newton_iterations, linear_iterations, simulated_time (the
        solver's clock, :attr:`time`), residual_norm (the steady residual
        at the end: zero once the flow is steady) and the wall time. A
        failed integration raises SolverError saying where it stopped and
        leaves the state where it started.

        ``progress``: a bar over the steps (stderr, rank 0, a terminal only;
        granular._progress). ``on_step(time, steps)``: called after each
        accepted step on every rank (e.g. to record a history); an
        exception from it (or Ctrl-C during the run) stops the run, leaves
        the state where it started and propagates."""
        for name, v in (("duration", duration), ("dt", dt)):
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"{name} = {v!r} is outside its valid range (0, inf) s")
        if method not in self.TIME_METHODS:
            raise ValueError(f"method = {method!r}: one of {sorted(self.TIME_METHODS)} is needed")
        if on_step is not None and not callable(on_step):
            raise ValueError(f"on_step must be a function (time, steps), got {type(on_step).__name__}")
        steps = max(1, math.ceil(duration / dt - 1e-9))
        bar = progress_bar(steps, "2D flow: transient", enabled=progress, comm=self.comm)

        def stepped(t: float, n: int) -> None:
            bar.set_postfix(t=f"{t:.4g} s", refresh=False)
            bar.update(min(n, steps) - bar.n)
            if on_step is not None:
                on_step(t, n)

        try:
            return self._solver.advance(float(duration), float(dt), self.TIME_METHODS[method], stepped)
        finally:
            bar.close()

    @property
    def time(self) -> float:
        """The clock of the transient [s], advanced by step() and advance();
        settable (e.g. back to 0 after set_state)."""
        return self._solver.time

    @time.setter
    def time(self, t: float) -> None:
        if not math.isfinite(t):
            raise ValueError(f"time = {t!r} must be finite")
        self._solver.time = float(t)

    def _mask(self, mask):
        if mask is None:
            return None
        g = self.grid
        m = mask(g.centroids[..., 0], g.centroids[..., 1]) if callable(mask) else mask
        m = np.asarray(m, dtype=bool)
        if m.shape != (g.ny, g.nx):
            raise ValueError(
                f"mask must be a function of (x, y) or a boolean array {(g.ny, g.nx)}, got shape {m.shape}"
            )
        if m.all():
            raise ValueError("mask: every cell is masked")
        return m

    def _factors(self, factor):
        e = np.zeros(0)
        if factor is None:
            return e, e, e
        if not callable(factor):
            raise ValueError("viscosity_factor must be a function m(x, y)")
        g = self.grid
        fi, fj = g.face_midpoints()
        out = []
        for pts in (g.centroids, fi, fj):
            m = np.asarray(factor(pts[..., 0], pts[..., 1]), float)
            m = np.broadcast_to(m, pts.shape[:-1])
            if not (np.isfinite(m).all() and (m > 0).all()):
                raise ValueError("viscosity_factor must be positive and finite everywhere")
            out.append(np.ascontiguousarray(m).ravel())
        return tuple(out)

    # -- state ----------------------------------------------------------------------
    def state(self) -> np.ndarray:
        """u, v, p (and ln theta) per cell, shape (ny, nx, 3 or 4), on every rank."""
        return self._solver.state()

    def set_state(self, state: np.ndarray) -> None:
        s = np.asarray(state, float)
        shape = (self.grid.ny, self.grid.nx, self._solver.dof)
        if s.shape != shape:
            raise ValueError(f"state must have shape {shape}, got {s.shape}")
        if not np.isfinite(s).all():
            raise ValueError("state is not finite")
        self._solver.set_state(s)

    def snapshot(self):
        """The current state and time, kept distributed as the solver holds
        them (no gather: what continuation keeps to go back to); collective.
        :meth:`restore` returns to it."""
        return self._solver.snapshot()

    def restore(self, snapshot) -> None:
        """Back to a :meth:`snapshot` of this flow (state and time);
        collective. ValueError for a snapshot of another flow."""
        if not isinstance(snapshot, _cpp.fv.FlowState2D):
            raise ValueError(f"snapshot must come from StokesFlow2D.snapshot(), got {type(snapshot).__name__}")
        self._solver.restore(snapshot)

    def scale_velocity(self, factor: float) -> None:
        """Multiplies the velocity of every cell by ``factor`` in place (no
        gather); continuation in a boundary velocity starts from it, since
        continuity and the velocity boundaries are linear in the velocity."""
        self._solver.scale_velocity(_v.real("factor", factor))

    def prolong_from(self, coarse: "StokesFlow2D") -> None:
        """The state prolongated from ``coarse``, a flow on the nested grid
        half as fine (granular.flow2d.sequence.coarsened of this one's):
        bilinear in logical coordinates, as
        :func:`granular.flow2d.sequence.prolong`, but each rank fetches only
        the coarse cells its own cells need (no gather); collective.
        ValueError when the grids are not nested so or the unknowns differ."""
        if not isinstance(coarse, StokesFlow2D):
            raise ValueError(f"coarse must be a StokesFlow2D, got {type(coarse).__name__}")
        self._solver.prolong_from(coarse._solver)

    def residual_time(self, repeats: int = 10) -> float:
        """Mean wall time of one residual evaluation [s] (benchmarks)."""
        return self._solver.time_residual(int(repeats))

    def jacobian_time(self, repeats: int = 3, exact: bool = True) -> float:
        """Mean wall time of one Jacobian [s] (benchmarks): the exact
        assembly, or coloured finite differences (``exact=False``)."""
        return self._solver.time_jacobian(int(repeats), bool(exact))

    @property
    def jacobian_directions(self) -> int:
        """Directional derivatives the exact Jacobian carries per pass: the
        colours of its compressed columns (25 per unknown in the box
        colouring, fewer once directions that no equation couples are
        merged)."""
        return int(self._solver.jacobian_directions)

    def check_jacobian(self) -> float:
        """The exact Jacobian (forward-mode differentiation of the residual,
        what Newton uses unless ``-<prefix>jacobian fd``) against coloured
        finite differences of the residual at the current state: the
        largest difference of an entry relative to the largest entry of its
        row. Finite differences are good to about 1e-7 here; collective."""
        return float(self._solver.jacobian_discrepancy())

    # -- solve ----------------------------------------------------------------------
    def solve(
        self,
        continuation: Optional[Sequence[float]] = None,
        progress: bool = True,
        pseudo_transient_steps: Optional[int] = None,
    ) -> Result:
        """Newton from the current state (zero at first). ``continuation``:
        regularisation shear rates gd_min, solved in turn (each from the
        last), before the viscosity's own; a failed step raises SolverError
        and leaves the last converged state in place.
        ``pseudo_transient_steps``: the most pseudo-transient steps after a
        failed Newton (default -<prefix>ptc_max_steps, 200).
        ``progress``: a bar over the continuation steps when there is a
        continuation (stderr, rank 0, a terminal only; granular._progress)."""
        if pseudo_transient_steps is not None and (
            int(pseudo_transient_steps) != pseudo_transient_steps or pseudo_transient_steps < 0
        ):
            raise ValueError(
                f"pseudo_transient_steps = {pseudo_transient_steps!r} is outside its valid range: an integer >= 0"
            )
        ptc = -1 if pseudo_transient_steps is None else int(pseudo_transient_steps)
        t0 = time.perf_counter()
        steps = []
        laws = []
        if continuation:
            for gd in continuation:
                laws.append(self.viscosity.with_regularisation(float(gd)))
        laws.append(self.viscosity)
        setter = self._solver.set_temperature if self.thermal else self._solver.set_viscosity
        bar = progress_bar(len(laws), "2D flow: continuation", enabled=progress and len(laws) > 1, comm=self.comm)
        try:
            for k, law in enumerate(laws):
                setter(law._cpp)
                try:
                    rep = self._solver.solve(ptc)
                except SolverError as err:
                    if k > 0:
                        raise SolverError(
                            f"{err} (continuation step {k + 1} of {len(laws)}, regularisation "
                            f"{law.describe().get('shear_rate_min')})"
                        ) from err
                    raise
                steps.append(
                    dict(rep, regularisation=law.describe().get("viscosity_max" if self.thermal else "shear_rate_min"))
                )
                bar.set_postfix(newton=rep["newton_iterations"], residual=f"{rep['residual_norm']:.3g}", refresh=False)
                bar.update()
        finally:
            bar.close()
        setter(self.viscosity._cpp)
        self._has_solution = True
        return self._result(steps, time.perf_counter() - t0)

    def wall_profile(self, side: str) -> Dict[str, np.ndarray]:
        """Along one side, per face (in the order of the grid): the face
        midpoints x, y, the traction the material exerts on the boundary
        (sigma.n, n out of the domain), the normal stress on it
        (compressive positive, -n.sigma.n), the shear stress along the
        tangent t = (-n_y, n_x), the velocity there, its tangential part
        (slip velocity) and theta there."""
        if side not in self._side_data:
            raise ValueError(f"side = {side!r} is not a boundary of this grid ({sorted(self._side_data)})")
        v = self._solver.boundary_values(side)
        d = self._side_data[side]
        n = d["normal"]
        t = np.stack([-n[:, 1], n[:, 0]], axis=1)
        traction = v[:, 3:5]
        out = {
            "x": d["mid"][:, 0],
            "y": d["mid"][:, 1],
            "traction_x": traction[:, 0],
            "traction_y": traction[:, 1],
            "normal_stress": -np.sum(traction * n, axis=1),
            "shear_stress": np.sum(traction * t, axis=1),
            "u": v[:, 0],
            "v": v[:, 1],
            "slip_velocity": np.sum(v[:, :2] * t, axis=1),
            "p": v[:, 2],
        }
        if self.thermal:
            out["theta"] = v[:, 5]
        return out

    def side_flux(self, side: str) -> float:
        """Volume flux out through the faces of one side [m^3/s per radian
        when axisymmetric, m^2/s planar]: the face velocity the residual
        uses (imposed on velocity faces, the cell's on traction faces such
        as a free outlet, zero normal part on walls and symmetry lines)
        times the face's area, summed. Collective."""
        if side not in self._side_data:
            raise ValueError(f"side = {side!r} is not a boundary of this grid ({sorted(self._side_data)})")
        v = self._solver.boundary_values(side)
        d = self._side_data[side]
        un = v[:, 0] * d["normal"][:, 0] + v[:, 1] * d["normal"][:, 1]
        return float(np.sum(un * d["area"]))

    def _result(self, steps, elapsed) -> Result:
        g = self.grid
        s = self.state()
        u, v, p = s[..., 0], s[..., 1], s[..., 2]
        if not np.isfinite(s).all():
            raise SolverError("2D flow: the converged state is not finite")
        eta = self._solver.cell_viscosity()
        fields = {"u": u, "v": v, "p": p, "speed": np.hypot(u, v), "viscosity": eta}
        if self.thermal:
            fields["theta"] = np.exp(s[..., 3])
        if self.mask is not None:
            fields["mask"] = self.mask
        diag: Dict[str, object] = {
            "newton_iterations": int(sum(st["newton_iterations"] for st in steps)),
            "linear_iterations": int(sum(st["linear_iterations"] for st in steps)),
            "residual_norm": float(steps[-1]["residual_norm"]),
            "solve_time": elapsed,
            "continuation_steps": len(steps),
            "cells": g.nx * g.ny,
            "ranks": self.comm.size,
        }
        for side in self._side_data:
            diag[f"imposed_outflow_{side}"] = self.side_flux(side)
        return Result(
            fields=fields,
            grid={"x": g.centroids[..., 0], "y": g.centroids[..., 1], "vertices": g.vertices, "volume": g.volumes},
            diagnostics=diag,
            meta={
                "scene": {
                    "grid": g.describe(),
                    "boundary": {
                        k: ([c.describe() for c in v] if isinstance(v, (list, tuple)) else v.describe())
                        for k, v in self.boundary_spec.items()
                    },
                },
                "model_level": "2D incompressible generalised-Newtonian flow"
                + (" with inertia" if self.inertia else " (Stokes limit)"),
                "regularization": self.viscosity.describe(),
                "solver_options": {
                    "options_prefix": self.options_prefix,
                    "pressure_stabilisation": self.pressure_stabilisation,
                },
                "solver_statistics": {
                    "steps": steps,
                    "time": elapsed,
                    "levels": [grid_level(g, diag["newton_iterations"], diag["linear_iterations"], elapsed)],
                    "linear_solver": steps[-1].get("linear_solver", "lu"),
                },
            },
        )
