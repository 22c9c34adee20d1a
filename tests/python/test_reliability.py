"""Reliability (issue 15): no hang, no crash, no silent nonsense.

- Damaged result files: ``granular.load`` either returns exactly what was
  saved or raises a ValueError naming the file (CorruptFileError), for
  bytes changed all over a file, and never loops (HDF5 loops on a global
  heap collection whose free-space object claims 0 bytes).
- Uncaught exceptions on one of several ranks abort the MPI job.
- Collective entry points refuse parameters that differ between ranks.
- Results refuse +-inf in fields, grid arrays and diagnostic arrays.

Timeouts given to subprocess.run below are hang detectors only (a job that
waits forever would otherwise make the test hang instead of fail), not
limits on how fast the code must be: they are far above the seconds the
runs take.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mpi4py import MPI

import granular
from granular._collective import canonical_hash, require_all_same, require_same_on_all_ranks
from granular.errors import CorruptFileError
from granular.result import Result, checksum, load
from test_examples import clean_env as examples_clean_env

COMM = MPI.COMM_WORLD
serial_only = pytest.mark.skipif(COMM.Get_size() > 1, reason="launches its own processes")
needs_mpirun = pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
#: Hang detector for the child processes (see the module's docstring).
HANG_DETECTOR_S = 900


def clean_env() -> dict:
    """The environment for a child that must not join this process's MPI job
    (test_examples.clean_env), with one OpenMP thread."""
    env = examples_clean_env()
    env["OMP_NUM_THREADS"] = "1"
    return env


def run_script(code: str, tmp_path: Path, ranks: int = 1, args=()) -> subprocess.CompletedProcess:
    script = tmp_path / "script.py"
    script.write_text(textwrap.dedent(code))
    cmd = [sys.executable, str(script), *map(str, args)]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks)] + cmd
    return subprocess.run(cmd, capture_output=True, text=True, env=clean_env(), timeout=HANG_DETECTOR_S)


def make_result() -> Result:
    y = np.linspace(0.0, 1.0, 6)
    return Result(
        fields={
            "u": np.outer(y, np.arange(1.0, 4.0)),
            "p": 1e3 * (1.0 - y),
            "phase": np.array([0, 1, 1, 2, 0, 1]),
            "mask": y > 0.5,
        },
        grid={"y": y},
        diagnostics={
            "flow_rate": 0.25,
            "iterations": 12,
            "regime": "dense",
            "converged": True,
            "slip_length": math.inf,
            "wall_stress": np.array([1.5, 2.5]),
            "peak": np.array(3.0),
        },
        history={"residual": np.array([1.0, 1e-3, 1e-8])},
        meta={
            "scene": {"kind": "chute", "angle": 24.0},
            "parameters": {"mu_s": 0.38, "I0": 0.279},
            "model_level": "mu(I)",
            "solver_statistics": {"newton_its": 7},
        },
    )


def same(a: Result, b: Result, created: bool = True) -> bool:
    """Equal contents (dtype, shape and values of every array, every
    diagnostic with its type, the provenance; with its time of creation
    unless ``created`` is false: each rank makes its own Result)."""
    for part in ("fields", "grid", "history"):
        da, db = getattr(a, part), getattr(b, part)
        if set(da) != set(db):
            return False
        for n in da:
            if da[n].dtype != db[n].dtype or da[n].shape != db[n].shape or not np.array_equal(da[n], db[n]):
                return False
    if set(a.diagnostics) != set(b.diagnostics):
        return False
    for n, v in a.diagnostics.items():
        w = b.diagnostics[n]
        if isinstance(v, np.ndarray):
            if not (isinstance(w, np.ndarray) and v.dtype == w.dtype and v.shape == w.shape and np.array_equal(v, w)):
                return False
        elif not (type(v) is type(w) and v == w):
            return False

    def meta(r: Result) -> dict:
        return r.meta if created else {k: v for k, v in r.meta.items() if k != "created"}

    return meta(a) == meta(b)


# -- Result: +-inf refused like NaN ------------------------------------------------------------
@pytest.mark.parametrize("bad", [math.inf, -math.inf])
def test_result_refuses_inf_in_fields_and_grid(bad):
    with pytest.raises(ValueError, match=r"field 'p' contains [+-]inf \(1 of 3 values, the first at index \(2,\)\)"):
        Result({"p": np.array([1.0, 2.0, bad])})
    with pytest.raises(ValueError, match=r"grid array 'y' contains [+-]inf"):
        Result({"u": np.zeros(2)}, grid={"y": [0.0, bad]})
    with pytest.raises(ValueError, match=r"diagnostic 'wall_stress' contains [+-]inf"):
        Result({"u": np.zeros(2)}, diagnostics={"wall_stress": np.array([1.0, bad])})
    with pytest.raises(ValueError, match="field 'u' contains NaN and"):
        Result({"u": np.array([[np.nan, bad]])})


def test_result_keeps_infinite_scalar_diagnostics_nan_entries_and_histories():
    # A plug that slides without shearing has an infinite slip length: a
    # limit, not an overflow (granular.scenes.profiles.wall_diagnostics).
    from granular.scenes.profiles import wall_diagnostics

    diag = wall_diagnostics(np.linspace(0.0, 1.0, 5), np.full(5, 0.3), wall_shear_rate=0.0)
    assert diag["slip_length"] == math.inf
    r = Result(
        {"u": np.full(5, 0.3)},
        diagnostics=dict(diag, margin=-math.inf, fit_error=math.nan, stderr=np.array([0.1, math.nan])),
        history={"residual": np.array([1.0, math.inf, math.nan])},
    )
    assert r.diagnostics["slip_length"] == math.inf and r.diagnostics["margin"] == -math.inf


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from([0.0, 1.5, -2.0, math.inf, -math.inf, math.nan]), min_size=1, max_size=12))
def test_result_accepts_exactly_the_finite_fields(values):
    arr = np.array(values)
    if np.isfinite(arr).all():
        assert np.array_equal(Result({"u": arr}).fields["u"], arr)
    else:
        with pytest.raises(ValueError, match="field 'u' contains"):
            Result({"u": arr})


# -- result files: checksums, bounds, links ------------------------------------------------------
def test_saved_arrays_carry_checksums(shared_dir):
    r = make_result()
    path = r.save(shared_dir / "r.h5")
    with h5py.File(path, "r") as f:
        assert f.attrs["checksum"].startswith("sha256:")
        for group in ("fields", "grid", "history", "diagnostics"):
            for name, ds in f[group].items():
                assert ds.fletcher32 == (ds.ndim > 0), (group, name)  # scalars cannot be chunked
        assert f["fields/p"].attrs["units"] == "Pa"
        stored = f.attrs["checksum"]
    back = load(path)
    assert same(back, r, created=False) and checksum(back) == stored
    if COMM.Get_size() == 1:
        assert checksum(r) == stored


def data_offset(ds: h5py.Dataset) -> int:
    """Where the (first chunk of the) data of a dataset starts in its file."""
    return ds.id.get_chunk_info(0).byte_offset if ds.chunks else ds.id.get_offset()


def _flip_in_place(path: Path, offset: int) -> None:
    with open(path, "r+b") as fh:
        fh.seek(offset)
        byte = fh.read(1)
        fh.seek(offset)
        fh.write(bytes([byte[0] ^ 0xFF]))


def test_altered_array_or_attribute_raises_naming_the_file(shared_dir):
    r = make_result()
    path = r.save(shared_dir / "altered.h5")
    COMM.Barrier()
    if COMM.rank == 0:
        # A byte of the raw data of /fields/u: Fletcher-32 catches it.
        with h5py.File(path, "r") as f:
            offset = data_offset(f["fields/u"]) + 3
        data_flip = shared_dir / "data_flip.h5"
        shutil.copy(path, data_flip)
        _flip_in_place(data_flip, offset)
        # An attribute rewritten by another program: the checksum catches it.
        attr_change = shared_dir / "attr_change.h5"
        shutil.copy(path, attr_change)
        with h5py.File(attr_change, "r+") as f:
            f["diagnostics"].attrs["flow_rate"] = 0.26
            f["meta"].attrs["parameters"] = json.dumps({"mu_s": 0.39, "I0": 0.279})
        # A file written before the checksum existed is read without it.
        old = shared_dir / "old.h5"
        shutil.copy(path, old)
        with h5py.File(old, "r+") as f:
            del f.attrs["checksum"]
        # An earlier granular saved p = inf (now refused): the file is not
        # damaged, its contents are refused; with a checksum it was altered.
        for name, keep in (("old_inf.h5", False), ("new_inf.h5", True)):
            shutil.copy(path, shared_dir / name)
            with h5py.File(shared_dir / name, "r+") as f:
                f["fields/p"][2] = math.inf
                if not keep:
                    del f.attrs["checksum"]
    COMM.Barrier()
    with pytest.raises(CorruptFileError, match=r"data_flip\.h5 is corrupted: .*(checksum|filter)") as e:
        load(shared_dir / "data_flip.h5")
    assert isinstance(e.value, ValueError) and e.value.path == shared_dir / "data_flip.h5"
    with pytest.raises(CorruptFileError, match=r"attr_change\.h5 is corrupted: its contents do not match the checksum"):
        load(shared_dir / "attr_change.h5")
    assert same(load(shared_dir / "old.h5"), r, created=False)
    with pytest.raises(ValueError, match=r"old_inf\.h5 does not hold a valid Result: field 'p' contains \+inf") as e:
        load(shared_dir / "old_inf.h5")
    assert not isinstance(e.value, CorruptFileError)
    with pytest.raises(CorruptFileError, match=r"new_inf\.h5 is corrupted: its contents are not a valid Result"):
        load(shared_dir / "new_inf.h5")


def test_load_refuses_claims_beyond_the_file_and_links(shared_dir, tmp_path):
    r = make_result()
    path = r.save(shared_dir / "base.h5")
    COMM.Barrier()
    if COMM.rank == 0:
        huge = shared_dir / "huge.h5"
        shutil.copy(path, huge)
        with h5py.File(huge, "r+") as f:
            # Never written: a dataset of 8 TB that takes no room in the file.
            f["fields"].create_dataset("w", shape=(2**40,), dtype=float, chunks=(1024,))
        linked = shared_dir / "linked.h5"
        shutil.copy(path, linked)
        with h5py.File(linked, "r+") as f:
            f["fields/elsewhere"] = h5py.ExternalLink("base.h5", "/fields/u")
    COMM.Barrier()
    with pytest.raises(CorruptFileError, match=r"huge\.h5 is corrupted: /fields/w claims shape \(1099511627776,\)"):
        load(shared_dir / "huge.h5")
    with pytest.raises(CorruptFileError, match=r"linked\.h5 is corrupted: /fields/elsewhere is a ExternalLink"):
        load(shared_dir / "linked.h5")


def test_corrupt_error_pickles():
    import pickle

    e = pickle.loads(pickle.dumps(CorruptFileError(Path("a.h5"), "bad")))
    assert isinstance(e, CorruptFileError) and str(e) == "a.h5 is corrupted: bad" and e.path == Path("a.h5")


def _heap_object_size_offsets(data: bytes) -> list:
    """Offsets of the size fields of the objects of every global heap
    collection ("GCOL") of an HDF5 file with 8-byte lengths."""
    out, at = [], data.find(b"GCOL\x01\x00\x00\x00")
    while at >= 0:
        end = at + int.from_bytes(data[at + 8 : at + 16], "little")
        p = at + 16
        while p + 16 <= end:
            index = int.from_bytes(data[p : p + 2], "little")
            size = int.from_bytes(data[p + 8 : p + 16], "little")
            out.append(p + 8)
            if index == 0 or size == 0:
                break  # the free space: the rest of the collection
            p += 16 + -(-size // 8) * 8
        at = data.find(b"GCOL\x01\x00\x00\x00", at + 1)
    return out


_LOAD_FLIPPED = r"""
import json, sys
import numpy as np
import granular
from granular.result import load
sys.path.insert(0, sys.argv[3])
from test_reliability import same

