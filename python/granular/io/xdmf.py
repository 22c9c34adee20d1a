"""XDMF (version 3) descriptions of 2D results, for ParaView, VisIt and meshio.

An XDMF file is light XML that points into heavy data. Here the heavy data
is the HDF5 file :meth:`granular.Result.save` writes, with one more group,
``/xdmf``, that holds the grid of the 2D flow solver (granular.flow2d) as an
unstructured mesh of quadrilaterals and a copy of every field that can be
attached to it, each in the flat layout readers take without reshaping. The
file still loads with :func:`granular.load` (which ignores ``/xdmf``), and
the XDMF file refers to it by a path relative to itself, so the pair can be
moved together.

- :func:`save_xdmf` ``(result, path)``: writes ``path.h5`` (the Result with
  its ``/xdmf`` group) and ``path.xdmf`` beside it.
- :func:`write_xdmf` ``(h5_path, xdmf_path=None)``: describes a result file
  already written (and adds, or renews, its ``/xdmf`` group: the file is
  copied, completed and renamed, so that it is never left half-written).
- :func:`save_xdmf_series` / :func:`write_xdmf_series`: a list of
  ``(time, result)`` (or ``(time, h5_path)``) as one temporal collection,
  one HDF5 file per step.

What is written, for a grid of nx x ny cells (M = nx ny cells, N = (nx + 1)
(ny + 1) vertices; vertex (i, j) is number ``j (nx + 1) + i``, cell (i, j)
number ``j nx + i``, the C order of ``grid["vertices"][j, i]`` and of the
fields ``[j, i]``)::

    /xdmf/points         (N, 3) float64  x, y and z = 0 of the vertices
    /xdmf/connectivity   (M, 4) int32    the vertices of each cell, counter-clockwise
    /xdmf/cell/<name>    (M,) or (M, 3)  cell-centred fields
    /xdmf/node/<name>    (N,) or (N, 3)  node-centred fields

and the XDMF grid is a ``Quadrilateral`` topology (NumberOfElements M) on an
``XYZ`` geometry, with one ``Attribute`` per array: every field and grid
array of shape (ny, nx) is a cell-centred scalar, of shape (ny + 1, nx + 1)
a node-centred one, of shape (ny, nx, 2) or (ny, nx, 3) (or the node
shapes) a vector, stored with three components (a zero third one for two).
When the fields u and v both exist (same centring) a vector ``velocity``
(u, v, 0) is added. There are no XDMF functions, hyperslabs or structured
topologies: every DataItem is a plain HDF5 dataset of exactly its declared
Dimensions, which ParaView's XDMF readers (Xdmf3 and the legacy XDMF 2),
VisIt and meshio all read. Booleans are stored as Int 0/1 and small
integers as Int 4. Arrays of other shapes (1-D profiles, say) are listed in
an XML comment and not described. A grid array named like a field is
described as ``grid_<name>``. Every dataset of ``/xdmf`` with a known unit
carries it as the attribute ``units`` (:func:`granular.result.unit_of`).
Like the arrays of the Result, every dataset of ``/xdmf`` is chunked with a
Fletcher-32 checksum (an HDF5 filter every reader applies), so that altered
data fail to read.

Writing is collective over ``comm`` (default ``MPI.COMM_WORLD``), as for
Result.save: rank 0 writes, every rank returns once the files exist, and if
rank 0 fails every rank raises. Files are written to a temporary name and
renamed.
"""

from __future__ import annotations

import math
import os
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import h5py
import numpy as np

from granular.result import FORMAT, Result, atomic_output, on_rank_zero, set_units

PathLike = Union[str, "os.PathLike[str]"]
XDMF_VERSION = "3.0"
#: The HDF5 group of the mesh and of the flat copies of the fields.
VIEW_GROUP = "xdmf"
#: Version of the layout of that group (an attribute of it).
VIEW_LAYOUT = 1

# numpy dtype of the stored copy -> (XDMF NumberType, Precision): the types
# every reader knows.
_NUMBER_TYPES = {"float32": ("Float", 4), "float64": ("Float", 8), "int32": ("Int", 4), "int64": ("Int", 8)}


# -- collective plumbing --------------------------------------------------------------------
def _collective(action, path: Path, comm: Any) -> None:
    """Run ``action`` on rank 0 of ``comm``; every rank returns after it, or
    raises its error (the pattern of Result.save)."""
    on_rank_zero(action, path, comm)


