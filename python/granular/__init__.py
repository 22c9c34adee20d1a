"""granular: continuum simulation of dense granular flows.

Importing the package initialises MPI (through mpi4py) and then PETSc on
``MPI.COMM_WORLD``; PETSc is finalised at exit. The same script runs under
``python`` and ``mpirun -n N python``.
"""

from granular import _runtime

_runtime.initialize()

from granular import dem, materials, rheology  # noqa: E402
from granular.errors import GranularError, PETScError, SolverError, SUNDIALSError  # noqa: E402
from granular.info import info  # noqa: E402
from granular.options import clear_options, get_option, set_options  # noqa: E402
from granular.result import Result, load  # noqa: E402
from granular.scenes import FlatBottomSilo, InclinedChute, MovingBed, ShearCellProfile, Silo, VerticalChute, VerticalChute2D  # noqa: E402
from granular import flow2d  # noqa: E402
from granular import study  # noqa: E402
from granular.advisor import advise  # noqa: E402
from granular import scaleup  # noqa: E402
from granular import analysis  # noqa: E402

__version__ = info()["version"]

__all__ = [
    "VerticalChute", "InclinedChute", "ShearCellProfile", "MovingBed", "Silo", "FlatBottomSilo", "VerticalChute2D", "flow2d", "advise", "rheology", "dem", "materials", "study", "scaleup", "analysis", "info", "Result", "load", "set_options", "get_option", "clear_options",
    "GranularError", "PETScError", "SUNDIALSError", "SolverError", "__version__",
]
