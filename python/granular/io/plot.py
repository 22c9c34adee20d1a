"""A quick figure of a 1D Result: its main profiles against its coordinate."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional, Union

#: Fields drawn when present, in this order (at most four panels).
PREFERRED = ("u", "mu_star", "I", "theta", "tau", "sigma_zx", "p", "sigma_zz", "phi", "shear_rate")
LABELS = {"u": "u [m/s]", "mu_star": "mu* = tau/p", "I": "I", "theta": "theta [m^2/s^2]", "tau": "tau [Pa]",
          "sigma_zx": "sigma_zx [Pa]", "p": "p [Pa]", "sigma_zz": "sigma_zz [Pa]", "phi": "phi",
          "shear_rate": "shear rate [1/s]"}


def _draw(result: Any, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")  # no display needed (batch runs, mpirun)
    import matplotlib.pyplot as plt

    coord, x = next(iter(result.grid.items()), ("index", None))
    names = [n for n in PREFERRED if n in result.fields][:4] or list(result.fields)[:4]
    fig, axes = plt.subplots(1, max(len(names), 1), figsize=(3.2 * max(len(names), 1), 3.4), squeeze=False)
    for ax, name in zip(axes[0], names):
        y = result.fields[name]
        ax.plot(x if x is not None and len(x) == len(y) else range(len(y)), y)
        ax.set_xlabel(f"{coord} [m]" if x is not None else "index")
        ax.set_ylabel(LABELS.get(name, name))
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_result(result: Any, path: Union[str, Path], title: str = "", comm: Optional[Any] = None) -> Path:
    """Draw the profiles of ``result`` to a PNG at ``path``. Collective over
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


__all__ = ["plot_result"]
