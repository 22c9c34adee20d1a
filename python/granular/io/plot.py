"""A quick figure of a 1D Result: its main profiles against its coordinate."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional, Union

if TYPE_CHECKING:  # matplotlib loads when a figure is drawn, not at import
    from matplotlib.figure import Figure

#: Fields drawn when present, in this order (at most four panels).
PREFERRED = ("u", "mu_star", "I", "theta", "tau", "sigma_zx", "p", "sigma_zz", "phi", "shear_rate")
LABELS = {
    "u": "u [m/s]",
    "mu_star": "mu* = tau/p",
    "I": "I",
    "theta": "theta [m^2/s^2]",
    "tau": "tau [Pa]",
    "sigma_zx": "sigma_zx [Pa]",
    "p": "p [Pa]",
    "sigma_zz": "sigma_zz [Pa]",
    "phi": "phi",
    "shear_rate": "shear rate [1/s]",
}


def result_figure(result: Any, title: str = "") -> "Figure":
    """The profiles of a 1D ``result`` (at most four of PREFERRED, else its
    first four fields) against its first grid coordinate, as a matplotlib
    Figure: shown by a notebook as the cell's value, saved with
    ``fig.savefig(path)``. Made without pyplot, so it neither switches the
    session's backend nor stays open in pyplot's figure list."""
    from matplotlib.figure import Figure

    coord, x = next(iter(result.grid.items()), ("index", None))
    names = [n for n in PREFERRED if n in result.fields][:4] or list(result.fields)[:4]
    fig = Figure(figsize=(3.2 * max(len(names), 1), 3.4))
    axes = fig.subplots(1, max(len(names), 1), squeeze=False)
    for ax, name in zip(axes[0], names):
        y = result.fields[name]
        ax.plot(x if x is not None and len(x) == len(y) else range(len(y)), y)
        ax.set_xlabel(f"{coord} [m]" if x is not None else "index")
        ax.set_ylabel(LABELS.get(name, name))
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def _draw(result: Any, path: Path, title: str) -> None:
    # A Figure saved by its own canvas: PNG through Agg whatever the
    # session's backend, with or without a display.
    fig = result_figure(result, title)
    save_figure(fig, path, dpi=120)


def save_figure(fig: Any, path: Union[str, Path], **options: Any) -> Path:
    """``fig.savefig`` to ``path`` all at once (granular.result.atomic_output:
    a new temporary file beside it, renamed when complete; a symbolic link
    at ``path`` is replaced, not written through). The format follows the
    suffix (PNG without one); ``options`` go to savefig."""
    from granular.result import atomic_output

    path = Path(path)
    options.setdefault("format", path.suffix[1:].lower() or "png")
    with atomic_output(path) as out:
        fig.savefig(out.file, **options)
    return path


def plot_result(result: Any, path: Union[str, Path], title: str = "", comm: Optional[Any] = None) -> Path:
    """Draw the profiles of ``result`` (:func:`result_figure`) to a PNG at
    ``path``; returns the path. Collective over
    ``comm`` (default MPI.COMM_WORLD): rank 0 draws, and if it fails every
    rank raises, so that no rank is left waiting."""
    path = Path(path)
    if comm is None:
        from mpi4py import MPI

        comm = MPI.COMM_WORLD
    failure = None
    if comm.Get_rank() == 0:
        try:
            _draw(result, path, title)
        except Exception as err:
            failure = err
    message = comm.bcast(None if failure is None else f"{type(failure).__name__}: {failure}", root=0)
    if failure is not None:
        raise failure
    if message is not None:
        raise RuntimeError(f"rank 0 failed to draw {path}: {message}")
    return path


__all__ = ["plot_result", "result_figure", "save_figure"]
