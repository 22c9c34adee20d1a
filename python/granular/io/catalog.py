"""The scenes a scene file can name and the schema of their arguments.

Each :class:`SceneSchema` lists the constructor keywords (``[parameters]``)
and the ``solve`` keywords (``[solve]``) a file may give, with their kinds:
types, allowed strings and ranges. They are built from the specs the scenes
and laws check their own arguments with (:mod:`granular._validate`), so a
file and the Python call accept the same values; most mistakes are caught
while the file is read, before anything is built. What the scenes check
beyond single values (relations such as an outlet inside its silo, a layer
at least a few grains deep, a material that lacks the constants a model
needs) still raises their ValueError, which :func:`granular.io.build` turns
into a SceneFileError naming the file.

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
* ``temperature_function`` (InclinedChute, yield-stress f(T)): a table
  ``{law = "PowerLawTemperatureFunction", prefactor = ..., exponent = ...,
  T_ref = ...}`` or ``{law = "BagnoldTemperatureFunction", T_ref = ...}``.
* ``regularization``: a table ``{gd_min = ..., eta_max = ..., cap_form =
  "hard"}``; ``gas`` (MovingBed): a table ``{eta_g = ..., rho_g = ..., d =
  ...}`` (an ErgunLaw).
* the cells of a 2D grid: a table of counts, ``cells = {radial = 8,
  vertical = 40}`` (Silo), ``{orifice = 2, outer_radial = 6, vertical = 40}``
  (FlatBottomSilo, SiloDischarge), ``{across = 8, along = 16}``
  (VerticalChute2D).

Left out (no TOML form): ``granular.dem.StochasticWallLaw`` (built from a
stochastic-wall run), Material objects other than overrides of a named
one, MPI communicators and PETSc options prefixes; the ``omitted`` set of
each scene names the constructor arguments not in its schema.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Mapping, Optional, Tuple

from granular import _validate as _v
from granular import materials as _materials
from granular import rheology
from granular.io.schema import AnyOf, Boolean, Choice, Field, Integer, Kind, Names, Number, NumberList, Table, Tagged
from granular.scenes import (
    FlatBottomSilo,
    InclinedChute,
    MovingBed,
    ShearCellProfile,
    Silo,
    SiloDischarge,
    VerticalChute,
    VerticalChute2D,
)

INF = math.inf


def positive(unit: str = "") -> Number:
    return Number(0.0, INF, unit=unit)


def non_negative(unit: str = "") -> Number:
    return Number(0.0, INF, lo_open=False, unit=unit)


def kind_of(spec: _v.Spec) -> Optional[Kind]:
    """The TOML kind of a spec of granular._validate (None: no TOML form,
    e.g. an object such as a wall law, given by its own table)."""
    if isinstance(spec, _v.Maybe):  # TOML has no None: the key is left out
        return kind_of(spec.spec)
    if isinstance(spec, _v.Real):
        return Number(spec.lo, spec.hi, spec.lo_open, spec.hi_open, spec.unit, spec.allow_inf)
    if isinstance(spec, _v.Integer):
        return Integer(spec.lo, spec.hi)
    if isinstance(spec, _v.Choice):
        return Choice(spec.choices)
    if isinstance(spec, _v.Flag):
        return Boolean()
    if isinstance(spec, _v.Fractions):
        return NumberList(Number(0.0, 1.0, hi_open=False))
    if isinstance(spec, _v.Counts):
        return Table(
            {
                _key(label): Field(Integer(item.lo, item.hi), required=True)
                for label, item in zip(spec.labels, spec.items)
            },
            what="a table of cell counts",
        )
    if isinstance(spec, _v.AnyOf):
        kinds = tuple(k for k in (kind_of(s) for s in spec.specs) if k is not None)
        return kinds[0] if len(kinds) == 1 else AnyOf(kinds) if kinds else None
    return None


def _key(label: str) -> str:
    return label.replace(" ", "_")


def spec_field(spec: _v.Spec, required: bool = False) -> Field:
    kind = kind_of(spec)
    if kind is None:
        raise TypeError(f"{spec!r} has no TOML form")
    if isinstance(spec, _v.Counts):
        keys = [_key(label) for label in spec.labels]
        return Field(kind, required, build=lambda v: tuple(v[k] for k in keys))
    return Field(kind, required)


def _required(cls: Callable[..., Any]) -> set:
    """The keywords of ``cls`` without a default."""
    return {name for name, p in inspect.signature(cls).parameters.items() if p.default is inspect.Parameter.empty}


def law_fields(name: str, cls: Callable[..., Any], skip: Tuple[str, ...] = ()) -> Dict[str, Field]:
    """The fields of a law's constructor keywords, from the law's specs;
    required where the constructor has no default."""
    required = _required(cls)
    return {k: spec_field(spec, k in required) for k, spec in _v.LAWS[name].items() if k not in skip}


# -- materials ------------------------------------------------------------
_MATERIAL_NUMBERS: Dict[str, Kind] = {k: kind_of(spec) for k, spec in _v.MATERIAL_FIELDS.items()}
_MATERIAL_TABLES: Dict[str, Any] = {
    "temperature": Table(
        {k: Field(kind_of(spec)) for k, spec in _v.MATERIAL_TEMPERATURE.items()},
        what="a table of granular-temperature constants",
    ),
    "yield_stress": Table(
        {k: Field(kind_of(spec)) for k, spec in _v.MATERIAL_YIELD_STRESS.items()},
        what="a table of yield-stress constants",
    ),
    "wall_friction_deg": Names(kind_of(_v.WALL_FRICTION_ANGLE), what="a table of wall surfaces"),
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
    table = Table(
        {
            "name": Field(names, required=True),
            **{k: Field(kind) for k, kind in _MATERIAL_NUMBERS.items()},
            **{k: Field(kind) for k, kind in _MATERIAL_TABLES.items()},
        },
        what="a material table (name and overrides)",
    )
    return Field(AnyOf((names, table)), build=build_material)


# -- wall laws, regularisation and gas --------------------------------------
_points = NumberList(kind_of(_v.LAWS["TabulatedWallLaw"]["v"]))
WALL_LAWS: Dict[str, Tuple[Callable[..., Any], Mapping[str, Field]]] = {
    "ConstantWallFriction": (
        rheology.ConstantWallFriction,
        law_fields("ConstantWallFriction", rheology.ConstantWallFriction),
    ),
    "SaturatingWallFriction": (
        rheology.SaturatingWallFriction,
        law_fields("SaturatingWallFriction", rheology.SaturatingWallFriction),
    ),
    "GeneralizedWallLaw": (rheology.GeneralizedWallLaw, law_fields("GeneralizedWallLaw", rheology.GeneralizedWallLaw)),
    "TabulatedWallLaw": (
        rheology.TabulatedWallLaw,
        {"v": Field(_points, required=True), "mu": Field(_points, required=True), "theta": Field(_points)},
    ),
}
WALL_LAW = Tagged("law", {name: fields for name, (_, fields) in WALL_LAWS.items()}, what="a wall-law table")


def build_wall(value: Any) -> Any:
    """A wall name (or a constant wall friction) passes through; a wall-law
    table becomes the law."""
    if not isinstance(value, dict):
        return value
    cls, _ = WALL_LAWS[value["law"]]
    return cls(**{k: v for k, v in value.items() if k != "law"})


def wall_field(spec: _v.Spec) -> Field:
    """A wall keyword: the names (or number) its spec allows, or a
    wall-law table."""
    kinds = [k for k in (kind_of(s) for s in getattr(spec, "specs", ())) if k is not None]
    return Field(AnyOf(tuple(kinds) + (WALL_LAW,)) if kinds else WALL_LAW, build=build_wall)


REGULARIZATION = Field(
    Table(law_fields("Regularization", rheology.Regularization), what="a regularisation table"),
    build=lambda v: rheology.Regularization(**v),
)
GAS = Field(
    Table(law_fields("ErgunLaw", rheology.ErgunLaw), what="a gas table (Ergun's law)"),
    build=lambda v: rheology.ErgunLaw(**v),
)
TEMPERATURE_FUNCTIONS: Dict[str, Callable[..., Any]] = {
    "PowerLawTemperatureFunction": rheology.PowerLawTemperatureFunction,
    "BagnoldTemperatureFunction": rheology.BagnoldTemperatureFunction,
}
TEMPERATURE_FUNCTION = Field(
    Tagged(
        "law",
        {name: law_fields(name, cls) for name, cls in TEMPERATURE_FUNCTIONS.items()},
        what="a temperature-function table",
    ),
    build=lambda v: TEMPERATURE_FUNCTIONS[v["law"]](**{k: x for k, x in v.items() if k != "law"}),
)
#: Keywords whose value is an object, by name: their TOML form.
OBJECTS = {
    "material": material_field(),
    "regularization": REGULARIZATION,
    "gas": GAS,
    "temperature_function": TEMPERATURE_FUNCTION,
}
WALLS = ("wall", "base", "sidewall")


def scene_fields(specs: Mapping[str, _v.Spec], omitted: Tuple[str, ...] = ()) -> Dict[str, Field]:
    """The fields of a scene's keywords, from the scene's specs: objects by
    their tables, the rest by kind_of."""
    out: Dict[str, Field] = {}
    for name, spec in specs.items():
        if name in omitted:
            continue
        out[name] = (
            OBJECTS[name]
            if name in OBJECTS
            else wall_field(spec.spec if isinstance(spec, _v.Maybe) else spec)
            if name in WALLS
            else spec_field(spec)
        )
    return out


# Kept for the sweep files and for callers: the common kinds.
CELLS = spec_field(_v.CELLS)
GRADING = spec_field(_v.GRADING)
SOLID_FRACTION = spec_field(_v.SOLID_FRACTION)
GRAVITY = spec_field(_v.GRAVITY)


@dataclass(frozen=True)
class SceneSchema:
    """What a scene file may say about one scene.

    cls: the scene class. parameters, solve: the fields of the constructor
    and of ``solve``. one_of: solve keys of which exactly one must be
    given; also_one_of: further such groups (MovingBed: the solids and the
    gas are each imposed one way). omitted: constructor arguments left out
    of the schema (no TOML form). summary: diagnostics ``granular run``
    prints.
    """

    cls: Callable[..., Any]
    parameters: Mapping[str, Field]
    solve: Mapping[str, Field] = field(default_factory=dict)
    one_of: Tuple[str, ...] = ()
    omitted: Tuple[str, ...] = ()
    summary: Tuple[str, ...] = ()
    also_one_of: Tuple[Tuple[str, ...], ...] = ()

    @property
    def groups(self) -> Tuple[Tuple[str, ...], ...]:
        """Every group of solve keys of which exactly one must be given."""
        return ((self.one_of,) if self.one_of else ()) + self.also_one_of

    def field_of(self, name: str) -> Field:
        """The field of a constructor or solve keyword."""
        return self.parameters[name] if name in self.parameters else self.solve[name]

    def arguments(self, values: Mapping[str, Any], fields: Mapping[str, Field]) -> Dict[str, Any]:
        """Checked TOML values to the keyword arguments of the scene."""
        return {k: (fields[k].build or (lambda v: v))(v) for k, v in values.items()}


def _schema(
    cls: Callable[..., Any], omitted: Tuple[str, ...] = (), solve_omitted: Tuple[str, ...] = (), **options: Any
) -> SceneSchema:
    name = cls.__name__
    return SceneSchema(
        cls,
        parameters=scene_fields(_v.SCENES[name], omitted),
        solve=scene_fields(_v.SOLVE[name], solve_omitted),
        omitted=omitted,
        **options,
    )


_2D = ("comm", "options_prefix")
SCENES: Dict[str, SceneSchema] = {
    "VerticalChute": _schema(
        VerticalChute,
        one_of=("flow_rate", "plug_velocity", "pressure"),
        summary=(
            "shear_band_width",
            "slip_velocity",
            "plug_velocity",
            "flow_rate",
            "pressure",
            "wall_shear_stress",
            "I_max",
            "state",
            "solve_time",
        ),
    ),
    # solve: initial is a uniform initial temperature for the yield-stress
    # model's Newton.
    "InclinedChute": _schema(
        InclinedChute,
        summary=(
            "surface_velocity",
            "depth_averaged_velocity",
            "flow_rate",
            "slip_velocity",
            "static",
            "I_max",
            "solve_time",
        ),
    ),
    "ShearCellProfile": _schema(
        ShearCellProfile,
        summary=(
            "regime",
            "bottom_shear_stress",
            "stress_ratio_slope",
            "shear_peak_height",
            "decay_length",
            "sheared_fraction",
            "solve_time",
        ),
    ),
    "MovingBed": _schema(
        MovingBed,
        one_of=("froude", "solids_flow_rate"),
        also_one_of=(("pressure_gradient", "gas_flow_rate"),),
        summary=(
            "bypass_fraction",
            "shear_band_width",
            "slip_velocity",
            "porosity_wall",
            "residence_time_ratio",
            "pressure_gradient",
            "gas_flow_rate",
            "solids_flow_rate",
            "froude",
            "solve_time",
        ),
    ),
    "Silo": _schema(
        Silo,
        omitted=_2D,
        summary=(
            "discharge_rate",
            "peak_wall_normal_stress",
            "peak_wall_normal_stress_height",
            "janssen_wall_friction",
            "walker_wall_friction",
            "min_pressure",
            "tension",
            "newton_iterations",
            "solve_time",
        ),
    ),
    "FlatBottomSilo": _schema(
        FlatBottomSilo,
        omitted=_2D,
        summary=(
            "discharge_rate",
            "stagnant_volume_fraction",
            "stagnant_height_off_wall",
            "wall_load_fraction",
            "bottom_load_fraction",
            "janssen_wall_friction",
            "min_pressure",
            "tension",
            "newton_iterations",
            "solve_time",
        ),
    ),
    "SiloDischarge": _schema(
        SiloDischarge,
        omitted=_2D,
        summary=(
            "discharge_rate",
            "inflow_rate",
            "froude_number",
            "mean_orifice_velocity",
            "free_fall_arch_height",
            "time_to_steady",
            "steps",
            "solve_time",
        ),
    ),
    "VerticalChute2D": _schema(
        VerticalChute2D,
        omitted=_2D,
        one_of=("pressure",),
        summary=(
            "flow_rate",
            "outlet_pressure",
            "development_length",
            "developed_velocity_error",
            "developed_theta_error",
            "newton_iterations",
            "solve_time",
        ),
    ),
}
SCENE_NAMES = Choice(tuple(SCENES))

__all__ = [
    "SceneSchema",
    "SCENES",
    "SCENE_NAMES",
    "WALL_LAWS",
    "build_material",
    "build_wall",
    "kind_of",
    "spec_field",
    "scene_fields",
]
