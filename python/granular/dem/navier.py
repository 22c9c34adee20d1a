"""The Navier reading of the stochastic wall model (MODELS 4, T4.9-4.13).

Under mu(I), a Navier condition u_s = lambda du/dy at a wall where the
mobilised friction is mu* = T' mu_pw gives ``V' = (lambda/d) I(T' mu_pw)``
(zero below mu_s: a yield-stress-like curve). Matching it to the stochastic
curve with ``lambda = k_lambda d zeta(T')``,
``zeta = (mu_2/mu_pw - T')/(1 - T')``, gives a slip length proportional to d.
"""

from __future__ import annotations

from typing import Optional, Union

import numpy as np

from granular.materials import Material
from granular.result import Result
from granular.rheology import FrictionLaw, MuI


def _law_and_wall(material: Union[Material, FrictionLaw], mu_pw: Optional[float]):
    if isinstance(material, Material):
        law = material.mu_i()
        if mu_pw is None:
            mu_pw = material.wall_friction()
    elif isinstance(material, FrictionLaw):
        law = material
    else:
        raise ValueError(f"material must be a granular Material or a FrictionLaw, got {type(material).__name__}")
    if mu_pw is None:
        raise ValueError("mu_pw (particle-wall friction coefficient) is needed: the material has none")
    if not mu_pw > 0:
        raise ValueError(f"mu_pw = {mu_pw} is outside its valid range (0, inf)")
    mu_2 = law.mu_2 if isinstance(law, MuI) else law.mu_sup
    return law, float(mu_pw), mu_2


def navier_curve(
    T_prime, material: Union[Material, FrictionLaw], mu_pw: Optional[float] = None, k_lambda: float = 1.0
) -> np.ndarray:
    """V'(T') of the Navier condition with lambda = k_lambda d zeta(T');
    NaN-free: 0 below yield, and ValueError if T' mu_pw reaches mu_2."""
    law, mu_pw, mu_2 = _law_and_wall(material, mu_pw)
    T = np.asarray(T_prime, dtype=float)
    if np.any(T * mu_pw >= mu_2):
        raise ValueError(f"T' mu_pw must stay below mu_2 = {mu_2:.4g}: mu(I) has no inertial number beyond it")
    zeta = (mu_2 / mu_pw - T) / (1.0 - T)
    return k_lambda * zeta * law.inertial_number(T * mu_pw)


def navier_slip_factor(result: Result, material: Union[Material, FrictionLaw], mu_pw: Optional[float] = None) -> float:
    """Best-fit k_lambda (weighted least squares, linear in k_lambda) of the
    Navier curve to the stochastic V_mean(T'), over the T' where the Navier
    curve is defined and positive (mu_s < T' mu_pw < mu_2)."""
    law, mu_pw, mu_2 = _law_and_wall(material, mu_pw)
    T = np.asarray(result.grid["T_prime"], dtype=float)
    V = np.asarray(result.fields["V_mean"], dtype=float)
    err = np.asarray(result.fields["V_mean_err"], dtype=float)
    usable = (T * mu_pw < mu_2) & (T * mu_pw > law.mu_static) & (err > 0)
    if usable.sum() < 1:
        raise ValueError(
            f"no T' with mu_s < T' mu_pw < mu_2 (mu_pw = {mu_pw:.4g}): the Navier curve is zero or undefined everywhere"
        )
    N = navier_curve(T[usable], law, mu_pw)
    w = 1.0 / err[usable] ** 2
    return float((w * V[usable] * N).sum() / (w * N * N).sum())


__all__ = ["navier_curve", "navier_slip_factor"]