original = load(sys.argv[1])
data = open(sys.argv[1], "rb").read()
target = sys.argv[2] + "/flipped.h5"
for offset, value in json.loads(open(sys.argv[2] + "/flips.json").read()):
    changed = bytearray(data)
    changed[offset] = value
    open(target, "wb").write(changed)
    print(json.dumps({"offset": offset, "start": True}), flush=True)
    try:
        outcome = {"kind": "same" if same(load(target), original) else "different"}
    except Exception as err:
        outcome = {"kind": "error", "type": type(err).__name__, "value_error": isinstance(err, ValueError),
                   "named": target in str(err), "message": str(err)[:300]}
    print(json.dumps(dict(outcome, offset=offset)), flush=True)
"""


@serial_only
@pytest.mark.slow
def test_load_of_byte_flipped_files_returns_the_data_or_raises(tmp_path):
    """About 150 copies of a result file, each with one byte changed: at
    evenly spaced offsets over the whole file (every byte value inverted),
    in the size of every object of its global heaps (set to 204, the change
    that made HDF5 loop forever) and in the data of every array. Each load
    returns exactly the saved data or raises a ValueError naming the file;
    none hangs or crashes (all in one child process, to see both)."""
    r = make_result()
    path = r.save(tmp_path / "result.h5")
    data = path.read_bytes()
    flips = {off: data[off] ^ 0xFF for off in range(0, len(data), max(1, len(data) // 100))}
    heap = _heap_object_size_offsets(data)
    assert len(heap) >= 10  # the meta, units and string diagnostics live there
    flips.update({off: 204 for off in heap if data[off] != 204})
    with h5py.File(path, "r") as f:
        for group in ("fields", "grid", "history"):
            for ds in f[group].values():
                flips[data_offset(ds) + 1] = 0x5A
    flips = sorted((off, v) for off, v in flips.items() if v != data[off])
    assert 100 <= len(flips) <= 170
    (tmp_path / "flips.json").write_text(json.dumps(flips))
    try:
        run = subprocess.run(
            [sys.executable, "-c", _LOAD_FLIPPED, str(path), str(tmp_path), str(Path(__file__).parent)],
            capture_output=True,
            text=True,
            env=clean_env(),
            timeout=HANG_DETECTOR_S,
        )
    except subprocess.TimeoutExpired as err:
        out = err.stdout or b""
        lines = (out.decode() if isinstance(out, bytes) else out).splitlines()
        pytest.fail(f"a load hung: the last one started was {lines[-1] if lines else 'the first'}")
    lines = [json.loads(line) for line in run.stdout.splitlines()]
    outcomes = [o for o in lines if "start" not in o]
    assert run.returncode == 0, (
        f"the child died (rc {run.returncode}) loading the file flipped at "
        f"{lines[-1] if lines else None}: {run.stderr[-2000:]}"
    )
    assert len(outcomes) == len(flips)
    wrong = [o for o in outcomes if o["kind"] == "different"]
    assert not wrong, f"loads returned altered data without an error: {wrong}"
    unclear = [o for o in outcomes if o["kind"] == "error" and not (o["value_error"] and o["named"])]
    assert not unclear, f"errors that are not a ValueError naming the file: {unclear}"
    by_offset = {o["offset"]: o for o in outcomes}
    assert all(by_offset[off]["kind"] == "error" for off in heap if off in by_offset and data[off] != 204)
    assert sum(o["type"] == "CorruptFileError" for o in outcomes if o["kind"] == "error") >= 40


# -- uncaught exceptions under MPI ----------------------------------------------------------------
def test_excepthook_only_on_several_ranks():
    from granular import _runtime

    installed = getattr(sys.excepthook, "_granular_abort", False)
    assert installed == (COMM.Get_size() > 1)
    assert _runtime.install_excepthook() == (COMM.Get_size() > 1)  # again: no second wrapper
    assert getattr(sys.excepthook, "_granular_abort", False) == installed


_RAISE_ON_RANK_ONE = """
import sys
import granular
from mpi4py import MPI

