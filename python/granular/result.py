"""Results of a granular computation and their HDF5 file.

A :class:`Result` holds the computed fields, the grid they live on, scalar
diagnostics, iteration histories and the provenance (``meta``) needed to
reproduce the run. :meth:`Result.save` writes one HDF5 file::

    /                  attrs: format="granular.result", format_version=1
    /meta              attrs: one JSON string per provenance entry
    /grid/<name>       coordinates
    /fields/<name>     computed fields
    /diagnostics       scalars as attrs, arrays as datasets
    /history/<name>    1-D histories (e.g. residuals)

and :func:`load` reads it back. Every dataset whose unit is known from its
name (the table :data:`UNITS`, :func:`unit_of`) carries it as the string
attribute ``units`` (``"m/s"``, ``"Pa"``, ``"1"`` for dimensionless, ...).

:meth:`Result.to_xarray` and :meth:`Result.to_dataframe` give the fields
with their coordinates as an ``xarray.Dataset`` (xarray is optional) or a
``pandas.DataFrame``, for 1D profiles and 2D fields alike.
"""

from __future__ import annotations

import builtins
import importlib
import json
import os
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Dict, List, Mapping, NamedTuple, Optional, Tuple, Union

import numpy as np

# h5py loads on first save or load (inside the functions), not at `import granular`.

FORMAT = "granular.result"
FORMAT_VERSION = 1

