"""Results of a granular computation and their HDF5 file.

A :class:`Result` holds the computed fields, the grid they live on, scalar
diagnostics, iteration histories and the provenance (``meta``) needed to
reproduce the run. :meth:`Result.save` writes one HDF5 file::

    /                  attrs: format="granular.result", format_version=1,
                              checksum="sha256:<hex>" (of the contents: :func:`checksum`)
    /meta              attrs: one JSON string per provenance entry
    /grid/<name>       coordinates
    /fields/<name>     computed fields
    /diagnostics       scalars as attrs, arrays as datasets
    /history/<name>    1-D histories (e.g. residuals)

Arrays are stored chunked with Fletcher-32 checksums (scalars plainly), and
:func:`load` reads the file back within bounds set by its size, checking
both checksums: a damaged file raises :class:`granular.errors.CorruptFileError`.
Every dataset whose unit is known from its name (the table :data:`UNITS`,
:func:`unit_of`) carries it as the string attribute ``units`` (``"m/s"``,
``"Pa"``, ``"1"`` for dimensionless, ...).

:meth:`Result.to_xarray` and :meth:`Result.to_dataframe` give the fields
with their coordinates as an ``xarray.Dataset`` (xarray is optional) or a
``pandas.DataFrame``, for 1D profiles and 2D fields alike.
"""

from __future__ import annotations

import builtins
import contextlib
import importlib
import json
import os
import re
import signal
import stat
import tempfile
import threading
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, BinaryIO, Callable, Dict, Iterator, List, Mapping, NamedTuple, Optional, Tuple, Union

import numpy as np

from granular.errors import CorruptFileError

# h5py loads on first save or load (inside the functions), not at `import granular`.

FORMAT = "granular.result"
FORMAT_VERSION = 1

# Provenance entries and their defaults; "version" and "created" are filled
# in when the Result is made.
_META_DEFAULTS: Dict[str, Any] = {
    "scene": {},
    "parameters": {},
    "model_level": None,
    "regularization": None,
    "solver_options": {},
    "solver_statistics": {},
    "model_selection": None,
}
_META_KEYS = ("version", "created") + tuple(_META_DEFAULTS)
_ARRAY_KINDS = "biuf"  # bool, signed/unsigned int, float: what HDF5 stores plainly
_SCALAR_TYPES = (bool, int, float, str, np.bool_, np.integer, np.floating, np.str_)

PathLike = Union[str, "os.PathLike[str]"]

#: Units (SI) of the arrays of results, by name: the one table behind the
#: ``units`` attribute of the HDF5 datasets, of xarray variables and of the
#: XDMF arrays. "1" is dimensionless. Names not here, and not of the forms
#: :func:`unit_of` reduces to these, have no known unit (volume, for one, is
#: m^2 for planar and m^3/rad for axisymmetric 2D grids).
UNITS: Dict[str, str] = {
    # positions
    "x": "m",
    "y": "m",
    "z": "m",
    "r": "m",
    "vertices": "m",
    "distance": "m",
    # velocities
    "u": "m/s",
    "v": "m/s",
    "speed": "m/s",
    "velocity": "m/s",
    # stresses
    "p": "Pa",
    "pressure": "Pa",
    "tau": "Pa",
    "sigma_zx": "Pa",
    "sigma_zz": "Pa",
    "sidewall_shear": "Pa",
    "closure_pressure_at_unit_shear_rate": "Pa",
    # rates, viscosities, granular temperatures, times
    "shear_rate": "1/s",
    "viscosity": "Pa s",
    "theta": "m^2/s^2",
    "T": "m^2/s^2",
    "times": "s",
    # dimensionless
    "phi": "1",
    "porosity": "1",
    "I": "1",
    "I_dilatancy": "1",
    "mu": "1",
    "mu_star": "1",
    "mu_linear": "1",
    "mu_partially_regularized": "1",
    "inertial_number_of_shear_rate": "1",
}
#: Where a profile was taken (``wall_theta``, ``bottom_r``, ``reference_velocity``,
#: ``onset_times``): the unit is that of the rest of the name.
_UNIT_PREFIXES = ("wall_", "bottom_", "reference_", "onset_")
#: Kinds of quantity named by their last word(s) (``slip_velocity``, ``wall_normal_stress``).
_UNIT_SUFFIXES = (("_velocity", "m/s"), ("_stress", "Pa"), ("_viscosity", "Pa s"), ("_theta", "m^2/s^2"))


def unit_of(name: str) -> Optional[str]:
    """The unit of the result array ``name`` (see :data:`UNITS`), or None if
    it is not known. ``<name>_centres`` has the unit of ``<name>``;
    ``viscosity_<variant>`` is a viscosity."""
    if name in UNITS:
        return UNITS[name]
    for prefix in _UNIT_PREFIXES:
        if name.startswith(prefix) and name[len(prefix) :] in UNITS:
            return UNITS[name[len(prefix) :]]
    if name.endswith("_centres") and name[: -len("_centres")] in UNITS:
        return UNITS[name[: -len("_centres")]]
    if name.startswith("viscosity_"):
        return "Pa s"
    for suffix, unit in _UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    return None


def replace_durably(tmp: Path, path: Path) -> None:
    """Rename the finished file ``tmp`` over ``path``, fsync'ed first, so that
    after a crash the final name never points at a file whose contents were
    not yet on disk."""
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, path)


