"""Validated inputs: one catalogue of types and ranges (granular._validate)
behind the Python constructors and the scene files alike; wrong types and
values named; inputs whose arithmetic would overflow refused up front;
scenes outside the continuum model's validity refused, outside the
calibration warned about; tension in the 2D silo flagged; the silos'
collective entry points checked across MPI ranks."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
from mpi4py import MPI

import granular
from granular import _validate as _v
from granular import io
from granular import rheology as rh
from granular.errors import CalibrationWarning, ParameterTypeError, TensionWarning
from granular.io.catalog import SCENES
from test_reliability import HANG_DETECTOR_S, clean_env

COMM = MPI.COMM_WORLD
serial_only = pytest.mark.skipif(COMM.Get_size() > 1, reason="launches its own processes")
GLASS = granular.materials.get("glass_beads")


# -- one source: the constructors and the scene files refuse alike ------------
def outside(spec):
    """Values just outside a spec's range (empty: no finite bound)."""
    spec = spec.spec if isinstance(spec, _v.Maybe) else spec
    if isinstance(spec, _v.Integer):
        return [spec.lo - 1, spec.hi + 1]
    if not isinstance(spec, _v.Real):
        return []
    out = []
    if math.isfinite(spec.lo):
        out.append(spec.lo if spec.lo_open else float(np.nextafter(spec.lo, -math.inf)))
    if math.isfinite(spec.hi):
        out.append(spec.hi if spec.hi_open else float(np.nextafter(spec.hi, math.inf)))
    return out


def cases(table):
    return [
        (scene, name, value)
        for scene, specs in table.items()
        if scene in SCENES
        for name, spec in specs.items()
        for value in outside(spec)
    ]


PARAMETER_CASES = cases(_v.SCENES)
#: A valid value for a key of each group of imposed solve keys.
IMPOSED = {"flow_rate": 80.0, "froude": 0.5, "pressure_gradient": 1000.0, "pressure": 1000.0}


def completed(scene: str, name: str, value) -> dict:
    """The solve keywords: ``name = value`` and one valid key of each other
    group of which one must be given."""
    given = {name: value}
    for group in SCENES[scene].groups:
        if name not in group:
            key = next(k for k in group if k in IMPOSED)
            given[key] = IMPOSED[key]
    return given


def toml(scene: str, parameters: dict, solve: dict) -> str:
    lines = [f'scene = "{scene}"', "[parameters]"] + [f"{k} = {v!r}" for k, v in parameters.items()]
    return "\n".join(lines + ["[solve]"] + [f"{k} = {v!r}" for k, v in solve.items()]) + "\n"


@pytest.mark.parametrize("scene, name, value", PARAMETER_CASES, ids=[f"{s}-{n}-{v!r}" for s, n, v in PARAMETER_CASES])
def test_constructor_and_scene_file_refuse_the_same_values(scene, name, value):
    """Every bounded parameter of every scene, just outside its range: the
    constructor and the scene file both refuse it, naming it and stating
    the same range (the spec's)."""
    spec = _v.SCENES[scene][name]
    spec = spec.spec if isinstance(spec, _v.Maybe) else spec
    with pytest.raises(ValueError) as direct:
        getattr(granular, scene)(**{name: value})
    solve = {}
    for group in SCENES[scene].groups:  # a valid [solve], so that only the parameter is wrong
        key = next(k for k in group if k in IMPOSED)
        solve[key] = IMPOSED[key]
    with pytest.raises(io.SceneFileError) as from_file:
        io.parse_scene(toml(scene, {name: value}, solve))
    for message in (str(direct.value), str(from_file.value)):
        assert name in message
        assert spec.range in message, (spec.range, message)


SOLVE_CASES = cases(_v.SOLVE)


@pytest.mark.parametrize("scene, name, value", SOLVE_CASES, ids=[f"{s}-{n}-{v!r}" for s, n, v in SOLVE_CASES])
def test_solve_and_scene_file_refuse_the_same_values(scene, name, value):
    spec = _v.SOLVE[scene][name]
    spec = spec.spec if isinstance(spec, _v.Maybe) else spec
    given = completed(scene, name, value)
    small = {"VerticalChute": {"wall_friction": 0.5}, "VerticalChute2D": {"cells": (4, 4)}}.get(scene, {})
    with pytest.raises(ValueError) as direct:
        getattr(granular, scene)(**small).solve(**given)
    with pytest.raises(io.SceneFileError) as from_file:
        io.parse_scene(toml(scene, {}, given))
    for message in (str(direct.value), str(from_file.value)):
        assert name in message and spec.range in message, (spec.range, message)


