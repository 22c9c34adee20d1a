"""Boundary conditions of the 2D flow solver, one per boundary face.

Each side of the logical rectangle ("west", "east", "south", "north") takes
one condition, or a list of conditions with ``where`` (a function of the face
midpoints x, y returning a boolean mask; the first that matches a face
applies to it), e.g. an orifice in a flat silo bottom.
"""

from __future__ import annotations

import math
from typing import Callable, Dict, Optional, Sequence, Union

import numpy as np

from granular import _cpp

Where = Optional[Callable[[np.ndarray, np.ndarray], np.ndarray]]
# Codes of cpp/fv/flow2d.h BoundaryKind, from the binding.
_KIND = _cpp.fv.BoundaryKind
_VELOCITY, _NAVIER, _TRACTION, _SYMMETRY, _FRICTION = (
    int(_KIND.velocity),
    int(_KIND.navier_slip),
    int(_KIND.traction),
    int(_KIND.symmetry),
    int(_KIND.friction),
)


#: The named data of a face (cpp/fv/flow2d.h BoundaryFace), each with one
#: meaning: the number of values per face.
FIELDS = {"velocity": 2, "slip_length": 1, "traction": 2, "wall_friction": 1, "grain_density": 1, "grain_size": 1}


def _values(value, x: np.ndarray, y: np.ndarray, name: str) -> np.ndarray:
    v = value(x, y) if callable(value) else value
    v = np.broadcast_to(np.asarray(v, dtype=float), x.shape).astype(float)
    if not np.isfinite(v).all():
        raise ValueError(f"{name} is not finite on every face")
    return v


class BoundaryCondition:
    kind = -1

    def __init__(self, where: Where = None):
        self.where = where

    def arrays(self, mid: np.ndarray, normal: np.ndarray) -> Dict[str, np.ndarray]:
        """The data of this condition on faces with midpoints ``mid``: a
        dict from names of FIELDS to arrays (n,) or (n, 2); fields left out
        are zero."""
        raise NotImplementedError

    def describe(self) -> dict:
        return {"condition": type(self).__name__}


class Velocity(BoundaryCondition):
    """Imposed velocity (u, v) [m/s]: walls, inlets and outlets. u and v may
    be numbers or functions of the face midpoint (x, y). A uniform outlet
    velocity is an imposed discharge rate (a screw feeder)."""

    kind = _VELOCITY

    def __init__(self, u: Union[float, Callable] = 0.0, v: Union[float, Callable] = 0.0, where: Where = None):
        super().__init__(where)
        self.u, self.v = u, v

    def arrays(self, mid, normal):
        x, y = mid[:, 0], mid[:, 1]
        return {"velocity": np.stack([_values(self.u, x, y, "u"), _values(self.v, x, y, "v")], axis=1)}

    def describe(self):
        return {
            "condition": "Velocity",
            "u": self.u if not callable(self.u) else "function",
            "v": self.v if not callable(self.v) else "function",
        }


class NoSlip(Velocity):
    """A wall at rest (or moving with (u, v) along itself)."""

    def __init__(self, u: float = 0.0, v: float = 0.0, where: Where = None):
        super().__init__(u, v, where)

    def describe(self):
        return {"condition": "NoSlip"}


class NavierSlip(BoundaryCondition):
    """Navier slip, ``u_t = lambda (2 D n).t`` (MODELS 3.4), impermeable;
    slip_length lambda > 0 [m] (no slip as lambda -> 0, perfect slip as
    lambda -> inf); the wall may move along itself with (u, v)."""

    kind = _NAVIER

    def __init__(self, slip_length: float, u: float = 0.0, v: float = 0.0, where: Where = None):
        super().__init__(where)
        if not (slip_length > 0 and math.isfinite(slip_length)):
            raise ValueError(
                f"slip_length = {slip_length!r} is outside its valid range (0, inf) m "
                "(NoSlip for lambda = 0, Symmetry for perfect slip)"
            )
        self.slip_length, self.u, self.v = float(slip_length), float(u), float(v)

    def arrays(self, mid, normal):
        n = len(mid)
        return {"slip_length": np.full(n, self.slip_length), "velocity": np.tile([self.u, self.v], (n, 1))}

    def describe(self):
        return {"condition": "NavierSlip", "slip_length": self.slip_length}


class Traction(BoundaryCondition):
    """Imposed traction sigma.n = (t_x, t_y) [Pa] (numbers or functions of
    the face midpoint); zero is a stress-free surface."""

    kind = _TRACTION

    def __init__(self, tx: Union[float, Callable] = 0.0, ty: Union[float, Callable] = 0.0, where: Where = None):
        super().__init__(where)
        self.tx, self.ty = tx, ty

    def arrays(self, mid, normal):
        x, y = mid[:, 0], mid[:, 1]
        return {"traction": np.stack([_values(self.tx, x, y, "tx"), _values(self.ty, x, y, "ty")], axis=1)}

    def describe(self):
        return {"condition": "Traction"}


