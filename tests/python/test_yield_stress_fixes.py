"""Yield-stress incline (MODELS 2.6): the pluggable f(T) of the scene and
the checks of its inputs, the accuracy of the default grid, and layers
that run away."""

import math

import numpy as np
import pytest

import granular
from granular import io
from granular.errors import ParameterTypeError
from granular.rheology import (
    BagnoldTemperatureFunction,
    CallableTemperatureFunction,
    PowerLawTemperatureFunction,
)
from granular.scenes.hysteresis import flow_thresholds
from granular.scenes.yield_stress_incline import classify_undecided, default_cells

D, G = 1e-3, 9.81
H, Z0 = 20 * D, 1 * D
RHO = 2500 * 0.6  # rho_p phi of the chute
MATERIAL = granular.materials.get("dem_yield_stress")
T_END = 2e5 * math.sqrt(D / G)


def chute(angle=25.5, cells=60, material=MATERIAL, **kw):
    return granular.InclinedChute(material, depth=H, angle=angle, z0=Z0, model="yield_stress", cells=cells, **kw)


def sheared(r):
    """Faces that shear far above the regularisation (gd_min = 1e-6 sqrt(g/d))."""
    return r["shear_rate"] > 1e-2 * math.sqrt(G / D)


# -- 1. f(T) is a parameter of the scene ---------------------------------------
def test_default_f_is_the_dem_fit():
    a, b = chute().solve(), chute(temperature_function=PowerLawTemperatureFunction.dem_fitted(D)).solve()
    np.testing.assert_array_equal(a["u"], b["u"])
    assert a.meta["scene"]["yield_stress"]["temperature_function"] == {
        "form": "power_law",
        "prefactor": 10.0,
        "exponent": 1.75,
        "T_ref": G * D,
    }


def test_the_profile_follows_the_law_with_the_given_f():
    # tau - mu_y p = rho d^2 |gd|^2 eta_0 f(T) on every sheared face, f = 1 + T_ref/T.
    f = BagnoldTemperatureFunction(T_ref=0.1 * G * D)
    r = chute(temperature_function=f).solve()
    assert r.diagnostics["state"] == "flowing"
    on = sheared(r)
    assert on.sum() > 20
    T, gd = r["theta"][on], r["shear_rate"][on]
    excess = (r["tau"][on] - 0.37 * r["p"][on]) / (RHO * D**2 * gd**2)
    np.testing.assert_allclose(excess, 1.0 + 0.1 * G * D / T, rtol=1e-6)
    # ... and not the DEM fit's profile.
    dem = chute().solve()
    assert abs(r.diagnostics["surface_velocity"] / dem.diagnostics["surface_velocity"] - 1) > 0.1
    assert r.meta["scene"]["yield_stress"]["temperature_function"]["form"] == "bagnold"


def test_doubling_the_prefactor_keeps_T_and_slows_the_layer_by_sqrt2():
    # With f -> 2 f the steady balance holds with T unchanged and gd / sqrt(2):
    # tau - mu_y p = rho d^2 gd^2 f(T) fixed, and heating gd (tau - mu p) and
    # conduction d/dz(k_0 rho d^2 gd dT/dz) both scale with gd.
    one = chute(temperature_function=PowerLawTemperatureFunction(10.0, 1.75, G * D)).solve()
    two = chute(temperature_function=PowerLawTemperatureFunction(20.0, 1.75, G * D)).solve()
    on = sheared(one)
    np.testing.assert_allclose(two["theta"][on], one["theta"][on], rtol=1e-4)
    np.testing.assert_allclose(two["shear_rate"][on], one["shear_rate"][on] / math.sqrt(2), rtol=1e-4)
    ratio = two.diagnostics["surface_velocity"] / one.diagnostics["surface_velocity"]
    assert ratio == pytest.approx(1 / math.sqrt(2), rel=1e-5)


