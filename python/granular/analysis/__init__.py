"""Post-processing of results: fits of closed-form models to computed or
measured profiles.

- :func:`fit_janssen`: Janssen's wall normal stress in a cylinder or slot;
  wall friction mu_w, stress ratio K, asymptote, wall and internal friction
  angles (K read as the active Rankine state by default, or by Jaky).
- :func:`fit_walker`: Walker's wall normal stress in a converging conical
  hopper; stress ratio D, wall friction mu_w, exponent n, wall and internal
  friction angles.
- :func:`fit_beverloo`: Beverloo's law of the discharge rate against the
  orifice size; discharge coefficient C, annulus coefficient k and the
  exponent fitted free.

All return a result with the fitted parameters, their standard errors,
the residual RMS and the fitted curve (call it on positions or orifice sizes).
"""

from granular.analysis.beverloo import BeverlooFit, fit_beverloo
from granular.analysis.silo import (
    JanssenFit,
    WalkerFit,
    fit_janssen,
    fit_walker,
    internal_friction_from_k,
    internal_friction_from_walker,
    k_from_internal_friction,
    walker_exponent,
    walker_wall_ratio,
)

__all__ = [
    "fit_janssen",
    "fit_walker",
    "fit_beverloo",
    "JanssenFit",
    "BeverlooFit",
    "WalkerFit",
    "internal_friction_from_k",
    "k_from_internal_friction",
    "walker_wall_ratio",
    "internal_friction_from_walker",
    "walker_exponent",
]