def test_negative_gravity_is_refused_everywhere():
    """The case that started the catalogue: the scene file refused negative
    gravity, the constructor returned negative pressures."""
    for scene in ("InclinedChute", "VerticalChute", "ShearCellProfile", "MovingBed"):
        with pytest.raises(ValueError, match=r"g = -9.81 is outside its valid range \[1e-06, 100000\] m/s\^2"):
            getattr(granular, scene)(g=-9.81)
    with pytest.raises(io.SceneFileError, match=r"\[parameters\] g = -9.81 .*\[1e-06, 100000\] m/s\^2"):
        io.parse_scene('scene = "InclinedChute"\n[parameters]\ng = -9.81\n')


def test_scene_file_wall_law_constants_follow_the_laws():
    """A wall law's constant the law refuses is refused by the file too
    (SaturatingWallFriction's mu_inf must be > 0)."""
    with pytest.raises(ValueError, match="mu_inf = 0"):
        rh.SaturatingWallFriction(0.0, 0.01, 1.0)
    with pytest.raises(io.SceneFileError, match=r"mu_inf = 0.0 is outside its valid range: a number in \[1e-30"):
        io.parse_scene(
            'scene = "ShearCellProfile"\n[parameters.sidewall]\nlaw = "SaturatingWallFriction"\n'
            "mu_inf = 0.0\nc = 0.01\nzeta = 1.0\n"
        )


# -- a scene file for every scene the command line runs ---------------------------
SCENES_DIR = __import__("pathlib").Path(__file__).resolve().parents[2] / "examples" / "scenes"
EXAMPLE_FILES = sorted(p for p in SCENES_DIR.glob("*.toml") if not p.name.startswith("sweep_"))


def test_every_scene_has_a_valid_example_file(capsys):
    """examples/scenes has a scene file for each scene of the catalogue, and
    `granular run --check` accepts each."""
    from granular import cli

    named = {io.read_scene(p).scene: p for p in EXAMPLE_FILES}
    assert set(named) == set(SCENES)
    for path in EXAMPLE_FILES:
        assert cli.main(["run", "--check", str(path)]) == 0
        out, err = capsys.readouterr()
        assert err == "" and (COMM.rank or out == f"{path}: a valid {io.read_scene(path).scene} scene file\n")


def same_result(a: granular.Result, b: granular.Result) -> None:
    assert a.keys() == b.keys()
    for name in a.keys():
        np.testing.assert_array_equal(a[name], b[name])
    skip = {"solve_time"}
    assert {k: v for k, v in a.diagnostics.items() if k not in skip} == {
        k: v for k, v in b.diagnostics.items() if k not in skip
    }
    assert a.meta["scene"] == b.meta["scene"]


CHEAP = {
    "moving_bed.toml": lambda: granular.MovingBed(
        "moving_bed",
        half_width=0.05,
        geometry="slot",
        wall=1.05,
        cells=200,
        gas=rh.ErgunLaw(eta_g=1e-5, rho_g=1.0, d=1e-3),
    ).solve(froude=0.5, pressure_gradient=2000.0),
    "vertical_chute_2d.toml": lambda: granular.VerticalChute2D(
        "silo_hopper", half_width=0.02, height=0.4, wall_temperature=0.5, cells=(8, 20)
    ).solve(pressure=2000.0, progress=False),
}


@pytest.mark.parametrize("name", sorted(CHEAP))
def test_cheap_example_files_run_like_the_python_call(name):
    same_result(io.run(io.read_scene(SCENES_DIR / name)), CHEAP[name]())


# -- types and names ------------------------------------------------------------
TYPE_CASES = [
    (lambda: granular.VerticalChute(wall="navier", slip_length_factor="abc"), "slip_length_factor", "str"),
    (lambda: granular.VerticalChute(regularization="yes"), "regularization", "str"),
    (lambda: granular.VerticalChute(cells="10"), "cells", "str"),
    (lambda: granular.VerticalChute(cells=True), "cells", "bool"),
    (lambda: granular.VerticalChute(cells=400.0), "cells", "float"),
    (lambda: granular.InclinedChute(angle=True), "angle", "bool"),
    (lambda: granular.InclinedChute(material=3), "material", "int"),
    (lambda: granular.ShearCellProfile(sidewall="rough"), "sidewall", "str"),
    (lambda: granular.Silo(cells=(12.5, 60)), "cells[0]", "float"),
    (lambda: granular.FlatBottomSilo(cells="5, 15, 100"), "cells", "str"),
    (lambda: granular.dem.StochasticWall().run(0.5, grains=2.7), "grains", "float"),
    (lambda: rh.MuI(0.38, 0.64, 0.279).well_posed_window(samples=2.5), "samples", "float"),
    (lambda: rh.MuI(None, 0.64, 0.279), "mu_s", "NoneType"),
    (lambda: rh.ConstantWallFriction("0.3"), "mu_w", "str"),
    (lambda: rh.Regularization(gd_min="1e-3"), "gd_min", "str"),
    (lambda: rh.MuI(0.38, 0.64, 0.279).mu("abc"), "I", "str"),
    (lambda: rh.ErgunLaw().pressure_gradient(None, 0.5), "U", "NoneType"),
    (lambda: GLASS.replace(d="0.5 mm"), "d", "str"),
]


