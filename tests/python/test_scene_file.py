"""Scene and sweep files (granular.io) and the commands behind them
(``granular run``, ``granular sweep``, ``granular bench``).

A file gives the same result as the Python call it stands for; every kind of
mistake gives SceneFileError naming the key; random and malformed files
(hypothesis) give SceneFileError and nothing else. Under mpirun every rank
runs every test: outputs that ranks share go to ``shared_dir``, inputs to
each rank's own ``tmp_path``.
"""

from __future__ import annotations

import inspect
import json
import math
import sys
import types
from pathlib import Path

import tomllib

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mpi4py import MPI

import granular
from granular import cli, io
from granular import rheology as rh
from granular.io.catalog import SCENES
from granular.io.schema import AnyOf, Choice, Field, Integer, Names, Number, NumberList, Table, Tagged
from granular.io.sweep_file import SWEEP_KEYS

SCENES_DIR = Path(__file__).resolve().parents[2] / "examples" / "scenes"
COMM = MPI.COMM_WORLD


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def shared(shared_dir: Path) -> Path:
    shared_dir.mkdir(parents=True, exist_ok=True)  # every rank: exist_ok makes it race-free
    return shared_dir


def same_result(a: granular.Result, b: granular.Result) -> None:
    assert a.keys() == b.keys()
    for name in a.keys():
        np.testing.assert_array_equal(a[name], b[name])
    timing = {"solve_time"}
    assert {k: v for k, v in a.diagnostics.items() if k not in timing} == {
        k: v for k, v in b.diagnostics.items() if k not in timing
    }
    assert a.meta["scene"] == b.meta["scene"]


# -- valid files give the Python call's result ------------------------------
SHEAR_BEADS = granular.materials.get("glass_beads_shear_cell").replace(mu_s=0.38, mu_2=0.64, I_0=0.279)
EXAMPLES = {
    "vertical_chute.toml": lambda: granular.VerticalChute(
        "glass_beads", half_width=0.02, geometry="slot", model="mu_i", wall="coulomb", wall_friction=0.53, cells=400
    ).solve(flow_rate=80.0),
    "inclined_chute.toml": lambda: granular.InclinedChute(
        "glass_beads", depth=0.01, angle=25.0, base="no_slip", cells=400
    ).solve(),
    "shear_cell.toml": lambda: granular.ShearCellProfile(
        SHEAR_BEADS,
        height=0.18,
        gap=0.04,
        velocity=0.1,
        pressure=500.0,
        lateral_ratio=1.0,
        cells=1600,
        sidewall=rh.SaturatingWallFriction(0.5, 0.01, 1.0),
    ).solve(),
}


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_example_scene_files_match_the_python_call(name):
    spec = io.read_scene(SCENES_DIR / name)
    assert spec.source == str(SCENES_DIR / name) and spec.output.endswith(".h5") and spec.plot.endswith(".png")
    same_result(io.run(spec), EXAMPLES[name]())


def test_free_discharge_scene_file_matches_the_python_call():
    """A 2D scene file (no plot: the fields go to the HDF5 file). The same
    solve twice: bit for bit on one rank; on several, MUMPS's parallel
    factorisation sums in a varying order, so to round-off (1e-10)."""
    spec = io.read_scene(SCENES_DIR / "silo_discharge.toml")
    assert spec.output.endswith(".h5") and spec.plot is None
    a = io.run(spec)
    b = granular.SiloDischarge(
        "glass_beads", geometry="planar", radius=0.015, height=0.045, orifice_radius=0.0025, cells=(4, 6, 20)
    ).solve(progress=False)
    if MPI.COMM_WORLD.size == 1:
        same_result(a, b)
        return
    assert a.keys() == b.keys() and a.meta["scene"] == b.meta["scene"]
    for name in a.keys():
        scale = max(float(np.max(np.abs(b[name]))), 1e-300)
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-10 * scale)
    assert a.diagnostics["discharge_rate"] == pytest.approx(b.diagnostics["discharge_rate"], rel=1e-10)


