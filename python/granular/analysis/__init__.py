"""Post-processing of results: fits of closed-form models to computed or
measured profiles.

- :func:`fit_janssen`: Janssen's wall normal stress in a cylinder or slot;
  wall friction mu_w, stress ratio K, asymptote, wall and internal friction
  angles (K read as the active Rankine state by default, or by Jaky).
- :func:`fit_walker`: Walker's wall normal stress in a converging conical
  hopper; stress ratio D, wall friction mu_w, exponent n, wall and internal
  friction angles.

Both return a result with the fitted parameters, their standard errors,
the residual RMS and the fitted curve (call it on positions).
"""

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
    "JanssenFit",
    "WalkerFit",
    "internal_friction_from_k",
    "k_from_internal_friction",
    "walker_wall_ratio",
    "internal_friction_from_walker",
    "walker_exponent",
]
