"""Tests of granular.io.xdmf: XDMF descriptions of 2D results.

The XML is parsed back and every DataItem resolved against the HDF5 file it
names, as a reader would: a plain HDF5 dataset of exactly the declared
dimensions and type, whose values must match the Result (flattened in C
order onto the quadrilateral mesh). meshio, VTK: tests/python/test_io_ecosystem.py.
Collective: under ``mpirun -n N python -m pytest`` every rank runs
every test, files live in a directory shared by all ranks, and only rank 0
may write.
"""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest
from mpi4py import MPI

from granular.flow2d import NoSlip, Newtonian, StokesFlow2D, StructuredGrid2D
from granular.io import save_xdmf, save_xdmf_series, write_xdmf, write_xdmf_series
from granular.io import xdmf as xdmf_module
from granular.result import Result

COMM = MPI.COMM_WORLD
NUMBER_TYPES = {
    "float64": ("Float", "8"),
    "float32": ("Float", "4"),
    "int64": ("Int", "8"),
    "int32": ("Int", "4"),
    "int8": ("Char", "1"),
    "uint8": ("UChar", "1"),
}


# -- a minimal XDMF reader -----------------------------------------------------------------
def _dims(item):
    return tuple(int(n) for n in item.get("Dimensions").split())


def resolve(item, xdmf_path):
    """The array a DataItem describes, read from the HDF5 file it names
    (relative to the XDMF file), checked against its Dimensions and type."""
    assert item.get("ItemType") is None and not item.findall("DataItem")  # no functions
    assert item.get("Format") == "HDF"
    ref, dataset = item.text.strip().split(":")
    h5_path = xdmf_path.parent / ref
    assert h5_path.is_file(), f"{ref} does not exist beside {xdmf_path}"
    with h5py.File(h5_path, "r") as f:
        assert dataset in f, f"{dataset} is not in {h5_path}"
        data = f[dataset][()]
    assert data.shape == _dims(item), (dataset, data.shape, item.get("Dimensions"))
    assert (item.get("NumberType"), item.get("Precision")) == NUMBER_TYPES[data.dtype.name], dataset
    return data


def parse(xdmf_path):
    root = ET.parse(xdmf_path).getroot()
    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    return root


def attributes(grid):
    return {a.get("Name"): a for a in grid.findall("Attribute")}


def check_grid(grid, result, xdmf_path):
    """Every described array equals the Result's, on the right mesh."""
    vertices = result.grid["vertices"]
    ny, nx = vertices.shape[0] - 1, vertices.shape[1] - 1
    topo = grid.find("Topology")
    assert topo.get("TopologyType") == "Quadrilateral" and int(topo.get("NumberOfElements")) == nx * ny
    cells = resolve(topo.find("DataItem"), xdmf_path)
    geom = grid.find("Geometry")
    assert geom.get("GeometryType") == "XYZ"
    points = resolve(geom.find("DataItem"), xdmf_path)
    np.testing.assert_array_equal(points[:, :2], vertices.reshape(-1, 2))
    assert not points[:, 2].any()
    # Cell k = j nx + i has the corners (i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1).
    corners = np.stack([vertices[:-1, :-1], vertices[:-1, 1:], vertices[1:, 1:], vertices[1:, :-1]], axis=2)
    np.testing.assert_array_equal(points[cells][..., :2], corners.reshape(-1, 4, 2))
    attrs = attributes(grid)
    # A grid array named like a field is described as grid_<name>.
    items = list(result.fields.items()) + [
        (f"grid_{n}" if n in result.fields else n, a) for n, a in result.grid.items() if n != "vertices"
    ]
    for label, arr in items:
        if arr.shape[:2] not in ((ny, nx), (ny + 1, nx + 1)) or arr.ndim > 3:
            continue
        a = attrs[label]
        assert a.get("Center") == ("Cell" if arr.shape[:2] == (ny, nx) else "Node")
        assert a.get("AttributeType") == ("Scalar" if arr.ndim == 2 else "Vector")
        rows = arr.shape[0] * arr.shape[1]
        expected = arr.reshape(rows) if arr.ndim == 2 else arr.reshape(rows, 3)
        np.testing.assert_array_equal(resolve(a.find("DataItem"), xdmf_path), expected)
    return attrs