#: Temporary files of writes in progress are named ``<target's name>.tmp-<8
#: random characters>`` (tempfile.mkstemp, created exclusively) beside the
#: target; earlier granular versions used ``<name>.tmp-<pid>``.
TEMPORARY_MARK = ".tmp-"


def _temporaries(name: str) -> "re.Pattern[str]":
    """The names of the temporary files of writes to the file ``name``."""
    return re.compile(re.escape(name + TEMPORARY_MARK) + r"(?:[a-z0-9_]{8}|[0-9]+)\Z")


def _new_file_mode(path: Path) -> int:
    """Permissions of a file written over ``path``: those of the regular file
    there, else what open() would give a new file (0o666 less the umask)."""
    try:
        st = os.lstat(path)
        if stat.S_ISREG(st.st_mode):
            return stat.S_IMODE(st.st_mode)
    except OSError:
        pass
    umask = None
    try:  # Linux reports the umask without changing it
        with open("/proc/self/status", encoding="ascii", errors="replace") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    umask = int(line.split()[1], 8)
                    break
    except (OSError, ValueError, IndexError):
        pass
    if umask is None:
        umask = os.umask(0o022)
        os.umask(umask)
    return 0o666 & ~umask


def _lock(fd: int, blocking: bool = False) -> bool:
    """An exclusive flock on ``fd``; False if another open file holds one
    (or the file system has no locks)."""
    import fcntl

    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
        return True
    except OSError:
        return False