def _write_atomic(root: ET.Element, path: Path) -> None:
    """Write the XML ``root`` to ``path`` all at once (:func:`atomic_output`:
    a new temporary file created exclusively beside it, so that nothing
    planted under a predictable name is written through, then renamed)."""
    ET.indent(root, space="  ")
    text = '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
    with atomic_output(path) as out:
        out.file.write(text.encode("utf-8"))


# -- the mesh and the flat copies ---------------------------------------------------------
def _stored_dtype(arr: np.ndarray) -> Optional[np.dtype]:
    """The dtype of the copy of ``arr`` in /xdmf (one of _NUMBER_TYPES), or None."""
    kind, size = arr.dtype.kind, arr.dtype.itemsize
    if kind == "f":
        return np.dtype(np.float32 if size == 4 else np.float64)
    if kind == "b" or (kind == "i" and size <= 4) or (kind == "u" and size <= 2):
        return np.dtype(np.int32)
    if (kind == "i" and size == 8) or (kind == "u" and size == 4):
        return np.dtype(np.int64)
    if kind == "u" and size == 8 and (arr.size == 0 or arr.max() <= np.iinfo(np.int64).max):
        return np.dtype(np.int64)
    return None


def _connectivity(ny: int, nx: int) -> np.ndarray:
    """(ny nx, 4) vertex numbers of the cells, counter-clockwise: (i, j),
    (i + 1, j), (i + 1, j + 1), (i, j + 1)."""
    k = np.arange((ny + 1) * (nx + 1)).reshape(ny + 1, nx + 1)
    cells = np.stack([k[:-1, :-1], k[:-1, 1:], k[1:, 1:], k[1:, :-1]], axis=-1).reshape(-1, 4)
    return cells.astype(np.int32 if k.size <= np.iinfo(np.int32).max else np.int64)


def _check_result_file(f: h5py.File, h5_path: Path) -> Tuple[int, int]:
    """(ny, nx) of a result file with the grid of granular.flow2d, or an error."""
    fmt = f.attrs.get("format")
    if isinstance(fmt, bytes):
        fmt = fmt.decode()
    if fmt != FORMAT:
        raise ValueError(f"{h5_path} is not a granular result (format attribute {fmt!r}, expected {FORMAT!r})")
    if "grid/vertices" not in f:
        raise ValueError(
            f"{h5_path} has no /grid/vertices: XDMF describes the structured 2D grids of "
            "granular.flow2d, whose results carry grid['vertices'] of shape (ny + 1, nx + 1, 2)"
        )
    vertices = f["grid/vertices"]
    vshape = vertices.shape
    if len(vshape) != 3 or vshape[2] != 2 or vshape[0] < 2 or vshape[1] < 2:
        raise ValueError(f"{h5_path}: /grid/vertices has shape {vshape}; expected (ny + 1, nx + 1, 2) with nx, ny >= 1")
    if vertices.dtype.kind != "f":
        raise ValueError(f"{h5_path}: /grid/vertices has dtype {vertices.dtype}; expected floats")
    return vshape[0] - 1, vshape[1] - 1