P_HOT = 0.95 * 1000.0 * 9.81 * 0.05 / 0.3  # silo_hopper slot with a wall band (test_temperature_chute)
VARIANTS = [
    (
        'scene = "VerticalChute"\n[parameters]\nhalf_width = 0.02\ngeometry = "pipe"\nmodel = "phi_closure"\n'
        'wall = "navier"\nslip_length_factor = 2\n[solve]\nflow_rate = 0.1\n',
        lambda: granular.VerticalChute(
            "glass_beads", half_width=0.02, geometry="pipe", model="phi_closure", wall="navier", slip_length_factor=2.0
        ).solve(flow_rate=0.1),
    ),
    (
        'scene = "VerticalChute"\n[parameters]\nwall = "no_slip"\n[solve]\nplug_velocity = 0.5\n',
        lambda: granular.VerticalChute(wall="no_slip").solve(plug_velocity=0.5),
    ),
    (
        'scene = "VerticalChute"\nparameters = {wall = {law = "TabulatedWallLaw", v = [0, 0.1, 1], '
        "mu = [0.4, 0.5, 0.6]}}\nsolve = {flow_rate = 80}\n",
        lambda: granular.VerticalChute(wall=rh.TabulatedWallLaw([0, 0.1, 1.0], [0.4, 0.5, 0.6])).solve(flow_rate=80.0),
    ),
    (
        'scene = "VerticalChute"\n[parameters]\nwall = {law = "GeneralizedWallLaw", mu_pw = 0.6}\n'
        "[solve]\nflow_rate = 80.0\n",
        lambda: granular.VerticalChute(wall=rh.GeneralizedWallLaw(0.6)).solve(flow_rate=80.0),
    ),
    (
        'scene = "VerticalChute"\n[parameters]\nmaterial = "silo_hopper"\nhalf_width = 0.05\n'
        'model = "granular_temperature"\nwall = "navier"\nwall_temperature = 1.0\ncells = 100\n'
        '[parameters.regularization]\neta_max = 9e7\ncap_form = "hard"\n'
        f"[solve]\npressure = {P_HOT!r}\n",
        lambda: granular.VerticalChute(
            "silo_hopper",
            half_width=0.05,
            model="granular_temperature",
            wall="navier",
            wall_temperature=1.0,
            cells=100,
            regularization=rh.Regularization(eta_max=9e7),
        ).solve(pressure=P_HOT),
    ),
    (
        'scene = "InclinedChute"\n[parameters]\nangle = 24\nz0 = 0.001\nbase = "navier"\n'
        '[parameters.material]\nname = "glass_beads"\nd = 1e-3\n',
        lambda: granular.InclinedChute(
            granular.materials.get("glass_beads").replace(d=1e-3), angle=24.0, z0=0.001, base="navier"
        ).solve(),
    ),
    (
        'scene = "ShearCellProfile"\n[parameters]\npressure = 50.0\ncells = 400\n'
        'material = {name = "glass_beads_shear_cell", mu_s = 0.38, mu_2 = 0.64, I_0 = 0.279}\n',
        lambda: granular.ShearCellProfile(SHEAR_BEADS, pressure=50.0, cells=400).solve(),
    ),
]


@pytest.mark.parametrize("text, direct", VARIANTS, ids=[f"variant{i}" for i in range(len(VARIANTS))])
def test_scene_file_variants_match_the_python_call(text, direct):
    same_result(io.run(io.parse_scene(text)), direct())


def test_spec_values_are_converted_and_nothing_is_built():
    spec = io.parse_scene(
        'scene = "VerticalChute"\n[parameters]\nhalf_width = 1\ncells = 50\nwall_friction = 0.5\n'
        '[solve]\nflow_rate = 3\n[output]\nfile = "a.h5"\n'
    )
    assert spec.parameters == {"half_width": 1.0, "cells": 50, "wall_friction": 0.5}
    assert isinstance(spec.parameters["half_width"], float)
    assert spec.solve == {"flow_rate": 3.0} and spec.output == "a.h5" and spec.plot is None
    assert isinstance(io.build(spec), granular.VerticalChute)


def test_schema_follows_the_scene_signatures():
    """Every schema key is a keyword of the scene; every keyword is in the
    schema or in its list of omitted ones (a new keyword must be added)."""
    for name, schema in SCENES.items():
        assert schema.cls.__name__ == name
        init = set(inspect.signature(schema.cls).parameters)
        solve = set(inspect.signature(schema.cls.solve).parameters) - {"self"}
        assert set(schema.parameters) | set(schema.omitted) == init, name
        assert set(schema.solve) == solve, name
        assert not set(schema.parameters) & set(schema.solve), name  # swept keys are told apart by name
        assert set(schema.one_of) <= set(schema.solve)


