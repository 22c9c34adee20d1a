"""Tests of granular.study.Sweep: parameter sweeps over MPI ranks, resumable.

Collective: under ``mpirun -n N python -m pytest`` every rank runs every test,
so sweep files go to a directory shared by all ranks (made by rank 0 and
broadcast) and every rank calls ``Sweep.run`` in the same order.
"""

from __future__ import annotations


import h5py
import numpy as np
import pandas as pd
import pytest
from mpi4py import MPI

import granular
from granular.study import Sweep, case_key

COMM = MPI.COMM_WORLD
GRID = {"b": [0.01, 0.02], "Q": [20.0, 60.0, 150.0]}  # (0.02, 20) is below the minimum flow rate


def chute(b: float, Q: float) -> granular.Result:
    return granular.VerticalChute(half_width=b, wall="coulomb", wall_friction=0.53).solve(flow_rate=Q)


class Counting:
    """A run callable that counts its calls on this rank."""

    def __init__(self, run):
        self.run, self.calls = run, 0

    def __call__(self, **case):
        self.calls += 1
        return self.run(**case)

    def total(self) -> int:
        return COMM.allreduce(self.calls)


def tagged(i: int) -> granular.Result:
    return granular.Result({"x": np.arange(3.0) * i}, diagnostics={"rank": COMM.rank, "twice": 2 * i})


def test_chute_sweep(shared_dir):
    sweep = Sweep(chute, GRID, shared_dir / "deep" / "chute.h5", progress=False)
    df = sweep.run()
    assert isinstance(df, pd.DataFrame) and len(df) == 6
    assert list(df.columns[:5]) == ["b", "Q", "status", "error", "time"]
    assert list(zip(df["b"], df["Q"])) == [(b, Q) for b in GRID["b"] for Q in GRID["Q"]]
    failed = (df["b"] == 0.02) & (df["Q"] == 20.0)
    assert df.loc[failed, "status"].item() == "failed"
    assert df.loc[failed, "error"].item().startswith("NegativeSlipError: ")
    assert "negative slip velocity" in df.loc[failed, "error"].item()
    assert (df.loc[~failed, "status"] == "ok").all() and df.loc[~failed, "error"].isna().all()
    assert np.isnan(df.loc[failed, "shear_band_width"].item())
    for _, row in df[~failed].iterrows():
        direct = chute(row["b"], row["Q"]).diagnostics
        assert row["shear_band_width"] == direct["shear_band_width"]
        assert row["evaluations"] == direct["evaluations"]
    assert "result_flow_rate" not in df  # no clash: the parameter is named Q
    assert (df["time"] > 0).all()
    with h5py.File(sweep.path, "r") as f:
        assert f.attrs["format"] == "granular.sweep" and f.attrs["format_version"] == 1
        assert set(f["cases"]) == set(sweep.keys)
        ok = f["cases"][case_key({"b": 0.01, "Q": 60.0})]
        assert ok.attrs["status"] == "ok" and set(ok) == {"meta", "grid", "fields", "diagnostics", "history"}
        bad = f["cases"][case_key({"b": 0.02, "Q": 20.0})]
        assert bad.attrs["error_type"] == "NegativeSlipError" and set(bad) == set()
    COMM.Barrier()


def test_results_load_back(shared_dir):
    sweep = Sweep(chute, GRID, shared_dir / "chute.h5", progress=False)
    sweep.run()
    direct = chute(0.02, 150.0)
    back = sweep.result(b=0.02, Q=150.0)
    assert back.keys() == direct.keys()
    for name in direct.keys():
        np.testing.assert_array_equal(back[name], direct[name])
    assert back.diagnostics["shear_band_width"] == direct.diagnostics["shear_band_width"]
    assert back.meta["scene"] == direct.meta["scene"]
    np.testing.assert_array_equal(sweep.load_case(case_key({"b": 0.01, "Q": 20.0}))["u"], chute(0.01, 20.0)["u"])
    with pytest.raises(ValueError, match="negative slip velocity"):
        sweep.result(b=0.02, Q=20.0)
    with pytest.raises(KeyError):
        sweep.result(b=0.03, Q=20.0)


def test_resume(shared_dir):
    path = shared_dir / "chute.h5"
    first = Sweep(chute, GRID, path, progress=False).run()
    again = Counting(chute)
    assert Sweep(again, GRID, path, progress=False).run().equals(first)
    assert again.total() == 0  # a finished sweep computes nothing, failed cases included
    more = Counting(chute)
    df = Sweep(more, dict(GRID, Q=GRID["Q"] + [100.0]), path, progress=False).run()
    assert more.total() == 2 and len(df) == 8  # only the new flow rate, for both widths
    assert df[df["Q"] != 100.0].reset_index(drop=True).drop(columns="time").equals(first.drop(columns="time"))
    retry = Counting(chute)
    Sweep(retry, GRID, path, progress=False, retry_failed=True).run()
    assert retry.total() == 1  # the failed case only