def _add_view(f: h5py.File, h5_path: Path) -> Dict[str, Any]:
    """Write the group /xdmf of the open result file ``f`` (replacing an
    old one) from its /grid and /fields; return what the XML describes."""
    ny, nx = _check_result_file(f, h5_path)
    cell, node = (ny, nx), (ny + 1, nx + 1)
    if VIEW_GROUP in f:
        del f[VIEW_GROUP]
    view = f.create_group(VIEW_GROUP, track_order=True)
    view.attrs["layout_version"] = VIEW_LAYOUT
    view.attrs["description"] = (
        "XDMF view of this result: a quadrilateral mesh and flat copies of the "
        "fields (granular.io.xdmf); granular.load ignores it"
    )
    vertices = f["grid/vertices"][()].reshape(-1, 2)
    points = np.zeros((vertices.shape[0], 3))
    points[:, :2] = vertices
    set_units(view.create_dataset("points", data=points, fletcher32=True), "vertices")
    view.create_dataset("connectivity", data=_connectivity(ny, nx), fletcher32=True)

    fields = list(f["fields"]) if "fields" in f else []
    grid = [n for n in f["grid"] if n != "vertices"]
    arrays: List[Dict[str, Any]] = []
    skipped: List[str] = []
    labels = set()
    for group, names in (("fields", fields), ("grid", grid)):
        for name in names:
            ds = f[f"{group}/{name}"]
            if not isinstance(ds, h5py.Dataset):
                skipped.append(f"/{group}/{name} (a group)")
                continue
            shape = tuple(ds.shape)
            center = {cell: "Cell", node: "Node"}.get(shape[:2])
            kind = {2: "Scalar", 3: "Vector" if shape[2:] in ((2,), (3,)) else None}.get(len(shape))
            label = f"grid_{name}" if group == "grid" and name in fields else name
            arr = ds[()] if center and kind else None
            dtype = None if arr is None else _stored_dtype(arr)
            if dtype is None or ":" in label or label in labels:
                # ':' would end the file name in the XDMF reference "file:dataset".
                skipped.append(f"/{group}/{name} {shape} {ds.dtype}")
                continue
            labels.add(label)
            arrays.append(_add_array(view, label, name, arr, center, kind, dtype))
    by_label = {a["name"]: a for a in arrays}
    u, v = by_label.get("u"), by_label.get("v")
    if (
        u
        and v
        and u["kind"] == v["kind"] == "Scalar"
        and u["center"] == v["center"]
        and u["type"][0] == v["type"][0] == "Float"
        and "velocity" not in labels
    ):
        uv = np.stack([f["fields/u"][()], f["fields/v"][()]], axis=-1)
        arrays.append(
            _add_array(view, "velocity", "velocity", uv, u["center"], "Vector", np.result_type(uv.dtype, np.float32))
        )
    return {"ny": ny, "nx": nx, "arrays": arrays, "skipped": skipped}


def _add_array(
    view: h5py.Group, label: str, name: str, arr: np.ndarray, center: str, kind: str, dtype: np.dtype
) -> Dict[str, Any]:
    """Store the flat copy of one array in /xdmf/cell or /xdmf/node; return its description."""
    rows = arr.shape[0] * arr.shape[1]
    if kind == "Vector":
        flat = np.zeros((rows, 3), dtype=dtype)
        flat[:, : arr.shape[2]] = arr.reshape(rows, arr.shape[2])
    else:
        flat = arr.reshape(rows).astype(dtype)
    dataset = f"/{VIEW_GROUP}/{center.lower()}/{label}"
    set_units(view.create_dataset(dataset, data=flat, fletcher32=True), name)
    return {
        "name": label,
        "dataset": dataset,
        "shape": flat.shape,
        "type": _NUMBER_TYPES[flat.dtype.name],
        "center": center,
        "kind": kind,
    }


def _renew_view(h5_path: Path) -> Dict[str, Any]:
    """Add (or renew) /xdmf in a result file already written, on a copy that
    then replaces it (rank 0 only); return what the XML describes."""
    if not h5_path.is_file():
        raise FileNotFoundError(f"no granular result at {h5_path}")
    if not h5py.is_hdf5(h5_path):
        raise ValueError(f"{h5_path} is not a granular result (not an HDF5 file)")
    with h5py.File(h5_path, "r") as f:  # check before copying
        _check_result_file(f, h5_path)
    # The copy goes to a temporary file created exclusively (atomic_output)
    # and HDF5 works on it through its descriptor (h5py's file-object
    # driver): no name that could have been replaced, a planted link say, is
    # opened or written through.
    with atomic_output(h5_path) as out:
        with open(h5_path, "rb") as src:
            shutil.copyfileobj(src, out.file, 1 << 20)
        out.check_interrupt()
        out.file.seek(0)
        with h5py.File(out.file, "r+") as f:
            spec = _add_view(f, h5_path)
            f.flush()
    return spec


# -- the XML ----------------------------------------------------------------------------------
def _data_item(parent: ET.Element, ref: str, dataset: str, shape: Sequence[int], ntype: Tuple[str, int]) -> None:
    item = ET.SubElement(
        parent,
        "DataItem",
        {
            "Dimensions": " ".join(str(int(n)) for n in shape),
            "NumberType": ntype[0],
            "Precision": str(ntype[1]),
            "Format": "HDF",
        },
    )
    item.text = f"{ref}:{dataset}"


