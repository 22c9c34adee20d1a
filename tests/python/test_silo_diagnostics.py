"""What the silo scenes report beside the fields: the Janssen fits (K free
and K = 1) against the wall's own friction, fits that fail without losing
the solution, the boundaries' least normal stress with a warning on
tension, and the wall's shear band along the height."""

import warnings

import numpy as np
import pytest

from granular.scenes.silo import Silo


@pytest.fixture(scope="module")
def solved(solved_silo):
    """The default silo on 8 x 40 cells and the warnings of its solve
    (solved once, see conftest.py)."""
    return solved_silo


@pytest.mark.slow
def test_janssen_with_k_one_reads_the_walls_friction(solved):
    """The continuum model has no normal-stress difference (K = 1): with K
    held, the fitted mu_w is the wall's own mean tau / sigma_n within a few
    per cent, and so is Walker's in the hopper."""
    _, r, _ = solved
    d = r.diagnostics
    mean = d["janssen_wall_mean_friction"]
    w = r["wall_shear_stress"] / r["wall_normal_stress"]
    assert 0.2 < mean < 0.6 and np.isfinite(w).any()
    assert d["janssen_k1_wall_friction"] == pytest.approx(mean, rel=0.1)
    assert d["walker_wall_friction"] == pytest.approx(d["walker_wall_mean_friction"], rel=0.1)
    assert d["janssen_points"] > 10


@pytest.mark.slow
def test_boundary_tension_is_reported_and_warned(solved):
    """The imposed outlet velocity pulls on the material at the outlet: the
    least normal stress of each side is in the diagnostics (on every rank)
    and tension is warned about."""
    silo, r, caught = solved
    d = r.diagnostics
    sides = ("south", "east", "north")
    per_side = {s: silo.flow.wall_profile(s)["normal_stress"].min() for s in sides}
    for s in sides:
        assert d[f"min_boundary_normal_stress_{s}"] == pytest.approx(per_side[s])
    assert d["min_boundary_normal_stress"] == min(per_side.values())
    assert d["min_boundary_normal_stress_side"] == min(per_side, key=per_side.get)
    tensile = d["min_boundary_normal_stress"] < 0
    warned = [w for w in caught if issubclass(w.category, RuntimeWarning) and "tension" in str(w.message)]
    assert bool(warned) == (tensile and silo.flow.comm.rank == 0)  # warned once, by rank 0


@pytest.mark.slow
def test_shear_band_along_the_height(solved):
    """One band width per cell row, in grains: between zero and the radius,
    the 99 % band wider than the 95 % one; in mid-cylinder the band is
    narrower than the radius (a plug in the core)."""
    silo, r, _ = solved
    d_grain = silo.model._params["d"]
    z, w95, w99 = r["band_z"], r["shear_band_width_95"], r["shear_band_width_99"]
    assert z.shape == w95.shape == w99.shape == (silo.grid.ny,)
    assert (w95 >= 0).all() and (w99 >= w95 - 1e-12).all()
    assert (w99 * d_grain <= silo.radius + 1e-12).all()
    mid = np.argmin(np.abs(z - (silo.hopper_height + 0.5 * silo.cylinder_height)))
    assert w95[mid] * d_grain < 0.8 * silo.radius


@pytest.mark.slow
def test_a_failed_fit_keeps_the_solution():
    """At slip length 30 d the cylinder's wall stress does not saturate like
    Janssen's: the fits record what they found (or why they failed) and the
    solved state is returned."""
    silo = Silo(cells=(8, 40), slip_length_factor=30)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = silo.solve()
    d = r.diagnostics
    assert np.isfinite(r["v"]).all()
    assert ("janssen_error" in d) or np.isfinite(d["janssen_wall_friction"])
    assert d["janssen_k1_wall_friction"] == pytest.approx(d["janssen_wall_mean_friction"], rel=0.15)


@pytest.mark.slow
def test_flat_bottom_silo_reports_the_same(solved_flat_bottom_silo):
    silo, r, _ = solved_flat_bottom_silo  # FlatBottomSilo(cells=(3, 6, 40)), see conftest.py
    d = r.diagnostics
    assert {"min_boundary_normal_stress_south", "janssen_wall_mean_friction", "janssen_k1_wall_friction"} <= set(d)
    assert r["shear_band_width_95"].shape == (silo.grid.ny,)
