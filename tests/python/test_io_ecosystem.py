"""Output that other tools read: the XDMF files of granular.io.xdmf read back
with meshio (as ParaView and VisIt read them: a quadrilateral mesh, plain
HDF5 datasets), the units of the HDF5 datasets, and Result.to_xarray /
Result.to_dataframe.

Collective: under ``mpirun -n N python -m pytest`` every rank runs every
test; files live in a directory shared by all ranks and only rank 0 writes.
"""

from __future__ import annotations

import shutil
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest
from mpi4py import MPI

import granular
from granular.flow2d import Newtonian, NoSlip, StokesFlow2D, StructuredGrid2D
from granular.io import save_xdmf, save_xdmf_series, write_xdmf
from granular.result import UNITS, Result, load, unit_of

COMM = MPI.COMM_WORLD


# -- results ---------------------------------------------------------------------------------
def curved(shift: float = 0.0) -> Result:
    """A curved 3 x 2 grid (nx != ny: a transposition shows) with fields of
    every kind the writer meets."""
    s, t = np.meshgrid(np.linspace(0, 1, 4), np.linspace(0, 1, 3))
    vertices = np.stack([s + 0.3 * t, 0.5 * t + 0.1 * s**2], axis=-1)
    ny, nx = 2, 3
    rng = np.random.default_rng(7)
    centres = 0.25 * (vertices[:-1, :-1] + vertices[1:, :-1] + vertices[:-1, 1:] + vertices[1:, 1:])
    return Result(
        fields={
            "u": rng.standard_normal((ny, nx)) + shift,
            "v": rng.standard_normal((ny, nx)),
            "p": np.arange(6.0).reshape(ny, nx),
            "phi": rng.random((ny + 1, nx + 1)),
            "traction": rng.random((ny, nx, 2)),
            "stress": rng.random((ny, nx, 3)),
            "label": np.arange(6, dtype=np.int16).reshape(ny, nx),
            "mask": np.eye(2, 3, dtype=bool),
            "small": np.full((ny, nx), 0.5, np.float32),
            "wall_z": np.linspace(0, 1, 7),
        },
        grid={"vertices": vertices, "x": centres[..., 0], "y": centres[..., 1], "volume": np.ones((ny, nx))},
        diagnostics={"converged": True, "cells": ny * nx, "flux": 0.25, "profile": np.arange(3.0)},
    )


@pytest.fixture(scope="module")
def stokes():
    grid = StructuredGrid2D.rectangle(1.0, 0.5, 4, 3)
    flow = StokesFlow2D(
        grid, Newtonian(1.0), {s: NoSlip() for s in ("west", "east", "south", "north")}, body_force=(1.0, -2.0)
    )
    return flow.solve()


def profile() -> Result:
    y = np.linspace(0.0, 1.0, 6)
    return Result(
        fields={"u": 1 - y**2, "tau": 2 * y, "p": np.full(6, 3.0), "I": 0.1 * y, "phase": np.arange(6)},
        grid={"y": y},
        diagnostics={"flow_rate": 0.5, "static": False},
        history={"residual": np.array([1.0, 1e-9])},
    )


def cells_of(vertices):
    """The quadrilaterals of grid cells (j, i), as 4 corner coordinates,
    counter-clockwise from (i, j): the order the writer promises."""
    return np.stack([vertices[:-1, :-1], vertices[:-1, 1:], vertices[1:, 1:], vertices[1:, :-1]], axis=2)