@pytest.mark.parametrize("make, name, given", TYPE_CASES, ids=[c[1] + "-" + c[2] for c in TYPE_CASES])
def test_wrong_types_raise_parameter_type_error_naming_the_parameter(make, name, given):
    with pytest.raises(ParameterTypeError) as info:
        make()
    assert isinstance(info.value, TypeError) and isinstance(info.value, ValueError)
    message = str(info.value)
    assert message.startswith(name) or f" {name} " in message or f"{name} =" in message, message
    assert given in message, message


def test_wrong_values_name_their_parameter():
    with pytest.raises(ValueError, match=r"wall_temperature = 'hot' is not one of 'insulated'"):
        granular.VerticalChute("silo_hopper", model="granular_temperature", wall="navier", wall_temperature="hot")
    with pytest.raises(ValueError, match=r"grading = nan is outside its valid range \[0, 10\]"):
        granular.InclinedChute(grading=math.nan)
    # d = -1 used to be reported as a missing f (the default f is built from d)
    with pytest.raises(ValueError, match=r"^d = -1 is outside its valid range"):
        rh.YieldStressModel(d=-1)
    with pytest.raises(ValueError, match=r"^mu = 0.3 is outside its valid range \(mu_y, inf\)"):
        rh.YieldStressModel(mu_y=0.4, mu=0.3)


def test_material_values_are_checked_at_construction_and_replace():
    with pytest.raises(ValueError, match=r"material 'glass_beads': d = -1 is outside its valid range"):
        GLASS.replace(d=-1)
    with pytest.raises(ValueError, match="rho_p = 0 is outside its valid range"):
        GLASS.replace(rho_p=0)
    with pytest.raises(ValueError, match="phi_min = 0.9 and phi_max = 0.83: phi_min < phi_max is needed"):
        GLASS.replace(phi_min=0.9)
    with pytest.raises(ValueError, match="mu_s = 0.7 and mu_2 = 0.64"):
        GLASS.replace(mu_s=0.7, mu_2=0.64)
    with pytest.raises(ValueError, match="has no field 'diameter'"):
        GLASS.replace(diameter=1e-3)
    with pytest.raises(ValueError, match="temperature lacks eta_0, k_0, theta_star, mu"):
        GLASS.replace(temperature={"rho": 1000.0})
    with pytest.raises(ValueError, match=r"wall_friction_deg\['wood'\] = 95"):
        GLASS.replace(wall_friction_deg={"wood": 95.0})
    with pytest.raises(ValueError, match=r"yield_stress: mu = 0.3 is outside its valid range \(mu_y, inf\)"):
        GLASS.replace(yield_stress={"mu_y": 0.4, "mu": 0.3})
    with pytest.raises(ValueError, match="d = 0"):
        granular.materials.Material(name="m", description="", source="", d=0.0)
    # valid values pass, as floats
    m = GLASS.replace(d=1, rho_p=np.float64(2600.0))
    assert m.d == 1.0 and type(m.d) is float and type(m.rho_p) is float


