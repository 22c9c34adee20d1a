"""Figures: the profiles of a 1D Result, the speed map of a 2D one, and an atomic save."""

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


def speed_map(
    ax: Any,
    vertices: Any,
    speed: Any,
    *,
    floor: float = 1e-4,
    mirror: bool = True,
    label: str = "speed [m/s]",
    cmap: str = "viridis",
) -> Any:
    """Draw a 2D (axisymmetric: ``mirror`` about r = 0) speed field on a
    logarithmic colour scale, with a labelled colour bar beside ``ax``, axes
    in metres and equal aspect; returns the QuadMesh. The speed of a
    discharging silo spans decades, from the core over the outlet to the
    nearly stagnant zones: the scale runs to the largest speed from the
    smallest, but from no lower than ``floor`` (in (0, 1)) times the
    largest; slower cells take the lowest colour (an arrow on the bar).
    ``vertices``: the cell corners, shape (ny + 1, nx + 1, 2) (x or r, z);
    ``speed``: the cell values, shape (ny, nx)."""
    import numpy as np
    from matplotlib.colors import LogNorm

    if not 0.0 < floor < 1.0:
        raise ValueError(f"floor = {floor!r} is outside its valid range (0, 1)")
    V = np.asarray(vertices, dtype=float)
    f = np.abs(np.asarray(speed, dtype=float))
    if V.ndim != 3 or V.shape[2] != 2 or f.shape != (V.shape[0] - 1, V.shape[1] - 1):
        raise ValueError(
            f"vertices of shape {V.shape} and speed of shape {f.shape}: need (ny + 1, nx + 1, 2), (ny, nx)"
        )
    top = float(np.nanmax(f)) if np.isfinite(f).any() else 0.0
    if not top > 0.0:
        raise ValueError("speed: no positive value to draw on a log scale")
    # From the slowest cell, or floor * top if that is slower still: no
    # empty decades at the foot of the colour bar.
    low = max(floor * top, float(np.nanmin(np.where(f > 0.0, f, np.inf))))
    norm = LogNorm(vmin=min(low, 0.5 * top), vmax=top, clip=True)
    shown = np.maximum(f, norm.vmin)
    mesh = ax.pcolormesh(V[..., 0], V[..., 1], shown, shading="flat", cmap=cmap, norm=norm)
    if mirror:
        ax.pcolormesh(-V[..., 0], V[..., 1], shown, shading="flat", cmap=cmap, norm=norm)
    clipped = bool(np.nanmin(f) < norm.vmin)  # an arrow at the foot: slower cells below the scale
    ax.figure.colorbar(mesh, ax=ax, label=f"{label}, log scale", extend="min" if clipped else "neither")
    ax.set_aspect("equal")
    ax.set_xlabel("r [m]" if mirror else "x [m]")
    ax.set_ylabel("z [m]")
    return mesh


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


__all__ = ["plot_result", "result_figure", "save_figure", "speed_map"]
