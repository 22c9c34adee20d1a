"""granular: continuum simulation of dense granular flows.

Importing the package initialises MPI (through mpi4py) and then PETSc on
``MPI.COMM_WORLD``; PETSc is finalised at exit. The same script runs under
``python`` and ``mpirun -n N python``.
"""

from granular import _mpi_start

_chosen = _mpi_start.choose_singleton_layer()  # before mpi4py starts MPI

from granular import _runtime  # noqa: E402

_runtime.initialize()
if _chosen:  # MPI has started: the processes this one launches choose their own
    _mpi_start.forget_singleton_layer()
del _chosen

from granular import dem, materials, rheology  # noqa: E402
from granular.errors import (  # noqa: E402
    ClosureLimitError,
    CorruptFileError,
    GranularError,
    NegativeSlipError,
    PETScError,
    SolverError,
    SUNDIALSError,
)
from granular.info import info  # noqa: E402
from granular.options import clear_options, get_option, set_options  # noqa: E402
from granular.result import Result, load  # noqa: E402
from granular.scenes import (
    FlatBottomSilo,
    InclinedChute,
    MovingBed,
    ShearCellProfile,
    Silo,
    SiloDischarge,
    VerticalChute,
    VerticalChute2D,
)  # noqa: E402
from granular import flow2d  # noqa: E402
from granular.advisor import advise  # noqa: E402
from granular import scaleup  # noqa: E402
from granular import analysis  # noqa: E402

# From the native module directly: info() also imports h5py for its version.
__version__ = _runtime._cpp.core.build_info()["version"]

# Subpackages imported on first use (PEP 562), so that `import granular`
# stays cheap: granular.io (scene and sweep files, XDMF) and granular.study
# (sweeps, which load h5py; stability maps and work-precision studies, which
# load scipy and matplotlib when they run).
_LAZY_SUBMODULES = ("io", "study")


def __getattr__(name):
    if name in _LAZY_SUBMODULES:
        import importlib

        return importlib.import_module(f"granular.{name}")  # also sets granular.<name>
    raise AttributeError(f"module 'granular' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY_SUBMODULES))


# "io" is left out of __all__: `from granular import *` would shadow the standard library's io.
__all__ = [
    "VerticalChute",
    "InclinedChute",
    "ShearCellProfile",
    "MovingBed",
    "Silo",
    "FlatBottomSilo",
    "SiloDischarge",
    "VerticalChute2D",
    "flow2d",
    "advise",
    "rheology",
    "dem",
    "materials",
    "study",
    "scaleup",
    "analysis",
    "info",
    "Result",
    "load",
    "set_options",
    "get_option",
    "clear_options",
    "GranularError",
    "PETScError",
    "SUNDIALSError",
    "SolverError",
    "ClosureLimitError",
    "NegativeSlipError",
    "CorruptFileError",
    "__version__",
]