# -- XDMF read by meshio -----------------------------------------------------------------------
def test_meshio_reads_a_stokes_solution(shared_dir, stokes):
    meshio = pytest.importorskip("meshio")
    h5_path, xdmf_path = save_xdmf(stokes, shared_dir / "stokes")
    mesh = meshio.read(xdmf_path)
    vertices = stokes.grid["vertices"]
    ny, nx = vertices.shape[0] - 1, vertices.shape[1] - 1
    # One block of nx ny quadrilaterals on the (nx + 1)(ny + 1) vertices.
    assert [block.type for block in mesh.cells] == ["quad"]
    assert len(mesh.cells[0].data) == nx * ny == 12
    np.testing.assert_array_equal(mesh.points[:, :2], vertices.reshape(-1, 2))
    assert not mesh.points[:, 2].any()
    # Cell k is the grid cell (j, i) = divmod(k, nx): its corners and its values.
    np.testing.assert_array_equal(mesh.points[mesh.cells[0].data][..., :2], cells_of(vertices).reshape(-1, 4, 2))
    for name in ("u", "v", "p", "speed", "viscosity", "x", "y", "volume"):
        np.testing.assert_array_equal(mesh.cell_data[name][0], stokes[name].ravel(), err_msg=name)
    velocity = mesh.cell_data["velocity"][0]
    assert velocity.shape == (12, 3)
    np.testing.assert_array_equal(velocity, np.stack([stokes["u"].ravel(), stokes["v"].ravel(), np.zeros(12)], 1))
    assert np.abs(stokes["u"]).max() > 0
    # The cell centres the solver reports lie inside their quadrilaterals: the
    # centroid of the corners equals them on this affine grid.
    corners = mesh.points[mesh.cells[0].data][..., :2].mean(axis=1)
    np.testing.assert_allclose(corners, np.stack([stokes["x"].ravel(), stokes["y"].ravel()], 1), atol=1e-14)
    # The HDF5 file is still the Result's file.
    back = load(h5_path)
    np.testing.assert_array_equal(back["u"], stokes["u"])
    assert set(back.fields) == set(stokes.fields)


def test_meshio_reads_every_kind_of_array(shared_dir):
    meshio = pytest.importorskip("meshio")
    result = curved()
    _, xdmf_path = save_xdmf(result, shared_dir / "curved.xdmf")
    mesh = meshio.read(xdmf_path)
    assert len(mesh.cells[0].data) == 6 and len(mesh.points) == 12
    np.testing.assert_array_equal(mesh.points[:, :2], result.grid["vertices"].reshape(-1, 2))
    cd, pd = mesh.cell_data, mesh.point_data
    np.testing.assert_array_equal(cd["p"][0], np.arange(6.0))
    np.testing.assert_array_equal(pd["phi"], result["phi"].ravel())  # node-centred
    np.testing.assert_array_equal(cd["stress"][0], result["stress"].reshape(6, 3))
    traction = cd["traction"][0]  # 2 components -> 3
    assert traction.shape == (6, 3) and not traction[:, 2].any()
    np.testing.assert_array_equal(traction[:, :2], result["traction"].reshape(6, 2))
    assert cd["small"][0].dtype == np.float32
    assert cd["label"][0].dtype == np.int32 and list(cd["label"][0]) == list(range(6))
    np.testing.assert_array_equal(cd["mask"][0], np.eye(2, 3).ravel())  # booleans as 0/1
    assert "wall_z" not in cd and "wall_z" not in pd  # a 1-D profile: not on the mesh
    assert "/fields/wall_z" in xdmf_path.read_text()  # but named in a comment