def test_killed_sweep_resumes(shared_dir):
    path, n = shared_dir / "killed.h5", COMM.size

    def dies(i: int) -> granular.Result:
        if i >= 2 * n:  # in the third round, on every rank
            raise KeyboardInterrupt
        return tagged(i)

    cases = {"i": list(range(3 * n + 1))}
    with pytest.raises(KeyboardInterrupt):  # not recorded as a failed case
        Sweep(dies, cases, path, progress=False).run()
    with h5py.File(path, "r") as f:
        assert len(f["cases"]) == 2 * n  # the first two rounds were kept
    COMM.Barrier()  # every rank has closed the file before rank 0 writes to it again
    rest = Counting(tagged)
    df = Sweep(rest, cases, path, progress=False).run()
    assert rest.total() == n + 1 and (df["status"] == "ok").all()
    assert df["twice"].tolist() == [2 * i for i in cases["i"]]


def test_mpi_spread_and_written_once(shared_dir, monkeypatch):
    opened = []
    real = h5py.File

    def counting(name, mode="r", *args, **kwargs):
        if mode != "r":
            opened.append(mode)
        return real(name, mode, *args, **kwargs)

    monkeypatch.setattr(h5py, "File", counting)
    cases = [{"i": i} for i in range(5)]
    df = Sweep(tagged, cases, shared_dir / "spread.h5").run()  # with a progress bar
    monkeypatch.undo()
    assert df["rank"].tolist() == [i % COMM.size for i in range(5)]
    assert df["twice"].tolist() == [0, 2, 4, 6, 8]
    frames = COMM.allgather(df)
    assert all(frame.equals(frames[0]) for frame in frames)
    writes = COMM.allgather(len(opened))
    assert writes[0] >= 1 and not any(writes[1:])  # only rank 0 writes


def test_bad_parameters(tmp_path):
    with pytest.raises(ValueError, match="at least one parameter"):
        Sweep(chute, {}, tmp_path / "s.h5")
    with pytest.raises(ValueError, match="non-empty list of dicts"):
        Sweep(chute, [], tmp_path / "s.h5")
    with pytest.raises(ValueError, match="'Q' has no values"):
        Sweep(chute, {"b": [0.01], "Q": []}, tmp_path / "s.h5")
    with pytest.raises(ValueError, match="'half width' is not a Python identifier"):
        Sweep(chute, {"half width": [0.01]}, tmp_path / "s.h5")
    with pytest.raises(ValueError, match="'b' has value .* expected a JSON scalar"):
        Sweep(chute, {"b": [[0.01]]}, tmp_path / "s.h5")
    with pytest.raises(ValueError, match="must be finite"):
        Sweep(chute, {"b": [float("nan")]}, tmp_path / "s.h5")
    with pytest.raises(ValueError, match="case 1 has parameters"):
        Sweep(chute, [{"b": 0.01, "Q": 60.0}, {"b": 0.01}], tmp_path / "s.h5")
    with pytest.raises(ValueError, match="more than once"):
        Sweep(chute, [{"b": 0.01}, {"b": 0.01}], tmp_path / "s.h5")


def test_bad_files(foreign_files, shared_dir):
    plain, text = foreign_files
    for path in (plain, text):
        with pytest.raises(ValueError, match="not a granular sweep"):  # on every rank
            Sweep(tagged, {"i": [0]}, path, progress=False).run()
    with h5py.File(plain, "r") as f:
        assert set(f) == {"u"}  # left untouched
    COMM.Barrier()
    Sweep(tagged, {"i": [0]}, shared_dir / "s.h5", progress=False).run()
    with pytest.raises(ValueError, match=r"over parameters \['i'\], not \['j'\]"):
        Sweep(lambda j: tagged(j), {"j": [0]}, shared_dir / "s.h5", progress=False).run()


def test_collective_mode_and_case_communicators(shared_dir):
    # mode "collective": one case at a time on all ranks (run may use the
    # communicator it is given); mode "cases": each case on COMM_SELF.
    def summed(i: int, comm) -> granular.Result:
        return granular.Result({"x": np.array([comm.allreduce(float(i))])}, diagnostics={"size": comm.Get_size()})

    cases = {"i": [1, 2, 3]}
    df = Sweep(summed, cases, shared_dir / "collective.h5", progress=False, mode="collective").run()
    assert (df["status"] == "ok").all() and (df["size"] == COMM.size).all()
    again = Sweep(summed, cases, shared_dir / "collective.h5", progress=False, mode="collective")
    assert [float(again.result(i=i)["x"][0]) for i in cases["i"]] == [COMM.size * i for i in cases["i"]]
    df = Sweep(summed, cases, shared_dir / "own.h5", progress=False).run()
    assert (df["size"] == 1).all()
    with pytest.raises(ValueError, match="mode"):
        Sweep(summed, cases, shared_dir / "x.h5", mode="everywhere")
