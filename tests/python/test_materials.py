"""Named material parameter sets build the laws their data allow."""

import math

import pytest

import granular.materials as gm


def test_all_materials_listed_and_build_what_they_can():
    names = gm.names()
    for required in (
        "glass_beads",
        "silo_hopper",
        "silo_flat_bottom",
        "steel_grit",
        "zinc_grit",
        "iron_beads",
        "glass_beads_shear_cell",
        "moving_bed",
        "dem_yield_stress",
    ):
        assert required in names
    g = gm.get("glass_beads")
    assert g.mu_i().mu(0.0) == pytest.approx(math.tan(math.radians(20.9)))
    assert g.dilatancy().solid_fraction(1.0) == pytest.approx(0.75)
    assert g.phi_closure().F(0.79) == pytest.approx(0.5)
    assert 0 < g.partially_regularized_mu_i().threshold < 0.279
    s = gm.get("silo_hopper").eyring()
    assert s.viscosity(1e9) == pytest.approx(1000.0 * 9e-6, rel=1e-6)
    assert gm.get("moving_bed").linear_mu_i().mu(0.5) == pytest.approx(2.0)
    assert gm.get("moving_bed").dilatancy().porosity(0.01) == pytest.approx(0.41)
    assert gm.get("iron_beads").wall_friction("wood") == pytest.approx(math.tan(math.radians(31.5)))
    assert gm.get("steel_grit").wall_friction() == pytest.approx(math.tan(math.radians(17.75)))
    y = gm.get("dem_yield_stress").yield_stress_model()
    assert y.mu_y == 0.37


def test_missing_values_named():
    with pytest.raises(ValueError, match="mu_2, I_0"):
        gm.get("steel_grit").mu_i()
    with pytest.raises(ValueError, match="rho_p"):
        gm.get("iron_beads").inertial_rheology()
    with pytest.raises(ValueError, match="several wall surfaces"):
        gm.get("iron_beads").wall_friction()
    with pytest.raises(ValueError, match="not one of"):
        gm.get("sand")
    filled = gm.get("steel_grit").replace(mu_2=0.8, I_0=0.3)
    assert filled.mu_i().mu_2 == 0.8