def test_plain_xdmf(shared_dir):
    """Nothing that a reader could choke on: a Quadrilateral topology, an
    XYZ geometry, and DataItems that are each one HDF5 dataset of exactly
    the declared Dimensions and type (no functions, no structured mesh)."""
    _, xdmf_path = save_xdmf(curved(), shared_dir / "plain")
    root = ET.parse(xdmf_path).getroot()
    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    grid = root.find("Domain/Grid")
    topology, geometry = grid.find("Topology"), grid.find("Geometry")
    assert (topology.get("TopologyType"), topology.get("NumberOfElements")) == ("Quadrilateral", "6")
    assert geometry.get("GeometryType") == "XYZ"
    items = root.findall(".//DataItem")
    assert len(items) == 2 + len(grid.findall("Attribute"))  # topology, geometry, one per attribute
    numpy_type = {("Float", "4"): "float32", ("Float", "8"): "float64", ("Int", "4"): "int32", ("Int", "8"): "int64"}
    with h5py.File(shared_dir / "plain.h5", "r") as f:
        for item in items:
            assert item.get("ItemType") in (None, "Uniform") and item.get("Format") == "HDF"
            assert not item.findall("DataItem")
            ref, dataset = item.text.strip().split(":")
            assert ref == "plain.h5"
            data = f[dataset]
            assert data.shape == tuple(int(n) for n in item.get("Dimensions").split()), dataset
            assert data.dtype.name == numpy_type[item.get("NumberType"), item.get("Precision")], dataset
    assert "Function" not in xdmf_path.read_text() and "2DSMesh" not in xdmf_path.read_text()


def test_write_xdmf_on_a_saved_file_and_moved(shared_dir):
    meshio = pytest.importorskip("meshio")
    result = curved()
    h5_path = result.save(shared_dir / "data" / "run.h5")
    with h5py.File(h5_path, "r") as f:
        assert "xdmf" not in f  # Result.save alone writes no XDMF view
    view = write_xdmf(h5_path, shared_dir / "views" / "run.xdmf")
    again = write_xdmf(h5_path, shared_dir / "views" / "run.xdmf")  # renews the view: same file
    assert view == again
    # The pair moves together: the reference is relative.
    moved = shared_dir / "moved"
    if COMM.rank == 0:
        shutil.copytree(shared_dir / "data", moved / "data")
        shutil.copytree(shared_dir / "views", moved / "views")
    COMM.Barrier()
    mesh = meshio.read(moved / "views" / "run.xdmf")
    np.testing.assert_array_equal(mesh.cell_data["u"][0], result["u"].ravel())
    back = load(moved / "data" / "run.h5")
    np.testing.assert_array_equal(back["u"], result["u"])
    assert set(back.fields) == set(result.fields)


def test_meshio_reads_a_time_series(shared_dir):
    meshio = pytest.importorskip("meshio")
    steps = [(0.0, curved(0.0)), (0.5, curved(1.0)), (1.25, curved(2.0))]
    files, xdmf_path = save_xdmf_series(steps, shared_dir / "series")
    assert [f.name for f in files] == ["series_0000.h5", "series_0001.h5", "series_0002.h5"]
    with meshio.xdmf.TimeSeriesReader(xdmf_path) as reader:
        points, cells = reader.read_points_cells()
        assert len(cells[0].data) == 6
        np.testing.assert_array_equal(points[:, :2], steps[0][1].grid["vertices"].reshape(-1, 2))
        for k, (t, r) in enumerate(steps):
            time, point_data, cell_data = reader.read_data(k)
            assert time == t
            np.testing.assert_array_equal(cell_data["u"][0], r["u"].ravel())
            np.testing.assert_array_equal(point_data["phi"], r["phi"].ravel())


def test_vtk_legacy_xdmf_reader(shared_dir, stokes):
    """ParaView's legacy "XDMF Reader" (VTK's vtkXdmfReader, Xdmf 2), which
    crashed on the XDMF function of the former velocity attribute. Runs where
    VTK is installed (pip install vtk)."""
    xdmf2 = pytest.importorskip("vtkmodules.vtkIOXdmf2")
    numpy_support = pytest.importorskip("vtkmodules.util.numpy_support")
    _, xdmf_path = save_xdmf(stokes, shared_dir / "vtk")
    reader = xdmf2.vtkXdmfReader()
    reader.SetFileName(str(xdmf_path))
    reader.Update()
    out = reader.GetOutputDataObject(0)
    ny, nx = stokes["u"].shape
    assert (out.GetNumberOfCells(), out.GetNumberOfPoints()) == (nx * ny, (nx + 1) * (ny + 1))
    assert {out.GetCellType(k) for k in range(out.GetNumberOfCells())} == {9}  # VTK_QUAD
    array = lambda name: numpy_support.vtk_to_numpy(out.GetCellData().GetArray(name))  # noqa: E731
    np.testing.assert_array_equal(array("u"), stokes["u"].ravel())
    np.testing.assert_array_equal(array("velocity")[:, 1], stokes["v"].ravel())
    points = numpy_support.vtk_to_numpy(out.GetPoints().GetData())
    np.testing.assert_array_equal(points[:, :2], stokes.grid["vertices"].reshape(-1, 2))


