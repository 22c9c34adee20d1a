"""Scale-up of a moving bed with countercurrent gas (MODELS 6, thesis 6.2):
the kept groups, the Froude rule, the Ergun regime change of the worked
example, bad input, the files and the example."""

import csv
import math
import shutil

import h5py
import numpy as np
import pytest

import granular
from granular import scaleup
from test_examples import same_report, serial_only, serial_run, serial_then_mpi

G_STD = 9.81


def worked(a=1.0, **changes):
    return scaleup.ScaleDesign.worked_example(dilatancy_slope=a).replace(**changes)


# -- the definitions, evaluated here independently -------------------------------


def band_state(s):
    """I_band, g', chi and the porosities of a design from T6.3-6.14: a
    linear velocity profile in the band, Janssen's pressure with the section
    weight, the section-mean porosity; means by quadrature, the band inertial
    number by fixed-point iteration."""
    b, n = s.D / 2, 20001
    # Distance from the centre; the band edge is a node of both pieces, so
    # the jump of the porosity there costs the trapezoid rule nothing.
    y = np.concatenate([np.linspace(0.0, b - s.shear_band_width, n), np.linspace(b - s.shear_band_width, b, n)])
    in_band = np.arange(2 * n) >= n
    wt = 2 * np.pi * y if s.geometry == "pipe" else np.ones_like(y)
    shape = np.where(in_band, s.slip_fraction + (1 - s.slip_fraction) * (b - y) / s.shear_band_width, 1.0)

    def mean(f):
        g = f * wt
        return float(np.sum(0.5 * (g[1:] + g[:-1]) * np.diff(y))) / float(np.sum(0.5 * (wt[1:] + wt[:-1]) * np.diff(y)))

    janssen = 4.0 if s.geometry == "pipe" else 2.0  # p = rho g' D / (janssen mu_w)
    I = 0.0
    for _ in range(10000):
        eps = np.where(in_band, s.eps_min + s.dilatancy_slope * I, s.eps_min)
        phi = 1 - eps
        u_max = s.solids_velocity * mean(phi) / mean(phi * shape)  # mass-weighted mean velocity
        eps_mean = 1 - mean(phi)
        g_eff = s.g - s.pressure_gradient / (s.rho_s * (1 - eps_mean))
        p = s.rho_s * (1 - eps_mean) * g_eff * s.D / (janssen * s.wall_friction)
        new = (1 - s.slip_fraction) * u_max * s.d / (s.shear_band_width * math.sqrt(p / s.rho_s))
        if abs(new - I) <= 1e-15 * new:
            break
        I = new
    chi = s.pressure_gradient / ((s.rho_s - s.rho_g) * s.g * (1 - eps_mean))
    printed = (
        (1 - s.slip_fraction)
        * u_max
        * (s.d / s.shear_band_width)
        * math.sqrt(janssen * s.wall_friction / (g_eff * s.D))
    )
    return {
        "I": new,
        "I_printed": printed,
        "g_eff": g_eff,
        "chi": chi,
        "eps_mean": eps_mean,
        "eps_band": s.eps_min + s.dilatancy_slope * new,
        "u_max": u_max,
        "p": p,
    }


def ergun_plug(s):
    """Ergun's superficial velocity (root of A U + B U^2 = DP/L) at eps_min,
    its Reynolds number and inertial/viscous ratio."""
    e = s.eps_min
    A = 150 * s.eta_g * (1 - e) ** 2 / (e**3 * s.d**2)
    B = 1.75 * s.rho_g * (1 - e) / (e**3 * s.d)
    U = (-A + math.sqrt(A * A + 4 * B * s.pressure_gradient)) / (2 * B)
    Re = s.rho_g * U * s.d / s.eta_g
    return U, Re, B * U * U / (A * U)


def rows(report):
    return {r.quantity: r for r in report.table()}


# -- the kept groups -------------------------------------------------------------


@pytest.mark.parametrize("geometry", ["pipe", "slot"])
def test_froude_rule_without_gas(geometry):
    full = worked(pressure_gradient=0.0, geometry=geometry)
    for D_model in (0.1, 0.5):
        model = scaleup.model_operating_point(full, D_model * full.d / full.D, D_model)
        assert model.solids_velocity == pytest.approx(full.solids_velocity * math.sqrt(D_model / full.D), rel=1e-12)
        assert model.pressure_gradient == 0.0
        assert model.shear_band_width / model.d == pytest.approx(full.shear_band_width / full.d, rel=1e-14)
    # D_model defaults to the size that keeps d/D.
    assert scaleup.model_operating_point(full, 1e-3).D == pytest.approx(0.1, rel=1e-14)


