"""Tests of granular.result: the Result container and its HDF5 file.

Collective: under ``mpirun -n N python -m pytest`` every rank runs every test,
so files go to a directory shared by all ranks (made by rank 0 and broadcast)
and every rank calls ``save`` in the same order.
"""

from __future__ import annotations

import json
import os
from datetime import datetime, timezone

import h5py
import numpy as np
import pytest
from mpi4py import MPI

import granular
from granular.result import Result, load

COMM = MPI.COMM_WORLD


def make_result(**overrides) -> Result:
    y = np.linspace(0.0, 1.0, 5)
    parts = dict(
        fields={"u": np.outer(y, np.arange(3.0)), "phase": np.array([0, 1, 1, 2, 0])},
        grid={"y": y},
        diagnostics={
            "flow_rate": 0.25,
            "iterations": 12,
            "regime": "dense",
            "converged": True,
            "wall_stress": np.array([1.5, 2.5]),
        },
        history={"residual": np.array([1.0, 1e-3, 1e-8])},
        meta={
            "scene": {"kind": "chute", "geometry": {"angle": 24.0, "walls": [0.0, 1.0]}},
            "parameters": {"mu_s": 0.38, "mu_2": 0.64, "I0": 0.279},
            "model_level": "mu(I)",
            "regularization": {"kind": "bercovier", "eps": 1e-6},
            "solver_options": {"snes_rtol": 1e-10},
            "solver_statistics": {"newton_its": 7},
        },
    )
    parts.update(overrides)
    return Result(**parts)


def assert_same(a: Result, b: Result) -> None:
    for part in ("fields", "grid", "history"):
        da, db = getattr(a, part), getattr(b, part)
        assert list(da) == list(db)
        for name in da:
            assert da[name].dtype == db[name].dtype, (part, name)
            np.testing.assert_array_equal(da[name], db[name])
    assert set(a.diagnostics) == set(b.diagnostics)
    for name, value in a.diagnostics.items():
        if isinstance(value, np.ndarray):
            np.testing.assert_array_equal(value, b.diagnostics[name])
        else:
            assert b.diagnostics[name] == value and type(b.diagnostics[name]) is type(value), name
    # Two Results made at different moments differ in their creation time.
    drop = lambda meta: {k: v for k, v in meta.items() if k != "created"}  # noqa: E731
    assert drop(a.meta) == drop(b.meta)


def test_round_trip(shared_dir):
    r = make_result()
    path = r.save(shared_dir / "nested" / "chute.h5")  # parent made on demand
    assert path == shared_dir / "nested" / "chute.h5" and path.is_file()
    back = load(path)
    assert_same(r, back)
    assert back.meta["scene"]["geometry"]["walls"] == [0.0, 1.0]
    assert back.fields["phase"].dtype.kind == "i"
    assert back.diagnostics["converged"] is True


def test_file_layout(shared_dir):
    path = make_result().save(str(shared_dir / "layout.h5"))
    with h5py.File(path, "r") as f:
        assert f.attrs["format"] == "granular.result" and f.attrs["format_version"] == 1
        assert set(f) == {"meta", "grid", "fields", "diagnostics", "history"}
        assert set(f["meta"].attrs) == {
            "version",
            "created",
            "scene",
            "parameters",
            "model_level",
            "regularization",
            "solver_options",
            "solver_statistics",
            "model_selection",
        }
        assert json.loads(f["meta"].attrs["model_level"]) == "mu(I)"
        assert f["diagnostics"].attrs["flow_rate"] == 0.25
        assert f["diagnostics/wall_stress"].shape == (2,)
        assert f["fields/u"].shape == (5, 3)


def test_file_written_once(shared_dir):
    path = make_result().save(shared_dir / "once.h5")
    assert path == shared_dir / "once.h5"
    make_result().save(shared_dir / "once.h5")  # overwriting leaves one file too
    # save returns on every rank only after rank 0 has renamed the file.
    assert sorted(os.listdir(shared_dir)) == ["once.h5"]


def test_meta_defaults_and_lookup():
    r = Result({"u": [1.0, 2.0]}, grid={"y": [0.0, 1.0]})
    assert r.meta["version"] == granular.__version__
    assert datetime.fromisoformat(r.meta["created"]).utcoffset() == timezone.utc.utcoffset(None)
    assert r.meta["scene"] == {} and r.meta["model_level"] is None
    np.testing.assert_array_equal(r["u"], [1.0, 2.0])
    np.testing.assert_array_equal(r["y"], [0.0, 1.0])
    assert "u" in r and "y" in r and "p" not in r
    assert r.keys() == ["u", "y"]
    with pytest.raises(KeyError, match="available.*'u'.*'y'"):
        r["p"]
    assert "u: (2,) float64" in repr(r)


