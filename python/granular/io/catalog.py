"""The scenes a scene file can name and the schema of their arguments.

Each :class:`SceneSchema` lists the constructor keywords (``[parameters]``)
and the ``solve`` keywords (``[solve]``) a file may give, with their kinds:
types, allowed strings and the ranges the scenes (or their native solvers)
accept, so that most mistakes are caught while the file is read, before
anything is built. What the scenes check beyond that (e.g. a material that
lacks the constants a model needs) still raises their ValueError, which
:func:`granular.io.build` turns into a SceneFileError naming the file.

Written as TOML tables rather than objects:

* ``material``: a name of :mod:`granular.materials`, or a table
  ``{name = "...", <field> = ...}`` overriding numeric fields of that
  material (``Material.replace``); the dict-valued fields ``temperature``,
  ``yield_stress`` and ``wall_friction_deg`` are tables merged into the
  material's own.
* a wall law (``wall``, ``base``, ``sidewall``): a table
  ``{law = "SaturatingWallFriction", mu_inf = ..., c = ..., zeta = ...}``
  for ConstantWallFriction, SaturatingWallFriction, GeneralizedWallLaw or
  TabulatedWallLaw (arrays ``v``, ``mu``, optional ``theta``).
* ``regularization``: a table ``{gd_min = ..., eta_max = ..., cap_form =
  "hard"}``.

Left out (no TOML form): ``granular.dem.StochasticWallLaw`` (built from a
stochastic-wall run) and Material objects other than overrides of a named
one; the ``OMITTED`` set of each scene names the constructor arguments not
in its schema.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Mapping, Tuple

from granular import materials as _materials
from granular import rheology
from granular.io.schema import AnyOf, Choice, Field, Integer, Names, Number, NumberList, Table, Tagged
from granular.scenes import InclinedChute, ShearCellProfile, VerticalChute
from granular.scenes import inclined_chute as _inclined
from granular.scenes import shear_cell as _shear
from granular.scenes import vertical_chute as _vertical

INF = math.inf


def positive(unit: str = "") -> Number:
    return Number(0.0, INF, unit=unit)


def non_negative(unit: str = "") -> Number:
    return Number(0.0, INF, lo_open=False, unit=unit)


# -- materials ------------------------------------------------------------
_FRACTION = Number(0.0, 1.0, hi_open=False)
_ANGLE = Number(0.0, 90.0, unit="deg")
_MATERIAL_NUMBERS: Dict[str, Number] = {
    "d": positive("m"), "rho_p": positive("kg/m^3"), "mu_s": Number(), "mu_2": Number(), "I_0": Number(),
    "mu_0": Number(), "b_mu": Number(), "phi_max": _FRACTION, "phi_min": Number(0.0, 1.0, lo_open=False),
    "dilatancy_slope": Number(), "internal_friction_deg": _ANGLE, "repose_angle_deg": _ANGLE,
}
_MATERIAL_TABLES: Dict[str, Any] = {
    "temperature": Table({k: Field(Number()) for k in ("rho", "eta_0", "k_0", "theta_star", "mu")},
                         what="a table of granular-temperature constants"),
    "yield_stress": Table({k: Field(Number()) for k in ("mu_y", "mu")}, what="a table of yield-stress constants"),
    "wall_friction_deg": Names(_ANGLE, what="a table of wall surfaces"),
}


def build_material(value: Any) -> "_materials.Material":
    """A material name, or a table naming one and overriding some fields."""
    if isinstance(value, str):
        return _materials.get(value)
    base = _materials.get(value["name"])
    changes = {k: v for k, v in value.items() if k != "name"}
    for name in _MATERIAL_TABLES:  # merged, so that one constant can be changed alone
        if name in changes:
            changes[name] = {**getattr(base, name), **changes[name]}
    return base.replace(**changes)


def material_field() -> Field:
    names = Choice(tuple(_materials.names()))
    table = Table({"name": Field(names, required=True),
                   **{k: Field(kind) for k, kind in _MATERIAL_NUMBERS.items()},
                   **{k: Field(kind) for k, kind in _MATERIAL_TABLES.items()}},
                  what="a material table (name and overrides)")
    return Field(AnyOf((names, table)), build=build_material)


# -- wall laws and regularisation -----------------------------------------
_any = Field(Number())
WALL_LAWS: Dict[str, Tuple[Callable[..., Any], Mapping[str, Field]]] = {
    "ConstantWallFriction": (rheology.ConstantWallFriction, {"mu_w": Field(non_negative(), required=True)}),
    "SaturatingWallFriction": (rheology.SaturatingWallFriction, {
        "mu_inf": Field(non_negative(), required=True), "c": Field(positive(), required=True),
        "zeta": Field(positive(), required=True), "c_2": _any, "beta_t": _any}),
    "GeneralizedWallLaw": (rheology.GeneralizedWallLaw, {
        "mu_pw": Field(positive(), required=True), "b1": _any, "c_I": _any, "b2": _any, "c_g": _any, "a": _any,
        "m": _any}),
    "TabulatedWallLaw": (rheology.TabulatedWallLaw, {
        "v": Field(NumberList(non_negative()), required=True), "mu": Field(NumberList(Number()), required=True),
        "theta": Field(NumberList(Number()))}),
}
WALL_LAW = Tagged("law", {name: fields for name, (_, fields) in WALL_LAWS.items()}, what="a wall-law table")


def build_wall(value: Any) -> Any:
    """A wall name passes through; a wall-law table becomes the law."""
    if isinstance(value, str):
        return value
    cls, _ = WALL_LAWS[value["law"]]
    return cls(**{k: v for k, v in value.items() if k != "law"})


def wall_field(*names: str) -> Field:
    return Field(AnyOf((Choice(names), WALL_LAW)), build=build_wall)


REGULARIZATION = Field(Table({"gd_min": Field(non_negative("1/s")),
                              "eta_max": Field(Number(0.0, INF, unit="Pa s", allow_inf=True)),
                              "cap_form": Field(Choice(("hard", "smooth")))}, what="a regularisation table"),
                       build=lambda v: rheology.Regularization(**v))

# -- the scenes -----------------------------------------------------------
CELLS = Field(Integer(4, 2**31 - 1))  # the native solvers need 4 cells; C int beyond
GRADING = Field(Number(0.0, 10.0, lo_open=False, hi_open=False))
SOLID_FRACTION = Field(_FRACTION)
GRAVITY = Field(positive("m/s^2"))


@dataclass(frozen=True)
class SceneSchema:
    """What a scene file may say about one scene.

    cls: the scene class. parameters, solve: the fields of the constructor
    and of ``solve``. one_of: solve keys of which exactly one must be given.
    omitted: constructor arguments left out of the schema (no TOML form).
    summary: diagnostics ``granular run`` prints.
    """

    cls: Callable[..., Any]
    parameters: Mapping[str, Field]
    solve: Mapping[str, Field] = field(default_factory=dict)
    one_of: Tuple[str, ...] = ()
    omitted: Tuple[str, ...] = ()
    summary: Tuple[str, ...] = ()

    def field_of(self, name: str) -> Field:
        """The field of a constructor or solve keyword."""
        return self.parameters[name] if name in self.parameters else self.solve[name]

    def arguments(self, values: Mapping[str, Any], fields: Mapping[str, Field]) -> Dict[str, Any]:
        """Checked TOML values to the keyword arguments of the scene."""
        return {k: (fields[k].build or (lambda v: v))(v) for k, v in values.items()}


SCENES: Dict[str, SceneSchema] = {
    "VerticalChute": SceneSchema(
        VerticalChute,
        parameters={
            "material": material_field(), "half_width": Field(positive("m")),
            "geometry": Field(Choice(("slot", "pipe"))), "model": Field(Choice(tuple(_vertical.MODELS) + ("auto",))),
            "wall": wall_field("coulomb", "no_slip", "navier"), "wall_friction": Field(positive()),
            "slip_length_factor": Field(non_negative()), "solid_fraction": SOLID_FRACTION, "g": GRAVITY,
            "cells": CELLS, "grading": GRADING, "wall_temperature": Field(AnyOf((positive("m^2/s^2"), Choice(("insulated",))))),
            "regularization": REGULARIZATION, "temperature_root": Field(Choice(("cold", "hot")))},
        solve={"flow_rate": Field(positive("kg/(m s) (slot) or kg/s (pipe)")),
               "plug_velocity": Field(positive("m/s")), "pressure": Field(positive("Pa"))},
        one_of=("flow_rate", "plug_velocity", "pressure"),
        summary=("shear_band_width", "slip_velocity", "plug_velocity", "flow_rate", "pressure",
                 "wall_shear_stress", "I_max", "state", "solve_time")),
    "InclinedChute": SceneSchema(
        InclinedChute,
        parameters={
            "material": material_field(), "depth": Field(positive("m")), "angle": Field(_ANGLE),
            "z0": Field(non_negative("m")), "model": Field(Choice(tuple(_inclined.MODELS))),
            "base": wall_field("no_slip", "navier"), "slip_length_factor": Field(non_negative()),
            "solid_fraction": SOLID_FRACTION, "g": GRAVITY, "cells": CELLS, "grading": GRADING,
            "base_energy": Field(Choice(("insulated", "fixed"))),
            "surface_energy": Field(Choice(("insulated", "fixed"))),
            "base_temperature": Field(non_negative("m^2/s^2")),
            "surface_temperature": Field(non_negative("m^2/s^2")),
            "regularization": REGULARIZATION, "temperature_floor": Field(non_negative("m^2/s^2"))},
        # A uniform initial temperature for the yield-stress model's Newton.
        solve={"initial": Field(positive("m^2/s^2"))},
        summary=("surface_velocity", "depth_averaged_velocity", "flow_rate", "slip_velocity", "static",
                 "I_max", "solve_time")),
    "ShearCellProfile": SceneSchema(
        ShearCellProfile,
        parameters={
            "material": material_field(), "height": Field(positive("m")), "gap": Field(positive("m")),
            "velocity": Field(positive("m/s")), "pressure": Field(positive("Pa")),
            "sidewall": Field(WALL_LAW, build=build_wall), "lateral_ratio": Field(positive()),
            "solid_fraction": SOLID_FRACTION, "g": GRAVITY, "cells": CELLS,
            "model": Field(Choice(tuple(_shear.MODELS) + ("auto",))),
            "bottom_temperature": Field(positive("m^2/s^2")),
            "top_temperature": Field(AnyOf((positive("m^2/s^2"), Choice(("insulated",))))),
            "regularization": REGULARIZATION, "grading": GRADING},
        summary=("regime", "bottom_shear_stress", "stress_ratio_slope", "shear_peak_height", "decay_length",
                 "sheared_fraction", "solve_time")),
}
SCENE_NAMES = Choice(tuple(SCENES))

__all__ = ["SceneSchema", "SCENES", "SCENE_NAMES", "WALL_LAWS", "build_material", "build_wall"]
