"""Sizes refused up front: a grid whose solve needs more memory than the
machine has (the 2D and 1D scenes, StokesFlow2D, StructuredGrid2D), and a
sweep of more than MAX_CASES cases (the Python API and sweep files), each
with a ValueError naming the size, before anything is allocated.

Under ``mpirun -n N python -m pytest`` every rank runs every test: a 2D
refusal is collective (the least available memory over the ranks), so
every rank must raise alike.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest
from mpi4py import MPI

import granular
from granular import _validate as _v
from granular.flow2d import Newtonian, NoSlip, StokesFlow2D, StructuredGrid2D, Velocity
from granular.flow2d import grid as grid_module
from granular.io import parse_sweep
from granular.io.schema import SceneFileError
from granular.study import Sweep
from granular.study import sweep as sweep_module

COMM = MPI.COMM_WORLD
MB = 10**6


@pytest.fixture
def memory(monkeypatch):
    """Set this process's available memory [bytes] (what /proc/meminfo
    would say, with no cgroup limit)."""

    def set_available(n: int) -> None:
        monkeypatch.setattr(_v, "_meminfo", lambda key: n)
        monkeypatch.setattr(_v, "_cgroup_room", lambda: None)

    return set_available


def refused(match_cells: str, fn) -> str:
    with pytest.raises(ValueError) as info:
        fn()
    text = str(info.value)
    assert match_cells in text and "is too large for this machine" in text, text
    assert "bytes" in text and "available" in text, text
    return text


# -- memory estimates -----------------------------------------------------------------
def test_estimates_grow_with_the_cells_and_the_unknowns():
    for unknowns in (3, 4):
        small, large = _v.solve_memory_2d(1000, unknowns), _v.solve_memory_2d(1_000_000, unknowns)
        assert large > 1000 * small  # N log N: more than in proportion
    assert _v.solve_memory_2d(10_000, 4) > _v.solve_memory_2d(10_000, 3)
    assert _v.solve_memory_1d(10**6) == 1000 * _v.solve_memory_1d(10**3)
    # The sizes of the reports: 2^28 cells of a 2D solve need tens of TB.
    assert _v.solve_memory_2d(2**28, 4) > 1e13


def test_available_memory_is_positive_and_at_most_the_physical_memory():
    room = _v.available_memory()
    physical = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    assert 0 < room <= physical
    assert _v.available_memory(COMM) <= room  # the least over the ranks


_MEASURE = """
import sys
from granular.flow2d import Newtonian, NoSlip, StokesFlow2D, StructuredGrid2D, Velocity

def peak():
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmHWM"))

