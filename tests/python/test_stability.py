"""Where methods fail (granular.study.stability): transient runs of mu(I)
linearised about simple shear grow faster under grid refinement outside the
well-posed window and not inside it; the partially regularised law stops
that; the boundary the runs find is the root of the criterion Q; the runs,
the discrete dispersion relation and the continuum agree."""

import json
import math

import numpy as np
import pytest
from mpi4py import MPI

import granular
from granular import rheology as rh
from granular.study import stability as st

# The study is numpy alone (no communicator anywhere): under mpirun every
# rank would only repeat the serial run.
pytestmark = pytest.mark.skipif(MPI.COMM_WORLD.Get_size() > 1, reason="no MPI involved: run serially")

GRIDS = (16, 32, 64)
I_MAP = 10.0 ** (-3 + np.arange(11) / 3)  # 1e-3 .. 2.15, three per decade


@pytest.fixture(scope="module")
def jop():
    return granular.materials.get("glass_beads").mu_i()


@pytest.fixture(scope="module")
def pr(jop):
    return rh.PartiallyRegularizedMuI(jop.mu_s, jop.mu_2, jop.I_0)


@pytest.fixture(scope="module")
def jop_map(jop):
    return st.stability_map(jop, I_MAP, GRIDS)


@pytest.fixture(scope="module")
def pr_map(pr):
    return st.stability_map(pr, I_MAP, GRIDS)


# ---------------------------------------------------------------- theory
@pytest.mark.parametrize(
    "law",
    [
        rh.MuI(0.38, 0.64, 0.279),
        rh.MuI(0.38, 0.64, 0.279, 0.05),
        rh.PartiallyRegularizedMuI(0.38, 0.64, 0.279),
        rh.LinearMuI(0.3, 0.4),
    ],
)
def test_linearisation_reproduces_the_criterion(law):
    I = np.geomspace(1e-4, 0.9 if isinstance(law, rh.LinearMuI) else 10.0, 300)
    nu, m = st.base_coefficients(law, I)
    Q = law.ill_posedness_indicator(I)
    # The package's Q is 4 nu^2 - 4 nu + m^2 with this linearisation's nu and m ...
    np.testing.assert_allclose(Q, 4 * nu**2 - 4 * nu + m**2, rtol=1e-9, atol=1e-12)
    # ... and the k^2 coefficient of the growth rate is positive in some
    # direction exactly where Q > 0.
    g = st.max_principal_growth(law, I)
    clear = np.abs(Q) > 1e-6
    np.testing.assert_array_equal((g > 0)[clear], (Q > 0)[clear])


def test_continuum_dispersion_has_the_principal_part(jop):
    theta = np.radians([3.0, 6.0, 20.0, 45.0, 84.0, 120.0])
    k = 1e3
    lam = st.continuum_growth(jop, [1e-3, 0.1], k * np.cos(theta), k * np.sin(theta))
    nu, m = st.base_coefficients(jop, [1e-3, 0.1])
    g = st.principal_growth(nu[:, None], m[:, None], np.sin(2 * theta))
    np.testing.assert_allclose(lam / k**2, g, atol=1e-5)
    assert lam[0].max() > 0 > lam[1].max()  # 1e-3 ill posed, 0.1 well posed


def test_grid_dispersion_converges_at_second_order(jop):
    errors = []
    for N in (32, 64, 128):
        box = st.Box(N)
        kx, ky = box.wavenumbers()
        modes = [(1, 2), (3, 5), (-2, 7)]
        g = st.grid_growth(jop, [1e-3, 0.1], box)
        exact = st.continuum_growth(jop, [1e-3, 0.1], [kx[i, j] for i, j in modes], [ky[i, j] for i, j in modes])
        errors.append(np.abs(np.array([g[:, i, j] for i, j in modes]).T - exact).max())
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > 1.9), rates


def test_discrete_boundary_converges_to_the_criterion(jop):
    """The discretisation is ill posed exactly where the law is: 3 % inside
    either edge the largest discrete growth rate quadruples when N doubles,
    3 % outside it converges."""
    ((lo, hi),) = jop.well_posed_window()
    ill, well = np.array([lo / 1.03, hi * 1.03]), np.array([lo * 1.03, hi / 1.03])
    top = {
        N: (
            np.nanmax(st.grid_growth(jop, ill, st.Box(N)), axis=(1, 2)),
            np.nanmax(st.grid_growth(jop, well, st.Box(N)), axis=(1, 2)),
        )
        for N in (256, 512)
    }
    assert np.all(top[512][0] > 3.5 * top[256][0]) and np.all(top[256][0] > 1)
    assert np.all(top[512][1] < 0) and np.all(np.abs(top[512][1] - top[256][1]) < 0.02)


