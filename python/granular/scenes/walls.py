"""Wall specifications shared by the scenes: a name or a WallLaw object."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Union

from granular import _validate as _v
from granular.rheology.wall_laws import ConstantWallFriction, WallLaw

WallLike = Union[str, WallLaw]
WALL_NAMES = ("no_slip", "coulomb", "navier", "perfect_slip")


@dataclass
class WallSpec:
    """What the native solvers take: a kind and its constants."""

    kind: str  # no_slip, coulomb, navier, law
    mu_w: float = 0.0
    slip_length: float = 0.0
    law: Optional[WallLaw] = None

    def as_dict(self) -> dict:
        d = {"kind": self.kind}
        if self.kind == "coulomb":
            d["mu_w"] = self.mu_w
        if self.kind == "navier":
            d["slip_length"] = self.slip_length
        if self.law is not None:
            d["law"] = self.law.as_dict()
        return d


def wall_spec(
    wall: WallLike, d: float, wall_friction: Optional[float], slip_length_factor: float, what: str = "wall"
) -> WallSpec:
    """Resolve a wall given by name ("no_slip", "coulomb", "navier",
    "perfect_slip") or a WallLaw. Coulomb needs wall_friction (mu_w =
    tan(wall friction angle)); Navier uses lambda = slip_length_factor d."""
    if isinstance(wall, ConstantWallFriction):
        return WallSpec("coulomb", mu_w=wall._params["mu_w"])
    if isinstance(wall, WallLaw):
        return WallSpec("law", law=wall)
    if not isinstance(wall, str) or wall not in WALL_NAMES:
        raise ValueError(f"{what} = {wall!r} is not one of {WALL_NAMES} or a granular.rheology.WallLaw")
    if wall == "perfect_slip":
        raise ValueError(
            f"{what} = 'perfect_slip' carries no shear stress, so no fully developed flow "
            "exists (the material accelerates); use coulomb, navier or no_slip"
        )
    if wall == "coulomb":
        if wall_friction is None:
            raise ValueError(f"wall_friction = None: a Coulomb wall needs mu_w, in {_v.WALL_FRICTION.range}")
        return WallSpec("coulomb", mu_w=_v.WALL_FRICTION.check("wall_friction", wall_friction))
    if wall == "navier":
        k = _v.SLIP_LENGTH_FACTOR.check("slip_length_factor", slip_length_factor)
        return WallSpec("navier", slip_length=k * d)
    return WallSpec("no_slip")


__all__ = ["WallSpec", "wall_spec", "WallLike"]