# -- units -------------------------------------------------------------------------------------
def test_unit_table():
    assert (unit_of("u"), unit_of("p"), unit_of("shear_rate"), unit_of("viscosity")) == ("m/s", "Pa", "1/s", "Pa s")
    assert (unit_of("theta"), unit_of("phi"), unit_of("I"), unit_of("y")) == ("m^2/s^2", "1", "1", "m")
    # Profiles taken somewhere, and the kinds named by the last words.
    assert (unit_of("wall_theta"), unit_of("bottom_r"), unit_of("reference_distance")) == ("m^2/s^2", "m", "m")
    assert (unit_of("wall_normal_stress"), unit_of("gas_superficial_velocity")) == ("Pa", "m/s")
    assert (unit_of("eyring_viscosity"), unit_of("viscosity_cap"), unit_of("z_centres")) == ("Pa s", "Pa s", "m")
    # Unknown: no unit rather than a guess.
    for name in ("volume", "mask", "T_prime", "V_mean", "label", "stress"):
        assert unit_of(name) is None, name
    assert all(isinstance(u, str) and u for u in UNITS.values())


def test_datasets_carry_units(shared_dir, stokes):
    path = stokes.save(shared_dir / "units.h5")
    with h5py.File(path, "r") as f:
        units = {f"{g}/{n}": f[g][n].attrs.get("units") for g in ("fields", "grid") for n in f[g]}
    assert units["fields/u"] == units["fields/v"] == units["fields/speed"] == "m/s"
    assert units["fields/p"] == "Pa" and units["fields/viscosity"] == "Pa s"
    assert units["grid/vertices"] == units["grid/x"] == units["grid/y"] == "m"
    assert units["grid/volume"] is None  # m^2 or m^3/rad: not known from the name
    h5_path, _ = save_xdmf(stokes, shared_dir / "units_view")
    with h5py.File(h5_path, "r") as f:
        assert f["xdmf/cell/u"].attrs["units"] == "m/s" and f["xdmf/cell/velocity"].attrs["units"] == "m/s"
        assert f["xdmf/points"].attrs["units"] == "m" and "units" not in f["xdmf/connectivity"].attrs


def test_units_of_a_profile_file(shared_dir):
    path = profile().save(shared_dir / "profile.h5")
    with h5py.File(path, "r") as f:
        assert f["grid/y"].attrs["units"] == "m" and f["fields/tau"].attrs["units"] == "Pa"
        assert f["fields/I"].attrs["units"] == "1" and "units" not in f["fields/phase"].attrs
    back = load(path)
    assert set(back.fields) == set(profile().fields)  # the attributes load as nothing else


# -- xarray and pandas -------------------------------------------------------------------------
def test_to_xarray_profile():
    xr = pytest.importorskip("xarray")
    r = profile()
    ds = r.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert dict(ds.sizes) == {"y": 6} and list(ds.indexes) == ["y"]
    np.testing.assert_array_equal(ds["y"].values, r["y"])
    for name in r.fields:
        assert ds[name].dims == ("y",)
        np.testing.assert_array_equal(ds[name].values, r[name])
    assert ds["u"].attrs["units"] == "m/s" and ds["y"].attrs["units"] == "m" and "units" not in ds["phase"].attrs
    assert ds.attrs["flow_rate"] == 0.5 and ds.attrs["static"] == 0  # booleans as 0/1
    assert "residual" not in ds  # histories stay in the Result
    np.testing.assert_array_equal(ds["u"].sel(y=1.0).values, 0.0)