def test_eta_0_of_the_material_multiplies_the_given_f():
    # eta_0 f(T): eta_0 = 2 with prefactor 10 is prefactor 20 with eta_0 = 1.
    doubled = MATERIAL.replace(yield_stress={"mu_y": 0.37, "mu": 0.45, "eta_0": 2.0})
    a = chute(material=doubled, temperature_function=PowerLawTemperatureFunction(10.0, 1.75, G * D)).solve()
    b = chute(temperature_function=PowerLawTemperatureFunction(20.0, 1.75, G * D)).solve()
    assert a.diagnostics["surface_velocity"] == pytest.approx(b.diagnostics["surface_velocity"], rel=1e-10)
    # Without a given f the DEM fit is divided by eta_0: the same layer as eta_0 = 1.
    c = chute(material=doubled).solve()
    assert c.diagnostics["surface_velocity"] == pytest.approx(
        chute().solve().diagnostics["surface_velocity"], rel=1e-10
    )


def test_a_callable_f_gives_the_built_in_result():
    def f(T):
        return 10.0 * (T / (G * D)) ** -1.75

    def df(T):
        return -1.75 * 10.0 * (T / (G * D)) ** -2.75 / (G * D)

    a = chute(cells=40, temperature_function=CallableTemperatureFunction(f, df, name="dem by hand")).solve()
    b = chute(cells=40).solve()
    assert a.diagnostics["surface_velocity"] == pytest.approx(b.diagnostics["surface_velocity"], rel=1e-8)
    assert a.meta["scene"]["yield_stress"]["temperature_function"] == {"form": "callable", "name": "dem by hand"}


def test_bad_temperature_function_is_named():
    for bad in ("dem", 1.0, lambda T: 1.0, PowerLawTemperatureFunction):
        with pytest.raises(ParameterTypeError, match="temperature_function must be a granular.rheology"):
            chute(temperature_function=bad)
    negative = CallableTemperatureFunction(lambda T: -1.0, lambda T: 0.0)
    with pytest.raises(ValueError, match=r"temperature_function .*f must be finite and > 0"):
        chute(temperature_function=negative)
    wrong_slope = CallableTemperatureFunction(lambda T: 1.0 + G * D / T, lambda T: 0.0)
    with pytest.raises(ValueError, match=r"temperature_function .*derivative must be that of f"):
        chute(temperature_function=wrong_slope)
    failing = CallableTemperatureFunction(lambda T: 1.0 / 0.0, lambda T: 0.0)
    with pytest.raises(ValueError, match=r"temperature_function .*failed: .*division by zero"):
        chute(temperature_function=failing)
    with pytest.raises(ValueError, match="temperature_function applies to model='yield_stress' only"):
        granular.InclinedChute("glass_beads", temperature_function=BagnoldTemperatureFunction(1e-3))


def test_bad_yield_stress_table_entries_are_named():
    f = PowerLawTemperatureFunction.dem_fitted(D)
    # At construction: f is no material constant.
    with pytest.raises(ValueError, match=r"yield_stress\['f'\].*temperature_function"):
        MATERIAL.replace(yield_stress={"mu_y": 0.37, "mu": 0.45, "f": f})
    # The table is a plain dict: changed after construction, it is checked
    # again where it is used, by the scene and by yield_stress_model.
    cases = [
        ("f", f, ValueError, r"yield_stress\['f'\]: f\(T\) is not a material constant.*temperature_function"),
        ("mu_y", "0.37", ParameterTypeError, r"yield_stress\['mu_y'\] = '0.37' has type str"),
        ("eta_0", None, ParameterTypeError, r"yield_stress\['eta_0'\] = None has type NoneType"),
        ("rho", 1500.0, ValueError, r"yield_stress has no constant 'rho'"),
        ("mu", 0.3, ValueError, r"yield_stress: mu = 0.3 is outside its valid range \(mu_y, inf\)"),
    ]
    for key, value, error, message in cases:
        m = MATERIAL.replace()
        m.yield_stress[key] = value
        for build in (lambda: chute(material=m), m.yield_stress_model):
            with pytest.raises(error, match=message) as info:
                build()
            assert "dem_yield_stress" in str(info.value)
            assert "keyword argument" not in str(info.value)


