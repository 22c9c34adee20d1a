"""The examples run as tests (small sizes), serially and under mpirun -n 2."""

import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from mpi4py import MPI

import granular

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
# Each test runs an example (or the command line) in a subprocess.
pytestmark = pytest.mark.slow
serial_only = pytest.mark.skipif(MPI.COMM_WORLD.Get_size() > 1, reason="launches its own processes")


def clean_env():
    env = dict(os.environ)
    for k in list(env):
        if k.startswith(("OMPI_COMM_WORLD", "PMIX_", "OMPI_MCA_orte", "OMPI_MCA_ess", "OMPI_FILE")):
            env.pop(k)
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    env["OMPI_MCA_rmaps_base_oversubscribe"] = "1"
    return env


def run_example(script, out, ranks=1, check=False):
    """Run examples/<script> --quick --out <out>, under mpirun with ranks > 1."""
    cmd = [sys.executable, str(EXAMPLES / script), "--quick", "--out", str(out)]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks)] + cmd
    return subprocess.run(cmd, capture_output=True, text=True, env=clean_env(), check=check)


_serial_runs = {}
# The examples with a serial run, the longest first (about 12 s down to 2 s
# on one core), so that two at a time finish at about the same time.
SERIAL_EXAMPLES = (
    "solver_maps.py",
    "silo_discharge_rate.py",
    "moving_bed_maps.py",
    "silo_discharge.py",
    "inclined_chute_hysteresis.py",
    "stochastic_wall.py",
    "stability_map.py",
    "flat_bottom_silo.py",
    "shear_cell_regimes.py",
    "vertical_chute.py",
)


def serial_run(script, tmp_path_factory):
    """The serial run of an example (completed process, its folder): run
    once per session and shared by its serial test and its comparison with
    mpirun -n 2, so that the slow examples are not run serially twice."""
    if script not in _serial_runs:
        run_serially([script], tmp_path_factory)
    return _serial_runs[script]


def run_serially(scripts, tmp_path_factory):
    """The serial runs of the examples `scripts`, as many at a time as there
    are cores to run them (two at most), into the session's cache."""

    outs = {script: tmp_path_factory.mktemp(Path(script).stem) for script in scripts}

    def one(script):
        return script, (run_example(script, outs[script]), outs[script])

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    workers = max(1, min(2, cores, len(scripts)))
    with ThreadPoolExecutor(max_workers=workers) as pool:
        _serial_runs.update(pool.map(one, scripts))


def checks_serial_run(script):
    """Mark a test as one that checks the serial run of examples/<script>."""

    def mark(test):
        test.serial_example = script
        return test

    return mark


@pytest.fixture(scope="module", autouse=True)
def serial_runs_first(request, tmp_path_factory):
    """A serial pytest leaves the second core idle: the serial runs that the
    selected tests of this file check run first, two at a time, before any
    test here launches mpirun (which needs both cores)."""
    if MPI.COMM_WORLD.Get_size() > 1:
        return  # every test here is serial only
    wanted = {
        getattr(getattr(item, "function", None), "serial_example", None)
        for item in request.session.items
        if getattr(item, "module", None) is request.module
    }
    run_serially([s for s in SERIAL_EXAMPLES if s in wanted and s not in _serial_runs], tmp_path_factory)


def serial_then_mpi(script, tmp_path, tmp_path_factory):
    """Run an example serially (it must succeed) and under mpirun -n 2:
    (serial run, its folder, mpi run, its folder); the mpi run succeeded."""
    s, serial = serial_run(script, tmp_path_factory)
    assert s.returncode == 0, s.stderr
    out = tmp_path / "mpi"
    r = run_example(script, out, ranks=2)
    assert r.returncode == 0, r.stderr
    return s, serial, r, out


def same_report(s, serial, r, out):
    """The serial and the mpi runs printed the same report (paths aside)."""
    assert r.stdout.replace(str(out), "OUT") == s.stdout.replace(str(serial), "OUT")


