"""Named parameter sets for the materials printed in the sources (MODELS.md
sections 2 and 8).

Each :class:`Material` records what the sources print, with SI units, and
builds the constitutive laws from it. A value the sources do not print is
``None``; a law that needs it raises ValueError saying which value is missing,
and :meth:`Material.replace` supplies it::

    steel = granular.materials.get("steel_grit").replace(mu_2=0.7, I_0=0.3)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Dict, Optional

from granular import _validate as _v
from granular.rheology import (
    EyringTemperatureModel,
    InertialRheology,
    LinearDilatancy,
    LinearMuI,
    MuI,
    PartiallyRegularizedMuI,
    PhiClosure,
    PowerLawTemperatureFunction,
    Regularization,
    TemperatureFunction,
    YieldStressModel,
)


def _tan(deg: Optional[float]) -> Optional[float]:
    return None if deg is None else math.tan(math.radians(deg))


@dataclass(frozen=True)
class Material:
    """A granular material.

    Attributes (None where the sources print no value)
    ----------
    name, description, source: identification and where the values come from.
    d: mean grain diameter [m].
    rho_p: grain material density [kg/m^3].
    mu_s, mu_2, I_0: mu(I) constants [-] (MODELS 2.1).
    mu_0, b_mu: linear mu(I) constants [-] (MODELS 2.2).
    phi_max, phi_min: solid fractions of the dilatancy law [-] (MODELS 2.3).
    dilatancy_slope: |dphi/dI| [-]; default phi_max - phi_min.
    internal_friction_deg, repose_angle_deg: angles [deg].
    wall_friction_deg: wall friction angle [deg] per wall surface.
    temperature: Eyring model constants rho [kg/m^3], eta_0, k_0 [1/s],
        theta_star [m^2/s^2], mu [-] (MODELS 2.5).
    yield_stress: yield-stress model constants mu_y, mu [-] (MODELS 2.6).
    assumed: names of values that are typical rather than printed.
    """

    name: str
    description: str
    source: str
    d: Optional[float] = None
    rho_p: Optional[float] = None
    mu_s: Optional[float] = None
    mu_2: Optional[float] = None
    I_0: Optional[float] = None
    mu_0: Optional[float] = None
    b_mu: Optional[float] = None
    phi_max: Optional[float] = None
    phi_min: Optional[float] = None
    dilatancy_slope: Optional[float] = None
    internal_friction_deg: Optional[float] = None
    repose_angle_deg: Optional[float] = None
    wall_friction_deg: Dict[str, float] = field(default_factory=dict)
    temperature: Dict[str, float] = field(default_factory=dict)
    yield_stress: Dict[str, float] = field(default_factory=dict)
    assumed: tuple = ()

    def __post_init__(self):
        """Check every value (granular._validate: the same ranges as the
        scene files'): ValueError or ParameterTypeError naming the field."""
        _v.Text().check("name", self.name)
        for name in ("description", "source"):
            _v.Text(empty=True).check(name, getattr(self, name))
        try:
            for name, spec in _v.MATERIAL_FIELDS.items():
                object.__setattr__(self, name, spec.check(name, getattr(self, name)))
            for low, high in (("mu_s", "mu_2"), ("phi_min", "phi_max")):
                lo, hi = getattr(self, low), getattr(self, high)
                if lo is not None and hi is not None and not lo < hi:
                    raise ValueError(f"{low} = {lo!r} and {high} = {hi!r}: {low} < {high} is needed")
            object.__setattr__(
                self,
                "wall_friction_deg",
                self._table("wall_friction_deg", self.wall_friction_deg, None, (), _v.WALL_FRICTION_ANGLE),
            )
            object.__setattr__(
                self,
                "temperature",
                self._table("temperature", self.temperature, _v.MATERIAL_TEMPERATURE, tuple(_v.MATERIAL_TEMPERATURE)),
            )
            object.__setattr__(self, "yield_stress", self._yield_stress_table(self.yield_stress))
            if (
                isinstance(self.assumed, str)
                or not isinstance(self.assumed, (tuple, list))
                or not all(isinstance(a, str) for a in self.assumed)
            ):
                raise _v.wrong_type("assumed", self.assumed, "a tuple of field names")
            object.__setattr__(self, "assumed", tuple(self.assumed))
        except ValueError as err:
            raise type(err)(f"material {self.name!r}: {err}") from None

    @classmethod
    def _yield_stress_table(cls, value) -> dict:
        """The checked yield-stress constants (mu_y, mu, optionally eta_0,
        k_0; mu > mu_y). f(T) is no material constant: it is told apart."""
        if isinstance(value, dict) and "f" in value:
            raise ValueError(
                "yield_stress['f']: f(T) is not a material constant; the constants are "
                f"{', '.join(_v.MATERIAL_YIELD_STRESS)}. Pass f to the scene as temperature_function=... "
                "(InclinedChute) or to Material.yield_stress_model(f=...), a granular.rheology.TemperatureFunction"
            )
        ys = cls._table("yield_stress", value, _v.MATERIAL_YIELD_STRESS, ("mu_y", "mu"))
        if ys and not ys["mu"] > ys["mu_y"]:
            raise ValueError(
                f"yield_stress: mu = {ys['mu']!r} is outside its valid range (mu_y, inf) = ({ys['mu_y']!r}, inf)"
            )
        return ys

    def yield_stress_constants(self) -> dict:
        """A checked copy of the yield-stress table (mu_y, mu and any of
        eta_0, k_0). The table is a plain dict that may have been changed
        since the Material was made: it is checked again, and a key that is
        unknown or holds something other than a number raises ValueError
        (ParameterTypeError) naming ``yield_stress[key]``."""
        try:
            return self._yield_stress_table(self.yield_stress)
        except ValueError as err:
            raise type(err)(f"material {self.name!r}: {err}") from None

    @staticmethod
    def _table(name: str, value, specs, required: tuple, each=None) -> dict:
        """A dict field: the keys it may have (specs; None: free names of
        ``each``), all or none of ``required``, each value checked."""
        if not isinstance(value, dict):
            raise _v.wrong_type(name, value, "a dict")
        if not value:
            return {}
        out = {}
        for key, v in value.items():
            if specs is None:
                _v.Text().check(f"{name} key", key)
                out[key] = each.check(f"{name}[{key!r}]", v)
            elif key not in specs:
                raise ValueError(f"{name} has no constant {key!r}; its constants are {', '.join(specs)}")
            else:
                out[key] = specs[key].check(f"{name}[{key!r}]", v)
        missing = [k for k in required if k not in out]
        if missing:
            raise ValueError(f"{name} lacks {', '.join(missing)}: give {', '.join(required)} (or none)")
        return out

    def replace(self, **changes) -> "Material":
        """A copy with some values changed (e.g. ones the sources lack),
        checked as a new Material is."""
        fields = [f.name for f in dataclasses.fields(self)]
        unknown = [k for k in changes if k not in fields]
        if unknown:
            raise ValueError(
                f"a Material has no field {', '.join(map(repr, unknown))}; its fields are {', '.join(fields)}"
            )
        return dataclasses.replace(self, **changes)

    def _need(self, *names: str) -> None:
        missing = [n for n in names if getattr(self, n) is None]
        if missing:
            raise ValueError(
                f"material {self.name!r} has no {', '.join(missing)} in its sources; "
                f"supply {'them' if len(missing) > 1 else 'it'} with "
                f"material.replace({', '.join(m + '=...' for m in missing)})"
            )

    # -- laws -------------------------------------------------------------
    def mu_i(self, mu_inf: float = 0.0) -> MuI:
        """Jop's mu(I) (mu_inf > 0: Barker & Gray's extension)."""
        self._need("mu_s", "mu_2", "I_0")
        return MuI(self.mu_s, self.mu_2, self.I_0, mu_inf)

    def partially_regularized_mu_i(self, mu_inf: float = 0.05, alpha: float = 1.9) -> PartiallyRegularizedMuI:
        self._need("mu_s", "mu_2", "I_0")
        return PartiallyRegularizedMuI(self.mu_s, self.mu_2, self.I_0, mu_inf, alpha)

    def linear_mu_i(self) -> LinearMuI:
        self._need("mu_0", "b_mu")
        return LinearMuI(self.mu_0, self.b_mu)

    def inertial_rheology(
        self, regularization: Optional[Regularization] = None, partially_regularized: bool = False
    ) -> InertialRheology:
        self._need("d", "rho_p")
        law = self.partially_regularized_mu_i() if partially_regularized else self.mu_i()
        return InertialRheology(law, self.d, self.rho_p, regularization)

    def dilatancy(self) -> LinearDilatancy:
        self._need("phi_max", "phi_min")
        return LinearDilatancy(self.phi_max, self.phi_min, self.dilatancy_slope)

    def phi_closure(self, regularization: Optional[Regularization] = None) -> PhiClosure:
        self._need("phi_max", "phi_min", "d", "rho_p")
        return PhiClosure(self.mu_i(), self.phi_max, self.phi_min, self.d, self.rho_p, regularization)

    def eyring(self, regularization: Optional[Regularization] = None) -> EyringTemperatureModel:
        self._need("d")
        if not self.temperature:
            raise ValueError(
                f"material {self.name!r} has no granular-temperature constants "
                "(material.replace(temperature={'rho': ..., 'eta_0': ..., ...}))"
            )
        return EyringTemperatureModel(d=self.d, regularization=regularization, **self.temperature)

    def yield_stress_model(
        self,
        regularization: Optional[Regularization] = None,
        g: float = 9.81,
        f: Optional[TemperatureFunction] = None,
    ) -> YieldStressModel:
        """The yield-stress model of this material (rho = rho_p) with f(T)
        = `f`, by default the DEM fit for its d, g and eta_0."""
        self._need("d", "rho_p")
        constants = self.yield_stress_constants()
        if not constants:
            raise ValueError(
                f"material {self.name!r} has no yield-stress constants "
                "(material.replace(yield_stress={'mu_y': ..., 'mu': ...}))"
            )
        if f is None:
            f = PowerLawTemperatureFunction.dem_fitted(self.d, g, eta_0=constants.get("eta_0", 1.0))
        return YieldStressModel(rho=self.rho_p, d=self.d, f=f, regularization=regularization, **constants)

    def wall_friction(self, surface: Optional[str] = None) -> float:
        """Wall friction coefficient tan(angle) for a named wall surface (the
        only one if there is one)."""
        if not self.wall_friction_deg:
            raise ValueError(f"material {self.name!r} has no wall friction angle in its sources")
        if surface is None:
            if len(self.wall_friction_deg) > 1:
                raise ValueError(
                    f"material {self.name!r} has several wall surfaces {sorted(self.wall_friction_deg)}: name one"
                )
            surface = next(iter(self.wall_friction_deg))
        if not isinstance(surface, str) or surface not in self.wall_friction_deg:
            raise ValueError(f"surface {surface!r} is not one of {sorted(self.wall_friction_deg)}")
        return _tan(self.wall_friction_deg[surface])

    def as_dict(self) -> dict:
        # Shallow copies of the dict fields (their values are numbers):
        # much cheaper than dataclasses.asdict, and scenes call this on
        # every solve.
        return {
            f.name: (
                dict(v) if isinstance(v := getattr(self, f.name), dict) else list(v) if isinstance(v, tuple) else v
            )
            for f in dataclasses.fields(self)
        }


_MATERIALS: Dict[str, Material] = {}


def _register(m: Material) -> Material:
    _MATERIALS[m.name] = m
    return m


_register(
    Material(
        name="glass_beads",
        description="Glass beads, mu(I) of Jop, Forterre & Pouliquen (2006); dilatancy of 2D disks",
        source="thesis Table 2.1 (MODELS 2.1, 2.3)",
        d=0.5e-3,
        rho_p=2500.0,
        mu_s=_tan(20.9),
        mu_2=_tan(32.76),
        I_0=0.279,
        phi_max=0.83,
        phi_min=0.75,
        assumed=("d", "rho_p"),
    )
)
_register(
    Material(
        name="silo_hopper",
        description="Granular-temperature model of the converging-hopper silo",
        source="thesis Table 3.1 (MODELS 2.5); Navier slip length 1 d, outlet velocity 0.05 m/s",
        d=3e-3,
        rho_p=1000.0,
        temperature={"rho": 1000.0, "eta_0": 1.0, "k_0": 1.0, "theta_star": 10.0, "mu": 0.3},
    )
)
_register(
    Material(
        name="silo_flat_bottom",
        description="Granular-temperature model of the flat-bottomed silo (no-slip walls, insulated theta)",
        source="thesis Table 3.2 (MODELS 2.5); d and mu as Table 3.1",
        d=3e-3,
        rho_p=1000.0,
        temperature={"rho": 1000.0, "eta_0": 1.0, "k_0": 1.0, "theta_star": 10.0, "mu": 0.3},
        assumed=("d", "temperature.mu"),
    )
)
_register(
    Material(
        name="dem_yield_stress",
        description="Yield-stress variant with the DEM-fitted f(T) = 10 (T/(g d))^-1.75",
        source="thesis T7.20-7.21 (MODELS 2.6)",
        d=1e-3,
        rho_p=2500.0,
        yield_stress={"mu_y": 0.37, "mu": 0.45},
        assumed=("d", "rho_p", "yield_stress.mu"),
    )
)
_register(
    Material(
        name="moving_bed",
        description="Moving-bed solids: linear mu(I) and porosity dilatancy eps = eps_min + a I (as printed)",
        source="thesis Table 5.1 (MODELS 5): mu_0 = 1 and wall mu_w_inf = 3 are as printed",
        d=1e-3,
        rho_p=1000.0,
        mu_0=1.0,
        b_mu=2.0,
        phi_max=1.0 - 0.36,
        phi_min=0.0,
        dilatancy_slope=5.0,
    )
)
_register(
    Material(
        name="steel_grit",
        description="Steel grit of the pilot silo",
        source="thesis Table 6.4 (MODELS 8)",
        d=0.825e-3,
        rho_p=7800.0,
        mu_s=_tan(25.29),
        internal_friction_deg=25.29,
        wall_friction_deg={"silo_wall": 17.75},
    )
)
_register(
    Material(
        name="zinc_grit",
        description="Zinc grit of the pilot silo",
        source="thesis Table 6.4 (MODELS 8)",
        d=0.825e-3,
        rho_p=7100.0,
        mu_s=_tan(35.22),
        internal_friction_deg=35.22,
        wall_friction_deg={"silo_wall": 16.41},
    )
)
_register(
    Material(
        name="iron_beads",
        description="Iron beads of the vertical-chute experiments",
        source="thesis Table 8.1 (MODELS 8); grain density not printed",
        d=710e-6,
        repose_angle_deg=32.27,
        mu_s=_tan(32.27),
        wall_friction_deg={"wood": 31.5, "sandpaper_40_grit": 47.7, "sandpaper_120_grit": 39.0},
    )
)
_register(
    Material(
        name="glass_beads_shear_cell",
        description="Glass beads of the confined annular shear cell (gap 12.5 d, bed 10-25 d)",
        source="J. Fluid Mech. 849 (2018) (MODELS 7, 8); density typical of glass",
        d=4e-3,
        rho_p=2500.0,
        assumed=("rho_p",),
    )
)


def names() -> list:
    """Names of the built-in materials."""
    return sorted(_MATERIALS)


def get(name: str) -> Material:
    """The built-in material of that name."""
    try:
        return _MATERIALS[name]
    except KeyError:
        raise ValueError(f"material {name!r} is not one of {names()}") from None


__all__ = ["Material", "get", "names"]