# -- results -----------------------------------------------------------------------------
def hand_made(shift=0.0):
    """A curved 3 x 2 grid (nx != ny, so a transposition shows) and fields of
    every kind the writer meets."""
    s, t = np.meshgrid(np.linspace(0, 1, 4), np.linspace(0, 1, 3))
    vertices = np.stack([s + 0.3 * t, 0.5 * t + 0.1 * s**2], axis=-1)
    ny, nx = 2, 3
    rng = np.random.default_rng(3)
    u, v = rng.standard_normal((ny, nx)) + shift, rng.standard_normal((ny, nx))
    return Result(
        fields={
            "u": u,
            "v": v,
            "p": np.arange(6.0).reshape(ny, nx),
            "phi": rng.random((ny + 1, nx + 1)),
            "stress": rng.random((ny, nx, 3)),
            "label": np.arange(6, dtype=np.int32).reshape(ny, nx),
            "mask": np.ones((ny, nx), bool),
            "profile": np.linspace(0, 1, 7),
            "y": np.ones((ny, nx)),
            "small": np.ones((ny, nx), np.float32),
        },
        grid={"vertices": vertices, "x": vertices[:-1, :-1, 0], "y": vertices[:-1, :-1, 1]},
    )


def stokes_result():
    grid = StructuredGrid2D.rectangle(1.0, 0.5, 4, 3)
    flow = StokesFlow2D(
        grid, Newtonian(1.0), {s: NoSlip() for s in ("west", "east", "south", "north")}, body_force=(1.0, -2.0)
    )
    return flow.solve()


# -- tests -------------------------------------------------------------------------------
def test_hand_made_result(shared_dir):
    result = hand_made()
    h5_path, xdmf_path = save_xdmf(result, shared_dir / "hand.xdmf")
    assert (h5_path.name, xdmf_path.name) == ("hand.h5", "hand.xdmf")
    assert h5_path.is_file() and xdmf_path.is_file()
    root = parse(xdmf_path)
    grids = root.findall("Domain/Grid")
    assert len(grids) == 1 and grids[0].get("GridType") == "Uniform"
    attrs = check_grid(grids[0], result, xdmf_path)
    assert attrs["phi"].get("Center") == "Node"
    assert attrs["stress"].get("AttributeType") == "Vector"
    assert attrs["small"].find("DataItem").get("Precision") == "4"
    assert attrs["label"].find("DataItem").get("NumberType") == "Int"
    # The grid array "y" is shadowed by the field "y" and described under another name.
    np.testing.assert_array_equal(resolve(attrs["grid_y"].find("DataItem"), xdmf_path), result.grid["y"].ravel())
    np.testing.assert_array_equal(resolve(attrs["y"].find("DataItem"), xdmf_path), result.fields["y"].ravel())
    # Booleans are described as Int 0/1; 1-D profiles are not described, but named in a comment.
    assert attrs["mask"].find("DataItem").get("NumberType") == "Int"
    assert "profile" not in attrs and "/fields/profile" in xdmf_path.read_text()
    # velocity = (u, v, 0) per cell, stored.
    vel = attrs["velocity"]
    assert (vel.get("AttributeType"), vel.get("Center")) == ("Vector", "Cell")
    np.testing.assert_array_equal(
        resolve(vel.find("DataItem"), xdmf_path),
        np.stack([result["u"], result["v"], np.zeros((2, 3))], axis=-1).reshape(6, 3),
    )
    # The HDF5 file is the Result's own file.
    import granular

    loaded = granular.load(h5_path)
    np.testing.assert_array_equal(loaded["u"], result["u"])


def test_stokes_solve_cells_line_up_with_the_geometry(shared_dir):
    result = stokes_result()
    assert np.abs(result["u"]).max() > 0
    _, xdmf_path = save_xdmf(result, shared_dir / "stokes")
    grid = parse(xdmf_path).find("Domain/Grid")
    attrs = check_grid(grid, result, xdmf_path)
    assert set(result.fields) | {"x", "y", "volume", "velocity"} == set(attrs)
    # Cell (j, i) of the attributes is the quadrilateral of vertices
    # [j:j+2, i:i+2] of the geometry: its centre is the centroid x, y.
    # Cell k of the attributes is the quadrilateral k of the topology: its
    # centre is the centroid x, y.
    pts = resolve(grid.find("Geometry/DataItem"), xdmf_path)
    centres = pts[resolve(grid.find("Topology/DataItem"), xdmf_path)].mean(axis=1)
    np.testing.assert_allclose(resolve(attrs["x"].find("DataItem"), xdmf_path), centres[:, 0], atol=1e-14)
    np.testing.assert_allclose(resolve(attrs["y"].find("DataItem"), xdmf_path), centres[:, 1], atol=1e-14)
    vel = resolve(attrs["velocity"].find("DataItem"), xdmf_path)
    np.testing.assert_array_equal(vel[:, 0], result["u"].ravel())
    np.testing.assert_array_equal(vel[:, 1], result["v"].ravel())
    assert not vel[:, 2].any()