@pytest.mark.parametrize(
    "a, geometry, model_gas",
    [(1.0, "pipe", {}), (5.0, "pipe", {}), (3.0, "slot", {}), (1.0, "pipe", {"rho_g": 20.0, "eta_g": 3e-5})],
)
def test_chi_and_band_inertial_number_are_kept(a, geometry, model_gas):
    full = worked(a, geometry=geometry)
    model = scaleup.model_operating_point(full, 1e-3, 0.1, **model_gas)
    f, m = band_state(full), band_state(model)
    for key in ("I", "I_printed", "chi", "eps_mean", "eps_band"):
        assert m[key] == pytest.approx(f[key], rel=1e-9), key
    # The package's closed form is the same as the independent one.
    for design, ref in ((full, f), (model, m)):
        st = design.state
        assert st.band_inertial_number == pytest.approx(ref["I"], rel=1e-7)
        assert st.band_inertial_number_printed == pytest.approx(ref["I_printed"], rel=1e-7)
        assert st.chi == pytest.approx(ref["chi"], rel=1e-7)
        assert st.effective_gravity == pytest.approx(ref["g_eff"], rel=1e-7)
        assert st.plug_velocity == pytest.approx(ref["u_max"], rel=1e-7)
    # The solids velocity follows sqrt(g' D): with a denser model gas g'
    # differs between the scales, and chi sets DP/L by (rho_s - rho_g).
    assert model.solids_velocity / full.solids_velocity == pytest.approx(
        math.sqrt(m["g_eff"] * model.D / (f["g_eff"] * full.D)), rel=1e-9
    )
    assert model.pressure_gradient / full.pressure_gradient == pytest.approx(
        (model.rho_s - model.rho_g) * (1 - m["eps_mean"]) / ((full.rho_s - full.rho_g) * (1 - f["eps_mean"])), rel=1e-12
    )
    if model_gas:
        assert abs(m["g_eff"] / f["g_eff"] - 1) > 0.01  # the case tests something


# -- the worked example ------------------------------------------------------------


def test_worked_example_flags_the_ergun_regime_change():
    full = worked()
    rep = scaleup.compare(full, d_model=1e-3, D_model=0.1, cells=100)
    t = rows(rep)
    (Uf, Ref, rf), (Um, Rem, rm) = ergun_plug(rep.full), ergun_plug(rep.model)
    # Full scale inertial (Burke-Plummer), model scale dominated by the
    # viscous term: independent Ergun against the report.
    assert rf > 10 and rm < 1
    assert t["Re_p plug (design)"].full == pytest.approx(Ref, rel=1e-9)
    assert t["Re_p plug (design)"].model == pytest.approx(Rem, rel=1e-9)
    assert t["gas U rel. solids, plug (Ergun)"].full == pytest.approx(Uf, rel=1e-9)
    assert t["gas U rel. solids, plug (Ergun)"].model == pytest.approx(Um, rel=1e-9)
    assert t["Ergun inertial/viscous, plug (design)"].model == pytest.approx(rm, rel=1e-9)
    # The solved centre is unsheared (eps_min): its Re_p is the plug's.
    assert t["Re_p min (solve)"].full == pytest.approx(Ref, rel=1e-9)
    assert t["Re_p min (solve)"].model == pytest.approx(Rem, rel=1e-9)
    assert t["Ergun regime (design)"].full == "inertial" and t["Ergun regime (design)"].model != "inertial"
    assert t["Ergun regime (solve)"].full == "inertial" and t["Ergun regime (solve)"].model != "inertial"
    assert rep.regime_change and "inertial-dominated at full scale" in rep.regime_message
    assert "viscous-dominated at model scale" in rep.regime_message
    # The solids scale alike: band width in d, slip, porosities, Froude.
    for q in (
        "shear band width (solve) / d",
        "slip fraction (solve)",
        "porosity band mean (solve)",
        "porosity wall (solve)",
        "band inertial number I (solve, uniform equivalent)",
        "effective gravity g' (solve)",
        "fluidisation margin (solve)",
    ):
        assert t[q].ratio == pytest.approx(1.0, rel=1e-6), q
    assert rep.model_result.diagnostics["froude"] == pytest.approx(rep.model.state.froude_d, rel=1e-9)
    # b_mu was calibrated on the design's slip fraction; the solve then has
    # the design's band inertial number to within the profile shape.
    assert t["slip fraction (solve)"].full == pytest.approx(full.slip_fraction, abs=1e-6)
    assert t["band inertial number I (solve, uniform equivalent)"].full == pytest.approx(
        full.state.band_inertial_number, rel=0.1
    )
    # The gas does not scale alike: the maldistribution grows at model scale.
    assert t["bypass fraction (solve)"].ratio > 1.5
    assert "regime change: YES" in str(rep)


