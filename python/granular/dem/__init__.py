"""Stochastic wall-friction model and the wall laws built on it (MODELS 4).

>>> wall = granular.dem.StochasticWall()              # Mueth et al. forces
>>> run = wall.run([0.2, 0.4, 0.6, 0.8], duration=2e4, grains=64)
>>> fit = granular.dem.fit_wall_laws(run)               # c1, gamma, c2, beta
>>> law = granular.dem.StochasticWallLaw.from_run(run, mu_pw=0.5)
"""

from granular.dem.distributions import (
    Empirical,
    Exponential,
    ForceDistribution,
    HalfGaussian,
    Mueth,
    Quantile,
    Tabulated,
    get_distribution,
)
from granular.dem.fits import fit_wall_laws, fitted_T_prime
from granular.dem.laws import StochasticWallLaw
from granular.dem.navier import navier_curve, navier_slip_factor
from granular.dem.wall import StochasticWall

__all__ = [
    "StochasticWall",
    "ForceDistribution",
    "Mueth",
    "HalfGaussian",
    "Exponential",
    "Tabulated",
    "Empirical",
    "Quantile",
    "get_distribution",
    "fit_wall_laws",
    "fitted_T_prime",
    "StochasticWallLaw",
    "navier_curve",
    "navier_slip_factor",
]