def remove_stale_temporaries(path: Path, older_than_ns: int) -> List[Path]:
    """Remove the temporary files that writes to ``path`` killed before they
    finished left beside it; the files removed. Conservative: only regular
    files (not links) of this user named by :data:`TEMPORARY_MARK` for this
    very target, last modified before ``older_than_ns`` (time.time_ns()) and
    not locked by a write in progress (every write holds a lock on its
    temporary file until it is renamed; a pid-named file of an earlier
    version is left while that process lives). Errors are ignored."""
    pattern, removed = _temporaries(path.name), []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    for entry in entries:
        if not pattern.match(entry.name):
            continue
        try:
            st = entry.stat(follow_symlinks=False)
            if not stat.S_ISREG(st.st_mode) or st.st_uid != os.geteuid() or st.st_mtime_ns >= older_than_ns:
                continue
            suffix = entry.name[len(path.name) + len(TEMPORARY_MARK) :]
            if suffix.isdigit() and _process_alive(int(suffix)):
                continue
            fd = os.open(entry.path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
        except OSError:
            continue
        try:
            opened = os.fstat(fd)
            if (opened.st_ino, opened.st_dev) != (st.st_ino, st.st_dev) or not _lock(fd):
                continue
            now = os.stat(entry.path, follow_symlinks=False)
            if (now.st_ino, now.st_dev) == (st.st_ino, st.st_dev):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:
            pass
        finally:
            os.close(fd)
    return removed


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return pid > 0
    return True


class _Interrupts:
    """SIGINT recorded, not raised, while a file is written: a
    KeyboardInterrupt raised inside h5py (or matplotlib) could be swallowed
    or turned into another error there. Installed in the main thread only,
    and only over Python's default handler; :meth:`check` raises the
    KeyboardInterrupt from granular's own code."""

    def __init__(self) -> None:
        self.received, self._previous = False, None

    def __enter__(self) -> "_Interrupts":
        if threading.current_thread() is threading.main_thread():
            try:
                if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
                    self._previous = signal.signal(signal.SIGINT, self._record)
            except (ValueError, OSError):  # no signals here (an embedded interpreter)
                self._previous = None
        return self

    def _record(self, signum: int, frame: Any) -> None:
        self.received = True

    def check(self) -> None:
        if self.received:
            raise KeyboardInterrupt

    def __exit__(self, *exc: Any) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None


class AtomicOutput(NamedTuple):
    """The temporary file of :func:`atomic_output`: ``file`` (binary, read
    and write), its ``name`` and ``check_interrupt()`` (raises the
    KeyboardInterrupt of a Ctrl-C received so far)."""

    file: BinaryIO
    name: Path
    check_interrupt: Callable[[], None]


@contextlib.contextmanager
def atomic_output(path: PathLike) -> Iterator[AtomicOutput]:
    """Write the file ``path`` all at once: the body writes to a new
    temporary file beside it (tempfile.mkstemp: created exclusively, so that
    nothing planted under a predictable name, a symbolic link say, is
    written through), which is then fsync'ed and renamed over ``path`` (the
    rename replaces a link at ``path`` itself, never its target). ``path``
    holds the previous file or the complete new one; if the body fails, the
    temporary file is removed and ``path`` is left as it was. Ctrl-C during
    the write is held back until the temporary file is removed, then raised
    as KeyboardInterrupt (main thread). Temporary files that killed writes
    to ``path`` left behind are removed (:func:`remove_stale_temporaries`).
    The new file keeps the permissions of the one it replaces."""
    import time

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    started = time.time_ns()
    with _Interrupts() as interrupts:
        fd, name = tempfile.mkstemp(prefix=path.name + TEMPORARY_MARK, dir=path.parent)
        tmp = Path(name)
        try:
            with os.fdopen(fd, "w+b") as fh:
                _lock(fh.fileno())  # held until the rename: not stale
                os.fchmod(fh.fileno(), _new_file_mode(path))
                yield AtomicOutput(fh, tmp, interrupts.check)
                fh.flush()
                os.fsync(fh.fileno())
                interrupts.check()
                os.replace(tmp, path)
        except BaseException as err:
            with contextlib.suppress(OSError):
                tmp.unlink()
            if interrupts.received and not isinstance(err, KeyboardInterrupt):
                raise KeyboardInterrupt from err
            raise
    _sync_directory(path.parent)
    remove_stale_temporaries(path, started)


def _sync_directory(folder: Path) -> None:
    """fsync a folder (its entries: a rename into it), where the system allows it."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _check_name(name: Any, what: str) -> str:
    # "/" would silently create nested HDF5 groups; "." and ".." name groups.
    if not isinstance(name, str) or not name or "/" in name or name in (".", ".."):
        raise ValueError(f"{what} name {name!r} is invalid: names must be non-empty strings without '/'")
    return name


def _non_finite(arr: np.ndarray, what: str, name: str, allow_nan: bool) -> None:
    """Raise if the float array holds +-inf (or NaN, unless ``allow_nan``),
    naming it, what it holds and where."""
    if arr.dtype.kind != "f" or arr.size == 0:
        return
    bad = np.isinf(arr) if allow_nan else ~np.isfinite(arr)
    if not bad.any():
        return
    found = [
        label
        for label, test in (("NaN", np.isnan), ("+inf", np.isposinf), ("-inf", np.isneginf))
        if not (allow_nan and label == "NaN") and test(arr).any()
    ]
    first = tuple(int(k) for k in np.unravel_index(int(np.flatnonzero(bad)[0]), arr.shape))
    rule = (
        "diagnostic arrays must not be infinite (NaN may mark an undefined entry)"
        if allow_nan
        else "its values must be finite"
    )
    raise ValueError(
        f"{what} {name!r} contains {' and '.join(found)} ({int(bad.sum())} of {arr.size} values, "
        f"the first at index {first}); {rule}"
    )


def _array(value: Any, what: str, name: str, finite: Optional[str]) -> np.ndarray:
    """``finite``: "all" (no NaN, no +-inf), "no_inf" (NaN allowed) or None."""
    arr = np.asarray(value)
    if arr.dtype.kind not in _ARRAY_KINDS:
        raise ValueError(f"{what} {name!r} has dtype {arr.dtype}; expected a float, int or bool array")
    if finite is not None:
        _non_finite(arr, what, name, allow_nan=finite == "no_inf")
    return arr


def _arrays(
    values: Optional[Mapping[str, Any]], what: str, finite: Optional[str], one_d: bool = False
) -> Dict[str, np.ndarray]:
    out = {}
    for name, value in (values or {}).items():
        arr = _array(value, what, _check_name(name, what), finite)
        if one_d and arr.ndim != 1:
            raise ValueError(f"{what} {name!r} must be 1-D, got shape {arr.shape}")
        out[name] = arr
    return out


def _diagnostics(values: Optional[Mapping[str, Any]]) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for name, value in (values or {}).items():
        _check_name(name, "diagnostic")
        if isinstance(value, _SCALAR_TYPES):
            # Plain Python values compare and print as users expect. A scalar
            # may be +-inf or NaN: a limit (the slip length of a plug that
            # slides without shearing, a decay length without decay) or
            # "undefined" is the right answer there, not an overflow.
            out[name] = value.item() if isinstance(value, np.generic) else value
        elif isinstance(value, (np.ndarray, list, tuple)):
            out[name] = _array(value, "diagnostic", name, finite="no_inf")
        else:
            raise ValueError(
                f"diagnostic {name!r} has type {type(value).__name__}; expected float, int, str, bool or a NumPy array"
            )
    return out


def _meta(values: Optional[Mapping[str, Any]]) -> Dict[str, Any]:
    values = dict(values or {})
    unknown = sorted(set(values) - set(_META_KEYS))
    if unknown:
        raise ValueError(f"unknown meta entries {unknown}; known: {list(_META_KEYS)}")
    if "version" not in values:
        import granular  # here, not at module level: granular imports this module

        values["version"] = granular.__version__
    values.setdefault("created", datetime.now(timezone.utc).isoformat(timespec="seconds"))
    out = {key: values.get(key, _META_DEFAULTS.get(key)) for key in _META_KEYS}
    try:
        # Round trip through JSON so that the Result equals its loaded copy
        # (tuples become lists) and holds no references to caller objects;
        # one pass over the whole dict (sweeps make many Results).
        return json.loads(json.dumps(out, allow_nan=False))
    except (TypeError, ValueError):
        for key, value in out.items():  # name the offending entry
            try:
                json.dumps(value, allow_nan=False)
            except (TypeError, ValueError) as err:
                raise ValueError(f"meta entry {key!r} is not JSON-serialisable: {err}") from None
        raise


#: Dimensions of the cells and of the vertices of a structured 2D grid in
#: Result.to_xarray / to_dataframe.
CELL_DIMS = ("j", "i")
NODE_DIMS = ("j_node", "i_node")


class _Variable(NamedTuple):
    label: str
    array: np.ndarray
    dims: Tuple[str, ...]
    lead: int  # how many of dims are grid dimensions
    coord: bool  # a grid array (coordinate) or a field (data variable)
    unit: Optional[str]


def _optional(package: str, what: str) -> Any:
    """Import an optional package, or say which one is missing and how to get it."""
    try:
        return importlib.import_module(package)
    except ImportError as err:
        raise ImportError(
            f"{what} needs the package {package!r}, which is not installed (pip install {package})"
        ) from err


class Result:
    """Fields, grid, diagnostics, histories and provenance of one computation.

    ``result["u"]`` looks a name up in ``fields``, then in ``grid``. Float
    fields and grid arrays must be finite (no NaN, no +-inf); diagnostic
    arrays must not hold +-inf (NaN may mark an undefined entry); scalar
    diagnostics may be +-inf or NaN (a limit such as the slip length of a
    plug that slides without shearing, or an undefined value); histories
    are not checked (a diverging iteration may end in inf or NaN).
    """

    def __init__(
        self,
        fields: Mapping[str, Any],
        grid: Optional[Mapping[str, Any]] = None,
        diagnostics: Optional[Mapping[str, Any]] = None,
        history: Optional[Mapping[str, Any]] = None,
        meta: Optional[Mapping[str, Any]] = None,
    ) -> None:
        self.fields: Dict[str, np.ndarray] = _arrays(fields, "field", finite="all")
        self.grid: Dict[str, np.ndarray] = _arrays(grid, "grid array", finite="all")
        self.diagnostics: Dict[str, Any] = _diagnostics(diagnostics)
        self.history: Dict[str, np.ndarray] = _arrays(history, "history", finite=None, one_d=True)
        self.meta: Dict[str, Any] = _meta(meta)

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.fields:
            return self.fields[name]
        if name in self.grid:
            return self.grid[name]
        raise KeyError(f"{name!r} is neither a field nor a grid array; available: {self.keys()}")

    def __contains__(self, name: object) -> bool:
        return name in self.fields or name in self.grid

    def keys(self) -> List[str]:
        """Names of the fields, then of the grid arrays not shadowed by a field."""
        return list(self.fields) + [n for n in self.grid if n not in self.fields]

    def __repr__(self) -> str:
        def shapes(d: Mapping[str, np.ndarray]) -> str:
            return "{" + ", ".join(f"{n}: {a.shape} {a.dtype}" for n, a in d.items()) + "}"

        return (
            f"Result(fields={shapes(self.fields)}, grid={shapes(self.grid)}, "
            f"diagnostics={list(self.diagnostics)}, history={shapes(self.history)}, "
            f"model_level={self.meta['model_level']!r}, version={self.meta['version']!r}, "
            f"created={self.meta['created']!r})"
        )

    def to_dict(self) -> Dict[str, Dict[str, Any]]:
        """The five parts as a dict of (shallow-copied) dicts."""
        return {
            "fields": dict(self.fields),
            "grid": dict(self.grid),
            "diagnostics": dict(self.diagnostics),
            "history": dict(self.history),
            "meta": dict(self.meta),
        }

    # -- tables: xarray and pandas ------------------------------------------------------------
    def _cells(self) -> Optional[Tuple[int, int]]:
        """(ny, nx) of the structured 2D grid of granular.flow2d (grid["vertices"]
        of shape (ny + 1, nx + 1, 2)), or None."""
        v = self.grid.get("vertices")
        if v is not None and v.ndim == 3 and v.shape[2] == 2 and v.shape[0] >= 2 and v.shape[1] >= 2:
            return v.shape[0] - 1, v.shape[1] - 1
        return None

    def _layout(self) -> List[_Variable]:
        """Every field and grid array with the dimensions it lies on (see
        :meth:`to_xarray`)."""
        cells = self._cells()
        labels = {n: (f"grid_{n}" if n in self.fields else n) for n in self.grid}
        # A 1-D grid array is the coordinate of a dimension (named after it) if
        # no other 1-D grid array has its length; arrays of a length several
        # share lie on a dimension "index" ("index_<n>" if more than one length is shared).
        lengths: Dict[int, List[str]] = {}
        for n, a in self.grid.items():
            if a.ndim == 1:
                lengths.setdefault(a.shape[0], []).append(n)
        shared = [k for k, names in lengths.items() if len(names) > 1]
        line_dims = {
            k: (labels[names[0]] if len(names) == 1 else ("index" if len(shared) == 1 else f"index_{k}"))
            for k, names in lengths.items()
        }

        def variable(label: str, name: str, arr: np.ndarray, coord: bool) -> _Variable:
            if cells and arr.shape[:2] == cells:
                lead: Tuple[str, ...] = CELL_DIMS
            elif cells and arr.shape[:2] == (cells[0] + 1, cells[1] + 1):
                lead = NODE_DIMS
            elif arr.ndim >= 1 and arr.shape[0] in line_dims:
                lead = (line_dims[arr.shape[0]],)
            else:
                lead = ()
            dims = lead + tuple(f"{label}_dim_{k}" for k in range(len(lead), arr.ndim))
            return _Variable(label, arr, dims, len(lead), coord, unit_of(name))

        out = []
        for n, a in self.grid.items():
            if cells and n == "vertices":
                for k, axis in enumerate("xy"):
                    label = f"{axis}_node"
                    if label not in self.fields and label not in self.grid:
                        out.append(_Variable(label, a[..., k], NODE_DIMS, 2, True, unit_of("vertices")))
                continue
            out.append(variable(labels[n], n, a, coord=True))
        if cells:
            # Cell centres, if the grid does not carry them (granular.flow2d's does: x, y).
            v = self.grid["vertices"]
            centres = 0.25 * (v[:-1, :-1] + v[1:, :-1] + v[:-1, 1:] + v[1:, 1:])
            for k, axis in enumerate("xy"):
                if axis not in self.grid and axis not in self.fields:
                    out.append(_Variable(axis, centres[..., k], CELL_DIMS, 2, True, unit_of("vertices")))
        out.extend(variable(n, n, a, coord=False) for n, a in self.fields.items())
        return out

    def _table_attrs(self) -> Dict[str, Any]:
        """Scalar diagnostics (booleans as 0/1, as netCDF stores them) and the
        provenance as JSON, for the attrs of a Dataset."""
        attrs: Dict[str, Any] = {
            n: (int(v) if isinstance(v, bool) else v)
            for n, v in self.diagnostics.items()
            if not isinstance(v, np.ndarray)
        }
        attrs["granular_meta"] = json.dumps(self.meta)
        return attrs

    def to_xarray(self) -> Any:
        """The fields and grid as an ``xarray.Dataset`` (needs the optional
        package xarray).

        Dimensions: for the structured 2D grid of granular.flow2d, ``j``, ``i``
        (cells, ny x nx; the row index j runs along the second coordinate) and
        ``j_node``, ``i_node`` (vertices); for 1D profiles, each 1-D grid array
        (``y``, ``z``, ...) is the coordinate of a dimension of its own name
        (1-D grid arrays of equal lengths share a dimension ``index``). Grid
        arrays become coordinates: ``x``, ``y`` (cell centres), ``x_node``,
        ``y_node`` (the vertices), ``volume``, ...; a grid array named like a
        field is called ``grid_<name>``. Fields become data variables; arrays
        that lie on none of these dimensions (the wall profiles of the silos,
        say) keep dimensions of their own, ``<name>_dim_0``, ... Every
        variable whose unit is known carries it as ``attrs["units"]``. The
        scalar diagnostics are the Dataset's attrs (booleans as 0/1), with
        the provenance as JSON in ``attrs["granular_meta"]``; histories and
        diagnostic arrays are left out.
        """
        xr = _optional("xarray", "Result.to_xarray()")
        coords, data_vars = {}, {}
        for v in self._layout():
            (coords if v.coord else data_vars)[v.label] = (v.dims, v.array, {"units": v.unit} if v.unit else {})
        return xr.Dataset(data_vars, coords=coords, attrs=self._table_attrs())

    def to_dataframe(self, on: Optional[str] = None) -> Any:
        """One table (``pandas.DataFrame``) of the arrays on one part of the grid.

        ``on``: ``"cells"`` (the default for 2D results: one row per cell,
        index (j, i), columns x, y, volume and the cell fields) or ``"nodes"``
        (one row per vertex, with x_node, y_node) for the structured 2D grid of
        granular.flow2d; for 1D profiles the name of a dimension of
        :meth:`to_xarray` (default: the only one), whose coordinate is then the
        index (``y`` for a vertical chute, ``z`` for an inclined one). An array
        with more components per row (a vector of shape (ny, nx, 3), say) gives
        the columns ``<name>_0``, ``<name>_1``, ...; arrays on other dimensions
        are left out (to_xarray keeps them). ``df.attrs["units"]`` maps the
        columns to their units, where known.
        """
        pd = _optional("pandas", "Result.to_dataframe()")
        variables = self._layout()
        cells = self._cells()
        choices: Dict[str, Tuple[str, ...]] = {"cells": CELL_DIMS, "nodes": NODE_DIMS} if cells else {}
        for v in variables:
            if v.lead == 1:
                choices.setdefault(v.dims[0], v.dims[:1])
        if not choices:
            raise ValueError(
                "the result has no grid dimension to tabulate on: no 1-D grid array and no "
                "grid['vertices'] of a structured 2D grid"
            )
        if on is None:
            if cells:
                on = "cells"
            elif len(choices) == 1:
                on = next(iter(choices))
            else:
                raise ValueError(
                    f"the result has several dimensions; choose one: to_dataframe(on=...) with on in {sorted(choices)}"
                )
        if on not in choices:
            raise ValueError(f"on = {on!r} is not a dimension of this result; choose one of {sorted(choices)}")
        lead = choices[on]
        picked = [v for v in variables if v.dims[: v.lead] == lead and v.lead == len(lead)]
        if len(lead) == 2:
            shape = cells if lead == CELL_DIMS else (cells[0] + 1, cells[1] + 1)
            index = pd.MultiIndex.from_product([range(shape[0]), range(shape[1])], names=list(lead))
        else:
            coord = next((v for v in picked if v.label == on), None)
            size = next(v.array.shape[0] for v in picked)
            index = pd.Index(coord.array, name=on) if coord is not None else pd.RangeIndex(size, name=on)
            picked = [v for v in picked if v is not coord]
        columns: Dict[str, np.ndarray] = {}
        units: Dict[str, str] = {}
        for v in picked:
            flat = v.array.reshape(len(index), -1)
            names = [v.label] if v.array.ndim == v.lead else [f"{v.label}_{k}" for k in range(flat.shape[1])]
            for k, name in enumerate(names):
                columns[name] = flat[:, k]
                if v.unit:
                    units[name] = v.unit
        df = pd.DataFrame(columns, index=index)
        df.attrs["units"] = units
        return df

    def save(self, path: PathLike, comm: Any = None) -> Path:
        """Write the result to one HDF5 file at ``path``; return it as a Path.

        The file is written to a new temporary file in the same directory
        (:func:`atomic_output`: created exclusively, written through its
        descriptor, fsync'ed) and renamed, so ``path`` holds either the
        previous file or the complete new one; a symbolic link at ``path`` is
        replaced, its target left alone. Ctrl-C during the write removes the
        temporary file, then raises KeyboardInterrupt; temporary files of
        earlier saves of ``path`` that were killed are removed. Collective
        over ``comm`` (default ``MPI.COMM_WORLD``): rank 0 writes, assuming
        every rank holds the same data; all ranks return once the file exists,
        and if rank 0 fails, every rank raises.
        """
        path = Path(path)
        on_rank_zero(lambda: self._write(path), path, comm)
        return path

    def _write(self, path: Path, extra: Optional[Callable[[Any], None]] = None) -> None:
        """Write the file (rank 0). ``extra(f)``, if given, adds more to the
        open h5py.File before it is closed and renamed (the XDMF view of
        granular.io.xdmf)."""
        import h5py

        # Through the descriptor of the temporary file (h5py's file-object
        # driver): HDF5 never opens a name that could have been replaced.
        with atomic_output(path) as out, h5py.File(out.file, "w", track_order=True) as f:
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            meta = f.create_group("meta", track_order=True)
            for key, value in self.meta.items():
                meta.attrs[key] = json.dumps(value)
            for group, arrays in (("grid", self.grid), ("fields", self.fields), ("history", self.history)):
                g = f.create_group(group, track_order=True)
                for name, arr in arrays.items():
                    out.check_interrupt()
                    write_dataset(g, name, arr)
            diag = f.create_group("diagnostics", track_order=True)
            for name, value in self.diagnostics.items():
                if isinstance(value, np.ndarray):
                    write_dataset(diag, name, value)
                else:
                    diag.attrs[name] = value
            if extra is not None:
                extra(f)
            f.attrs["checksum"] = checksum(self)
            f.flush()


def write_dataset(group: Any, name: str, arr: np.ndarray) -> Any:
    """Store ``arr`` as the dataset ``name`` of the h5py group, with its
    ``units``; arrays (not scalars, which HDF5 cannot chunk) are chunked with
    a Fletcher-32 checksum per chunk, so that altered data fail to read."""
    dataset = group.create_dataset(name, data=arr, fletcher32=np.ndim(arr) > 0)
    set_units(dataset, name)
    return dataset


def checksum(result: "Result") -> str:
    """SHA-256 of a canonical encoding of the Result's contents (every array's
    name, dtype, shape and bytes, every diagnostic, the provenance), as
    ``"sha256:<hex>"``: the root attribute ``checksum`` of its file, checked
    by :func:`load`. It covers what HDF5's checksums do not: attributes
    (provenance, scalar diagnostics) and the file's own structure."""
    import hashlib

    h = hashlib.sha256()

    def put(data: bytes) -> None:
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)

    def put_array(arr: np.ndarray) -> None:
        arr = np.ascontiguousarray(arr)
        put(arr.dtype.str.encode())
        put(repr(tuple(arr.shape)).encode())
        put(arr.reshape(-1).view(np.uint8).data)

    for part, arrays in (("fields", result.fields), ("grid", result.grid), ("history", result.history)):
        put(f"{part}:{len(arrays)}".encode())
        for name in sorted(arrays):
            put(name.encode())
            put_array(arrays[name])
    put(f"diagnostics:{len(result.diagnostics)}".encode())
    for name in sorted(result.diagnostics):
        value = result.diagnostics[name]
        put(name.encode())
        if isinstance(value, np.ndarray):
            put(b"array")
            put_array(value)
        elif isinstance(value, _SCALAR_TYPES):
            put(f"{type(value).__name__}:{value!r}".encode("utf-8", "surrogatepass"))
        else:
            raise TypeError(f"diagnostic {name!r} of type {type(value).__name__} cannot be stored")
    put(json.dumps(result.meta, sort_keys=True).encode())
    return "sha256:" + h.hexdigest()


