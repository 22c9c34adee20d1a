"""Stochastic wall-friction model: distributions, exact integration, limits,
statistics, reproducibility and MPI sweeps."""

import numpy as np
import pytest
from mpi4py import MPI
from scipy import integrate, stats

import granular
from granular import dem
from reference_wall import fixed_step_path

DISTRIBUTIONS = [
    dem.Mueth(),
    dem.Mueth(b=0.15),
    dem.Mueth(beta=3.0),
    dem.HalfGaussian(),
    dem.Exponential(),
    dem.Tabulated([0.0, 0.5, 1.0, 3.0], [0.2, 1.0, 0.6, 0.0]),
]


@pytest.mark.parametrize("d", DISTRIBUTIONS, ids=lambda d: repr(d))
def test_distribution_normalised_with_mean_one(d):
    area = integrate.quad(d.pdf, 0, np.inf, limit=200)[0]
    mean = integrate.quad(lambda f: f * d.pdf(f), 0, np.inf, limit=200)[0]
    assert area == pytest.approx(1.0, abs=1e-7)
    assert mean == pytest.approx(1.0, abs=1e-7)


@pytest.mark.parametrize("d", DISTRIBUTIONS, ids=lambda d: repr(d))
def test_samples_follow_the_distribution(d):
    x = d.sample(20000, seed=3)
    # Kolmogorov-Smirnov goodness of fit against the analytic CDF.
    p = stats.kstest(x, lambda f: np.vectorize(d.cdf)(f)).pvalue
    assert p > 1e-3
    assert x.mean() == pytest.approx(1.0, abs=5 * x.std() / np.sqrt(x.size))


def test_user_supplied_distributions():
    rng = np.random.default_rng(0)
    data = rng.gamma(2.0, 3.0, 50000)  # "DEM" forces with mean 6
    emp = dem.Empirical(data)
    assert emp.sample(50000).mean() == pytest.approx(1.0, rel=0.02)
    q = dem.Quantile(lambda u: stats.gamma.ppf(u, 2.0))
    np.testing.assert_allclose(q.quantile([0.25, 0.5, 0.75]), stats.gamma.ppf([0.25, 0.5, 0.75], 2.0) / 2.0, rtol=2e-3)
    with pytest.raises(ValueError, match="non-decreasing"):
        dem.Quantile(lambda u: -u)
    with pytest.raises(ValueError, match="b ="):
        dem.Mueth(b=1.2)
    with pytest.raises(ValueError, match="not one of"):
        dem.StochasticWall(distribution="gaussian")


def test_mueth_printed_normalisation():
    m = dem.Mueth()
    # a [1/beta - b sqrt(pi)/2 exp(beta^2/4) erfc(beta/2)]
    from math import erfc, exp, pi, sqrt

    assert m.raw_normalisation == pytest.approx(3.0 * (1 / 1.5 - 0.75 * sqrt(pi) / 2 * exp(0.5625) * erfc(0.75)))


def test_constant_normal_force_limits():
    w = dem.StochasticWall()
    ones = np.ones(201)
    for T in (0.05, 0.5, 0.99):
        r = w.integrate_path(T, ones)
        assert r["V"] == 0.0 and r["stuck"] == pytest.approx(200.0)
    r = w.integrate_path(1.2, ones)
    assert r["V_end"] == pytest.approx(0.2 * 200.0)


def test_exact_integrator_against_fixed_step_reference():
    """The fixed-step reference converges to the exact integrator at first
    order in the step, on the same force nodes."""
    w = dem.StochasticWall(node_spacing=1.0)
    nodes = dem.Mueth().sample(401, seed=11)
    for T in (0.3, 0.7):
        exact = w.integrate_path(T, nodes)
        errors = []
        steps = (10, 20, 40, 80, 160)
        for n in steps:
            ref = fixed_step_path(T, nodes, 1.0, 1.0, n)
            errors.append(abs(ref["V"] - exact["V"]) / exact["V"])
        orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
        assert np.all(orders > 0.7) and np.all(orders < 2.5), (errors, orders)
        assert errors[-1] < 5e-3
        ref = fixed_step_path(T, nodes, 1.0, 1.0, 160)
        assert ref["stuck"] == pytest.approx(exact["stuck"], rel=1e-2)


def test_impulse_bookkeeping_long_run():
    w = dem.StochasticWall(mu_static=1.2)
    nodes = dem.Mueth().sample(200001, seed=5)
    r = w.integrate_path(0.8, nodes)
    assert r["impulse"] == pytest.approx(r["V_end"], abs=1e-8 * r["time"])
    assert r["events"] > 1000