def _h5_reference(h5_path: Path, xdmf_path: Path) -> str:
    # Relative to the XDMF file, so the pair can be moved together.
    ref = Path(os.path.relpath(h5_path.resolve(), xdmf_path.resolve().parent)).as_posix()
    if ":" in ref:
        # XDMF separates file and dataset with ':'.
        raise ValueError(f"the HDF5 path {ref!r} contains ':', which XDMF reads as the dataset separator")
    return ref


def _grid(parent: ET.Element, spec: Dict[str, Any], ref: str, name: str, time: Optional[float] = None) -> None:
    ny, nx = spec["ny"], spec["nx"]
    cells, points = ny * nx, (ny + 1) * (nx + 1)
    grid = ET.SubElement(parent, "Grid", {"Name": name, "GridType": "Uniform"})
    if time is not None:
        ET.SubElement(grid, "Time", {"Value": repr(float(time))})
    topology = ET.SubElement(grid, "Topology", {"TopologyType": "Quadrilateral", "NumberOfElements": str(cells)})
    itype = "int32" if points <= np.iinfo(np.int32).max else "int64"
    _data_item(topology, ref, f"/{VIEW_GROUP}/connectivity", (cells, 4), _NUMBER_TYPES[itype])
    geometry = ET.SubElement(grid, "Geometry", {"GeometryType": "XYZ"})
    _data_item(geometry, ref, f"/{VIEW_GROUP}/points", (points, 3), _NUMBER_TYPES["float64"])
    for a in spec["arrays"]:
        attr = ET.SubElement(grid, "Attribute", {"Name": a["name"], "AttributeType": a["kind"], "Center": a["center"]})
        _data_item(attr, ref, a["dataset"], a["shape"], a["type"])
    if spec["skipped"]:
        grid.append(
            ET.Comment(
                " not described (shape or type XDMF cannot attach to this grid): " + "; ".join(spec["skipped"]) + " "
            )
        )


def _root() -> Tuple[ET.Element, ET.Element]:
    root = ET.Element("Xdmf", {"Version": XDMF_VERSION})
    return root, ET.SubElement(root, "Domain")


def _xdmf_beside(h5_path: Path) -> Path:
    return h5_path.with_suffix(".xdmf") if h5_path.suffix else h5_path.with_name(h5_path.name + ".xdmf")


def _stem_paths(path: PathLike) -> Tuple[Path, Path]:
    p = Path(path)
    if p.suffix.lower() in (".h5", ".hdf5", ".xdmf", ".xmf"):
        p = p.with_suffix("")
    return p.with_name(p.name + ".h5"), p.with_name(p.name + ".xdmf")


def _check_vertices(result: Result, what: str) -> None:
    # Checked on every rank before anything is written, so that all ranks
    # raise together (they hold the same Result).
    if not isinstance(result, Result):
        raise ValueError(f"{what} must be a granular.Result, got {type(result).__name__}")
    v = result.grid.get("vertices")
    if v is None or v.ndim != 3 or v.shape[2] != 2 or v.shape[0] < 2 or v.shape[1] < 2:
        got = "no grid['vertices']" if v is None else f"grid['vertices'] of shape {v.shape}"
        raise ValueError(
            f"{what} has {got}; XDMF output needs the structured 2D grid of granular.flow2d, "
            "grid['vertices'] of shape (ny + 1, nx + 1, 2)"
        )


def _check_times(times: Sequence[Any]) -> List[float]:
    out = []
    for k, t in enumerate(times):
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise ValueError(f"time of step {k} = {t!r} is not a number") from None
        if not math.isfinite(t):
            raise ValueError(f"time of step {k} = {t!r} is not finite")
        if out and not t > out[-1]:
            raise ValueError(f"times must increase strictly: step {k} has time {t!r} after {out[-1]!r}")
        out.append(t)
    if not out:
        raise ValueError("steps is empty: a time series needs at least one (time, result) step")
    return out