n = int(sys.argv[1])
before = peak()
grid = StructuredGrid2D.rectangle(1.0, 1.0, n, n)
sides = {"west": NoSlip(), "east": NoSlip(), "south": NoSlip(), "north": Velocity(1.0, 0.0)}
StokesFlow2D(grid, Newtonian(1.0), sides, comm=__import__("mpi4py.MPI").MPI.COMM_SELF).solve(progress=False)
print(peak() - before)
"""


@pytest.mark.skipif(COMM.size > 1, reason="measures a child process, one rank")
def test_the_2d_estimate_covers_the_measured_peak_and_is_not_far_above():
    """A lid-driven cavity of 64 x 64 cells in a fresh process: the peak
    resident memory the solve adds is below the estimate, and the estimate
    within 3 times of it (generous, not a blanket refusal)."""
    n = 64
    out = subprocess.run(
        [sys.executable, "-c", _MEASURE, str(n)],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
    )
    measured = int(out.stdout.split()[-1])
    estimate = _v.solve_memory_2d(n * n, 3)
    assert measured < estimate < 3 * measured, (measured, estimate)


# -- 2D: scenes, solver and grid ------------------------------------------------------------
SCENES_2D = [
    ("Silo", lambda: granular.Silo(cells=(4096, 4096)), (4096, 4096), 4096 * 4096),
    ("FlatBottomSilo", lambda: granular.FlatBottomSilo(cells=(2048, 2048, 4096)), None, 4096 * 4096),
    ("VerticalChute2D", lambda: granular.VerticalChute2D(cells=(4096, 4096)), (4096, 4096), 4096 * 4096),
]


@pytest.mark.parametrize("name, make, cells, total", SCENES_2D, ids=[s[0] for s in SCENES_2D])
def test_2d_scenes_refuse_grids_beyond_the_memory(name, make, cells, total):
    """The largest grids the ranges allow need terabytes: refused at once
    (no grid built), on every rank."""
    if _v.solve_memory_2d(total, 4) <= _v.available_memory(COMM):
        pytest.skip("this machine has the memory for the largest grid")
    t0 = time.perf_counter()
    text = refused("cells = ", make)
    assert f"a 2D solve of {total} cells with 4 unknowns per cell" in text
    assert time.perf_counter() - t0 < 5.0  # up front: nothing of size ~total was allocated


def test_2d_scene_refusal_follows_the_available_memory(memory):
    """With 50 MB available, the silo's default 12 x 60 grid is built and a
    96 x 480 grid (about 5 GB) refused."""
    memory(50 * MB)
    assert granular.Silo(cells=(12, 60)).cells == (12, 60)
    refused("cells = (96, 480)", lambda: granular.Silo(cells=(96, 480)))
    refused("cells = (10, 40, 400)", lambda: granular.FlatBottomSilo(cells=(10, 40, 400)))
    refused("cells = (64, 400)", lambda: granular.VerticalChute2D(cells=(64, 400)))


def cavity(grid, comm=None):
    sides = {"west": NoSlip(), "east": NoSlip(), "south": NoSlip(), "north": Velocity(1.0, 0.0)}
    return StokesFlow2D(grid, Newtonian(1.0), sides, comm=comm)


def test_stokes_flow_refuses_before_building_its_solver(memory):
    grid = StructuredGrid2D.rectangle(1.0, 1.0, 200, 200)  # 40000 cells: about 1.4 GB for a solve
    memory(100 * MB)
    text = refused("cells = (200, 200)", lambda: cavity(grid))
    assert "a 2D solve of 40000 cells with 3 unknowns per cell" in text
    memory(10**12)
    small = StructuredGrid2D.rectangle(1.0, 1.0, 8, 8)
    memory(50 * MB)
    assert cavity(small).state().shape == (8, 8, 3)


def test_a_rank_short_of_memory_refuses_on_every_rank(memory):
    """The least available memory over the ranks decides: rank 0 has 20 MB,
    the others plenty; a 40 x 40 cavity (about 30 MB) is refused on all."""
    memory(20 * MB if COMM.rank == 0 else 10**13)
    grid = StructuredGrid2D.rectangle(1.0, 1.0, 40, 40)
    assert 20 * MB < _v.solve_memory_2d(1600, 3) < 10**13
    refused("cells = (40, 40)", lambda: cavity(grid, COMM))
    refused("cells = (48, 160)", lambda: granular.Silo(cells=(48, 160), comm=COMM))


def test_grid_refuses_before_any_array(memory, monkeypatch):
    """StructuredGrid2D.mapped refuses nx x ny cells whose geometry alone
    exceeds the memory before it makes its points."""

    def no_points(*args, **kwargs):
        raise AssertionError("graded_points called before the memory check")

    memory(1 * MB)
    monkeypatch.setattr(grid_module, "graded_points", no_points)
    text = refused("cells (nx, ny) = (100, 100)", lambda: StructuredGrid2D.rectangle(1.0, 1.0, 100, 100))
    assert "a 2D grid of 100 x 100 = 10000 cells" in text
    # 2^28 cells (16384 x 16384) on the real machine: over 100 GB of geometry.
    monkeypatch.undo()
    if 2**28 * _v.MEMORY_GRID_2D > _v.available_memory():
        refused("cells (nx, ny) = (16384, 16384)", lambda: StructuredGrid2D.rectangle(1.0, 1.0, 2**14, 2**14))


# -- 1D scenes ----------------------------------------------------------------------------
SCENES_1D = [
    ("VerticalChute", lambda n: granular.VerticalChute(wall_friction=0.5, cells=n)),
    ("InclinedChute", lambda n: granular.InclinedChute(cells=n)),
    ("ShearCellProfile", lambda n: granular.ShearCellProfile(cells=n)),
    ("MovingBed", lambda n: granular.MovingBed(cells=n)),
]


@pytest.mark.parametrize("name, make", SCENES_1D, ids=[s[0] for s in SCENES_1D])
def test_1d_scenes_refuse_grids_beyond_the_memory(name, make, memory):
    """With 1 MB available, 400 cells are built and 100000 refused (about
    77 MB)."""
    memory(1 * MB)
    assert make(400).cells == 400
    text = refused("cells = 100000", lambda: make(100_000))
    assert "a 1D solve of 100000 cells" in text


def test_1d_scenes_take_the_largest_cells_the_range_allows_on_this_machine():
    """10^6 cells (the top of the range) need well under a GB: accepted
    when the machine has it."""
    if _v.solve_memory_1d(1_000_000) > _v.available_memory():
        pytest.skip("this machine has less than a GB available")
    assert granular.InclinedChute(cells=1_000_000).cells == 1_000_000


# -- sweeps -------------------------------------------------------------------------------
def never(**case):
    raise AssertionError("no case may run")


def test_sweep_counts_the_cases_before_building_them(tmp_path):
    t0 = time.perf_counter()
    with pytest.raises(ValueError) as info:
        Sweep(never, {"a": range(10**5), "b": range(10**5)}, tmp_path / "s.h5")
    text = str(info.value)
    assert "10000000000 cases" in text and f"limit of {sweep_module.MAX_CASES} cases" in text
    assert "100000 a x 100000 b" in text
    with pytest.raises(ValueError, match=r"1\.000e\+30 cases"):
        Sweep(never, {"a": range(10**30)}, tmp_path / "s.h5")  # len() of the range overflows
    with pytest.raises(ValueError, match="more than the limit"):
        Sweep(never, {"a": [1, 2], "b": (i for i in range(10**12))}, tmp_path / "s.h5")
    with pytest.raises(ValueError, match="more than the limit"):
        Sweep(never, ({"a": i} for i in range(10**12)), tmp_path / "s.h5")
    assert time.perf_counter() - t0 < 20.0  # no 10^10 cases built


def test_sweep_limit_is_the_module_constant(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_module, "MAX_CASES", 12)
    assert len(Sweep(never, {"a": range(3), "b": [0.1, 0.2, 0.3, 0.4]}, tmp_path / "s.h5").cases) == 12
    with pytest.raises(ValueError, match="13 cases .*limit of 12 cases"):
        Sweep(never, {"a": range(13)}, tmp_path / "s.h5")
    with pytest.raises(ValueError, match="the product of 3 a x 5 b"):
        Sweep(never, {"a": range(3), "b": range(5)}, tmp_path / "s.h5")
    assert len(Sweep(never, [{"a": i} for i in range(12)], tmp_path / "s.h5").cases) == 12
    with pytest.raises(ValueError, match="13 cases"):
        Sweep(never, [{"a": i} for i in range(13)], tmp_path / "s.h5")


def long_grid_file(values: int, arrays: int = 4) -> str:
    """A sweep file of ``values`` ** ``arrays`` cases, a few kB long."""
    keys = ["half_width", "solid_fraction", "g", "grading"][:arrays]
    starts = {"half_width": 0.01, "solid_fraction": 0.5, "g": 9.0, "grading": 0.0}
    steps = {"half_width": 1e-4, "solid_fraction": 1e-3, "g": 1e-2, "grading": 1e-2}
    lines = [f"{k} = [{', '.join(f'{starts[k] + i * steps[k]:.4g}' for i in range(values))}]" for k in keys]
    return (
        '[sweep]\nscene = "VerticalChute"\noutput = "s.h5"\n[sweep.parameters]\nwall_friction = 0.53\n'
        "[sweep.solve]\nflow_rate = 150.0\n[sweep.grid]\n" + "\n".join(lines) + "\n"
    )


def test_sweep_file_of_1e8_cases_is_refused_naming_the_file():
    text = long_grid_file(100)
    assert len(text) < 4000
    with pytest.raises(SceneFileError) as info:
        parse_sweep(text, "big.toml")
    message = str(info.value)
    assert message.startswith("big.toml: [sweep.grid]") and "100000000 cases" in message
    assert "100 half_width x 100 solid_fraction x 100 g x 100 grading" in message
    assert f"limit of {sweep_module.MAX_CASES} cases" in message
    assert len(parse_sweep(long_grid_file(10, 2), "small.toml").grid) == 2


def test_sweep_check_on_the_command_line(tmp_path, monkeypatch, capsys):
    from granular import cli

    monkeypatch.chdir(tmp_path)
    (tmp_path / "big.toml").write_text(long_grid_file(100))
    code = cli.main(["sweep", "--check", "big.toml"])
    err = capsys.readouterr().err
    assert code == 2 and "MemoryError" not in err
    assert "100000000 cases" in err or COMM.rank > 0  # messages are printed on rank 0
    (tmp_path / "small.toml").write_text(long_grid_file(3, 2))
    assert cli.main(["sweep", "--check", "small.toml"]) == 0
    assert "9 cases" in capsys.readouterr().out or COMM.rank > 0