comm = MPI.COMM_WORLD
where = sys.argv[1]
if where == "barrier":
    if comm.rank == 1:
        raise RuntimeError("rank one fails before the barrier")
    comm.barrier()
elif where == "solve":
    from granular.flow2d import Newtonian, NoSlip, StokesFlow2D, StructuredGrid2D
    grid = StructuredGrid2D.rectangle(0.5, 1.0, 4, 8, periodic_x=True)
    flow = StokesFlow2D(grid, Newtonian(1.0), {"south": NoSlip(), "north": NoSlip()}, body_force=(1.0, 0.0))
    if comm.rank == 1:
        raise RuntimeError("rank one fails before the solve")
    flow.solve()
print("rank", comm.rank, "went on", flush=True)
"""


@serial_only
@needs_mpirun
@pytest.mark.parametrize("where", ["barrier", "solve"])
@pytest.mark.mpi
def test_exception_on_one_rank_aborts_the_job(tmp_path, where):
    r = run_script(_RAISE_ON_RANK_ONE, tmp_path, ranks=2, args=[where])
    assert r.returncode != 0
    assert f"rank one fails before the {where}" in r.stderr and "Traceback" in r.stderr
    assert "uncaught RuntimeError on rank 1 of 2" in r.stderr
    assert "rank 0 went on" not in r.stdout


@serial_only
def test_exception_on_one_rank_alone_is_an_ordinary_error(tmp_path):
    r = run_script(_RAISE_ON_RANK_ONE.replace("comm.rank == 1", "comm.rank == 0"), tmp_path, args=["barrier"])
    assert r.returncode == 1 and "RuntimeError: rank one fails" in r.stderr
    assert "MPI_Abort" not in r.stderr and "MPI_ABORT" not in r.stderr


# -- ranks that disagree ---------------------------------------------------------------------------
def test_canonical_hash_compares_values():
    h = canonical_hash
    assert h(2) == h(2.0) == h(np.int64(2)) == h(np.float64(2.0))
    assert h(0.1) == h(np.float64(0.1)) != h(0.1 + 2**-56)  # the next float
    assert h(math.nan) == h(float("nan")) and h(math.inf) != h(-math.inf)
    assert h({"a": 1, "b": [1, 2]}) == h({"b": (1, 2), "a": 1.0})
    assert h((10, 20)) != h((20, 10)) and h("10") != h(10) and h(True) != h(1) and h(None) != h(0)
    assert h(np.arange(4.0)) == h(np.arange(4.0)) != h(np.arange(4.0).reshape(2, 2))
    assert h(np.zeros(3)) != h(np.zeros(3, dtype=np.float32))
    assert h(granular.materials.get("silo_hopper")) == h(granular.materials.get("silo_hopper"))
    assert h(granular.materials.get("silo_hopper")) != h(granular.materials.get("silo_hopper").replace(d=1e-3))
    with pytest.raises(TypeError, match="memory address"):
        h(object())


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=4), inner, max_size=4),
    max_leaves=20,
)


@settings(max_examples=80, deadline=None)
@given(json_values)
def test_canonical_hash_of_a_copy_is_the_same(value):
    # What travels through JSON (a scene file, a sweep) hashes the same.
    assert canonical_hash(json.loads(json.dumps(value))) == canonical_hash(value)


def test_require_same_on_all_ranks_in_process():
    """Under mpirun -n N: values equal on all ranks pass, rank-dependent ones
    raise on every rank naming them; serially both pass."""
    require_same_on_all_ranks(COMM, "cells", (10, 20))
    require_all_same(None, {"cells": (10, 20), "outlet_velocity": 0.05})
    require_same_on_all_ranks(MPI.COMM_SELF, "cells", (10 + COMM.rank, 20))
    if COMM.Get_size() == 1:
        require_same_on_all_ranks(COMM, "cells", (10 + COMM.rank, 20))
        return
    with pytest.raises(
        ValueError,
        match=r"^the \d+ ranks of the communicator were given different values of cells: "
        r".* \(rank \d+ has cells = \(1\d, 20\)\)",
    ):
        require_same_on_all_ranks(COMM, "cells", (10 + COMM.rank, 20))
    with pytest.raises(ValueError, match=r"different values of outlet_velocity, ramp: "):
        require_all_same(
            COMM,
            {"cells": (10, 20), "outlet_velocity": 0.05 * (1 + COMM.rank), "ramp": [0.1, 1.0] if COMM.rank else [1.0]},
        )
    # A value one rank cannot encode: every rank raises (none is left waiting).
    with pytest.raises(TypeError, match="cannot be compared"):
        require_same_on_all_ranks(COMM, "solver", object() if COMM.rank == 0 else 1.0)
    COMM.Barrier()


_DISAGREE = """
import json
import granular
from mpi4py import MPI
from granular.study import Sweep