@pytest.mark.parametrize("how", ["unstorable_diagnostic", "h5py_error"])
def test_save_is_atomic(shared_dir, monkeypatch, how):
    path = make_result().save(shared_dir / "r.h5")
    before = path.read_bytes()
    bad = make_result(fields={"u": np.zeros((2, 2))})
    seen_during_write = []
    if how == "unstorable_diagnostic":
        bad.diagnostics["solver"] = object()  # bypasses validation; h5py cannot store it
        error, match = TypeError, None
    else:
        create = h5py.Group.create_dataset

        def failing(self, name, *args, **kwargs):
            if name == "u":  # after the file has been opened and partly written
                seen_during_write.extend(os.listdir(shared_dir))
                raise OSError("disk full")
            return create(self, name, *args, **kwargs)

        monkeypatch.setattr(h5py.Group, "create_dataset", failing)
        error, match = OSError, "disk full"
    with pytest.raises(error, match=match):  # on every rank, not only rank 0
        bad.save(path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert os.listdir(shared_dir) == ["r.h5"]
    if COMM.rank == 0 and how == "h5py_error":
        assert any(".tmp-" in name for name in seen_during_write)  # it wrote to a temp file
    assert_same(load(path), make_result())


def test_nan_rejected():
    with pytest.raises(ValueError, match="field 'u'.*NaN"):
        Result({"u": np.array([0.0, np.nan])})
    with pytest.raises(ValueError, match="grid array 'y'.*NaN"):
        Result({"u": np.zeros(2)}, grid={"y": [0.0, float("nan")]})
    Result({"u": np.zeros(2)}, history={"residual": [1.0, np.nan]})  # histories may diverge


@pytest.mark.parametrize("name", ["", "a/b", "/u", ".", 3])
def test_bad_names_rejected(name):
    with pytest.raises(ValueError, match="name .* is invalid"):
        Result({name: np.zeros(2)})
    with pytest.raises(ValueError, match="name .* is invalid"):
        Result({"u": np.zeros(2)}, diagnostics={name: 1.0})


def test_bad_values_rejected():
    with pytest.raises(ValueError, match="diagnostic 'solver'"):
        Result({"u": np.zeros(2)}, diagnostics={"solver": object()})
    with pytest.raises(ValueError, match="field 'u' has dtype"):
        Result({"u": np.array(["a", "b"])})
    with pytest.raises(ValueError, match="history 'residual' must be 1-D"):
        Result({"u": np.zeros(2)}, history={"residual": np.zeros((2, 2))})
    with pytest.raises(ValueError, match="meta entry 'parameters' is not JSON"):
        Result({"u": np.zeros(2)}, meta={"parameters": {"mu": np.float32(0.4)}})
    with pytest.raises(ValueError, match="unknown meta entries"):
        Result({"u": np.zeros(2)}, meta={"paramters": {}})


def test_load_rejects_other_files(foreign_files, shared_dir):
    plain, text = foreign_files
    with pytest.raises(ValueError, match="not a granular result"):
        load(plain)
    with pytest.raises(ValueError, match="not a granular result"):
        load(text)
    with pytest.raises(FileNotFoundError):
        load(shared_dir / "missing.h5")


def test_every_1d_scene_reports_the_wall_diagnostics():
    # The diagnostics every 1D solve carries (issue: 1D fully developed flows).
    from granular import rheology

    need = {
        "shear_band_width",
        "shear_band_width_95",
        "slip_velocity",
        "slip_length",
        "flow_rate",
        "wall_shear_stress",
        "wall_normal_stress",
        "I_min",
        "I_max",
    }
    d = 4e-3
    beads = granular.materials.get("glass_beads_shear_cell").replace(
        mu_s=0.38,
        mu_2=0.64,
        I_0=0.279,
        temperature={"rho": 1500.0, "eta_0": 1.0, "k_0": 1.0, "theta_star": 10.0, "mu": 0.4},
    )
    side = rheology.SaturatingWallFriction(0.5, 0.01, 1.0)
    cell = dict(height=45 * d, gap=10 * d, velocity=0.1, pressure=500.0, sidewall=side)
    results = [
        granular.VerticalChute(wall_friction=0.5).solve(flow_rate=30.0),
        granular.VerticalChute(model="phi_closure", wall_friction=0.5).solve(flow_rate=80.0),
        granular.VerticalChute(
            "silo_hopper",
            half_width=0.05,
            model="granular_temperature",
            wall="no_slip",
            wall_temperature=1.0,
            cells=100,
        ).solve(pressure=0.95 * 1000 * 9.81 * 0.05 / 0.3),
        granular.InclinedChute().solve(),
        granular.InclinedChute(
            "dem_yield_stress", depth=0.02, angle=25.5, z0=1e-3, model="yield_stress", cells=60
        ).solve(),
        granular.ShearCellProfile(beads, **cell).solve(),
        granular.ShearCellProfile(beads, model="granular_temperature", cells=200, **cell).solve(),
    ]
    for r in results:
        assert need <= set(r.diagnostics), (r.meta["scene"]["scene"], need - set(r.diagnostics))
        assert r.meta["solver_statistics"], r.meta["scene"]["scene"]
        assert 0 <= r.diagnostics["shear_band_width"] and r.diagnostics["I_min"] <= r.diagnostics["I_max"]
        assert r.diagnostics["flow_rate"] > 0