def set_units(dataset: Any, name: str) -> None:
    """Give the h5py dataset the attribute ``units`` of the array ``name``, if known."""
    unit = unit_of(name)
    if unit is not None:
        dataset.attrs["units"] = unit


def on_rank_zero(action, path: PathLike, comm: Any = None) -> None:
    """Run ``action()`` (which writes ``path``) on rank 0 of ``comm``
    (default COMM_WORLD); every rank returns once it is done, and if it
    fails every rank raises (the same error type, naming ``path``)."""
    if comm is None:
        from mpi4py import MPI

        comm = MPI.COMM_WORLD
    failure = None
    if comm.Get_rank() == 0:
        try:
            action()
        except BaseException as err:
            failure = err
    # Only plain strings travel: pickling the exception itself could fail
    # on rank 0 and leave the other ranks waiting.
    message = None if failure is None else (type(failure).__name__, str(failure))
    message = comm.bcast(message, root=0)
    comm.Barrier()
    if failure is not None:
        raise failure
    if message is not None:
        raise _remote_error(*message, Path(path))


def _remote_error(name: str, text: str, path: Path) -> BaseException:
    """The error of rank 0, rebuilt on another rank (same built-in type if possible)."""
    text = f"rank 0 failed to write {path}: {text}"
    cls = getattr(builtins, name, None)
    if isinstance(cls, type) and issubclass(cls, Exception):
        try:
            return cls(text)
        except Exception:  # a built-in whose constructor wants other arguments
            pass
    return RuntimeError(f"{text} ({name})")


