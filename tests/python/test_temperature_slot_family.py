"""The insulated-wall family of the granular-temperature slot (MODELS 2.5):
traced from its cold end (the jammed uniform section) through alpha_max to
its hot end (the uniform hot section), at several widths; both roots of an
imposed pressure, the integrated energy balance, alpha_max and the
messages where no steady state exists."""

import math

import numpy as np
import pytest

import granular
from granular.scenes import temperature_slot as ts

RHO, G, MU, D = 1000.0, 9.81, 0.3, 3e-3  # silo_hopper (thesis Table 3.1)
B50 = 50 * D


def chute(half_width=B50, cells=100, **kw):
    args = dict(
        half_width=half_width,
        model="granular_temperature",
        wall="navier",
        slip_length_factor=1.0,
        wall_temperature="insulated",
        cells=cells,
    )
    args.update(kw)
    return granular.VerticalChute("silo_hopper", **args)


def pressure(alpha, half_width=B50):
    return alpha * RHO * G * half_width / MU


def balance(r):
    """int |gd| (tau - mu p) dy / int |gd| |tau - mu p| dy over the section
    (trapezoid rule on the faces)."""
    y, q = r["y"], r["shear_rate"] * (r["tau"] - MU * r["p"])
    return np.trapezoid(q, y) / np.trapezoid(np.abs(q), y)


# The finite volumes close the balance exactly at the cell centres (zero wall
# flux); a quadrature of the reconstructed profile misses it only by the
# discretisation error, O(h^2) on the wall-graded grid. So the checks are a
# small residual that falls at (close to) second order under refinement.


def test_wide_slot_solves_at_imposed_pressure_and_flow_rate():
    # b = 50 d with Navier slip at alpha = 0.75, on the default grid.
    r = chute(cells=400).solve(pressure=3678.75)
    d = r.diagnostics
    assert d["alpha"] == pytest.approx(0.75, rel=1e-10)
    assert d["state"] == "cold" and d["wall_heat_flux"] == 0.0
    assert 0.0 < d["flow_rate"] and r["theta"][-1] == pytest.approx(r["theta"].max())
    coarse = chute(cells=200).solve(pressure=3678.75)
    fine, half = abs(balance(r)), abs(balance(coarse))
    assert fine < 1e-4 and half / fine > 3.5  # second order: 1.0e-4 -> 2.6e-5
    # The grid converges: the flow rate moves less and less.
    q = [chute(cells=n).solve(pressure=3678.75).diagnostics["flow_rate"] for n in (100, 200)]
    assert abs(q[1] - d["flow_rate"]) < 0.5 * abs(q[0] - q[1])
    # The same state back from its flow rate.
    back = chute(cells=400).solve(flow_rate=d["flow_rate"])
    assert back.diagnostics["pressure"] == pytest.approx(3678.75, rel=1e-8)
    assert back.diagnostics["state"] == "cold"


def test_cold_and_hot_roots_at_the_same_alpha():
    for alpha, cells in ((0.75, 100), (0.95, 200), (0.95, 400)):
        cold = chute(cells=cells).solve(pressure=pressure(alpha))
        hot = chute(cells=cells, temperature_root="hot").solve(pressure=pressure(alpha))
        c, h = cold.diagnostics, hot.diagnostics
        for x in (c, h):
            assert x["alpha"] == pytest.approx(alpha, rel=1e-9)
            assert x["alpha_max"] == c["alpha_max"] and alpha < x["alpha_max"] < 1.0
        assert c["state"] == "cold" and h["state"] == "hot_runaway"
        # Two different states: the hot one is far hotter and faster, on the
        # other side of alpha_max.
        assert h["edge_temperature"] > 1e3 * c["edge_temperature"]
        assert c["edge_temperature"] < c["alpha_max_edge_temperature"] < h["edge_temperature"]
        assert h["flow_rate"] > 1e4 * c["flow_rate"]
        if cells == 100:
            assert abs(balance(cold)) < 1e-3 and abs(balance(hot)) < 2e-2
        elif cells == 200:
            coarse = (balance(cold), balance(hot))
        else:
            # The hot root's thin wall layer converges later (pre-asymptotic
            # ratio ~3): cold 3.2e-5 -> 8.1e-6, hot 1.05e-2 -> 3.3e-3.
            for was, now, tol in ((coarse[0], balance(cold), 2e-5), (coarse[1], balance(hot), 5e-3)):
                assert abs(now) < tol and abs(was) / abs(now) > 2.5