# ---------------------------------------------------------------- the transient solver
def single_mode(box, i, j):
    """Velocity of the lattice mode (i, j) from a streamfunction on the corners."""
    op = st.LinearisedShear(rh.MuI(0.38, 0.64, 0.279), [0.1], box)
    kx, ky = box.wavenumbers()
    x, y = np.arange(box.N)[:, None] * op.hx, np.arange(box.N)[None, :] * op.hy
    psi = np.cos(kx[i, j] * x + ky[i, j] * y)
    return st._dp(psi, 1, op.hy), -st._dp(psi, 0, op.hx)


@pytest.mark.parametrize("I", [1e-3, 0.1, 2.0])
def test_single_modes_grow_at_the_dispersion_rate(jop, I):
    box = st.Box(32)
    lam = st.grid_growth(jop, [I], box)[0]
    top = np.unravel_index(np.nanargmax(lam), lam.shape)
    for i, j in [top, (1, 1), (2, 5), (3, 2)]:
        run = st.LinearisedShear(jop, [I], box).run(0.1, initial=single_mode(box, i, j), fit_from=0.0)
        assert run.growth[0] == pytest.approx(lam[i, j], rel=1e-3, abs=1e-3), (i, j)
        assert run.divergence < 1e-12


def test_time_step_does_not_set_the_growth(jop):
    """RK4 at the default step against half of it, ill- and well-posed."""
    I = [1e-3, 0.1, 2.0]
    a = st.transient_run(jop, I, 32)
    b = st.transient_run(jop, I, 32, cfl=st.CFL / 2)
    assert b.steps >= 2 * a.steps - 1
    np.testing.assert_allclose(a.growth, b.growth, rtol=1e-3, atol=1e-3)
    assert a.growth[1] < 0  # the well-posed state decays: the stepping is stable


def test_noise_is_shared_between_grids(jop):
    """The same wave vector gets the same streamfunction amplitude on every
    grid: the velocity amplitudes differ only by the difference factor of
    u = dpsi/dy on each grid."""
    boxes = st.Box(16), st.Box(32)
    amps = [np.fft.fft2(st.LinearisedShear(jop, [0.1], b).noise(seed=3)[0][0]) / b.N**2 for b in boxes]
    ky = boxes[0].wavenumbers()[1]
    h16, h32 = boxes[0].spacing[1], boxes[1].spacing[1]
    for i, j in [(1, 1), (2, -3), (-1, 4)]:
        factor = ((np.exp(1j * ky[i, j] * h32) - 1) / h32) / ((np.exp(1j * ky[i, j] * h16) - 1) / h16)
        assert amps[1][i, j] / amps[0][i, j] == pytest.approx(factor, rel=1e-12)


# ---------------------------------------------------------------- the maps
def nearest(smap, I):
    return int(np.argmin(np.abs(np.log(smap.I / I))))


@pytest.mark.parametrize("I", [1e-3, 2.0])
@pytest.mark.slow
def test_ill_posed_growth_rises_like_N_squared(jop_map, I):
    g = jop_map.growth[nearest(jop_map, I)]
    assert jop_map.Q[nearest(jop_map, I)] > 0.1
    assert np.all(np.diff(g) > 0) and g[0] > 0
    assert g[-1] > 1.5 * 4 * g[0]  # 16 -> 64: far more than 1.5, about 16
    assert 3.0 < g[-1] / g[-2] < 5.0  # 32 -> 64: N^2 gives 4


@pytest.mark.slow
def test_well_posed_growth_is_bounded(jop_map):
    inside = jop_map.Q < -0.03
    assert inside.sum() >= 4
    assert np.all(jop_map.growth[inside] < 0)
    assert np.all(np.abs(jop_map.growth[inside, -1] - jop_map.growth[inside, -2]) < 0.1)


@pytest.mark.slow
def test_runs_agree_with_the_dispersion_relation(jop_map, pr_map):
    for smap in (jop_map, pr_map):
        # A norm is a sum of exponentials: its slope cannot beat the top mode.
        assert np.all(smap.growth <= smap.dispersion + 0.01 * np.abs(smap.dispersion) + 0.01)
    # Where the top modes outgrow the rest within the run, the fitted rate is
    # theirs (a band of nearly equal rates keeps it a little below the top).
    fast = jop_map.dispersion * jop_map.settings["duration"] > 20
    assert fast.sum() >= 3
    np.testing.assert_allclose(jop_map.growth[fast], jop_map.dispersion[fast], rtol=0.05)