def test_mu_of_i_domain_and_limits():
    jop = rh.MuI(0.38, 0.64, 0.279)
    assert jop.mu(math.inf) == 0.64 and jop.dmu_dI(math.inf) == 0.0
    np.testing.assert_array_equal(jop.mu(np.array([0.0, math.inf])), [0.38, 0.64])
    with pytest.raises(ValueError, match=r"I = -1.0 is outside its valid range \[0, inf\)"):
        jop.mu(-1)
    with pytest.raises(ValueError, match="I = nan"):
        jop.mu(math.nan)
    with pytest.raises(ValueError, match="grows without bound"):
        rh.LinearMuI(1.0, 2.0).mu(math.inf)  # an unbounded law has no value there
    with pytest.raises(ValueError, match=r"mu\(I\) is infinite at I = 1e\+300"):
        rh.MuI(0.38, 0.64, 0.279, 0.05).mu(1e300)  # overflow, not inf
    assert rh.MuI(0.38, 0.64, 0.279, 0.05).dmu_dI(math.inf) == 0.05
    # a refusal in the law's own terms names the inputs
    with pytest.raises(ValueError, match=r"shear_rate cannot be evaluated at these tau, p: mu_star = 1"):
        rh.InertialRheology(jop, 1e-3, 2500.0).shear_rate(100.0, 100.0)


# -- inputs whose arithmetic overflows, refused up front ---------------------------
def test_inputs_that_would_give_non_finite_results_are_refused():
    # z0 = 1e308 gave p = inf in every cell
    with pytest.raises(ValueError, match=r"z0 = 1e\+308 is outside its valid range \[0, depth\]"):
        granular.InclinedChute(z0=1e308)
    assert np.isfinite(granular.InclinedChute(z0=0.01, cells=50).solve()["p"]).all()  # z0 = depth: allowed
    # a pipe at b = mu_w = Q = 1e-320 gave u = inf
    tiny = 1e-320
    with pytest.raises(ValueError, match=r"wall_friction = 1e-320 is outside its valid range \[0.001, 10\]"):
        granular.VerticalChute(geometry="pipe", half_width=tiny, wall_friction=tiny).solve(flow_rate=tiny)
    with pytest.raises(ValueError, match=r"half_width = 1e-320 m is too small for grains of d = 0.0005 m"):
        granular.VerticalChute(geometry="pipe", half_width=tiny, wall_friction=0.5)
    with pytest.raises(ValueError, match=r"flow_rate = 1e-320 is outside its valid range \[1e-09, 1e\+09\]"):
        granular.VerticalChute(geometry="pipe", wall_friction=0.5).solve(flow_rate=tiny)


# -- physical validity --------------------------------------------------------------
def test_channels_narrower_than_a_few_grains_are_refused():
    d = GLASS.d
    with pytest.raises(ValueError, match=r"half_width = 1e-300 m is too small for grains of d = 0.0005 m"):
        granular.VerticalChute(half_width=1e-300)
    with pytest.raises(
        ValueError,
        match=r"half_width .* d = 0.0005 m: the slot's width 2 half_width is 3.8 d, "
        r"below the 4 grains",
    ):
        granular.VerticalChute(half_width=1.9 * d)
    granular.VerticalChute(half_width=2 * d, wall_friction=0.5)  # 4 grains across: accepted
    with pytest.raises(ValueError, match="the pipe's diameter 2 half_width"):
        granular.VerticalChute(geometry="pipe", half_width=d)
    with pytest.raises(ValueError, match="depth .* the layer's depth is 2 d"):
        granular.InclinedChute(depth=2 * d)
    with pytest.raises(ValueError, match="outlet_radius .* the outlet's diameter"):
        granular.Silo(outlet_radius=0.004)  # 2.7 grains of 3 mm across
    with pytest.raises(ValueError, match="half_width .* d = 0.001 m"):
        granular.MovingBed(half_width=1e-3)
    with pytest.raises(ValueError, match="gap .* below the 1 grains"):
        granular.ShearCellProfile(gap=0.4 * d)
    with pytest.warns(CalibrationWarning, match="the gap 0.001 m is 2 grains wide"):
        granular.ShearCellProfile(gap=2 * d)


def test_inertial_numbers_above_the_calibration_warn():
    pipe = granular.VerticalChute(geometry="pipe", wall="no_slip", cells=100)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CalibrationWarning)
        assert pipe.solve(flow_rate=0.1).diagnostics["I_max"] < 1.0
    with pytest.warns(CalibrationWarning, match=r"VerticalChute \(pipe, mu_i\): the inertial number reaches I = 5"):
        r = pipe.solve(flow_rate=10.0)
    assert r.diagnostics["I_max"] > 1.0