def test_yield_stress_model_takes_f():
    f = BagnoldTemperatureFunction(T_ref=0.1 * G * D)
    model = MATERIAL.yield_stress_model(f=f)
    p, gd, T = 100.0, 3.0, 0.05 * G * D
    tau = 0.37 * p + 2500 * D**2 * gd**2 * (1 + 0.1 * G * D / T)
    assert float(model.shear_stress(p, gd, T)) == pytest.approx(tau, rel=1e-12)
    # The default is the DEM fit for the material's eta_0.
    m = MATERIAL.replace(yield_stress={"mu_y": 0.37, "mu": 0.45, "eta_0": 2.0})
    assert float(m.yield_stress_model().shear_stress(p, gd, G * D)) == pytest.approx(
        0.37 * p + 2500 * D**2 * gd**2 * 10.0, rel=1e-12
    )


def test_scene_file_temperature_function():
    text = (
        'scene = "InclinedChute"\n[parameters]\nmaterial = "dem_yield_stress"\nmodel = "yield_stress"\n'
        "depth = 0.02\nz0 = 0.001\nangle = 25.5\ncells = 60\n"
        'temperature_function = {law = "BagnoldTemperatureFunction", T_ref = 0.000981}\n'
    )
    r = io.run(io.parse_scene(text))
    direct = chute(temperature_function=BagnoldTemperatureFunction(T_ref=0.000981)).solve()
    np.testing.assert_array_equal(r["u"], direct["u"])
    with pytest.raises(io.SceneFileError, match="temperature_function"):
        io.parse_scene(text.replace("BagnoldTemperatureFunction", "Bagnold"))
    with pytest.raises(io.SceneFileError, match="T_ref"):
        io.parse_scene(text.replace("T_ref = 0.000981", "T_ref = -1.0"))


