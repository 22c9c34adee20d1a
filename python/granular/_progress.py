"""Progress bars of the long runs: sweeps, continuations, grid sequences,
transients and threshold searches.

One convention everywhere: a tqdm bar with a total, written to standard
error, drawn by rank 0 of the run's communicator alone (every rank runs the
same loop under mpirun and updates its own, silent bar), and only when
standard error is a terminal, so that logs, pipes and test runs stay clean.
A ``progress=False`` argument turns it off. tqdm loads on first use, not at
``import granular``.
"""

from __future__ import annotations

import os
import sys
from typing import TYPE_CHECKING, Any, Optional

if TYPE_CHECKING:
    from tqdm import tqdm


def _rank(comm: Any) -> int:
    if comm is None:
        from mpi4py import MPI

        comm = MPI.COMM_WORLD
    rank = getattr(comm, "rank", None)
    return int(comm.Get_rank() if rank is None else rank)


def _terminal(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no stream, or a closed one
        return False


def shown(enabled: bool = True, comm: Any = None) -> bool:
    """Whether a bar is drawn here: ``enabled``, on rank 0 of ``comm``
    (default MPI.COMM_WORLD), with standard error a terminal."""
    return bool(enabled) and _rank(comm) == 0 and _terminal(sys.stderr)


def progress_bar(
    total: Optional[float], desc: str, unit: str = "step", enabled: bool = True, comm: Any = None, **options: Any
) -> "tqdm":
    """A tqdm bar over ``total`` units on standard error, disabled unless
    :func:`shown` (a disabled bar takes the same calls and draws nothing).
    ``options`` go to tqdm (e.g. ``initial``, ``leave``)."""
    from tqdm import tqdm

    draw = shown(enabled, comm)
    if draw and "ncols" not in options:
        # A terminal that reports no size (a bare pseudo-terminal) would get
        # an empty or a hidden bar: 80 x 24 there, the terminal's own
        # (followed as it is resized) elsewhere.
        try:
            size = os.get_terminal_size(sys.stderr.fileno())
        except (AttributeError, OSError, ValueError):
            size = os.terminal_size((0, 0))
        if size.columns > 0 and size.lines > 0:
            options["dynamic_ncols"] = True
        else:
            options.update(ncols=size.columns if size.columns > 0 else 80, nrows=size.lines if size.lines > 0 else 24)
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, disable=not draw, **options)


def extend(bar: "tqdm", more: float) -> None:
    """Raise the total of ``bar`` by ``more`` units (work found on the way,
    e.g. a ramp repeated on a finer grid)."""
    if bar.total is not None:
        bar.total += more
        bar.refresh()


__all__ = ["progress_bar", "shown", "extend"]
