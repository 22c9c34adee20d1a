"""Constitutive laws of dense granular flow (MODELS.md section 2).

Every law evaluates on scalars or NumPy arrays (broadcast together) in one
native loop, gives its derivatives (for Newton) and its inverse where one
exists. Invalid parameters and inputs raise ValueError naming the parameter
and range (a wrong type: granular.errors.ParameterTypeError, a TypeError and
a ValueError); a result that would not be finite (an overflow) raises
ValueError naming the inputs, so that no law returns NaN or inf. The ranges
are those of granular._validate.LAWS.
"""

from granular.rheology.closure import PhiClosure
from granular.rheology.friction import FrictionLaw, LinearMuI, MuI, PartiallyRegularizedMuI
from granular.rheology.gas import ErgunLaw, fluidisation_gradient, wen_fan_peclet
from granular.rheology.inertial import InertialRheology, LinearDilatancy
from granular.rheology.regularization import Regularization
from granular.rheology.wall_laws import (
    ConstantWallFriction,
    GeneralizedWallLaw,
    SaturatingWallFriction,
    TabulatedWallLaw,
    WallLaw,
)
from granular.rheology.temperature import (
    BagnoldTemperatureFunction,
    CallableTemperatureFunction,
    EyringTemperatureModel,
    PowerLawTemperatureFunction,
    TemperatureFunction,
    YieldStressModel,
)

__all__ = [
    "FrictionLaw",
    "MuI",
    "LinearMuI",
    "PartiallyRegularizedMuI",
    "Regularization",
    "InertialRheology",
    "LinearDilatancy",
    "PhiClosure",
    "EyringTemperatureModel",
    "TemperatureFunction",
    "PowerLawTemperatureFunction",
    "BagnoldTemperatureFunction",
    "CallableTemperatureFunction",
    "YieldStressModel",
    "WallLaw",
    "ConstantWallFriction",
    "SaturatingWallFriction",
    "TabulatedWallLaw",
    "GeneralizedWallLaw",
    "ErgunLaw",
    "fluidisation_gradient",
    "wen_fan_peclet",
]