def test_write_xdmf_beside_a_saved_file_and_relative_references(shared_dir):
    result = hand_made()
    h5_path = result.save(shared_dir / "data" / "run.h5")
    xdmf_path = write_xdmf(h5_path)
    assert xdmf_path == shared_dir / "data" / "run.xdmf"
    # An XDMF elsewhere refers to the file relatively, and the pair can move.
    other = write_xdmf(h5_path, shared_dir / "views" / "run-view.xdmf")
    item = parse(other).find("Domain/Grid/Geometry/DataItem")
    assert item.text == "../data/run.h5:/xdmf/points"
    check_grid(parse(other).find("Domain/Grid"), result, other)
    moved = shared_dir / "moved"
    if COMM.rank == 0:
        moved.mkdir()
        shutil.copytree(shared_dir / "data", moved / "data")
        shutil.copytree(shared_dir / "views", moved / "views")
    COMM.Barrier()
    check_grid(parse(moved / "views" / "run-view.xdmf").find("Domain/Grid"), result, moved / "views" / "run-view.xdmf")


def test_time_series(shared_dir):
    steps = [(0.0, hand_made(0.0)), (0.5, hand_made(1.0)), (1.25, hand_made(2.0))]
    files, xdmf_path = save_xdmf_series(steps, shared_dir / "series")
    assert [f.name for f in files] == ["series_0000.h5", "series_0001.h5", "series_0002.h5"]
    assert xdmf_path.name == "series.xdmf"
    collection = parse(xdmf_path).find("Domain/Grid")
    assert (collection.get("GridType"), collection.get("CollectionType")) == ("Collection", "Temporal")
    grids = collection.findall("Grid")
    assert [float(g.find("Time").get("Value")) for g in grids] == [0.0, 0.5, 1.25]
    for g, (_, r), f in zip(grids, steps, files):
        assert g.find("Geometry/DataItem").text.startswith(f.name + ":")
        check_grid(g, r, xdmf_path)
    # The same from saved files.
    again = write_xdmf_series([(t, f) for (t, _), f in zip(steps, files)], shared_dir / "again.xdmf")
    assert ET.tostring(parse(again).find("Domain/Grid/Grid")) == ET.tostring(grids[0])


def test_only_rank_0_writes(shared_dir, monkeypatch):
    calls = []
    real = xdmf_module._write_atomic
    monkeypatch.setattr(xdmf_module, "_write_atomic", lambda root, path: (calls.append(path), real(root, path)))
    _, xdmf_path = save_xdmf(hand_made(), shared_dir / "ranks")
    counts = COMM.allgather(len(calls))
    assert counts[0] == 1 and sum(counts) == 1
    parse(xdmf_path)  # every rank sees the complete file on return


def test_errors_are_raised_on_every_rank(shared_dir, foreign_files):
    plain, text = foreign_files
    no_vertices = Result(fields={"u": np.ones((2, 3))}, grid={"x": np.ones((2, 3))})
    with pytest.raises(ValueError, match="vertices"):
        save_xdmf(no_vertices, shared_dir / "bad")
    assert not (shared_dir / "bad.h5").exists()
    h5_path = no_vertices.save(shared_dir / "novert.h5")
    with pytest.raises(ValueError, match="vertices"):
        write_xdmf(h5_path)
    with pytest.raises(ValueError, match="not a granular result"):
        write_xdmf(plain, shared_dir / "plain.xdmf")
    with pytest.raises(ValueError, match="not an HDF5 file"):
        write_xdmf(text, shared_dir / "text.xdmf")
    with pytest.raises(FileNotFoundError):
        write_xdmf(shared_dir / "missing.h5")
    with pytest.raises(ValueError, match="save_xdmf"):
        write_xdmf(hand_made(), shared_dir / "r.xdmf")
    with pytest.raises(ValueError, match="increase"):
        save_xdmf_series([(1.0, hand_made()), (1.0, hand_made())], shared_dir / "s")
    with pytest.raises(ValueError, match="empty"):
        save_xdmf_series([], shared_dir / "s")
    with pytest.raises(ValueError, match="not finite"):
        write_xdmf_series([(float("nan"), h5_path)], shared_dir / "s.xdmf")
    with pytest.raises(ValueError, match="step 1"):
        save_xdmf_series([(0.0, hand_made()), (1.0, no_vertices)], shared_dir / "s")
    COMM.Barrier()
    assert not any(p.name.endswith(".xdmf") for p in Path(shared_dir).iterdir())