# -- each kind of mistake ---------------------------------------------------
VC = 'scene = "VerticalChute"\n'
ERRORS = {
    "unknown top-level key": (
        VC + "foo = 1\n",
        ["unknown key 'foo'", "at the top level", "allowed keys: scene, parameters, solve, output"],
    ),
    "unknown parameters key": (
        VC + "[parameters]\nwalll = 'coulomb'\n",
        ["unknown key 'walll'", "[parameters]", "did you mean 'wall'", "half_width"],
    ),
    "unknown solve key": (VC + "[solve]\nflowrate = 1.0\n", ["unknown key 'flowrate'", "[solve]", "flow_rate"]),
    "unknown output key": (
        VC + "[solve]\nflow_rate = 80.0\n[output]\nfil = 'a.h5'\n",
        ["unknown key 'fil'", "[output]", "allowed keys: file, plot"],
    ),
    "unknown wall-law key": (
        'scene = "ShearCellProfile"\n[parameters.sidewall]\nlaw = "ConstantWallFriction"\nmu_w = 0.3\nmu = 1\n',
        ["unknown key 'mu'", "[parameters.sidewall]", "mu_w"],
    ),
    "unknown material key": (
        'scene = "InclinedChute"\n[parameters.material]\nname = "glass_beads"\ndiameter = 1e-3\n',
        ["unknown key 'diameter'", "[parameters.material]", "rho_p"],
    ),
    "wrong type": (
        VC + "[parameters]\nhalf_width = 'wide'\n",
        ["[parameters] half_width", "expected a number in (0, inf) m", "got str 'wide'"],
    ),
    "boolean for a number": (VC + "[parameters]\nhalf_width = true\n", ["half_width", "got bool True"]),
    "float for an integer": (VC + "[parameters]\ncells = 400.0\n", ["cells", "expected an integer", "400.0"]),
    "table for a number": (VC + "[parameters.g]\nx = 1\n", ["[parameters] g", "expected a number", "dict"]),
    "out of range": ('scene = "InclinedChute"\n[parameters]\nangle = 95\n', ["angle = 95", "(0, 90) deg"]),
    "not finite": ('scene = "InclinedChute"\n[parameters]\ndepth = nan\n', ["depth = nan", "(0, inf)"]),
    "bad wall": (VC + "[parameters]\nwall = 'slippery'\n", ["wall = 'slippery'", "'coulomb', 'no_slip', 'navier'"]),
    "bad model": (VC + "[parameters]\nmodel = 'bingham'\n", ["model = 'bingham'", "'phi_closure'"]),
    "bad material": (VC + "[parameters]\nmaterial = 'sand'\n", ["material = 'sand'", "'glass_beads'"]),
    "bad scene": (
        'scene = "Hopper"\n',
        [
            "scene = 'Hopper'",
            "'VerticalChute', 'InclinedChute', 'ShearCellProfile', "
            "'MovingBed', 'Silo', 'FlatBottomSilo', 'SiloDischarge', 'VerticalChute2D'",
        ],
    ),
    "bad wall law": (
        'scene = "ShearCellProfile"\n[parameters]\nsidewall = {law = "Magic"}\n',
        ["[parameters.sidewall] law = 'Magic'", "'SaturatingWallFriction'"],
    ),
    "wall law without its constant": (
        'scene = "ShearCellProfile"\n[parameters]\n'
        'sidewall = {law = "SaturatingWallFriction", mu_inf = 0.5, zeta = 1}\n',
        ["missing key 'c'", "[parameters.sidewall]"],
    ),
    "bad TOML syntax": (VC + "[parameters\nhalf_width = 0.02\n", ["invalid TOML", "line 2"]),
    "duplicate key": (VC + "[parameters]\ncells = 4\ncells = 5\n", ["invalid TOML", "line 4"]),
    "missing scene": ("[parameters]\nhalf_width = 0.02\n", ["missing key 'scene'", "at the top level"]),
    "parameters not a table": (VC + "parameters = 3\n", ["[parameters] must be a table", "int 3"]),
    "two imposed quantities": (
        VC + "[solve]\nflow_rate = 1.0\npressure = 2.0\n",
        ["[solve]", "exactly one of flow_rate, plug_velocity, pressure", "got flow_rate, pressure"],
    ),
    "no imposed quantity": (VC, ["[solve]", "exactly one of", "got none"]),
    "empty output file": (VC + "[solve]\nflow_rate = 1.0\n[output]\nfile = ''\n", ["[output] file"]),
    "a sweep file": ('[sweep]\nscene = "VerticalChute"\n', ["sweep file", "granular sweep"]),
}