def test_family_runs_from_the_jammed_to_the_hot_uniform_section():
    sc = chute()
    fam = ts.insulated_family(sc)
    alpha = np.array([s["alpha"] for s in fam])
    q = np.array([s["flow_rate"] for s in fam])
    x = np.array([s["x"] for s in fam])
    assert np.all(np.diff(x) > 0) and np.all(np.diff(q) > 0)
    assert all(s["wall_heat_flux"] == 0.0 for s in fam)
    # Both ends are uniform sections, at the uniform alpha 2/3: the cold one
    # on the viscosity cap, the hot one far above theta_star.
    cold, hot = fam[0], fam[-1]
    assert cold["contrast"] < 1e-3 and hot["contrast"] < 1e-3
    assert cold["theta_centres"].max() <= ts.cap_temperature(sc)
    assert hot["theta_centres"].min() > 1e3 * sc.eyring.theta_star
    assert cold["alpha"] == pytest.approx(2.0 / 3.0, abs=1e-4) and hot["alpha"] == pytest.approx(2.0 / 3.0, abs=1e-4)
    # The hot end flows as the Newtonian section at the hot-limit viscosity.
    eta = RHO * D**2 * 1.0
    q_newton = 2.0 * RHO * (RHO * G / eta) * (B50**3 / 3.0 + D * B50**2)
    assert hot["flow_rate"] == pytest.approx(q_newton, rel=1e-3)
    # One maximum between them: alpha rises, then falls.
    k = int(np.argmax(alpha))
    assert np.all(np.diff(alpha[: k + 1]) >= -1e-12) and np.all(np.diff(alpha[k:]) <= 1e-12)
    assert alpha[k] - alpha[1] > 0.3 and alpha[k] - alpha[-2] > 0.01


def test_alpha_max_is_reported_and_consistent():
    sc = chute()
    fam = ts.insulated_family(sc)
    alpha = np.array([s["alpha"] for s in fam])
    k = int(np.argmax(alpha))
    results = [
        chute().solve(pressure=pressure(0.8)),
        chute(temperature_root="hot").solve(pressure=pressure(0.8)),
        chute().solve(flow_rate=1e5),
    ]
    for r in results:
        d = r.diagnostics
        assert d["alpha_max"] == alpha[k]
        assert d["alpha_max_edge_temperature"] == fam[k]["edge_temperature"]
        assert d["alpha_max_flow_rate"] == fam[k]["flow_rate"]
        assert d["alpha_max"] == pytest.approx(ts.alpha_of(sc, d["alpha_max_pressure"]), rel=1e-14)
    assert results[2].diagnostics["state"] == "hot_runaway"  # 1e5 > the flow rate at alpha_max
    # The maximum is refined: its neighbours, close on either side, agree
    # to 1e-9 and lie below it.
    assert alpha[k - 1] < alpha[k] and alpha[k + 1] < alpha[k]
    assert alpha[k] - max(alpha[k - 1], alpha[k + 1]) < 1e-9
    # Just below alpha_max both roots exist, on either side of it.
    target = alpha[k] - 1e-6
    lo = chute().solve(pressure=pressure(target)).diagnostics
    hi = chute(temperature_root="hot").solve(pressure=pressure(target)).diagnostics
    assert lo["edge_temperature"] < fam[k]["edge_temperature"] < hi["edge_temperature"]
    assert hi["edge_temperature"] / lo["edge_temperature"] < 1.5


