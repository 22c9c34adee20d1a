"""Wall laws built from the stochastic wall model, for the solvers."""

from __future__ import annotations


import numpy as np

from granular.result import Result
from granular.rheology.wall_laws import SaturatingWallFriction, TabulatedWallLaw


class StochasticWallLaw(TabulatedWallLaw):
    """Effective wall friction ``mu_w(v') = mu_pw T'(v')`` and wall
    temperature ``theta'(v') = var V'`` from a run of the stochastic model,
    through the origin, interpolated monotonically (constant beyond the
    fastest point). Use :meth:`from_run` or, for the fitted closed forms,
    :meth:`from_fit`."""

    @classmethod
    def from_run(cls, result: Result, mu_pw: float) -> "StochasticWallLaw":
        if not mu_pw > 0:
            raise ValueError(f"mu_pw = {mu_pw} is outside its valid range (0, inf)")
        T = np.asarray(result.grid["T_prime"], dtype=float)
        V = np.asarray(result.fields["V_mean"], dtype=float)
        th = np.asarray(result.fields["V_var"], dtype=float)
        order = np.argsort(T)
        T, V, th = T[order], V[order], th[order]
        if np.any(np.diff(V) <= 0) or V[0] <= 0:
            raise ValueError(
                "V_mean must increase strictly with T' for a tabulated wall law; the run is "
                "too noisy (run longer or with more grains, or use from_fit)"
            )
        law = cls(np.concatenate([[0.0], V]), mu_pw * np.concatenate([[0.0], T]), np.concatenate([[0.0], th]))
        law._params.update(mu_pw=float(mu_pw), source="run")
        return law

    @staticmethod
    def from_fit(fit: dict, mu_pw: float) -> SaturatingWallFriction:
        """The fitted laws as a wall law: ``mu_w = mu_pw (v/(v + c1))^gamma``,
        ``theta' = c2 v^beta`` (a :class:`SaturatingWallFriction`)."""
        return SaturatingWallFriction(mu_pw, fit["c1"], fit["gamma"], fit["c2"], fit["beta"])


__all__ = ["StochasticWallLaw"]
