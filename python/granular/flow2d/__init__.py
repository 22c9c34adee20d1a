"""Two-dimensional flows on mapped structured grids (planar or axisymmetric),
distributed over MPI ranks with PETSc.

- :class:`StructuredGrid2D`: body-fitted logically rectangular grids.
- boundary conditions: :class:`NoSlip`, :class:`Velocity`,
  :class:`NavierSlip`, :class:`Traction` (:func:`StressFree`),
  :class:`Symmetry`.
- viscosities: :class:`Newtonian`, :class:`Bingham`,
  :class:`HerschelBulkley`, :class:`MuIViscosity`.
- :class:`StokesFlow2D`: the steady incompressible flow, solved by Newton.
"""

from granular.flow2d.boundary import FrictionWall, NavierSlip, NoSlip, StressFree, Symmetry, Traction, Velocity
from granular.flow2d.flow import StokesFlow2D
from granular.flow2d.grid import StructuredGrid2D
from granular.flow2d.viscosity import Bingham, GranularTemperatureModel, HerschelBulkley, MuIViscosity, Newtonian

__all__ = [
    "StructuredGrid2D",
    "FrictionWall",
    "NoSlip",
    "Velocity",
    "NavierSlip",
    "Traction",
    "StressFree",
    "Symmetry",
    "Newtonian",
    "Bingham",
    "GranularTemperatureModel",
    "HerschelBulkley",
    "MuIViscosity",
    "StokesFlow2D",
]