def test_no_regime_change_between_similar_inertial_beds():
    # Both scales with coarse grains: inertial gas at both, no flag.
    full = worked(D=4.0, d=0.04, shear_band_width=0.4)
    rep = scaleup.compare(full, d_model=0.02, solve=False)
    assert rep.full.state.ergun_regime == rep.model.state.ergun_regime == "inertial"
    assert not rep.regime_change and rep.full_result is None and rep.solve_rows == []


def test_solver_errors_name_the_scale():
    full = worked()
    model = scaleup.model_operating_point(full, 1e-3, 0.1)
    # A band this soft alone carries more than the solids flow.
    with pytest.raises(ValueError, match="^full scale: .*negative slip"):
        scaleup.compare(full, model, mu_0=0.48, b_mu=1.0, cells=50)
    # A slower model than similarity asks: the full-scale band is calibrated,
    # the model's band alone carries more than its flow.
    slow = model.replace(solids_velocity=0.5 * model.solids_velocity)
    with pytest.raises(ValueError, match="^model scale: .*negative slip"):
        scaleup.compare(full, slow, cells=50)


def test_warnings_when_the_model_breaks_similarity():
    full = worked()
    model = scaleup.model_operating_point(full, 1e-3, 0.1)
    fast = scaleup.compare(full, model.replace(solids_velocity=1.5 * model.solids_velocity), cells=50)
    assert any("do not scale alike: slip fraction" in w for w in fast.warnings)
    narrow = scaleup.compare(full, model.replace(D=0.09), cells=50)
    assert any(w.startswith("d/D differs") for w in narrow.warnings)
    similar = scaleup.compare(full, model, cells=50)
    assert not any("scale alike" in w or "d/D" in w for w in similar.warnings)


# -- bad input -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "field, value",
    [
        ("solids_velocity", -0.1),
        ("solids_velocity", 0.0),
        ("D", -2.0),
        ("d", 0.0),
        ("d", 3.0),
        ("eps_min", 0.0),
        ("eps_min", 1.0),
        ("eps_min", 1.2),
        ("slip_fraction", 1.0),
        ("slip_fraction", -0.1),
        ("pressure_gradient", -1.0),
        ("pressure_gradient", 7000.0),
        ("pressure_gradient", math.nan),
        ("rho_g", 1000.0),
        ("rho_g", -1.0),
        ("eta_g", 0.0),
        ("wall_friction", -0.6),
        ("dilatancy_slope", -1.0),
        ("shear_band_width", 1.0),
        ("shear_band_width", -0.2),
        ("geometry", "annulus"),
    ],
)
def test_bad_design_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"^{field} = "):
        worked(**{field: value})


def test_pressure_gradient_that_fluidises_the_band():
    # Below fluidisation of the plug (6272 Pa/m) but the dilated band gets there.
    worked(a=5.0, pressure_gradient=5000.0)
    with pytest.raises(ValueError, match="^pressure_gradient = .*fluidisation"):
        worked(a=30.0, pressure_gradient=5800.0)


def test_bad_model_scale():
    full = worked()
    with pytest.raises(ValueError, match=r"d_model/D_model = 0\.0125 .* d/D = 0\.01"):
        scaleup.model_operating_point(full, 1e-3, 0.08)
    scaleup.model_operating_point(full, 1e-3, 0.1005)  # 0.5 %: within the tolerance
    with pytest.raises(ValueError, match="^d_model = "):
        scaleup.model_operating_point(full, -1e-3)
    with pytest.raises(ValueError, match="^rho_g = "):
        scaleup.model_operating_point(full, 1e-3, rho_g=2000.0)
    with pytest.raises(ValueError, match="not both"):
        scaleup.compare(full, full, d_model=1e-3)
    with pytest.raises(ValueError, match="^mu_0 = "):
        scaleup.compare(full, d_model=1e-3, mu_0=0.7, cells=50)


# -- files -----------------------------------------------------------------------------


def same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    return a == b