def test_to_xarray_2d(stokes):
    pytest.importorskip("xarray")
    ds = stokes.to_xarray()
    ny, nx = stokes["u"].shape
    assert dict(ds.sizes) == {"j": ny, "i": nx, "j_node": ny + 1, "i_node": nx + 1}
    assert {"x", "y", "volume", "x_node", "y_node"} <= set(ds.coords)
    assert set(ds.data_vars) == set(stokes.fields)
    np.testing.assert_array_equal(ds["u"].values, stokes["u"])
    np.testing.assert_array_equal(ds["x"].values, stokes.grid["x"])
    np.testing.assert_array_equal(ds["y_node"].values, stokes.grid["vertices"][..., 1])
    assert ds["u"].dims == ("j", "i") and ds["x_node"].dims == ("j_node", "i_node")
    assert ds["p"].attrs["units"] == "Pa" and ds["x_node"].attrs["units"] == "m"
    assert ds.attrs["cells"] == ny * nx


def test_to_xarray_curved_keeps_every_array():
    pytest.importorskip("xarray")
    r = curved()
    ds = r.to_xarray()
    assert ds["phi"].dims == ("j_node", "i_node")
    assert ds["stress"].dims == ("j", "i", "stress_dim_2")
    assert ds["wall_z"].dims == ("wall_z_dim_0",)  # not on the grid: a dimension of its own
    np.testing.assert_array_equal(ds["mask"].values, r["mask"])


def test_to_xarray_without_xarray(monkeypatch):
    monkeypatch.setitem(sys.modules, "xarray", None)  # import xarray now raises ImportError
    with pytest.raises(ImportError, match="'xarray'.*pip install xarray"):
        profile().to_xarray()


def test_to_dataframe_profile():
    pd = pytest.importorskip("pandas")
    r = profile()
    df = r.to_dataframe()
    assert isinstance(df, pd.DataFrame)
    assert df.index.name == "y" and list(df.columns) == list(r.fields)
    np.testing.assert_array_equal(df.index.values, r["y"])
    np.testing.assert_array_equal(df["tau"].values, r["tau"])
    assert df["phase"].dtype.kind == "i"
    assert df.attrs["units"]["u"] == "m/s" and "phase" not in df.attrs["units"]
    with pytest.raises(ValueError, match="not a dimension"):
        r.to_dataframe(on="z")


def test_to_dataframe_2d(stokes):
    pytest.importorskip("pandas")
    ny, nx = stokes["u"].shape
    df = stokes.to_dataframe()
    assert list(df.index.names) == ["j", "i"] and len(df) == ny * nx
    assert {"x", "y", "volume", "u", "v", "p"} <= set(df.columns)
    # Row (j, i) is cell (j, i).
    j, i = 2, 1
    assert df.loc[(j, i), "u"] == stokes["u"][j, i] and df.loc[(j, i), "x"] == stokes.grid["x"][j, i]
    np.testing.assert_array_equal(df["p"].values, stokes["p"].ravel())
    nodes = stokes.to_dataframe(on="nodes")
    assert len(nodes) == (ny + 1) * (nx + 1) and list(nodes.columns) == ["x_node", "y_node"]
    vectors = curved().to_dataframe()
    assert {"stress_0", "stress_1", "stress_2", "traction_0", "traction_1"} <= set(vectors.columns)
    assert "wall_z" not in vectors.columns and "phi" not in vectors.columns


def test_granular_io_is_an_attribute():
    # The README's granular.io.save_xdmf(...) after a plain `import granular`.
    assert granular.io.save_xdmf is save_xdmf
