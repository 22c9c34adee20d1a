"""Process-wide set-up: MPI through mpi4py, then PETSc on top of it.

mpi4py initialises MPI when imported; PETSc is then initialised once on
``MPI.COMM_WORLD`` (handed over as a Fortran handle) with the command-line
arguments, so that PETSc options on the command line take effect, and
finalised at exit, before mpi4py finalises MPI (atexit runs in reverse order
of registration).

On more than one rank, an uncaught exception aborts the whole job
(``MPI_Abort``, as ``python -m mpi4py`` does) once its traceback is printed:
otherwise the other ranks would wait forever in their next collective call.
"""

from __future__ import annotations

import atexit
import os
import sys

from mpi4py import MPI

from granular import _cpp


def _petsc_args() -> list[str]:
    # GRANULAR_PETSC_ARGV=0 keeps the command line away from PETSc (for
    # programs whose own flags PETSc would misread); PETSC_OPTIONS still works.
    if os.environ.get("GRANULAR_PETSC_ARGV", "1") == "0":
        return ["granular"]
    argv = list(getattr(sys, "argv", []) or [])
    return [sys.executable or "python"] + argv[1:]


def _abort_on_uncaught_exception(exc_type, exc, tb, _previous=None) -> None:
    """sys.excepthook on more than one rank: print the traceback (through the
    hook that was in place), then abort every rank of the job."""
    world = MPI.COMM_WORLD
    try:
        (_previous or sys.__excepthook__)(exc_type, exc, tb)
        print(f"granular: uncaught {exc_type.__name__} on rank {world.Get_rank()} of {world.Get_size()}: "
              "aborting the MPI job (MPI_Abort)", file=sys.stderr, flush=True)
    finally:
        world.Abort(130 if issubclass(exc_type, KeyboardInterrupt) else 1)


def install_excepthook() -> bool:
    """On more than one rank of COMM_WORLD, make an uncaught exception abort
    the job (see the module's docstring); on one rank, and in interactive
    sessions (where an exception at the prompt is not fatal), leave
    sys.excepthook as it is. Returns whether the hook is installed; doing it
    again does nothing."""
    if MPI.COMM_WORLD.Get_size() == 1 or hasattr(sys, "ps1") or sys.flags.interactive:
        return False
    current = sys.excepthook
    if getattr(current, "_granular_abort", False):
        return True

    def hook(exc_type, exc, tb):
        _abort_on_uncaught_exception(exc_type, exc, tb, current)

    hook._granular_abort = True  # type: ignore[attr-defined]
    sys.excepthook = hook
    return True


def initialize() -> None:
    install_excepthook()
    if _cpp.core.is_initialized():
        return
    _cpp.core.initialize(MPI.COMM_WORLD.py2f(), _petsc_args())
    atexit.register(_cpp.core.finalize)


def comm_world() -> MPI.Comm:
    return MPI.COMM_WORLD