def test_csv_and_hdf5_round_trip(shared_dir):
    reports = {
        name: scaleup.compare(worked(a), d_model=1e-3, cells=60, name=name) for name, a in (("a1", 1.0), ("a3", 3.0))
    }
    csv_path = scaleup.write_csv(shared_dir / "out" / "scaleup.csv", reports)
    h5_path = scaleup.write_hdf5(shared_dir / "out" / "scaleup.h5", reports)
    # Every rank reads after the collective write; no temporary is left.
    assert sorted(p.name for p in (shared_dir / "out").iterdir()) == ["scaleup.csv", "scaleup.h5"]
    with open(csv_path, newline="") as f:
        lines = list(csv.DictReader(f))
    expected = [(name, r) for name, rep in reports.items() for r in rep.table()]
    assert len(lines) == len(expected)
    for line, (name, r) in zip(lines, expected):
        assert (line["case"], line["quantity"], line["unit"]) == (name, r.quantity, r.unit)
        for col in ("full", "model"):
            v = getattr(r, col)
            assert same(v, line[col] if isinstance(v, str) else float(line[col])), (r.quantity, col)
        assert (line["ratio"] == "") if r.ratio is None else same(r.ratio, float(line["ratio"]))
    back = scaleup.read_hdf5(h5_path)
    assert list(back) == ["a1", "a3"]
    for name, rep in reports.items():
        got = back[name]
        assert len(got["table"]) == len(rep.table())
        for a, b in zip(got["table"], rep.table()):
            assert a.quantity == b.quantity and a.unit == b.unit
            assert all(same(x, y) for x, y in zip(a[2:], b[2:])), a.quantity
        assert got["regime_change"] == rep.regime_change and got["warnings"] == rep.warnings
        assert got["rheology"]["b_mu"] == rep.rheology["b_mu"]
        assert got["full"]["design"] == rep.full.as_dict() and got["model"]["design"] == rep.model.as_dict()
        assert got["model"]["state"]["band_inertial_number"] == rep.model.state.band_inertial_number
        assert got["full"]["solve"]["bypass_fraction"] == rep.full_result.diagnostics["bypass_fraction"]
        np.testing.assert_array_equal(got["model"]["fields"]["porosity"], rep.model_result["porosity"])
        np.testing.assert_array_equal(got["model"]["fields"]["x"], rep.model_result["x"])
    with h5py.File(h5_path, "r") as f:  # the layout, read without the package
        assert f.attrs["format"] == "granular.scaleup"
        t = f["a1/table"]
        k = [q.decode() for q in t["quantity"][()]].index("chi = DP/(L (rho_s-rho_g) g (1-eps)) (T6.14)")
        assert t["full"][k] == reports["a1"].full.state.chi and t["ratio"][k] == pytest.approx(1.0, rel=1e-12)


def test_as_dict_is_plain():
    import json

    rep = scaleup.compare(worked(), d_model=1e-3, solve=False)
    d = rep.as_dict()
    json.dumps(d, allow_nan=True)  # plain values only
    assert d["model"]["design"]["d"] == 1e-3 and d["full"]["solve"] is None
    assert d["table"][0]["quantity"] == "bed diameter D"


# -- the example ------------------------------------------------------------------------


def check_example_output(out, stdout):
    assert sorted(p.name for p in out.iterdir()) == ["scaleup.csv", "scaleup.h5", "scaleup.png"]
    assert (out / "scaleup.png").stat().st_size > 10_000
    cases = scaleup.read_hdf5(out / "scaleup.h5")
    assert list(cases) == ["a1", "a5"]
    for case in cases.values():
        t = {r.quantity: r for r in case["table"]}
        assert case["regime_change"]
        assert t["solids velocity v_s (mass mean)"].ratio == pytest.approx(math.sqrt(0.05), rel=1e-9)
        assert t["chi = DP/(L (rho_s-rho_g) g (1-eps)) (T6.14)"].ratio == pytest.approx(1.0, rel=1e-12)
        assert 1 < t["fluidisation margin (solve)"].full < 1.3
    # More dilation, more bypass.
    bypass = [{r.quantity: r for r in c["table"]}["bypass fraction (solve)"].full for c in cases.values()]
    assert bypass[0] < bypass[1]
    with open(out / "scaleup.csv", newline="") as f:
        assert {line["case"] for line in csv.DictReader(f)} == {"a1", "a5"}
    assert stdout.count("scale-up a1 (dilatancy constant a = 1)") == 1  # printed once, by rank 0
    assert stdout.count("regime change: YES") == 2


@serial_only
@pytest.mark.slow
def test_scaleup_example_serial(tmp_path_factory):
    r, tmp_path = serial_run("scaleup.py", tmp_path_factory)
    assert r.returncode == 0, r.stderr
    check_example_output(tmp_path, r.stdout)


@serial_only
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
@pytest.mark.slow
@pytest.mark.mpi
def test_scaleup_example_mpi(tmp_path, tmp_path_factory):
    s, serial, r, out = serial_then_mpi("scaleup.py", tmp_path, tmp_path_factory)
    check_example_output(out, r.stdout)
    same_report(s, serial, r, out)


def test_importable_from_the_package():
    assert granular.scaleup is scaleup and "scaleup" in granular.__all__