# -- 2. the default grid ---------------------------------------------------------
def test_default_grid_is_within_a_percent_of_the_converged_velocity():
    # Second order: the surface velocity's error falls by 4 per doubling, so
    # the Richardson extrapolation of 2N and 4N cells is the converged value.
    angle = 25.416  # a quarter of the way up the steady branch
    c = chute(angle, cells=None)
    n = c.cells
    assert n == default_cells(H, D)
    u = {k: chute(angle, cells=k).solve().diagnostics["surface_velocity"] for k in (n // 2, 2 * n, 4 * n)}
    u[n] = c.solve().diagnostics["surface_velocity"]
    converged = u[4 * n] + (u[4 * n] - u[2 * n]) / 3
    err = {k: abs(u[k] / converged - 1) for k in (n // 2, n)}
    assert err[n] < 0.01, err
    assert math.log2(err[n // 2] / err[n]) == pytest.approx(2.0, abs=0.1)
    # The tests' 60 cells are tens of per cent off (why they check shapes, not values).
    assert abs(chute(angle).solve().diagnostics["surface_velocity"] / converged - 1) > 0.1


def test_default_cells_rule():
    # 400 up to 20 grains, growing as sqrt(H) beyond.
    assert default_cells(10 * D, D) == default_cells(20 * D, D) == 400
    assert default_cells(80 * D, D) == 800
    deep = granular.InclinedChute("dem_yield_stress", depth=60 * D, z0=Z0, angle=24.7, model="yield_stress")
    assert deep.cells == math.ceil(400 * math.sqrt(3)) == deep.describe()["cells"]
    # The other models keep their 400 cells; an explicit count is kept.
    assert granular.InclinedChute("glass_beads", depth=60 * D).cells == 400
    assert chute(cells=60).cells == 60
    with pytest.raises(ParameterTypeError, match="cells"):
        chute(cells=400.0)


# -- 3. runaway ------------------------------------------------------------------
BAGNOLD = BagnoldTemperatureFunction(T_ref=0.1 * G * D)


def test_runaway_at_a_bounded_velocity_is_reported():
    # f -> 1 as T -> inf: once hot the heating no longer depends on T and,
    # insulated, nothing balances it: T grows as t, the velocity levels off
    # at the Bagnold limit gd = sqrt((tau - mu_y p)/(rho d^2)).
    c = chute(26.5, cells=40, temperature_function=BAGNOLD)
    r = c.transient(T_END)
    d = r.diagnostics
    assert d["outcome"] == "runaway" and d["runaway"]
    assert d["temperature_growth"] == pytest.approx(1.0, abs=0.05)
    # The energy of the layer grows at the rate of its heating.
    energy = np.trapezoid(1.5 * RHO * r["theta"], r["z"])
    assert energy / d["final_time"] == pytest.approx(d["source_integral"], rel=0.02)
    z = r["z"]
    excess = np.maximum(RHO * G * math.sin(math.radians(26.5)) * (H - z) - 0.37 * r["p"], 0.0)
    gd_limit = np.sqrt(excess / (RHO * D**2))
    u_limit = np.sum(0.5 * (gd_limit[1:] + gd_limit[:-1]) * np.diff(z))
    assert d["surface_velocity"] == pytest.approx(u_limit, rel=1e-4)
    with pytest.raises(granular.SolverError, match="runs away, T growing without bound"):
        c.solve()


def test_settling_and_heating_layers_are_not_runaways():
    # A layer still heating up from rest towards its steady state, and one
    # settling slowly, stay undecided when t_end comes too early.
    c = chute(25.5, cells=40, temperature_function=BAGNOLD)
    for t_end in (0.5, 1.0, 3.0):
        assert c.transient(t_end).diagnostics["outcome"] == "undecided"
    assert c.transient(T_END).diagnostics["outcome"] == "steady"
    dem = chute(25.79, cells=40).transient(T_END)
    assert dem.diagnostics["outcome"] == "undecided" and not dem.diagnostics["runaway"]
    # Synthetic histories: T ~ t at a fixed velocity runs away; T settling
    # exponentially, or growing exponentially with the velocity, does not.
    t = np.geomspace(1e-3, 10.0, 200)
    level = np.ones_like(t)
    assert classify_undecided(t, 1.0 + t, level, 10.0, energy_residual=0.7) == "runaway"
    assert classify_undecided(t, 1.0 + t, level, 10.0, energy_residual=1e-4) is None
    assert classify_undecided(t, 2.0 - np.exp(-t), level, 10.0, energy_residual=0.1) is None
    assert classify_undecided(t, np.exp(t), np.exp(0.875 * t), 10.0, energy_residual=1.0) is None


def test_flow_thresholds_report_runaway_instead_of_no_flow():
    # A low-friction material with Bagnold's f: above theta_start the layer
    # released from rest runs away; at theta_start + span no steady state.
    m = MATERIAL.replace(yield_stress={"mu_y": 0.25, "mu": 0.3})
    c = chute(18.0, cells=40, material=m, temperature_function=BAGNOLD)
    stop, start = c.thresholds()
    top = c.with_angle(start + 2.0).transient(T_END)
    assert top.diagnostics["outcome"] == "runaway"
    r = flow_thresholds(c, tolerance=0.05, progress=False)
    assert r["outcome_at_top"] == "runaway"
    assert r["acceleration_angle"] is not None and r["start_angle"] < r["acceleration_angle"] < start + 2.0
    assert c.with_angle(r["acceleration_angle"] + 0.1).transient(T_END).diagnostics["runaway"]
    # Steady flows below the runaway angle: the branch ends there.
    assert r["branch_high_end"] <= r["acceleration_angle"] + 0.05
    assert c.with_angle(r["branch_high_end"]).solve().diagnostics["state"] == "flowing"


def test_flow_thresholds_says_what_the_top_of_the_bracket_did():
    # A top run stopped too early is undecided, and the message says so.
    c = chute(25.5, cells=40)
    with pytest.raises(granular.SolverError, match=r"still evolving when t_end = .* was reached"):
        flow_thresholds(c, tolerance=0.05, t_end=1e-3, progress=False)