def StressFree(where: Where = None) -> Traction:
    """A stress-free surface (zero traction)."""
    return Traction(0.0, 0.0, where)


class Symmetry(BoundaryCondition):
    """No normal velocity and no shear traction: a symmetry plane, a
    perfectly slipping wall, or the axis r = 0 of an axisymmetric grid."""

    kind = _SYMMETRY

    def arrays(self, mid, normal):
        return {}


class FrictionWall(BoundaryCondition):
    """An impermeable wall whose shear stress is friction against the slip,
    ``tau_w = mu_w sigma_n`` (MODELS 3.3, 3.5): a constant ``friction``
    (Coulomb: the wall sticks below it), or a granular.rheology.WallLaw
    ``law`` giving mu_w(v', I) with ``v' = v_s / sqrt(sigma_n / rho_p)``
    (the stochastic-wall laws; the interface the 1D solvers take), with
    the grain density rho_p and, for laws that use I, the grain size d.
    sigma_n is the pressure at the wall. The face passes exactly mu_w
    sigma_n tangentially (the wall's share of the force balance holds
    whatever the viscosity next to it); the slip is the one at which the
    adjacent cell's shear meets that friction. A law that gives a wall
    temperature theta_w'(v') can also set theta there: theta_boundary
    "wall_law" (StokesFlow2D)."""

    kind = _FRICTION

    def __init__(
        self,
        friction: Optional[float] = None,
        law=None,
        rho_p: Optional[float] = None,
        d: Optional[float] = None,
        where: Where = None,
    ):
        super().__init__(where)
        if (friction is None) == (law is None):
            raise ValueError("FrictionWall: give exactly one of friction (a constant mu_w) or law (a WallLaw)")
        if friction is not None and not (friction > 0 and math.isfinite(friction)):
            raise ValueError(f"friction = {friction!r} is outside its valid range (0, inf)")
        if law is not None:
            from granular.rheology import WallLaw

            if not isinstance(law, WallLaw):
                raise ValueError(f"law must be a granular.rheology.WallLaw, got {type(law).__name__}")
            if rho_p is None or not (rho_p > 0 and math.isfinite(rho_p)):
                raise ValueError(f"rho_p = {rho_p!r} is outside its valid range (0, inf) kg/m^3 (a wall law needs it)")
            if d is not None and not (d > 0 and math.isfinite(d)):
                raise ValueError(f"d = {d!r} is outside its valid range (0, inf) m")
        self.friction, self.law = friction, law
        self.rho_p, self.d = rho_p, d

    def arrays(self, mid, normal):
        n = len(mid)
        if self.law is None:
            return {"wall_friction": np.full(n, float(self.friction))}
        return {
            "grain_density": np.full(n, float(self.rho_p)),
            "grain_size": np.full(n, 0.0 if self.d is None else float(self.d)),
        }

    def describe(self):
        return {
            "condition": "FrictionWall",
            "friction": self.friction,
            "law": None if self.law is None else self.law.as_dict(),
        }


SideSpec = Union[BoundaryCondition, Sequence[BoundaryCondition]]


def side_arrays(spec: SideSpec, mid: np.ndarray, normal: np.ndarray, side: str):
    """(kinds, fields, conditions) for one side: the kind code of each face
    and the named FIELDS arrays, each face taking the first condition whose
    ``where`` covers it."""
    conds = [spec] if isinstance(spec, BoundaryCondition) else list(spec)
    if not conds or not all(isinstance(c, BoundaryCondition) for c in conds):
        raise ValueError(f"boundary {side!r}: a boundary condition or a list of them is needed, got {spec!r}")
    n = len(mid)
    kinds = np.full(n, -1, dtype=np.int32)
    fields = {name: np.zeros((n, width) if width > 1 else n) for name, width in FIELDS.items()}
    for cond in conds:
        mask = np.ones(n, bool) if cond.where is None else np.asarray(cond.where(mid[:, 0], mid[:, 1]), bool)
        mask &= kinds < 0
        if not mask.any():
            continue
        kinds[mask] = cond.kind
        for name, values in cond.arrays(mid, normal).items():
            fields[name][mask] = values[mask]
    if (kinds < 0).any():
        k = int(np.argmax(kinds < 0))
        raise ValueError(f"boundary {side!r}: no condition applies to the face at ({mid[k, 0]:.4g}, {mid[k, 1]:.4g})")
    return kinds, fields, conds