# -- the 2D silo: tension flagged, friction angles finite or explained -------------
@pytest.fixture(scope="module")
def fast_silo():
    """A coarse silo discharged fast (2 m/s): the outlet pulls (p < 0)."""
    silo = granular.Silo(cells=(4, 16), outlet_velocity=2.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = silo.solve(levels=1, progress=False)
    return silo, r, caught


def test_silo_tension_is_flagged(fast_silo):
    silo, r, caught = fast_silo
    d = r.diagnostics
    p = r["p"]
    k = np.unravel_index(np.argmin(p), p.shape)
    assert d["tension"] is True and d["min_pressure"] == pytest.approx(p.min()) and p.min() < 0
    assert (d["min_pressure_r"], d["min_pressure_z"]) == pytest.approx(tuple(silo.grid.centroids[k]))
    warned = [w for w in caught if w.category is TensionWarning]
    assert len(warned) == (1 if COMM.rank == 0 else 0)
    if warned:
        text = str(warned[0].message)
        assert f"{d['min_pressure']:.4g} Pa" in text and f"r = {d['min_pressure_r']:.4g} m" in text
        assert f"z = {d['min_pressure_z']:.4g} m" in text


def test_silo_without_tension_is_not_flagged():
    with warnings.catch_warnings():
        warnings.simplefilter("error", TensionWarning)
        r = granular.Silo(cells=(4, 8), outlet_velocity=0.05).solve(levels=1, progress=False)
    assert r.diagnostics["tension"] is False and r.diagnostics["min_pressure"] > 0


def test_silo_diagnostics_are_finite_or_explained(fast_silo):
    _, r, _ = fast_silo
    d = r.diagnostics
    for key, value in d.items():
        if isinstance(value, float):
            assert math.isfinite(value), key
    for fit in ("janssen", "walker"):
        for angle in (f"{fit}_wall_friction_angle_deg", f"{fit}_internal_friction_angle_deg"):
            assert angle in d or f"{angle}_reason" in d or f"{fit}_error" in d, angle
    # the reasons are what the fits found, not placeholders
    for key in (k for k in d if k.endswith("_reason")):
        assert "K = " in d[key] or "Walker" in d[key] or "compressed" in d[key], (key, d[key])


def test_finite_fit_diagnostics_replaces_nan_by_a_reason():
    from granular.scenes.silo_results import finite_fit_diagnostics

    out = finite_fit_diagnostics(
        {
            "janssen_stress_ratio": 2.5,
            "janssen_internal_friction_angle_deg": math.nan,
            "janssen_wall_friction_angle_deg": 20.0,
            "walker_wall_mean_friction": math.nan,
        }
    )
    assert out["janssen_wall_friction_angle_deg"] == 20.0 and "janssen_internal_friction_angle_deg" not in out
    assert "K = 2.5 is outside (0, 1]" in out["janssen_internal_friction_angle_deg_reason"]
    assert out["walker_wall_mean_friction_reason"] == "no compressed wall points to average over"


# -- MPI: the silos' collective entry points compare their parameters ----------------
_DISAGREE = """
    import json
    from mpi4py import MPI
    import granular
    rank = MPI.COMM_WORLD.rank
    out = {}

    def attempt(name, call):
        try:
            call()
            out[name] = "ran"
        except ValueError as err:
            out[name] = str(err)

    attempt("silo", lambda: granular.Silo(cells=(4, 8), outlet_velocity=0.05 + 0.01 * rank))
    silo = granular.Silo(cells=(4, 8))
    attempt("solve", lambda: silo.solve(ramp=[0.5, 1.0] if rank else [1.0], levels=1, progress=False))
    attempt("onset", lambda: silo.discharge_onset(steps=2 + rank, snapshots=2, progress=False))
    attempt("flat", lambda: granular.FlatBottomSilo(cells=(2, 4, 8), inflow_theta=0.5 + rank))
    flat = granular.FlatBottomSilo(cells=(2, 4, 8))
    attempt("flat_solve", lambda: flat.solve(levels=1 + rank, progress=False))
    with open(f"outcomes-{rank}.json", "w") as f:
        json.dump(out, f)
"""


@serial_only
@pytest.mark.mpi
def test_silo_entry_points_refuse_parameters_that_differ_between_ranks(tmp_path):
    r = subprocess.run(
        ["mpirun", "-n", "2", sys.executable, "-c", textwrap.dedent(_DISAGREE)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=clean_env(),
        timeout=HANG_DETECTOR_S,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    expected = {
        "silo": "outlet_velocity",
        "solve": "ramp",
        "onset": "steps",
        "flat": "inflow_theta",
        "flat_solve": "levels",
    }
    for rank in range(2):
        out = json.loads((tmp_path / f"outcomes-{rank}.json").read_text())
        for entry, name in expected.items():
            assert out[entry].startswith("the 2 ranks of the communicator were given different values of "), out
            assert name in out[entry] and f"rank {rank} has" in out[entry], out[entry]