# -- public API -------------------------------------------------------------------------------
def write_xdmf(h5_path: PathLike, xdmf_path: Optional[PathLike] = None, comm: Any = None) -> Path:
    """Write an XDMF file describing the result file ``h5_path`` (written
    by Result.save, with the grid of granular.flow2d), adding (or renewing)
    the file's ``/xdmf`` group; default ``xdmf_path``: the same name with
    suffix ``.xdmf``. Returns its Path on every rank of ``comm``."""
    if isinstance(h5_path, Result):
        raise ValueError(
            "write_xdmf describes a saved result file: save the Result first "
            "(result.save(path)) or call save_xdmf(result, path)"
        )
    h5_path = Path(h5_path)
    xdmf_path = _xdmf_beside(h5_path) if xdmf_path is None else Path(xdmf_path)

    def action():
        spec = _renew_view(h5_path)
        root, domain = _root()
        _grid(domain, spec, _h5_reference(h5_path, xdmf_path), h5_path.stem)
        _write_atomic(root, xdmf_path)

    _collective(action, xdmf_path, comm)
    return xdmf_path


def _save_with_view(result: Result, h5_path: Path) -> Dict[str, Any]:
    """Result.save's file with the /xdmf group, in one write (rank 0)."""
    specs: List[Dict[str, Any]] = []
    result._write(h5_path, extra=lambda f: specs.append(_add_view(f, h5_path)))
    return specs[0]


def save_xdmf(result: Result, path: PathLike, comm: Any = None) -> Tuple[Path, Path]:
    """Save ``result`` as ``path.h5`` (the file of Result.save, with the
    group ``/xdmf``) and describe it in ``path.xdmf`` (a suffix .h5 or .xdmf
    on ``path`` is dropped first). Collective over ``comm``; returns
    (h5 path, xdmf path)."""
    _check_vertices(result, "result")
    h5_path, xdmf_path = _stem_paths(path)

    def action():
        spec = _save_with_view(result, h5_path)
        root, domain = _root()
        _grid(domain, spec, _h5_reference(h5_path, xdmf_path), h5_path.stem)
        _write_atomic(root, xdmf_path)

    _collective(action, xdmf_path, comm)
    return h5_path, xdmf_path


def _series(xdmf_path: Path, steps: Sequence[Tuple[float, Path, Dict[str, Any]]]) -> None:
    root, domain = _root()
    series = ET.SubElement(
        domain, "Grid", {"Name": xdmf_path.stem, "GridType": "Collection", "CollectionType": "Temporal"}
    )
    for t, h5, spec in steps:
        _grid(series, spec, _h5_reference(h5, xdmf_path), h5.stem, time=t)
    _write_atomic(root, xdmf_path)


def write_xdmf_series(steps: Sequence[Tuple[float, PathLike]], xdmf_path: PathLike, comm: Any = None) -> Path:
    """Write one XDMF temporal collection over result files:
    ``steps`` = [(time, h5_path), ...], times strictly increasing (each
    file gets its ``/xdmf`` group, as with write_xdmf)."""
    steps = list(steps)
    times = _check_times([t for t, _ in steps])
    files = [Path(p) for _, p in steps]
    xdmf_path = Path(xdmf_path)

    def action():
        _series(xdmf_path, [(t, h5, _renew_view(h5)) for t, h5 in zip(times, files)])

    _collective(action, xdmf_path, comm)
    return xdmf_path


def save_xdmf_series(
    steps: Sequence[Tuple[float, Result]], path: PathLike, comm: Any = None
) -> Tuple[List[Path], Path]:
    """Save each result of ``steps`` = [(time, result), ...] as
    ``path_<k>.h5`` and describe them all in ``path.xdmf`` as a temporal
    collection. Collective over ``comm``; returns (h5 paths, xdmf path)."""
    steps = list(steps)
    times = _check_times([t for t, _ in steps])
    for k, (_, r) in enumerate(steps):
        _check_vertices(r, f"step {k}")
    h5_base, xdmf_path = _stem_paths(path)
    stem = h5_base.with_suffix("")
    width = max(4, len(str(len(steps) - 1)))
    files = [stem.with_name(f"{stem.name}_{k:0{width}d}.h5") for k in range(len(steps))]

    def action():
        _series(xdmf_path, [(t, f, _save_with_view(r, f)) for t, (_, r), f in zip(times, steps, files)])

    _collective(action, xdmf_path, comm)
    return files, xdmf_path


__all__ = ["write_xdmf", "save_xdmf", "write_xdmf_series", "save_xdmf_series"]