def test_alpha_max_against_the_width():
    # The window below 1 narrows as the slot widens (b = 10, 20, 50 d); on
    # each, the cold root at alpha = 0.7, close to the family's cold end,
    # is reached.
    amax = []
    for n in (10, 20, 50):
        b = n * D
        r = chute(half_width=b).solve(pressure=pressure(0.7, b))
        d = r.diagnostics
        assert d["alpha"] == pytest.approx(0.7, rel=1e-9) and d["state"] == "cold"
        assert d["family_cold_end_alpha"] == pytest.approx(2.0 / 3.0, abs=1e-4)
        amax.append(d["alpha_max"])
        # Grid-converged to 1e-4.
        assert chute(half_width=b, cells=200).solve(pressure=pressure(0.7, b)).diagnostics[
            "alpha_max"
        ] == pytest.approx(d["alpha_max"], abs=1e-4)
    assert 2.0 / 3.0 < amax[0] < amax[1] < amax[2] < 1.0
    # 1 - alpha_max falls with b/d (about as (b/d)^-1.3 here).
    gaps = 1.0 - np.array(amax)
    assert gaps[0] / gaps[1] > 2.0 and gaps[1] / gaps[2] > 2.5


def test_messages_name_the_traced_range():
    sc = chute()
    fam = ts.insulated_family(sc)
    amax = max(s["alpha"] for s in fam)
    traced = (
        f"traced over theta_w from {fam[0]['edge_temperature']:.4g} to {fam[-1]['edge_temperature']:.4g} "
        f"m^2/s^2 ({len(fam)} states): alpha from {fam[0]['alpha']:.6g} up to alpha_max = {amax:.6g}"
    )
    with pytest.raises(granular.SolverError, match="above the family's maximum") as err:
        chute().solve(pressure=pressure(1.0001 * amax))
    assert f"alpha_max = {amax:.6g}" in str(err.value) and traced in str(err.value)
    with pytest.raises(granular.SolverError, match="cold end of the family") as err:
        chute().solve(pressure=pressure(0.6))
    assert "jammed on the viscosity cap" in str(err.value) and traced in str(err.value)
    with pytest.raises(granular.SolverError, match="no hot root") as err:
        chute(temperature_root="hot").solve(pressure=pressure(0.6))
    assert f"down to alpha = {fam[-1]['alpha']:.6g}" in str(err.value) and "hot end" in str(err.value)
    with pytest.raises(granular.SolverError, match="outside the insulated-wall family") as err:
        chute().solve(flow_rate=1.01 * fam[-1]["flow_rate"])
    assert "hot end" in str(err.value) and traced in str(err.value)


def test_family_seeded_inside_is_continued_both_ways():
    # From a state inside the family (a flat guess at theta_w = 0.5 m^2/s^2,
    # b = 16.7 d, no slip) the trace goes down to the jammed section and up
    # to the hot one: the same family as from its cold end.
    sc = chute(half_width=0.05, wall="no_slip")
    seeded = ts.insulated_family(sc, seed_edge_temperature=0.5)
    ref = ts.insulated_family(sc)
    assert seeded[0]["edge_temperature"] < 0.5 < seeded[-1]["edge_temperature"]
    assert seeded[0]["contrast"] < 1e-3 and seeded[0]["theta_centres"].max() < sc.eyring.theta_star
    assert seeded[-1]["contrast"] < 1e-3 and seeded[-1]["theta_centres"].min() > sc.eyring.theta_star
    a, r = [max(s["alpha"] for s in f) for f in (seeded, ref)]
    assert a == pytest.approx(r, abs=1e-9)
    # A state of the seeded trace on either branch is the root the
    # default family gives at its pressure.
    k = int(np.argmax([s["alpha"] for s in seeded]))
    for s, root in ((seeded[k // 2], "cold"), (seeded[(k + len(seeded)) // 2], "hot")):
        d = chute(half_width=0.05, wall="no_slip", temperature_root=root).solve(pressure=s["pressure"]).diagnostics
        assert d["edge_temperature"] == pytest.approx(s["edge_temperature"], rel=1e-6)
        assert d["flow_rate"] == pytest.approx(s["flow_rate"], rel=1e-6)
    with pytest.raises(ValueError, match="seed_edge_temperature"):
        ts.insulated_family(sc, seed_edge_temperature=-1.0)
    assert math.isclose(ts.uniform_alpha(chute(geometry="pipe")), 0.75)
