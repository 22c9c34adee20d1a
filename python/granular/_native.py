"""The 1D solvers' native problems, built by name.

The native solvers take one problem object (granular._cpp.fv.*Problem,
classes with named fields and enum kinds) instead of positional numbers;
:func:`problem` fills one from keywords, and the builders below make the
problems that several scenes and studies share from a scene object.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from granular import _cpp


def problem(cls, **fields: Any):
    """A native problem of class ``cls`` with ``fields`` set by name
    (TypeError for a name the class does not have: a typo would otherwise
    leave the default in place silently)."""
    obj = cls()
    for name, value in fields.items():
        if not hasattr(obj, name):
            raise TypeError(f"{cls.__name__} has no field {name!r}")
        setattr(obj, name, value)
    return obj


def kind(enum, name: str, parameter: str = "kind"):
    """The member ``name`` of a native enum; ValueError naming the
    ``parameter`` and the choices."""
    try:
        return enum.__members__[name]
    except KeyError:
        choices = ", ".join(sorted(enum.__members__))
        raise ValueError(f"{parameter} = {name!r} is not one of {choices}") from None


def newton(tolerance: float = 1e-10, max_iterations: int = 200, max_continuation_steps: int = 400):
    """The 1D solvers' Newton options."""
    return problem(
        _cpp.fv.NewtonOptions,
        residual_tolerance=float(tolerance),
        max_iterations=int(max_iterations),
        max_continuation_steps=int(max_continuation_steps),
    )


def temperature_chute_problem(
    chute,
    pressure: float,
    *,
    wall_temperature: str = "fixed",
    tolerance: float = 1e-10,
    max_iterations: int = 200,
    max_continuation_steps: int = 400,
    constraint: str = "pressure",
    flow_rate: float = 0.0,
    edge_temperature: float = 0.0,
    theta_guess: Optional[np.ndarray] = None,
):
    """The granular-temperature chute of a VerticalChute-like scene
    (geometry, half_width, eyring, g, wall_temperature, wall.slip_length,
    cells, grading) at ``pressure`` (imposed, or the initial guess when the
    constraint is the flow rate or the edge temperature)."""
    P = _cpp.fv.TemperatureChuteProblem
    return problem(
        P,
        geometry=kind(P.Geometry, chute.geometry, "geometry"),
        half_width=chute.half_width,
        model=chute.eyring._cpp,
        g=chute.g,
        pressure=float(pressure),
        wall_temperature=kind(P.WallTemperature, wall_temperature, "wall_temperature"),
        theta_wall=chute.wall_temperature if wall_temperature == "fixed" else 0.0,
        slip_length=chute.wall.slip_length,
        cells=chute.cells,
        grading=chute.grading,
        constraint=kind(P.Constraint, constraint, "constraint"),
        flow_rate=float(flow_rate),
        edge_temperature=float(edge_temperature),
        theta_guess=[] if theta_guess is None else np.asarray(theta_guess, dtype=float),
        newton=newton(tolerance, max_iterations, max_continuation_steps),
    )


def vertical_chute_problem(
    *, geometry: str, model: str, wall: str, law, wall_law=None, **fields: Any
) -> "_cpp.fv.VerticalChuteProblem":
    """The vertical chute: ``model`` "mu_i" (incompressible) or
    "phi_closure", ``wall`` a VerticalChuteProblem.Wall name, the laws as
    the scenes hold them (their ``_cpp``), the other fields by name."""
    P = _cpp.fv.VerticalChuteProblem
    return problem(
        P,
        geometry=kind(P.Geometry, geometry, "geometry"),
        model=kind(P.Model, "incompressible" if model == "mu_i" else model, "model"),
        wall=kind(P.Wall, wall, "wall"),
        law=law._cpp,
        wall_law=None if wall_law is None else wall_law._cpp,
        **fields,
    )


__all__ = ["problem", "kind", "newton", "temperature_chute_problem", "vertical_chute_problem"]