@pytest.fixture(scope="module")
def curve():
    w = dem.StochasticWall(seed=1)
    return w.run(np.array([0.05, 0.15, 0.3, 0.45, 0.6, 0.75, 0.9]), duration=4000, grains=32, blocks=16)


def test_run_result_arrays_and_limits(curve):
    for name in ("V_mean", "V_mean_err", "V_var", "V_var_err", "stick_fraction"):
        assert curve[name].shape == (7,)
    assert curve["T_prime"].tolist() == [0.05, 0.15, 0.3, 0.45, 0.6, 0.75, 0.9]
    V = curve["V_mean"]
    assert np.all(np.diff(V) > 0)  # increases monotonically with T'
    assert V[0] < 1e-3 * V[-1]  # vanishes as T' -> 0
    assert np.all(np.diff(curve["stick_fraction"]) < 0)
    assert np.all(curve["converged"])
    assert np.all(curve["V_mean_err"] < 0.1 * V)
    assert curve.diagnostics["all_converged"]


def test_standard_errors_are_honest():
    """Independent runs (other seeds) scatter as the reported errors say."""
    T = np.full(12, 0.5)
    runs = [dem.StochasticWall(seed=s).run(T[:1], duration=1000, grains=8, blocks=8) for s in range(12)]
    means = np.array([r["V_mean"][0] for r in runs])
    errs = np.array([r["V_mean_err"][0] for r in runs])
    ratio = means.std(ddof=1) / errs.mean()
    assert 0.5 < ratio < 2.0


def test_same_seed_same_numbers_and_streams():
    a = dem.StochasticWall(seed=7).run([0.4, 0.6], duration=500, grains=4, blocks=4, comm=MPI.COMM_SELF)
    b = dem.StochasticWall(seed=7).run([0.4, 0.6], duration=500, grains=4, blocks=4, comm=MPI.COMM_SELF)
    c = dem.StochasticWall(seed=8).run([0.4, 0.6], duration=500, grains=4, blocks=4, comm=MPI.COMM_SELF)
    np.testing.assert_array_equal(a["V_mean"], b["V_mean"])
    assert not np.array_equal(a["V_mean"], c["V_mean"])


def test_sweep_over_ranks_equals_serial():
    """Spread over all ranks or run on one, the sweep gives the same numbers
    (each T' has its own stream)."""
    T = np.linspace(0.2, 0.8, 5)
    w = dem.StochasticWall(seed=3)
    spread = w.run(T, duration=300, grains=4, blocks=4)
    alone = w.run(T, duration=300, grains=4, blocks=4, comm=MPI.COMM_SELF)
    for name in ("V_mean", "V_var", "stick_fraction"):
        np.testing.assert_array_equal(spread[name], alone[name])
    assert spread.meta["parameters"]["ranks"] == MPI.COMM_WORLD.Get_size()


def test_static_friction_and_node_spacing_change_the_curve():
    T = [0.5]
    base = dem.StochasticWall().run(T, duration=2000, grains=16)
    sticky = dem.StochasticWall(mu_static=1.5).run(T, duration=2000, grains=16)
    slow = dem.StochasticWall(node_spacing=2.0).run(T, duration=2000, grains=16)
    assert sticky["stick_fraction"][0] > base["stick_fraction"][0]
    assert sticky["V_mean"][0] < base["V_mean"][0]
    assert slow["V_mean"][0] > base["V_mean"][0]  # longer excursions between rearrangements
    with pytest.raises(ValueError, match="mu_static"):
        dem.StochasticWall(mu_static=0.5)
    with pytest.raises(ValueError, match="T_prime"):
        dem.StochasticWall().run([0.5, 1.0])


def test_result_saves(curve, tmp_path_factory):
    comm = MPI.COMM_WORLD
    path = comm.bcast(str(tmp_path_factory.mktemp("dem") / "curve.h5") if comm.rank == 0 else None)
    curve.save(path, comm=comm)
    back = granular.load(path)
    np.testing.assert_array_equal(back["V_mean"], curve["V_mean"])
    assert back.meta["scene"]["distribution"]["distribution"] == "mueth"


@pytest.mark.parametrize(
    "kw, name", [(dict(grains=8, blocks=268435457), "grains \\* blocks"), (dict(duration=1e30), "duration")]
)
def test_run_refuses_counts_beyond_memory_or_time(kw, name):
    # Overflowed an int (segfault) or cast 1e30 to an integer before.
    with pytest.raises(ValueError, match=name):
        dem.StochasticWall().run([0.5], **{"duration": 100.0, "grains": 8, **kw})
