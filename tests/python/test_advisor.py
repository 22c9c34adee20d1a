"""The model advisor (granular.advise) and model="auto": the level chosen
where the answer is known, the criteria against hand computations from the
dilatancy law and the closed forms, escalation on a failed check and its
record, and the stop (a warning, not an error) when the next level lacks
inputs."""

import contextlib
import math
import warnings

import numpy as np
import pytest

import granular
from granular import advisor, io
from granular.advisor import ModelSelectionWarning, model_selection
from granular.scenes import inclined_chute

BEADS = granular.materials.get("glass_beads")  # phi 0.83 -> 0.75 over I in [0, 1]
DILATANT = BEADS.replace(phi_max=0.64, phi_min=0.44)  # slope 0.2: compressibility shows by I ~ 0.3
# The silo_hopper temperature constants with mu(I) and dilatancy added, so
# that every level of the chute can be built (test_temperature_chute's slot).
ALL_LEVELS = granular.materials.get("silo_hopper").replace(
    mu_s=BEADS.mu_s, mu_2=BEADS.mu_2, I_0=BEADS.I_0, phi_max=0.64, phi_min=0.44
)
B_HOT, P_HOT = 0.05, 0.95 * 1000.0 * 9.81 * 0.05 / 0.3


def wall_inertial_number(material, mu_w):
    """mu(I_w) = mu_w at a Coulomb wall, mu(I) inverted by hand."""
    return material.I_0 * (mu_w - material.mu_s) / (material.mu_2 - mu_w)


def hand_variation(material, mu_w):
    """(phi(0) - phi(I_w)) / phi(0) of the linear dilatancy law: the plug is at
    I = 0, the wall at I_w (below saturation in these cases)."""
    I_w = wall_inertial_number(material, mu_w)
    assert I_w < 1.0
    return (material.phi_max - material.phi_min) * I_w / material.phi_max


def chute(material=BEADS, mu_w=0.5, **kw):
    return granular.VerticalChute(material, half_width=0.02, wall="coulomb", wall_friction=mu_w, **kw)