comm = MPI.COMM_WORLD
outcomes = []
try:
    granular.VerticalChute2D(cells=(8, 12 + 4 * comm.rank))
    outcomes.append("built")
except ValueError as err:
    outcomes.append("refused: " + str(err))

def run(a):
    return granular.Result({"u": [float(a)]})

try:  # rank 1 is given one more case
    Sweep(run, {"a": list(range(2 + comm.rank))}, "sweep.h5", progress=False).run()
    outcomes.append("swept")
except ValueError as err:
    outcomes.append("refused: " + str(err))
with open(f"outcomes-{comm.rank}.json", "w") as out:  # not stdout: mpirun interleaves the ranks' output
    json.dump(outcomes, out)
"""


@serial_only
@needs_mpirun
@pytest.mark.mpi
def test_ranks_given_different_parameters_refuse_instead_of_hanging(tmp_path):
    r = subprocess.run(
        ["mpirun", "-n", "2", sys.executable, "-c", textwrap.dedent(_DISAGREE)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=clean_env(),
        timeout=HANG_DETECTOR_S,
    )
    assert r.returncode == 0, r.stderr
    for rank in range(2):
        cells, sweep = json.loads((tmp_path / f"outcomes-{rank}.json").read_text())
        assert cells.startswith("refused: the 2 ranks of the communicator were given different values of cells:")
        assert cells.endswith(f"(rank {rank} has cells = (8, {12 + 4 * rank}))")
        assert sweep.startswith(
            "refused: the 2 ranks of the communicator were given different values of the sweep's cases:"
        )
    assert not (tmp_path / "sweep.h5").exists()  # refused before anything was written