@pytest.mark.slow
def test_boundary_matches_the_criterion(jop, jop_map):
    ((lo, hi),) = jop.well_posed_window()
    found = jop_map.comparison()
    assert [c["theory"] for c in found] == pytest.approx([lo, hi])
    assert all(c["steps"] <= 1.0 for c in found), found
    low = found[0]
    assert low["bracketed"] and low["bracket"][0] < lo < low["bracket"][1]
    # Away from the edges (more than one I step) the runs classify as the theory does.
    step = math.log(jop_map.I[1] / jop_map.I[0])
    far = np.min(np.abs(np.log(jop_map.I[:, None] / np.array([lo, hi])[None, :])), axis=1) > step
    np.testing.assert_array_equal(jop_map.ill_posed[far], (jop_map.Q > 0)[far])
    assert np.all(~jop_map.ill_posed[jop_map.Q < 0])  # no false alarm anywhere


@pytest.mark.slow
def test_partial_regularisation_stops_the_growth(pr, jop_map, pr_map):
    assert not pr_map.ill_posed.any() and pr_map.numeric_edges() == []
    low = (jop_map.I < pr.threshold) & jop_map.ill_posed
    assert low.sum() >= 3
    assert np.all(jop_map.refinement[low] > 10 * st.REFINEMENT_TOL)
    assert np.all(pr_map.growth[low] < 0)
    assert np.all(np.abs(pr_map.refinement[low]) < 0.1)


@pytest.mark.slow
def test_outputs(tmp_path, jop_map, pr_map):
    maps = {"mu_i": jop_map, "pr": pr_map}
    path = st.save_json(maps, tmp_path / "map.json")
    data = json.loads(path.read_text())
    assert data["mu_i"]["N"] == list(GRIDS) and len(data["pr"]["growth"]) == I_MAP.size
    assert data["mu_i"]["ill_posed_numeric"] == jop_map.ill_posed.tolist()
    again = st.StabilityMap.from_dict(data["mu_i"], jop_map.law)
    assert again.as_dict() == json.loads(json.dumps(jop_map.as_dict()))
    png = st.plot_maps(maps, tmp_path / "map.png", representative=[("mu_i", 1e-3), ("pr", 1e-3)])
    assert png.stat().st_size > 20_000


def synthetic_map(law, n_I):
    """A map of made-up growth rates (no runs): for the figure alone."""
    I = np.geomspace(1e-3, 2.0, n_I)
    growth = np.outer(np.linspace(-3.0, 300.0, n_I), [1.0, 4.0, 16.0])
    return st.StabilityMap(law, I, GRIDS, growth, growth, np.zeros(n_I), st.REFINEMENT_TOL, {}, (1, 1, 1))


def test_cell_labels_fit_and_contrast(jop):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import SymLogNorm, to_rgb
    from matplotlib.figure import Figure

    norm = SymLogNorm(linthresh=1.0, vmin=-5000.0, vmax=5000.0, base=10)
    fig = Figure(figsize=(6.5, 4.8), layout="constrained")
    ax = fig.subplots()
    smap = synthetic_map(jop, 11)
    ax.pcolormesh(st._cell_edges(smap.I), st._cell_edges(np.asarray(GRIDS, float)), smap.growth.T, norm=norm)
    ax.set(xscale="log", yscale="log")
    fig.draw_without_rendering()
    size = st._label_cells(ax, smap, norm, "RdBu_r")
    assert st.LABEL_FONT[1] <= size <= st.LABEL_FONT[0]
    texts = {t.get_text(): t for t in ax.texts}
    assert len(ax.texts) == smap.growth.size and "-3.0" in texts and "4800" in texts
    assert to_rgb(texts["4800"].get_color()) == (1.0, 1.0, 1.0)  # on dark red
    assert to_rgb(texts["-3.0"].get_color()) == (0.0, 0.0, 0.0)  # on pale blue
    # Labels no wider than their cells (the widest, laid out).
    renderer = FigureCanvasAgg(fig).get_renderer()
    cell = ax.get_window_extent(renderer).width / smap.I.size
    assert max(t.get_window_extent(renderer).width for t in ax.texts) < cell
    # Too many cells for the smallest font: none.
    crowded = synthetic_map(jop, 80)
    fig2 = Figure(figsize=(6.5, 4.8))
    ax2 = fig2.subplots()
    assert st._label_cells(ax2, crowded, norm, "RdBu_r") is None and not ax2.texts


def test_validation(jop):
    with pytest.raises(ValueError, match="> 0"):
        st.base_coefficients(jop, [0.0, 0.1])
    with pytest.raises(ValueError, match="not elliptic"):
        st.base_coefficients(rh.LinearMuI(0.9, 1.0), 1.0)
    with pytest.raises(ValueError, match="even"):
        st.Box(15)
    with pytest.raises(ValueError, match="increasing"):
        st.stability_map(jop, [0.1, 0.01], (16, 32))
    with pytest.raises(ValueError, match="increasing"):
        st.stability_map(jop, [0.01, 0.1], (16,))