def _value(node: Any) -> Any:
    return node.item() if isinstance(node, np.generic) else node


#: Bounds on what :func:`load` reads, whatever a damaged file claims: at most
#: this many attributes per object and members per group (and never more
#: than the file's size could hold), and no array larger than the file
#: (times this factor if the dataset is compressed: deflate's limit).
MAX_ATTRIBUTES = 100_000
MAX_MEMBERS = 1_000_000
_COMPRESSION_BOUND = 1100
#: HDF5 filters that do not shrink the data (shuffle, Fletcher-32).
_PLAIN_FILTERS = (2, 3)
_GROUPS = ("grid", "fields", "history", "diagnostics")


def _size_of_lengths(m: Any, size: int) -> Optional[int]:
    """The "size of lengths" of the HDF5 file mapped as ``m`` (from its
    superblock, at 0, 512, 1024, ...), or None if it cannot be read."""
    at = 0
    while at + 16 <= size:
        if m[at : at + 8] == b"\x89HDF\r\n\x1a\n":
            version = m[at + 8]
            lengths = m[at + 14] if version in (0, 1) else m[at + 10] if version in (2, 3) else None
            return lengths if lengths in (2, 4, 8, 16) else None
        at = 512 if at == 0 else 2 * at
    return None


def _check_global_heaps(path: Path, size: int) -> None:
    """Walk every global heap collection of the file (where HDF5 keeps
    variable-length strings: the attributes of a result) as HDF5 does, and
    refuse the file if one is inconsistent. HDF5 (2.0 included) loops
    forever on a collection whose free-space object claims 0 bytes (one
    changed byte in an object's size can leave the walk on zeros), and reads
    past a collection whose objects overrun it; this check is bounded (a
    collection has at most one object per 16 bytes)."""
    import mmap

    if size < 16:
        return
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as m:
        lengths = _size_of_lengths(m, size)
        if lengths is None:
            return  # HDF5 refuses such a file itself
        header = objhdr = 8 + lengths  # "GCOL", version, 3 reserved, size | index, refs, 4 reserved, size
        magic = b"GCOL\x01\x00\x00\x00"
        at = m.find(magic)
        while at >= 0:
            if at + header <= size:
                end = at + int.from_bytes(m[at + 8 : at + header], "little")
                p = at + header
                while p < min(end, size) and p + objhdr <= end:
                    index = int.from_bytes(m[p : p + 2], "little")
                    if p + objhdr > size:
                        break  # HDF5 fails to read past the end of the file
                    nbytes = int.from_bytes(m[p + 8 : p + objhdr], "little")
                    need = objhdr + -(-nbytes // 8) * 8 if index > 0 else nbytes
                    if need == 0:
                        raise CorruptFileError(
                            path,
                            f"the global heap collection at byte {at} has a free-space "
                            f"object of 0 bytes at byte {p} (HDF5 would loop forever "
                            "reading it)",
                        )
                    if p + need > end:
                        raise CorruptFileError(
                            path,
                            f"the global heap collection at byte {at} (ending at byte "
                            f"{end}) has an object of {nbytes} bytes at byte {p} that "
                            "runs past its end",
                        )
                    p += need
            at = m.find(magic, at + 1)


class _Refused(Exception):
    """A readable file that load() refuses (raised as ValueError)."""


class _Reader:
    """Reads the parts of one result file within bounds (see MAX_ATTRIBUTES)."""

    def __init__(self, f: Any, path: Path, size: int) -> None:
        self.f, self.path, self.size = f, path, size
        self.plain_bytes = 0  # of the uncompressed arrays read so far: all in the file

    def corrupt(self, reason: str) -> CorruptFileError:
        return CorruptFileError(self.path, reason)

    def attrs(self, obj: Any, where: str) -> Dict[str, Any]:
        """The attributes of ``obj``, each checked to fit in the file before it is read."""
        count = len(obj.attrs)
        if count > min(MAX_ATTRIBUTES, self.size // 8):
            raise self.corrupt(f"{where} claims {count} attributes")
        out: Dict[str, Any] = {}
        for name in obj.attrs:
            if len(out) >= count:
                raise self.corrupt(f"{where} lists more attributes than the {count} it claims")
            attr = obj.attrs.get_id(name)
            items = int(np.prod(attr.shape, dtype=object)) if attr.shape else 1
            if items * attr.dtype.itemsize > self.size or attr.get_storage_size() > self.size:
                raise self.corrupt(
                    f"the attribute {name!r} of {where} claims {items} values of "
                    f"{attr.dtype}, more than the file's {self.size} bytes hold"
                )
            out[name] = obj.attrs[name]
        return out

    def members(self, group: Any, where: str) -> List[Tuple[str, Any]]:
        """(name, object) of the members of ``group``: hard links only (a
        result file holds its data itself: no links into other files)."""
        import h5py

        count = len(group)
        if count > min(MAX_MEMBERS, self.size // 8):
            raise self.corrupt(f"{where} claims {count} members")
        out = []
        for name in group:
            if len(out) >= count:
                raise self.corrupt(f"{where} lists more members than the {count} it claims")
            link = group.get(name, getlink=True)
            if not isinstance(link, h5py.HardLink):
                raise self.corrupt(
                    f"{where}/{name} is a {type(link).__name__} ({getattr(link, 'filename', '')}"
                    f"{getattr(link, 'path', '')}): a granular result holds no links"
                )
            out.append((name, group[name]))
        return out

    def array(self, ds: Any, where: str) -> np.ndarray:
        """A dataset, read once its claimed size is known to fit in the file."""
        import h5py

        if not isinstance(ds, h5py.Dataset):
            raise self.corrupt(f"{where} is a {type(ds).__name__}, not a dataset")
        if ds.dtype.kind not in _ARRAY_KINDS:
            raise self.corrupt(f"{where} has dtype {ds.dtype}; a result stores float, int and bool arrays")
        nbytes = int(np.prod(ds.shape, dtype=object)) * ds.dtype.itemsize if ds.shape else ds.dtype.itemsize
        plist = ds.id.get_create_plist()
        compressed = any(plist.get_filter(k)[0] not in _PLAIN_FILTERS for k in range(plist.get_nfilters()))
        if not compressed:
            self.plain_bytes += nbytes
        if nbytes > self.size * (_COMPRESSION_BOUND if compressed else 1) or self.plain_bytes > self.size:
            raise self.corrupt(
                f"{where} claims shape {ds.shape} of {ds.dtype} ({nbytes} bytes), more than the "
                f"file's {self.size} bytes hold"
            )
        return np.asarray(ds[()])

    def group(self, name: str) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
        """(arrays, attributes) of the group /name (empty if absent)."""
        import h5py

        if name not in self.f:
            return {}, {}
        link = self.f.get(name, getlink=True)
        group = self.f[name]
        if not isinstance(link, h5py.HardLink) or not isinstance(group, h5py.Group):
            raise self.corrupt(f"/{name} is not a group of the file")
        arrays = {n: self.array(d, f"/{name}/{n}") for n, d in self.members(group, f"/{name}")}
        return arrays, self.attrs(group, f"/{name}")

    def result(self, root: Mapping[str, Any]) -> Result:
        parts = {name: self.group(name) for name in _GROUPS}
        _, meta_attrs = self.group("meta")
        meta = {}
        for key, text in meta_attrs.items():
            try:
                meta[key] = json.loads(text)
            except (TypeError, ValueError) as err:
                raise self.corrupt(f"the provenance entry /meta {key!r} is not JSON: {err}") from None
        diagnostics = {n: _value(v) for n, v in parts["diagnostics"][1].items()}
        diagnostics.update(parts["diagnostics"][0])
        stored = _value(root.get("checksum"))
        try:
            result = Result(parts["fields"][0], parts["grid"][0], diagnostics, parts["history"][0], meta)
        except ValueError as err:
            if stored is not None:  # it was a valid Result when it was saved
                raise self.corrupt(f"its contents are not a valid Result: {err}") from None
            # A file of an earlier granular, without a checksum: it may hold
            # what Results refuse today (+-inf in a field, say).
            raise _Refused(f"{self.path} does not hold a valid Result: {err}") from None
        if stored is not None:
            stored = stored.decode(errors="replace") if isinstance(stored, bytes) else stored
            if not isinstance(stored, str) or stored != checksum(result):
                raise self.corrupt(
                    "its contents do not match the checksum written with them (the file was altered after it was saved)"
                )
        return result


def load(path: PathLike) -> Result:
    """Read a result written by :meth:`Result.save` (any rank may call it).

    A damaged file raises :class:`granular.errors.CorruptFileError` (a
    ValueError) naming it: what is read is bounded by the file's size
    (attribute counts and sizes, array sizes), the arrays carry Fletcher-32
    checksums and the whole contents the SHA-256 ``checksum`` of the root
    (files written before it are read without that check). A file that is
    not a granular result raises ValueError; a missing one FileNotFoundError.
    """
    import h5py

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no granular result at {path}")
    if not h5py.is_hdf5(path):
        raise ValueError(f"{path} is not a granular result (not an HDF5 file)")
    size = path.stat().st_size
    refusal = None
    try:
        _check_global_heaps(path, size)
        with h5py.File(path, "r") as f:
            reader = _Reader(f, path, size)
            root = reader.attrs(f, "/")
            fmt = _value(root.get("format"))
            if isinstance(fmt, bytes):
                fmt = fmt.decode(errors="replace")
            version = int(_value(root.get("format_version", 0))) if fmt == FORMAT else 0
            if fmt != FORMAT:
                refusal = f"{path} is not a granular result (format attribute {fmt!r}, expected {FORMAT!r})"
            elif version > FORMAT_VERSION:
                refusal = (
                    f"{path} has format version {version}; this granular reads up to {FORMAT_VERSION}: upgrade granular"
                )
            else:
                return reader.result(root)
    except CorruptFileError:
        raise
    except _Refused as err:
        refusal = str(err)
    except Exception as err:  # HDF5's own complaints, decoding errors, ...
        raise CorruptFileError(path, f"{type(err).__name__}: {err}") from err
    raise ValueError(refusal)


__all__ = ["Result", "load", "checksum", "FORMAT", "FORMAT_VERSION", "UNITS", "unit_of", "CorruptFileError"]