@contextlib.contextmanager
def no_model_warnings():
    """A ModelSelectionWarning inside is an error."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelSelectionWarning)
        yield


# -- advice -------------------------------------------------------------------
def test_dense_slot_at_low_flow_rate_needs_only_mu_i():
    a = granular.advise(chute(), flow_rate=30.0)
    assert (a.model, a.level, a.needed, a.levels) == (
        "mu_i",
        0,
        "mu_i",
        ("mu_i", "phi_closure", "granular_temperature"),
    )
    c = a.criteria["solid_fraction_variation"]
    assert c["value"] == pytest.approx(hand_variation(BEADS, 0.5), rel=1e-9)  # 2.2 %
    assert c["value"] < 0.03 and c["threshold"] == 0.10 and c["passed"] is True
    # Band and plug against the closed form of the Coulomb chute: the plug
    # ends where tau/p = mu_s y/b reaches mu_s, y = b mu_s/mu_w.
    plug = a.criteria["plug_width_d"]
    assert plug["value"] == pytest.approx(2 * 0.02 * BEADS.mu_s / 0.5 / BEADS.d, rel=1e-6) and plug["passed"]
    assert 5.0 < a.criteria["shear_band_width_d"]["value"] < (0.02 - 0.02 * BEADS.mu_s / 0.5) / BEADS.d
    assert a.criteria["gas_drag_to_weight"]["passed"] is None  # no gas: not applicable
    assert a.criteria["development_length"]["passed"] is None  # 1D: by construction
    assert a.warnings == []
    assert any("2.2 %" in r for r in a.reasons)
    assert a.as_dict()["criteria"]["solid_fraction_variation"]["value"] == c["value"]


def test_fast_dilatant_flow_needs_phi_closure():
    a = granular.advise(chute(DILATANT, 0.55), flow_rate=300.0)
    assert (a.model, a.level, a.needed) == ("phi_closure", 1, "phi_closure")
    c = a.criteria["solid_fraction_variation"]
    expected = hand_variation(DILATANT, 0.55)  # 0.2 * 0.5016 / 0.64
    assert expected == pytest.approx(0.1568, abs=1e-3)
    assert c["value"] == pytest.approx(expected, rel=1e-9) and c["passed"] is False
    assert a.criteria["dilatancy_range"]["value"] == pytest.approx(wall_inertial_number(DILATANT, 0.55), rel=1e-9)
    assert a.criteria["dilatancy_range"]["passed"] is True
    assert any("15.7 %" in r for r in a.reasons)


def test_gas_and_length_criteria_against_hand_values():
    a = granular.advise(chute(), flow_rate=30.0, gas_pressure_gradient=2000.0, length=0.06)
    chi = 2000.0 / (BEADS.rho_p * 0.6 * 9.81)
    assert a.criteria["gas_drag_to_weight"]["value"] == pytest.approx(chi, rel=1e-12)  # 0.136
    assert a.criteria["gas_drag_to_weight"]["passed"] is False
    # Janssen: 3 lambda, lambda = b / (K mu_w), K = 1.
    assert a.criteria["development_length"]["value"] == pytest.approx(0.06 / (3 * 0.02 / 0.5), rel=1e-9)
    assert a.criteria["development_length"]["passed"] is False
    assert a.model == "mu_i"  # no level relaxes either: warnings, not a different level
    assert any("gas" in w for w in a.warnings) and any("development_length" in w for w in a.warnings)
    assert any("2D solver" in r for r in a.reasons)


def test_requested_creep_needs_the_temperature_level():
    a = granular.advise(chute(), flow_rate=30.0, outputs=["velocity", "creep"])
    assert a.criteria["outputs_nonlocal"] == {**a.criteria["outputs_nonlocal"], "value": ["creep"], "passed": False}
    assert a.needed == "granular_temperature" and a.model == "mu_i"  # glass beads: no temperature constants
    assert any("granular_temperature would relax" in w and "temperature constants" in w for w in a.warnings)


def test_unknown_outputs_and_context_are_errors_with_the_allowed_names():
    with pytest.raises(
        ValueError,
        match=r"outputs \['creap'\] are not known for VerticalChute; allowed: "
        r"velocity, flow_rate, .*creep, granular_temperature",
    ):
        granular.advise(chute(), outputs=["velocity", "creap"], flow_rate=30.0)
    with pytest.raises(
        ValueError,
        match=r"unknown context \['lenght'\].*allowed: flow_rate, plug_velocity, "
        r"pressure, length, gas_pressure_gradient",
    ):
        granular.advise(chute(), flow_rate=30.0, lenght=1.0)
    with pytest.raises(ValueError, match="exactly one of flow_rate, plug_velocity, pressure"):
        granular.advise(chute())
    with pytest.raises(ValueError, match="hysteresis"):  # an incline output, not a chute one
        granular.advise(chute(), outputs="hysteresis", flow_rate=30.0)


def test_inclined_chute_hysteresis():
    a = granular.advise(granular.InclinedChute(BEADS, depth=0.01, angle=25.0), outputs=["hysteresis"])
    assert a.model == "mu_i" and a.criteria["outputs_hysteresis"]["passed"] is False
    # Bagnold: the mu(I) layer has I = I_theta, mu(I_theta) = tan(theta), throughout.
    I = wall_inertial_number(BEADS, math.tan(math.radians(25.0)))
    assert a.criteria["solid_fraction_variation"]["value"] == pytest.approx(
        (BEADS.phi_max - BEADS.phi_min) * I / BEADS.phi_max, rel=1e-6
    )
    if "yield_stress" not in inclined_chute.MODELS:
        assert a.needed is None
        return
    assert a.needed == "yield_stress" and any("yield-stress constants" in w for w in a.warnings)
    # Inside [atan(mu_y), atan(mu)] = [20.30, 24.23] deg the state depends on history.
    ys = granular.InclinedChute("dem_yield_stress", depth=0.01, angle=22.0, model="yield_stress")
    b = granular.advise(ys)
    band = b.criteria["hysteresis_band"]
    assert band["threshold"] == pytest.approx([math.degrees(math.atan(0.37)), math.degrees(math.atan(0.45))])
    assert band["passed"] is False and b.model == "yield_stress"


# -- model="auto" ---------------------------------------------------------------
def test_auto_escalates_when_the_check_fails_and_records_it(shared_dir):
    with no_model_warnings():
        r = chute(DILATANT, 0.55, model="auto").solve(flow_rate=300.0)
    sel = model_selection(r)
    assert sel["model"] == "phi_closure" == r.meta["scene"]["model"] == r.diagnostics["model"]
    assert [t["model"] for t in sel["tried"]] == ["mu_i", "phi_closure"]
    first, second = sel["tried"]
    assert first["criteria"]["solid_fraction_variation"]["value"] == pytest.approx(
        hand_variation(DILATANT, 0.55), rel=1e-9
    )
    assert first["outcome"].startswith("escalated to phi_closure") and first["violates"] == ["incompressible"]
    assert second["outcome"] == "accepted" and sel["escalations"] == [first["outcome"]]
    assert sel["advice"]["model"] == "phi_closure" and sel["warnings"] == []
    # The level's own result: phi from phi_max in the plug to phi(I_w) at the wall.
    I_w = wall_inertial_number(DILATANT, 0.55)
    assert r["phi"].max() == 0.64 and r["phi"].min() == pytest.approx(0.64 - 0.2 * I_w, rel=1e-9)
    direct = chute(DILATANT, 0.55, model="phi_closure").solve(flow_rate=300.0)
    np.testing.assert_array_equal(r["u"], direct["u"])
    # The record survives the file.
    shared_dir.mkdir(parents=True, exist_ok=True)
    again = granular.load(r.save(shared_dir / "auto.h5"))
    assert model_selection(again)["tried"][0]["criteria"] == first["criteria"]


def test_auto_does_not_escalate_when_the_check_passes():
    with no_model_warnings():
        r = chute(model="auto").solve(flow_rate=30.0)
    sel = model_selection(r)
    assert [(t["model"], t["outcome"]) for t in sel["tried"]] == [("mu_i", "accepted")]
    assert sel["escalations"] == [] and r.diagnostics["model"] == "mu_i"
    np.testing.assert_array_equal(r["u"], chute().solve(flow_rate=30.0)["u"])


def test_auto_escalates_to_the_temperature_model_when_it_has_its_inputs():
    # mu_s p exceeds the wall stress: mu(I) leaves the slot static (a band
    # of 0 d), which only the non-local level can move.
    scene = granular.VerticalChute(ALL_LEVELS, half_width=B_HOT, wall="no_slip", wall_temperature=1.0, model="auto")
    with no_model_warnings():
        r = scene.solve(pressure=P_HOT)
    sel = model_selection(r)
    assert [t["model"] for t in sel["tried"]] == ["mu_i", "granular_temperature"]
    assert sel["tried"][0]["criteria"]["shear_band_width_d"]["value"] == 0.0
    assert sel["tried"][1]["criteria"]["temperature_root"]["value"] == "cold"
    assert r.diagnostics["state"] == "cold" and r.meta["scene"]["model"] == "granular_temperature"


@pytest.mark.parametrize("given, lacking", [({}, "wall temperature"), ({"wall_temperature": 1.0}, "imposed pressure")])
def test_auto_stops_with_a_warning_when_the_next_level_lacks_inputs(given, lacking):
    # A thin band under mu(I) (no-slip wall, low flow): non-local effects
    # matter, but the temperature level needs a pressure and a wall theta.
    scene = granular.VerticalChute(ALL_LEVELS, half_width=B_HOT, wall="no_slip", model="auto", **given)
    with pytest.warns(ModelSelectionWarning, match=lacking):
        r = scene.solve(flow_rate=1.0)
    sel = model_selection(r)
    (only,) = sel["tried"]
    band = only["criteria"]["shear_band_width_d"]
    assert band["value"] == pytest.approx(r.diagnostics["shear_band_width"] / ALL_LEVELS.d) and band["value"] < 5
    assert only["outcome"].startswith("kept: violates ['local']") and lacking in only["outcome"]
    assert r.meta["scene"]["model"] == "mu_i" and any(lacking in w for w in sel["warnings"])


def test_shear_cell_auto_checks_its_only_level():
    with no_model_warnings():
        r = granular.ShearCellProfile(BEADS, model="auto").solve()
    sel = model_selection(r)
    assert [(t["model"], t["outcome"]) for t in sel["tried"]] == [("mu_i", "accepted")]
    np.testing.assert_array_equal(r["u"], granular.ShearCellProfile(BEADS).solve()["u"])
    # Coarser grains: the same sheared layer is under 5 d; the non-local level
    # needs temperature constants these beads lack.
    coarse = BEADS.replace(d=2e-3)
    with pytest.warns(ModelSelectionWarning, match="granular_temperature would relax it but is not available"):
        r = granular.ShearCellProfile(coarse, model="auto").solve()
    t = model_selection(r)["tried"][0]["criteria"]["sheared_thickness_d"]
    z = r["z"][r["shear_rate"] > 0]
    assert t["value"] == pytest.approx((z.max() - z.min()) / coarse.d) and t["passed"] is False
    # With them, auto escalates to the granular-temperature profile.
    warm = coarse.replace(temperature={"rho": 1500.0, "eta_0": 1.0, "k_0": 1.0, "theta_star": 10.0, "mu": 0.4})
    with no_model_warnings():
        r = granular.ShearCellProfile(warm, model="auto", cells=200).solve()
    assert [t["model"] for t in model_selection(r)["tried"]] == ["mu_i", "granular_temperature"]
    assert r.diagnostics["model"] == "granular_temperature" and "theta" in r


def test_auto_in_a_scene_file_and_bad_model():
    r = io.run(
        io.parse_scene(
            'scene = "VerticalChute"\n[parameters]\nwall_friction = 0.5\nmodel = "auto"\n[solve]\nflow_rate = 30.0\n'
        )
    )
    assert model_selection(r)["model"] == "mu_i"
    with pytest.raises(ValueError, match="'auto'"):
        granular.VerticalChute(BEADS, wall_friction=0.5, model="mu_j")
    with pytest.raises(ValueError, match="cannot be built at any model level"):
        granular.VerticalChute("silo_hopper", wall="no_slip", model="auto")
    assert advisor.assumptions("phi_closure") >= {"local", "linear_dilatancy"}
    assert "incompressible" not in advisor.assumptions("phi_closure")