# Provenance entries and their defaults; "version" and "created" are filled
# in when the Result is made.
_META_DEFAULTS: Dict[str, Any] = {
    "scene": {}, "parameters": {}, "model_level": None, "regularization": None,
    "solver_options": {}, "solver_statistics": {}, "model_selection": None,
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
    "x": "m", "y": "m", "z": "m", "r": "m", "vertices": "m", "distance": "m",
    # velocities
    "u": "m/s", "v": "m/s", "speed": "m/s", "velocity": "m/s",
    # stresses
    "p": "Pa", "pressure": "Pa", "tau": "Pa", "sigma_zx": "Pa", "sigma_zz": "Pa", "sidewall_shear": "Pa",
    "closure_pressure_at_unit_shear_rate": "Pa",
    # rates, viscosities, granular temperatures, times
    "shear_rate": "1/s", "viscosity": "Pa s", "theta": "m^2/s^2", "T": "m^2/s^2", "times": "s",
    # dimensionless
    "phi": "1", "porosity": "1", "I": "1", "I_dilatancy": "1", "mu": "1", "mu_star": "1", "mu_linear": "1",
    "mu_partially_regularized": "1", "inertial_number_of_shear_rate": "1",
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
        if name.startswith(prefix) and name[len(prefix):] in UNITS:
            return UNITS[name[len(prefix):]]
    if name.endswith("_centres") and name[:-len("_centres")] in UNITS:
        return UNITS[name[:-len("_centres")]]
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


def _check_name(name: Any, what: str) -> str:
    # "/" would silently create nested HDF5 groups; "." and ".." name groups.
    if not isinstance(name, str) or not name or "/" in name or name in (".", ".."):
        raise ValueError(f"{what} name {name!r} is invalid: names must be non-empty strings without '/'")
    return name


def _array(value: Any, what: str, name: str, nan_check: bool) -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype.kind not in _ARRAY_KINDS:
        raise ValueError(f"{what} {name!r} has dtype {arr.dtype}; expected a float, int or bool array")
    if nan_check and arr.dtype.kind == "f" and np.isnan(arr).any():
        raise ValueError(f"{what} {name!r} contains NaN")
    return arr


def _arrays(values: Optional[Mapping[str, Any]], what: str, nan_check: bool,
            one_d: bool = False) -> Dict[str, np.ndarray]:
    out = {}
    for name, value in (values or {}).items():
        arr = _array(value, what, _check_name(name, what), nan_check)
        if one_d and arr.ndim != 1:
            raise ValueError(f"{what} {name!r} must be 1-D, got shape {arr.shape}")
        out[name] = arr
    return out


def _diagnostics(values: Optional[Mapping[str, Any]]) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for name, value in (values or {}).items():
        _check_name(name, "diagnostic")
        if isinstance(value, _SCALAR_TYPES):
            # Plain Python values compare and print as users expect.
            out[name] = value.item() if isinstance(value, np.generic) else value
        elif isinstance(value, (np.ndarray, list, tuple)):
            out[name] = _array(value, "diagnostic", name, nan_check=False)
        else:
            raise ValueError(f"diagnostic {name!r} has type {type(value).__name__}; "
                             "expected float, int, str, bool or a NumPy array")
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
    lead: int            # how many of dims are grid dimensions
    coord: bool          # a grid array (coordinate) or a field (data variable)
    unit: Optional[str]


def _optional(package: str, what: str) -> Any:
    """Import an optional package, or say which one is missing and how to get it."""
    try:
        return importlib.import_module(package)
    except ImportError as err:
        raise ImportError(f"{what} needs the package {package!r}, which is not installed "
                          f"(pip install {package})") from err


class Result:
    """Fields, grid, diagnostics, histories and provenance of one computation.

    ``result["u"]`` looks a name up in ``fields``, then in ``grid``. Float
    fields and grid arrays must not contain NaN.
    """

    def __init__(self, fields: Mapping[str, Any], grid: Optional[Mapping[str, Any]] = None,
                 diagnostics: Optional[Mapping[str, Any]] = None,
                 history: Optional[Mapping[str, Any]] = None,
                 meta: Optional[Mapping[str, Any]] = None) -> None:
        self.fields: Dict[str, np.ndarray] = _arrays(fields, "field", nan_check=True)
        self.grid: Dict[str, np.ndarray] = _arrays(grid, "grid array", nan_check=True)
        self.diagnostics: Dict[str, Any] = _diagnostics(diagnostics)
        self.history: Dict[str, np.ndarray] = _arrays(history, "history", nan_check=False, one_d=True)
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
        return (f"Result(fields={shapes(self.fields)}, grid={shapes(self.grid)}, "
                f"diagnostics={list(self.diagnostics)}, history={shapes(self.history)}, "
                f"model_level={self.meta['model_level']!r}, version={self.meta['version']!r}, "
                f"created={self.meta['created']!r})")

    def to_dict(self) -> Dict[str, Dict[str, Any]]:
        """The five parts as a dict of (shallow-copied) dicts."""
        return {"fields": dict(self.fields), "grid": dict(self.grid),
                "diagnostics": dict(self.diagnostics), "history": dict(self.history),
                "meta": dict(self.meta)}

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
        line_dims = {k: (labels[names[0]] if len(names) == 1 else
                         ("index" if len(shared) == 1 else f"index_{k}")) for k, names in lengths.items()}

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
        attrs: Dict[str, Any] = {n: (int(v) if isinstance(v, bool) else v) for n, v in self.diagnostics.items()
                                 if not isinstance(v, np.ndarray)}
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
            raise ValueError("the result has no grid dimension to tabulate on: no 1-D grid array and no "
                             "grid['vertices'] of a structured 2D grid")
        if on is None:
            if cells:
                on = "cells"
            elif len(choices) == 1:
                on = next(iter(choices))
            else:
                raise ValueError(f"the result has several dimensions; choose one: to_dataframe(on=...) with "
                                 f"on in {sorted(choices)}")
        if on not in choices:
            raise ValueError(f"on = {on!r} is not a dimension of this result; choose one of {sorted(choices)}")
        lead = choices[on]
        picked = [v for v in variables if v.dims[:v.lead] == lead and v.lead == len(lead)]
        if len(lead) == 2:
            shape = cells if lead == CELL_DIMS else (cells[0] + 1, cells[1] + 1)
            index = pd.MultiIndex.from_product([range(shape[0]), range(shape[1])], names=list(lead))
        else:
            coord = next((v for v in picked if v.label == on), None)
            size = next(v.array.shape[0] for v in picked)
            index = (pd.Index(coord.array, name=on) if coord is not None else pd.RangeIndex(size, name=on))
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

        The file is written to a temporary name in the same directory and
        renamed, so ``path`` holds either the previous file or the complete new
        one. Collective over ``comm`` (default ``MPI.COMM_WORLD``): rank 0
        writes, assuming every rank holds the same data; all ranks return once
        the file exists, and if rank 0 fails, every rank raises.
        """
        path = Path(path)
        on_rank_zero(lambda: self._write(path), path, comm)
        return path

    def _write(self, path: Path, extra: Optional[Callable[[Any], None]] = None) -> None:
        """Write the file (rank 0). ``extra(f)``, if given, adds more to the
        open h5py.File before it is closed and renamed (the XDMF view of
        granular.io.xdmf)."""
        import h5py

        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.name}.tmp-{os.getpid()}")
        try:
            with h5py.File(tmp, "w", track_order=True) as f:
                f.attrs["format"] = FORMAT
                f.attrs["format_version"] = FORMAT_VERSION
                meta = f.create_group("meta", track_order=True)
                for key, value in self.meta.items():
                    meta.attrs[key] = json.dumps(value)
                for group, arrays in (("grid", self.grid), ("fields", self.fields),
                                      ("history", self.history)):
                    g = f.create_group(group, track_order=True)
                    for name, arr in arrays.items():
                        set_units(g.create_dataset(name, data=arr), name)
                diag = f.create_group("diagnostics", track_order=True)
                for name, value in self.diagnostics.items():
                    if isinstance(value, np.ndarray):
                        set_units(diag.create_dataset(name, data=value), name)
                    else:
                        diag.attrs[name] = value
                if extra is not None:
                    extra(f)
                f.flush()
            replace_durably(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise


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


def load(path: PathLike) -> Result:
    """Read a result written by :meth:`Result.save` (any rank may call it)."""
    import h5py

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no granular result at {path}")
    if not h5py.is_hdf5(path):
        raise ValueError(f"{path} is not a granular result (not an HDF5 file)")
    with h5py.File(path, "r") as f:
        fmt = f.attrs.get("format")
        if isinstance(fmt, bytes):
            fmt = fmt.decode()
        if fmt != FORMAT:
            raise ValueError(f"{path} is not a granular result (format attribute {fmt!r}, "
                             f"expected {FORMAT!r})")
        version = int(f.attrs.get("format_version", 0))
        if version > FORMAT_VERSION:
            raise ValueError(f"{path} has format version {version}; this granular reads "
                             f"up to {FORMAT_VERSION}: upgrade granular")

        def arrays(group: str) -> Dict[str, np.ndarray]:
            return {n: np.asarray(d[()]) for n, d in f[group].items()} if group in f else {}

        diagnostics: Dict[str, Any] = {}
        if "diagnostics" in f:
            diag = f["diagnostics"]
            diagnostics = {n: _value(v) for n, v in diag.attrs.items()}
            diagnostics.update(arrays("diagnostics"))
        meta = {k: json.loads(v) for k, v in f["meta"].attrs.items()} if "meta" in f else {}
        return Result(arrays("fields"), arrays("grid"), diagnostics, arrays("history"), meta)


__all__ = ["Result", "load", "FORMAT", "FORMAT_VERSION", "UNITS", "unit_of"]