@pytest.mark.parametrize("case", sorted(ERRORS))
def test_scene_file_errors_name_the_key(case, tmp_path):
    text, expected = ERRORS[case]
    path = write(tmp_path, text)
    with pytest.raises(io.SceneFileError) as info:
        io.read_scene(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    for part in expected:
        assert part in message, (part, message)


def test_unreadable_and_non_text_files(tmp_path):
    with pytest.raises(io.SceneFileError, match="cannot read the file"):
        io.read_scene(tmp_path / "none.toml")
    with pytest.raises(io.SceneFileError, match="cannot read the file"):
        io.read_scene(tmp_path)  # a folder
    path = tmp_path / "binary.toml"
    path.write_bytes(b'scene = "\xff\xfe"\n')
    with pytest.raises(io.SceneFileError, match=r"not UTF-8 text \(byte 9"):
        io.read_scene(path)
    with pytest.raises(io.SceneFileError, match="nested too deeply"):
        io.parse_scene("x = " + "[" * 100_000)


def test_values_the_scene_rejects_name_the_file(tmp_path):
    assert issubclass(io.SceneFileError, ValueError)
    # iron_beads print no grain density: the scene says so
    spec = io.read_scene(write(tmp_path, VC + "[parameters]\nmaterial = 'iron_beads'\n[solve]\nflow_rate = 1.0\n"))
    with pytest.raises(io.SceneFileError, match=r"scene.toml: VerticalChute: material 'iron_beads' has no rho_p"):
        io.build(spec)
    # a constant-friction base is a Coulomb base, which an incline refuses
    spec = io.read_scene(
        write(tmp_path, 'scene = "InclinedChute"\n[parameters]\nbase = {law = "ConstantWallFriction", mu_w = 0.3}\n')
    )
    with pytest.raises(io.SceneFileError, match=r"scene.toml: InclinedChute.solve: base = 'coulomb'"):
        io.run(spec)
    # below the flow rate the wall band carries alone: the solve refuses it
    spec = io.read_scene(write(tmp_path, VC + "[parameters]\nwall_friction = 0.53\n[solve]\nflow_rate = 1.0\n"))
    with pytest.raises(io.SceneFileError, match=r"scene.toml: VerticalChute.solve: .*negative slip velocity"):
        io.run(spec)


# -- sweep files ------------------------------------------------------------
SWEEP = """
[sweep]
scene = "VerticalChute"
output = "{out}"
[sweep.parameters]
wall_friction = 0.53
[sweep.solve]
{solve}
[sweep.grid]
{grid}
"""


def sweep_text(out="s.h5", solve="", grid="half_width = [0.01, 0.02]\nflow_rate = [20, 150.0]") -> str:
    return SWEEP.format(out=out, solve=solve, grid=grid)


def chute(half_width: float, flow_rate: float) -> granular.Result:
    return granular.VerticalChute(half_width=half_width, wall_friction=0.53).solve(flow_rate=flow_rate)


def test_sweep_file_runs_like_the_python_sweep(tmp_path, shared_dir):
    out = shared(shared_dir)
    spec = io.read_sweep(write(tmp_path, sweep_text(out / "file.h5"), "sweep.toml"))
    grid = {"half_width": [0.01, 0.02], "flow_rate": [20.0, 150.0]}
    assert spec.grid == grid and spec.cases is None
    assert spec.names == ["half_width", "flow_rate"] and spec.output == str(out / "file.h5")
    sweep, table = io.run_sweep(spec, progress=False)
    python = granular.study.Sweep(chute, grid, out / "python.h5", progress=False)
    direct = python.run()
    assert sweep.keys == python.keys  # the same cases: the files can be compared case by case
    assert list(table["status"]) == ["ok", "ok", "failed", "ok"]  # (0.02, 20): below the band's own flow rate
    assert "negative slip velocity" in table["error"][2]
    cols = ["half_width", "flow_rate", "status", "shear_band_width", "slip_velocity", "evaluations"]
    assert table[cols].equals(direct[cols])
    same_result(sweep.result(half_width=0.01, flow_rate=150.0), chute(0.01, 150.0))
    COMM.Barrier()


def test_sweep_file_cases(tmp_path, shared_dir):
    out = shared(shared_dir) / "cases.h5"
    text = (
        f'[sweep]\nscene = "VerticalChute"\noutput = "{out}"\n[sweep.parameters]\nwall_friction = 0.53\n'
        "[[sweep.cases]]\nhalf_width = 0.01\nflow_rate = 150\n"
        "[[sweep.cases]]\nhalf_width = 0.02\nflow_rate = 60.0\n"
    )
    spec = io.read_sweep(write(tmp_path, text, "sweep.toml"))
    assert spec.grid is None and spec.names == ["half_width", "flow_rate"]
    assert spec.cases == [{"half_width": 0.01, "flow_rate": 150.0}, {"half_width": 0.02, "flow_rate": 60.0}]
    _, table = io.run_sweep(spec, progress=False)
    assert list(table["status"]) == ["ok", "ok"]
    assert table["shear_band_width"][1] == chute(0.02, 60.0).diagnostics["shear_band_width"]
    COMM.Barrier()


SWEEP_ERRORS = {
    "unknown key in [sweep]": (
        sweep_text() + "[sweep.extra]\n",
        ["unknown key 'extra'", "[sweep]", ", ".join(SWEEP_KEYS)],
    ),
    "unknown top-level key": (sweep_text() + "[other]\n", ["unknown key 'other'", "at the top level"]),
    "unknown swept key": (sweep_text(grid="width = [1.0]"), ["unknown key 'width'", "[sweep.grid]", "half_width"]),
    "unknown fixed key": (sweep_text(solve="rate = 1.0"), ["unknown key 'rate'", "[sweep.solve]"]),
    "swept and fixed": (
        sweep_text(grid="wall_friction = [0.5, 0.6]\nflow_rate = [80.0]"),
        ["[sweep.grid] wall_friction is swept and also fixed"],
    ),
    "bad swept value": (
        sweep_text(grid="half_width = [0.01, -1]\nflow_rate = [80.0]"),
        ["[sweep.grid] half_width[1] = -1", "(0, inf)"],
    ),
    "table swept": (
        sweep_text(grid="material = [{name = 'glass_beads'}]\nflow_rate = [80.0]"),
        ["[sweep.grid] material[0]", "tables and arrays cannot be swept"],
    ),
    "not an array": (
        sweep_text(grid="half_width = 0.01\nflow_rate = [80.0]"),
        ["[sweep.grid] half_width", "non-empty array"],
    ),
    "empty array": (sweep_text(grid="half_width = []\nflow_rate = [80.0]"), ["[sweep.grid] half_width"]),
    "repeated value": (
        sweep_text(grid="half_width = [0.01, 0.01]\nflow_rate = [80.0]"),
        ["[sweep.grid] half_width[1]", "more than once"],
    ),
    "empty grid": (sweep_text(solve="flow_rate = 1.0", grid=""), ["[sweep.grid] is empty"]),
    "two imposed quantities": (sweep_text(solve="pressure = 1.0"), ["exactly one of", "got flow_rate, pressure"]),
    "grid and cases": (sweep_text() + "[[sweep.cases]]\nhalf_width = 0.01\n", ["not both"]),
    "missing output": (sweep_text().replace('output = "s.h5"', ""), ["missing key 'output'", "[sweep]"]),
    "missing scene": (sweep_text().replace('scene = "VerticalChute"', ""), ["missing key 'scene'", "[sweep]"]),
    "bad retry": (
        sweep_text().replace('output = "s.h5"', 'output = "s.h5"\nretry_failed = 1'),
        ["[sweep] retry_failed", "boolean"],
    ),
    "a scene file": (VC, ["missing table [sweep]", "granular run"]),
}


@pytest.mark.parametrize("case", sorted(SWEEP_ERRORS))
def test_sweep_file_errors_name_the_key(case, tmp_path):
    text, expected = SWEEP_ERRORS[case]
    path = write(tmp_path, text, "sweep.toml")
    with pytest.raises(io.SceneFileError) as info:
        io.read_sweep(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    for part in expected:
        assert part in message, (part, message)


def test_sweep_cases_need_the_same_keys(tmp_path):
    text = (
        '[sweep]\nscene = "InclinedChute"\noutput = "s.h5"\n[[sweep.cases]]\nangle = 24\n'
        "[[sweep.cases]]\nangle = 25\ndepth = 0.02\n"
    )
    with pytest.raises(io.SceneFileError, match="case 2 has keys angle, depth; case 1 has angle"):
        io.parse_sweep(text)
    with pytest.raises(io.SceneFileError, match="case 2 repeats an earlier case"):
        io.parse_sweep(text.replace("\ndepth = 0.02", "").replace("angle = 25", "angle = 24.0"))


# -- the command line -------------------------------------------------------
def run_cli(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("name", ["vertical_chute.toml", "inclined_chute.toml", "shear_cell.toml"])
def test_cli_run_examples(name, shared_dir, monkeypatch, capsys):
    monkeypatch.chdir(shared(shared_dir))  # the files' outputs are relative to the working directory
    code, out, err = run_cli(capsys, "run", SCENES_DIR / name)
    assert code == 0, err
    spec = io.read_scene(SCENES_DIR / name)
    h5, png = Path(spec.output), Path(spec.plot)
    assert h5.is_file() and png.is_file() and png.stat().st_size > 10_000
    same_result(granular.load(h5), EXAMPLES[name]())
    if COMM.rank == 0:
        assert out.startswith(f"{spec.scene} from {SCENES_DIR / name}")
        assert f"wrote {h5}" in out and f"wrote {png}" in out
        assert spec.schema.summary[0] in out
    COMM.Barrier()


def test_cli_run_output_options_and_check(tmp_path, shared_dir, capsys):
    out = shared(shared_dir)
    scene = write(
        tmp_path, VC + "[parameters]\nwall_friction = 0.53\n[solve]\nflow_rate = 80.0\n[output]\nplot = 'never.png'\n"
    )
    code, stdout, err = run_cli(capsys, "run", scene, "--output", out / "r.h5", "--plot", out / "r.png")
    assert code == 0, err
    assert (out / "r.h5").is_file() and (out / "r.png").is_file() and not Path("never.png").exists()
    code, stdout, err = run_cli(capsys, "run", "--check", SCENES_DIR / "shear_cell.toml")
    assert code == 0 and err == ""
    assert stdout == ("" if COMM.rank else f"{SCENES_DIR / 'shear_cell.toml'}: a valid ShearCellProfile scene file\n")
    COMM.Barrier()


def test_cli_run_errors(tmp_path, capsys, monkeypatch):
    bad = write(tmp_path, VC + "[parameters]\nwall = 'slippery'\n")
    code, out, err = run_cli(capsys, "run", bad)
    assert code == 2 and out == ""
    if COMM.rank == 0:
        assert err.startswith(f"granular run: {bad}: [parameters] wall = 'slippery'") and "Traceback" not in err
    code, out, err = run_cli(capsys, "run", tmp_path / "missing.toml")
    assert code == 2
    # values the scene refuses, at build and at solve, are bad input too
    code, _, err = run_cli(capsys, "run", write(tmp_path, VC + "[solve]\nflow_rate = 1.0\n"))
    assert code == 2 and (COMM.rank or "a Coulomb wall needs mu_w" in err)
    code, _, err = run_cli(
        capsys, "run", write(tmp_path, VC + "[parameters]\nwall_friction = 0.53\n[solve]\nflow_rate = 1.0\n")
    )
    assert code == 2 and (COMM.rank or "negative slip velocity" in err)
    # a solver failure on valid input is not bad input: status 1

    def fail(spec):
        raise granular.SolverError("did not converge")

    monkeypatch.setattr(io, "run", fail)
    code, _, err = run_cli(capsys, "run", SCENES_DIR / "vertical_chute.toml")
    assert code == 1 and (COMM.rank or err == "granular run: SolverError: did not converge\n")


def test_cli_sweep(shared_dir, tmp_path, capsys):
    out = shared(shared_dir) / "sweep.h5"
    example = SCENES_DIR / "sweep_vertical_chute.toml"
    code, stdout, err = run_cli(capsys, "sweep", "--no-progress", example, "--output", out)
    assert code == 0, err
    table = io.make_sweep(io.read_sweep(example), out).table()
    assert len(table) == 9 and (table["status"] == "ok").all()
    with h5py.File(out, "r") as f:
        assert json.loads(f.attrs["parameters"]) == ["half_width", "wall_friction"]
    if COMM.rank == 0:
        assert f"9 cases, 9 ok, 0 failed -> {out}" in stdout and "shear_band_width" in stdout
    # run again: resumed, nothing to do, same table
    code, again, _ = run_cli(capsys, "sweep", "--no-progress", example, "--output", out)
    assert code == 0 and again == stdout
    code, stdout, _ = run_cli(capsys, "sweep", "--check", example)
    assert code == 0 and (COMM.rank or "a valid sweep of VerticalChute, 9 cases" in stdout)
    bad = write(tmp_path, sweep_text(grid="width = [1.0]"), "bad.toml")
    code, stdout, err = run_cli(capsys, "sweep", bad)
    assert code == 2 and (COMM.rank or err.startswith(f"granular sweep: {bad}: unknown key 'width'"))
    COMM.Barrier()


def test_cli_bench(monkeypatch, tmp_path, capsys):
    name = "granular.study.workprecision"
    monkeypatch.setitem(sys.modules, name, None)  # as if not installed
    code, _, err = run_cli(capsys, "bench", "--quick")
    assert code == 2 and (COMM.rank or "granular bench: the work-precision benchmark" in err)
    calls = []
    fake = types.ModuleType(name)
    fake.run = lambda out_dir, quick=False: calls.append((out_dir, quick))
    monkeypatch.setitem(sys.modules, name, fake)
    code, _, err = run_cli(capsys, "bench", "--out", tmp_path / "b", "--quick")
    assert code == 0, err
    assert calls == [(tmp_path / "b", True)]
    run_cli(capsys, "bench")
    assert calls[-1] == (Path("results/bench"), False)


# -- fuzzing: random and malformed files give SceneFileError, nothing else --
def toml_key(key: str) -> str:
    return json.dumps(key, ensure_ascii=False).replace("\x7f", "\\u007f")


def toml_value(value) -> str:
    """TOML for a value (tables inline): enough for the strategies below."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    if isinstance(value, str):
        return toml_key(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def toml_document(data: dict) -> str:
    return "".join(f"{toml_key(k)} = {toml_value(v)}\n" for k, v in data.items())


def schema_keys():
    """Every key the schema knows, at any depth, and every string choice."""
    keys, choices = set(), set()

    def walk(kind):
        if isinstance(kind, Choice):
            choices.update(kind.choices)
        elif isinstance(kind, AnyOf):
            for k in kind.kinds:
                walk(k)
        elif isinstance(kind, Table):
            for key, f in kind.fields.items():
                keys.add(key)
                walk(f.kind)
        elif isinstance(kind, Tagged):
            keys.add(kind.tag)
            choices.update(kind.variants)
            for fields in kind.variants.values():
                for key, f in fields.items():
                    keys.add(key)
                    walk(f.kind)

    for name, schema in SCENES.items():
        choices.add(name)
        for key, f in {**schema.parameters, **schema.solve}.items():
            keys.add(key)
            walk(f.kind)
    return sorted(keys), sorted(choices)


KEYS, CHOICES = schema_keys()
SECTIONS = ["scene", "parameters", "solve", "output", "sweep", "grid", "cases", "file", "plot", "retry_failed"]
key = st.one_of(st.sampled_from(KEYS + SECTIONS), st.text(max_size=8))
scalar = st.one_of(
    st.sampled_from(CHOICES),
    st.text(max_size=10),
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, 4, 0.02, 25.0, -1.0, 1e300]),
)
value = st.recursive(
    scalar, lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(key, inner, max_size=5)), max_leaves=12
)
# Documents shaped like scene and sweep files: the sections, then junk.
scene_like = st.fixed_dictionaries(
    {},
    optional={
        "scene": st.one_of(st.sampled_from(sorted(SCENES)), scalar),
        "parameters": st.dictionaries(key, value, max_size=6),
        "solve": st.dictionaries(key, value, max_size=3),
        "output": st.dictionaries(key, value, max_size=3),
    },
)
documents = st.one_of(
    scene_like,
    st.builds(lambda d, junk: {**d, **junk}, scene_like, st.dictionaries(key, value, max_size=2)),
    st.builds(
        lambda d, extra: {"sweep": {**d, **extra}},
        scene_like,
        st.fixed_dictionaries(
            {},
            optional={
                "grid": st.dictionaries(key, value, max_size=3),
                "cases": st.lists(st.dictionaries(key, value, max_size=3), max_size=3),
                "output": value,
                "retry_failed": value,
            },
        ),
    ),
    st.dictionaries(key, value, max_size=4),
)
_settings = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# Reading a file involves no MPI: one process fuzzes, not every rank.
_serial = pytest.mark.skipif(COMM.Get_size() > 1, reason="pure Python, no MPI: fuzzed serially")


def FUZZ(test):
    return _serial(_settings(test))


def only_scene_file_errors(data) -> None:
    for parse in (io.parse_scene, io.parse_sweep):
        try:
            spec = parse(data)
        except io.SceneFileError:
            continue
        assert spec.scene in SCENES


@FUZZ
@given(st.text(max_size=300))
def test_fuzz_random_text(text):
    only_scene_file_errors(text)


@FUZZ
@given(st.binary(max_size=300))
def test_fuzz_random_bytes(data):
    only_scene_file_errors(data)


@FUZZ
@given(documents)
def test_fuzz_structured_documents(data):
    text = toml_document(data)
    assert tomllib.loads(text) == data or any(isinstance(v, float) and math.isnan(v) for v in _leaves(data))
    only_scene_file_errors(text)
    for check in (io.scene_from_dict, io.sweep_from_dict):  # the parsed form directly, too
        try:
            check(data)
        except io.SceneFileError:
            pass


def valid(kind):
    """Values the kind accepts (drawn from its own description)."""
    if isinstance(kind, Number):
        return st.floats(
            None if kind.lo == -math.inf else kind.lo,
            None if kind.hi == math.inf else kind.hi,
            exclude_min=kind.lo_open and kind.lo > -math.inf,
            exclude_max=kind.hi_open and kind.hi < math.inf,
            allow_nan=False,
            allow_infinity=False,
        )
    if isinstance(kind, Integer):
        return st.integers(kind.lo, kind.hi)
    if isinstance(kind, Choice):
        return st.sampled_from(kind.choices)
    if isinstance(kind, AnyOf):
        return st.one_of([valid(k) for k in kind.kinds])
    if isinstance(kind, NumberList):
        return st.lists(valid(kind.item), min_size=kind.min_len, max_size=4)
    if isinstance(kind, Names):
        return st.dictionaries(st.text(max_size=6), valid(kind.value), max_size=3)
    if isinstance(kind, Table):
        return fields_of(kind.fields)
    if isinstance(kind, Tagged):
        return st.one_of(
            [
                st.builds(lambda d, n=name: {kind.tag: n, **d}, fields_of(fields))
                for name, fields in kind.variants.items()
            ]
        )
    raise AssertionError(f"no strategy for {kind}")


def fields_of(fields, junk=False):
    """Tables of these fields: the required ones and some optional ones."""

    def plausible(kind):
        return st.one_of(valid(kind), value) if junk else valid(kind)

    table = st.fixed_dictionaries(
        {k: plausible(f.kind) for k, f in fields.items() if f.required},
        optional={k: plausible(f.kind) for k, f in fields.items() if not f.required},
    )
    if junk:
        return st.builds(lambda d, extra: {**extra, **d}, table, st.dictionaries(key, value, max_size=1))
    return table


@st.composite
def scene_documents(draw, junk=False):
    """Scene files built from the schema: valid, or (junk) with wrong values and keys mixed in."""
    name = draw(st.sampled_from(sorted(SCENES)))
    schema = SCENES[name]
    doc = {"scene": name, "parameters": draw(fields_of(schema.parameters, junk))}
    if schema.groups:  # one key of each group of which exactly one is imposed
        imposed = [draw(st.sampled_from(group)) for group in schema.groups]
        doc["solve"] = draw(fields_of({k: Field(schema.solve[k].kind, required=True) for k in imposed}, junk))
    if draw(st.booleans()):
        doc["output"] = {"file": draw(st.text(min_size=1, max_size=8).filter(lambda t: "\0" not in t))}
    return doc


@st.composite
def sweep_documents(draw):
    """Valid sweep files: some scalar keys of [parameters] swept, the rest fixed."""
    doc = draw(scene_documents())
    schema = SCENES[doc["scene"]]
    scalar_keys = [k for k, f in schema.parameters.items() if not isinstance(f.kind, (Table, Tagged))]
    swept = draw(st.lists(st.sampled_from(scalar_keys), min_size=1, max_size=2, unique=True))
    scalar_value = {k: valid(schema.parameters[k].kind).filter(lambda v: not isinstance(v, dict)) for k in swept}
    grid = {
        k: draw(st.lists(scalar_value[k], min_size=1, max_size=3, unique_by=lambda v: json.dumps(v))) for k in swept
    }
    fixed = {k: v for k, v in doc["parameters"].items() if k not in swept}
    return {
        "sweep": {
            "scene": doc["scene"],
            "parameters": fixed,
            "solve": doc.get("solve", {}),
            "grid": grid,
            "output": "sweep.h5",
        }
    }


@FUZZ
@given(scene_documents())
def test_fuzz_valid_scene_files_are_accepted(doc):
    spec = io.parse_scene(toml_document(doc))
    assert spec.scene == doc["scene"] and spec.parameters.keys() == doc["parameters"].keys()
    assert spec.output == doc.get("output", {}).get("file")


@FUZZ
@given(sweep_documents())
def test_fuzz_valid_sweep_files_are_accepted(doc):
    spec = io.parse_sweep(toml_document(doc))
    assert spec.grid.keys() == doc["sweep"]["grid"].keys() and spec.output == "sweep.h5"


@FUZZ
@given(scene_documents(junk=True))
def test_fuzz_schema_keys_with_junk(doc):
    """Schema-shaped files with wrong values and unknown keys mixed in."""
    text = toml_document(doc)
    try:
        spec = io.parse_scene(text)
    except io.SceneFileError as err:
        assert str(err).startswith("<string>: ")
        return
    assert set(spec.parameters) <= set(SCENES[spec.scene].parameters)
    try:
        io.parse_sweep(toml_document({"sweep": {**doc, "output": "s.h5", "grid": {"cells": [4, 5]}}}))
    except io.SceneFileError:
        pass


def _leaves(value):
    if isinstance(value, dict):
        for v in value.values():
            yield from _leaves(v)
    elif isinstance(value, list):
        for v in value:
            yield from _leaves(v)
    else:
        yield value