def check_laws_output(out: Path):
    h5, png = out / "laws_glass_beads.h5", out / "laws_glass_beads.png"
    assert h5.is_file() and png.is_file() and png.stat().st_size > 10_000
    r = granular.load(h5)
    ((lo, hi),) = granular.materials.get("glass_beads").mu_i().well_posed_window()
    assert r.diagnostics["well_posed_I_min"] == pytest.approx(lo)
    assert r.diagnostics["well_posed_I_max"] == pytest.approx(hi)
    assert r.meta["scene"]["material"]["name"] == "glass_beads"
    assert sorted(p.name for p in out.iterdir()) == ["laws_glass_beads.h5", "laws_glass_beads.png"]


@serial_only
def test_rheology_laws_example_serial(tmp_path):
    r = subprocess.run(
        [sys.executable, str(EXAMPLES / "rheology_laws.py"), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        env=clean_env(),
    )
    assert r.returncode == 0, r.stderr
    assert "well_posed_I_min" in r.stdout
    check_laws_output(tmp_path)


@serial_only
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
@pytest.mark.mpi
def test_rheology_laws_example_mpi(tmp_path):
    r = subprocess.run(
        ["mpirun", "-n", "2", sys.executable, str(EXAMPLES / "rheology_laws.py"), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        env=clean_env(),
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("granular: laws of") == 1  # reported once, by rank 0
    check_laws_output(tmp_path)


@serial_only
def test_cli(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "granular", "laws", "--material", "silo_hopper", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        env=clean_env(),
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "laws_silo_hopper.h5").is_file()
    r = subprocess.run(
        [sys.executable, "-m", "granular", "laws", "--material", "sand"],
        capture_output=True,
        text=True,
        env=clean_env(),
    )
    assert r.returncode == 2 and "not one of" in r.stderr


def check_stochastic_wall_output(out: Path, stdout: str):
    names = ["navier.png", "sensitivity.png", "stochastic_wall.h5", "wall_laws.png"]
    assert sorted(p.name for p in out.iterdir()) == names
    for name in names[:2] + names[3:]:
        assert (out / name).stat().st_size > 10_000
    r = granular.load(out / "stochastic_wall.h5")
    T = r.grid["T_prime"]
    assert T.size == 5 and T.min() == pytest.approx(0.05) and T.max() == pytest.approx(0.95)
    assert r.fields["V_mean"].shape == T.shape and (r.fields["V_mean"] > 0).all()
    assert r.meta["scene"]["job"] == "stochastic_wall"
    assert r.diagnostics["k_lambda"] > 0 and r.diagnostics["gamma"] > 0
    assert stdout.count("stochastic wall: c1 =") == 1  # reported once, by rank 0
    assert "k_lambda =" in stdout
    return r


@serial_only
@checks_serial_run("stochastic_wall.py")
def test_stochastic_wall_example_serial(tmp_path_factory):
    r, tmp_path = serial_run("stochastic_wall.py", tmp_path_factory)
    assert r.returncode == 0, r.stderr
    check_stochastic_wall_output(tmp_path, r.stdout)


@serial_only
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
@pytest.mark.mpi
@checks_serial_run("stochastic_wall.py")
def test_stochastic_wall_example_mpi(tmp_path, tmp_path_factory):
    _, serial, r, out = serial_then_mpi("stochastic_wall.py", tmp_path, tmp_path_factory)
    result = check_stochastic_wall_output(out, r.stdout)
    # Each T' has its own random stream: the ranks reproduce the serial run.
    import numpy as np

    np.testing.assert_array_equal(
        result.fields["V_mean"], granular.load(serial / "stochastic_wall.h5").fields["V_mean"]
    )


def check_vertical_chute_output(out: Path, stdout: str):
    import json
    import math

    import numpy as np

    assert sorted(p.name for p in out.iterdir()) == ["sweeps.json", "vertical_chute.h5", "vertical_chute.png"]
    assert (out / "vertical_chute.png").stat().st_size > 10_000
    r = granular.load(out / "vertical_chute.h5")
    scene, g = r.meta["scene"], r.diagnostics
    assert scene["scene"] == "VerticalChute" and scene["geometry"] == "slot"
    assert scene["wall"] == {"kind": "coulomb", "mu_w": pytest.approx(math.tan(math.radians(28.0)))}
    assert g["flow_rate"] == pytest.approx(2.0 * g["min_flow_rate"]) and g["slip_velocity"] > 0
    assert 0 < g["shear_band_width_95"] < g["shear_band_width"] < 0.02 - g["plug_edge"]
    assert r["u"][-1] == pytest.approx(g["slip_velocity"]) and r["u"][0] == pytest.approx(g["plug_velocity"])
    # Coulomb wall: p = tau_w/mu_w whatever the flow rate, which only adds a
    # uniform slip velocity: u - u_w, hence the shear band, is the same at 10 Q.
    chute = granular.VerticalChute("glass_beads", half_width=0.02, wall="coulomb", wall_friction=scene["wall"]["mu_w"])
    other = chute.solve(flow_rate=10.0 * g["flow_rate"])
    np.testing.assert_allclose(
        other["u"] - other.diagnostics["slip_velocity"], r["u"] - g["slip_velocity"], rtol=1e-9, atol=1e-12
    )
    tables = json.loads((out / "sweeps.json").read_text())
    coulomb = tables["flow_rate"]["coulomb"]
    assert len(coulomb["flow_rate"]) >= 3 and min(coulomb["flow_rate_over_min"]) > 1
    for level in ("width_99_d", "width_95_d"):
        w = np.array(coulomb[level])
        assert np.ptp(w) < 1e-9 * w.max()
        assert w[0] == pytest.approx(g["shear_band_width" + ("_95" if "95" in level else "")] / tables["d"])
    # The band widens with the slot, in proportion (mu* = mu_w y/b: the scaled
    # profile depends on y/b only), and with the wall friction.
    wide = tables["half_width"]
    w, bd = np.array(wide["width_99_d"]), np.array(wide["b_over_d"])
    assert bd.min() == pytest.approx(10) and bd.max() == pytest.approx(100)
    assert np.all(np.diff(w) > 0)
    np.testing.assert_allclose(w / bd, w[0] / bd[0], rtol=1e-9)
    assert np.all(np.diff(tables["wall_friction"]["width_99_d"]) > 0)
    assert stdout.count("vertical chute: glass_beads") == 1  # reported once, by rank 0
    assert "shear band" in stdout and "slip velocity" in stdout
    return r, tables


@serial_only
@checks_serial_run("vertical_chute.py")
def test_vertical_chute_example_serial(tmp_path_factory):
    r, tmp_path = serial_run("vertical_chute.py", tmp_path_factory)
    assert r.returncode == 0, r.stderr
    check_vertical_chute_output(tmp_path, r.stdout)


@serial_only
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
@pytest.mark.mpi
@checks_serial_run("vertical_chute.py")
def test_vertical_chute_example_mpi(tmp_path, tmp_path_factory):
    _, serial, r, out = serial_then_mpi("vertical_chute.py", tmp_path, tmp_path_factory)
    result, tables = check_vertical_chute_output(out, r.stdout)
    import json

    import numpy as np

    np.testing.assert_array_equal(result["u"], granular.load(serial / "vertical_chute.h5")["u"])
    assert tables == json.loads((serial / "sweeps.json").read_text())


def check_shear_cell_output(out: Path, stdout: str):
    import math

    import numpy as np

    files = ["regime_A.h5", "regime_B.h5", "regime_C.h5", "shear_cell_regimes.png", "temperature_A.h5"]
    assert sorted(p.name for p in out.iterdir()) == sorted(files)
    assert (out / "shear_cell_regimes.png").stat().st_size > 10_000
    results = {}
    for key, (pressure, friction) in zip("ABC", ((500.0, True), (50.0, False), (1e6, False))):
        r = granular.load(out / f"regime_{key}.h5")
        scene, g = r.meta["scene"], r.diagnostics
        assert scene["scene"] == "ShearCellProfile" and scene["pressure"] == pytest.approx(pressure)
        assert (scene["sidewall"] is not None) == friction
        assert scene["material"]["name"] == "glass_beads_shear_cell" and scene["material"]["mu_s"] == 0.38
        assert scene["gap"] == pytest.approx(10 * 0.004) and scene["height"] == pytest.approx(45 * 0.004)
        assert g["regime"] == key
        z, u = r["z"], r["u"]
        assert u[0] == pytest.approx(10.0 if key == "C" else 0.1) and abs(u[-1]) < 1e-8 and np.all(np.diff(u) <= 1e-12)
        np.testing.assert_allclose(r["mu_star"], r["sigma_zx"] / r["sigma_zz"], rtol=1e-12)
        # B: the shear rate under the light top is singular, not exponential
        # (no fit); C: uniform shear, no decay within the depth.
        if key == "A":
            assert 0 < g["decay_length"] < math.inf
        elif key == "B":
            assert g["decay_length"] == math.inf
        else:
            assert g["decay_length"] > 5 * 0.18
        assert z[-1] == pytest.approx(45 * 0.004)
        results[key] = r
    a, b, c = (results[k].diagnostics for k in "ABC")
    assert a["stress_ratio_slope"] < 0 < b["stress_ratio_slope"]
    assert a["shear_peak_height"] < 0.1 * 0.18 < 0.9 * 0.18 < b["shear_peak_height"]
    assert c["sheared_fraction"] > 5 * b["sheared_fraction"]
    # Summary: header once (rank 0 alone prints), one row per regime.
    assert stdout.count("shear cell: glass_beads_shear_cell") == 1
    rows = [line.split() for line in stdout.splitlines() if line.strip()[:2] in ("A:", "B:", "C:")]
    assert [row[0] for row in rows] == ["A:", "B:", "C:"]
    for row, r in zip(rows, results.values()):
        g = r.diagnostics
        assert row[-4] == g["regime"]
        assert float(row[-2]) == pytest.approx(g["shear_peak_height"] / 0.004, rel=1e-2, abs=1e-3)
        assert float(row[-1]) == pytest.approx(g["decay_length"] / 0.004, rel=1e-2)
    assert stdout.count("decay length, ") == 2
    # The granular-temperature profile creeps: u falls monotonically from V
    # and stays positive up to the top wall.
    warm = granular.load(out / "temperature_A.h5")
    u = warm["u"]
    assert u[0] == pytest.approx(0.1) and u[-1] == 0.0 and np.all(np.diff(u) <= 0) and np.all(u[:-1] > 0)
    assert warm.meta["scene"]["model"] == "granular_temperature"
    assert stdout.count("granular temperature, sidewall friction") == 1
    return results


@serial_only
@checks_serial_run("shear_cell_regimes.py")
def test_shear_cell_example_serial(tmp_path_factory):
    r, tmp_path = serial_run("shear_cell_regimes.py", tmp_path_factory)
    assert r.returncode == 0, r.stderr
    check_shear_cell_output(tmp_path, r.stdout)


@serial_only
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
@pytest.mark.mpi
@checks_serial_run("shear_cell_regimes.py")
def test_shear_cell_example_mpi(tmp_path, tmp_path_factory):
    s, serial, r, out = serial_then_mpi("shear_cell_regimes.py", tmp_path, tmp_path_factory)
    results = check_shear_cell_output(out, r.stdout)
    # The sweep is shared among the ranks: the same summary, the same profiles.
    same_report(s, serial, r, out)
    import numpy as np

    for key, res in results.items():
        np.testing.assert_array_equal(res["u"], granular.load(serial / f"regime_{key}.h5")["u"])


def check_hysteresis_output(out: Path, stdout: str):
    import json

    assert sorted(p.name for p in out.iterdir()) == ["hysteresis.csv", "hysteresis.json", "hysteresis.png"]
    data = json.loads((out / "hysteresis.json").read_text())
    cases = data["cases"]
    assert len(cases) == 6  # 2 depths (--quick), 3 energy boundary conditions
    for c in cases:
        # No steady flow below theta_stop (tau < mu_y p everywhere), for
        # every energy boundary condition.
        assert c["stop_angle"] > c["theta_stop"]
        if c["boundary"] != "warm base":
            # Jammed state: unstable only above theta_start.
            assert abs(c["start_angle"] - c["theta_start"]) < 0.1
    rows = [line for line in stdout.splitlines() if line.split()[:1] in (["insulated"], ["cold"], ["warm"])]
    assert len(rows) == 6
    return data


@serial_only
@checks_serial_run("inclined_chute_hysteresis.py")
def test_hysteresis_example_serial(tmp_path_factory):
    r, tmp_path = serial_run("inclined_chute_hysteresis.py", tmp_path_factory)
    assert r.returncode == 0, r.stderr
    check_hysteresis_output(tmp_path, r.stdout)


@serial_only
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
@pytest.mark.mpi
@checks_serial_run("inclined_chute_hysteresis.py")
def test_hysteresis_example_mpi(tmp_path, tmp_path_factory):
    s, serial, r, out = serial_then_mpi("inclined_chute_hysteresis.py", tmp_path, tmp_path_factory)
    check_hysteresis_output(out, r.stdout)
    # The cases are shared among the ranks: the same table.
    same_report(s, serial, r, out)


@serial_only
@checks_serial_run("stability_map.py")
def test_stability_map_example_serial(tmp_path_factory):
    import json

    r, tmp_path = serial_run("stability_map.py", tmp_path_factory)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stability_map.json", "stability_map.png"]
    assert (tmp_path / "stability_map.png").stat().st_size > 20_000
    maps = json.loads((tmp_path / "stability_map.json").read_text())
    ((lo, hi),) = granular.materials.get("glass_beads").mu_i().well_posed_window()
    assert [c["theory"] for c in maps["mu_i"]["comparison"]] == pytest.approx([lo, hi])
    assert all(c["steps"] <= 1 for c in maps["mu_i"]["comparison"])
    assert maps["partially_regularised"]["numeric_edges"] == []
    assert r.stdout.count("stability map: glass beads") == 1


@serial_only
@checks_serial_run("solver_maps.py")
def test_solver_maps_example_serial(tmp_path_factory):
    import json

    r, tmp_path = serial_run("solver_maps.py", tmp_path_factory)
    assert r.returncode == 0, r.stderr
    names = ["newton_map.png", "regularisation_map.png", "solver_maps.json", "time_step_map.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == names
    for name in names:
        if name.endswith(".png"):
            assert (tmp_path / name).stat().st_size > 20_000
    maps = json.loads((tmp_path / "solver_maps.json").read_text())
    newton = maps["newton"]
    assert newton["chute"]["checks"]["theory_violations"] == []
    assert newton["chute"]["checks"]["rescued_states"] == ["hot_runaway"]
    assert newton["incline"]["checks"]["flowing_below_theta_start"] == []
    steps = maps["time_step"]
    assert 1.9 < steps["slope_dt_vs_h_min"] < 2.2
    assert all(0.5 < x < 2.0 for x in steps["ratio_to_von_neumann"])
    assert all(b["converged"] for b in steps["march"]["backward_euler"])
    reg = maps["regularisation"]["checks"]
    assert reg["max_error_at_or_above_threshold"] <= 1e-12 and reg["error_monotone_below_threshold"]
    assert r.stdout.count("solver maps: granular-temperature slot") == 1


def check_moving_bed_output(out: Path, stdout: str):
    import json

    import numpy as np

    assert sorted(p.name for p in out.iterdir()) == [
        "moving_bed_maps.json",
        "moving_bed_maps.png",
        "moving_bed_sweep.h5",
    ]
    assert (out / "moving_bed_maps.png").stat().st_size > 50_000
    data = json.loads((out / "moving_bed_maps.json").read_text())
    for name, axis, unit in (
        ("slot_pressure_gradient", "pressure_gradient", "gradient"),
        ("slot_reynolds", "reynolds", "reynolds"),
        ("pipe_pressure_gradient", "pressure_gradient", "gradient"),
    ):
        mp = data[name]
        B = np.array([[np.nan if v is None else v for v in row] for row in mp["bypass"]], dtype=float)
        state = np.array(mp["state"])
        assert not np.any(state == "failed"), mp["error"]
        assert np.isfinite(B).sum() >= 5 and np.nanmax(B) < 1
        # Bypass is drawn exactly where the section solved with the gas rising at the centre.
        np.testing.assert_array_equal(np.isfinite(B), state == "solved")
        # The grid agrees with the boundaries found by bisection at each Fr_s:
        # refused as fluidised above the one, gas down the centre below the other.
        Y = np.array(mp[axis])
        bounds = mp["boundaries"]
        assert bounds["froude"] == mp["froude"] and all(e is None for e in bounds["error"])
        for k in range(len(mp["froude"])):
            top = bounds[f"fluidisation_{unit}"][k]
            refused = np.isin(state[k], ["fluidised", "out_of_reach"])
            np.testing.assert_array_equal(refused, Y >= (-np.inf if top is None else top))
            zero = bounds[f"zero_centre_{unit}"][k]
            below = ~refused
            np.testing.assert_array_equal(
                state[k][below] == "reverses", np.ones(below.sum(), bool) if zero is None else Y[below] < zero
            )
    # Maldistribution grows with wall friction (the RTD runs of (f)).
    rtd = data["rtd"]
    walls = rtd["wall_friction"]["curves"]
    assert walls["mu_w 1.02"]["bypass"] < walls["mu_w 1.05"]["bypass"] < walls["mu_w 1.10"]["bypass"]
    for family in rtd.values():
        t = np.array(family["t"])
        curves = [c for c in family["curves"].values() if "E" in c]
        assert len(curves) >= 3
        for c in curves + [family.get("fixed_bed", curves[0])]:
            E = np.array(c["E"])
            assert float(np.sum(0.5 * (E[1:] + E[:-1]) * np.diff(t))) == pytest.approx(1.0, abs=2e-3)
        for c in curves:  # the mean residence time is the void volume over the gas flow
            assert c["mean"] == pytest.approx(c["void_time"], rel=2e-3)
    # Narrow channels: at a Coulomb wall the band scales with b and the wall
    # porosity does not depend on b.
    for entry in data["narrow_channels"]["walls"].values():
        over_b = [
            y / w for y, w in zip(entry["yield_band_width_d"], data["narrow_channels"]["widths_d"]) if y is not None
        ]
        assert len(over_b) >= 3 and max(over_b) == pytest.approx(min(over_b), rel=1e-9)
        assert [p for p in entry["porosity_wall"] if p is not None] == pytest.approx(
            [entry["porosity_wall_closed_form"]] * len(over_b), rel=1e-9
        )
    # The printed wall law admits only fast beds, never slower than its slowest plug.
    assert len(data["printed_wall_law"]) == 4
    for p in data["printed_wall_law"]:
        cf, admitted = p["closed_form"], p["admitted"]
        assert admitted is not None and cf["plug_froude_slowest"] > 5
        assert admitted["lowest_froude"] >= cf["plug_froude_slowest"] * (1 - 1e-9)
        assert admitted["highest_froude"] > admitted["lowest_froude"]
    assert stdout.count("moving bed: b = 20 d") == 1


@serial_only
@checks_serial_run("moving_bed_maps.py")
def test_moving_bed_example_serial(tmp_path_factory):
    r, tmp_path = serial_run("moving_bed_maps.py", tmp_path_factory)
    assert r.returncode == 0, r.stderr
    check_moving_bed_output(tmp_path, r.stdout)


@serial_only
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
@pytest.mark.mpi
@checks_serial_run("moving_bed_maps.py")
def test_moving_bed_example_mpi(tmp_path, tmp_path_factory):
    s, serial, r, out = serial_then_mpi("moving_bed_maps.py", tmp_path, tmp_path_factory)
    check_moving_bed_output(out, r.stdout)
    same_report(s, serial, r, out)


def check_silo_output(out: Path, stdout: str):
    import json

    import numpy as np

    assert sorted(p.name for p in out.iterdir()) == ["silo.h5", "silo.json", "silo.xdmf", "silo_discharge.png"]
    assert (out / "silo_discharge.png").stat().st_size > 30_000
    rep = json.loads((out / "silo.json").read_text())
    z, s = np.array(rep["wall"]["wall_z"]), np.array(rep["wall"]["wall_normal_stress"])
    d = rep["diagnostics"]
    # The wall stress peaks at the cylinder-hopper transition (within two wall faces).
    assert abs(d["peak_wall_normal_stress_height"] - d["transition_height"]) < 2 * (z[1] - z[0]) + 1e-9
    assert d["discharge_rate"] == pytest.approx(1000 * 0.05 * np.pi * 0.02**2, rel=1e-12)
    assert "janssen_wall_friction_angle_deg" in d and "walker_wall_friction_angle_deg" in d
    r = granular.load(out / "silo.h5")
    assert r["theta"].shape == (30, 6) and np.isfinite(r["theta"]).all()
    assert "Janssen (cylinder)" in stdout and "Walker (hopper)" in stdout
    assert s.shape == z.shape


@serial_only
@checks_serial_run("silo_discharge.py")
def test_silo_example_serial(tmp_path_factory):
    r, tmp_path = serial_run("silo_discharge.py", tmp_path_factory)
    assert r.returncode == 0, r.stderr
    check_silo_output(tmp_path, r.stdout)


@serial_only
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
@pytest.mark.mpi
@checks_serial_run("silo_discharge.py")
def test_silo_example_mpi(tmp_path, tmp_path_factory):
    """Distributed over two ranks: the same discharge, to the digits printed."""
    s, serial, r, out = serial_then_mpi("silo_discharge.py", tmp_path, tmp_path_factory)
    check_silo_output(out, r.stdout)
    same_report(s, serial, r, out)


def check_flat_bottom_silo_output(out: Path, stdout: str):
    import json

    import numpy as np

    assert sorted(p.name for p in out.iterdir()) == [
        "flat_bottom_silo.h5",
        "flat_bottom_silo.json",
        "flat_bottom_silo.png",
        "flat_bottom_silo.xdmf",
    ]
    assert (out / "flat_bottom_silo.png").stat().st_size > 30_000
    rep = json.loads((out / "flat_bottom_silo.json").read_text())
    d = rep["diagnostics"]
    R_o = rep["scene"]["orifice_radius"]
    assert d["discharge_rate"] == pytest.approx(1000 * 0.05 * np.pi * R_o**2, rel=1e-12)
    # The weight is carried by the wall friction and the bottom, mostly the wall.
    assert d["wall_load_fraction"] + d["bottom_load_fraction"] == pytest.approx(1.0, abs=1e-6)
    assert d["wall_load_fraction"] > 0.7
    # A stagnant corner between the orifice and the wall, far slower than the orifice flow.
    assert R_o < d["stagnant_bottom_inner_radius"] < rep["scene"]["radius"] and d["stagnant_corner_height"] > 0
    assert d["corner_speed"] < 1e-3 * d["orifice_speed"]
    assert d["orifice_theta"] > d["corner_theta"]
    z, s = np.array(rep["wall"]["wall_z"]), np.array(rep["wall"]["wall_normal_stress"])
    assert s.shape == z.shape and len(rep["bottom"]["bottom_r"]) == sum(rep["cells"][:2])
    assert d["janssen_asymptote"] == pytest.approx(np.median(s), rel=0.05)
    r = granular.load(out / "flat_bottom_silo.h5")
    assert r["theta"].shape == (40, 9) and np.isfinite(r["theta"]).all()
    assert "Janssen (side wall)" in stdout and "stagnant corner" in stdout


@serial_only
@checks_serial_run("flat_bottom_silo.py")
def test_flat_bottom_silo_example_serial(tmp_path_factory):
    r, tmp_path = serial_run("flat_bottom_silo.py", tmp_path_factory)
    assert r.returncode == 0, r.stderr
    check_flat_bottom_silo_output(tmp_path, r.stdout)


@serial_only
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
@pytest.mark.mpi
@checks_serial_run("flat_bottom_silo.py")
def test_flat_bottom_silo_example_mpi(tmp_path, tmp_path_factory):
    """Distributed over two ranks: the same discharge, stagnant zone and wall
    stress, to the digits printed."""
    s, serial, r, out = serial_then_mpi("flat_bottom_silo.py", tmp_path, tmp_path_factory)
    check_flat_bottom_silo_output(out, r.stdout)
    same_report(s, serial, r, out)


def check_silo_discharge_rate_output(out: Path, stdout: str):
    import json

    import numpy as np

    assert sorted(p.name for p in out.iterdir()) == [
        "silo_discharge_rate.h5",
        "silo_discharge_rate.json",
        "silo_discharge_rate.png",
        "silo_discharge_rate.xdmf",
    ]
    assert (out / "silo_discharge_rate.png").stat().st_size > 30_000
    rep = json.loads((out / "silo_discharge_rate.json").read_text())
    d = rep["diagnostics"]
    assert d["inflow_rate"] == pytest.approx(d["discharge_rate"], rel=1e-8)
    assert (np.array(rep["orifice"]["orifice_velocity"]) > 0).all()
    for geometry, (lo, hi) in (("planar", (1.2, 1.8)), ("axisymmetric", (2.1, 2.9))):
        sweep = rep["sweeps"][geometry]
        assert (np.diff(sweep["discharge_rates"]) > 0).all() and not any(sweep["jammed"])
        assert lo < sweep["fit"]["fitted_exponent"] < hi
    r = granular.load(out / "silo_discharge_rate.h5")
    assert r["speed"].shape == (16, 9) and np.isfinite(r["p"]).all()
    assert "Beverloo over" in stdout and "discharge rate" in stdout


@serial_only
@checks_serial_run("silo_discharge_rate.py")
def test_silo_discharge_rate_example_serial(tmp_path_factory):
    r, tmp_path = serial_run("silo_discharge_rate.py", tmp_path_factory)
    assert r.returncode == 0, r.stderr
    check_silo_discharge_rate_output(tmp_path, r.stdout)


@serial_only
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
@pytest.mark.mpi
@checks_serial_run("silo_discharge_rate.py")
def test_silo_discharge_rate_example_mpi(tmp_path, tmp_path_factory):
    """Distributed over two ranks: the same discharge rate, orifice profile
    and Beverloo fits, to the digits printed."""
    s, serial, r, out = serial_then_mpi("silo_discharge_rate.py", tmp_path, tmp_path_factory)
    check_silo_discharge_rate_output(out, r.stdout)
    same_report(s, serial, r, out)
