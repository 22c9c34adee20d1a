"""Stochastic wall model (MODELS 4): the exact event-by-event integrator
against a plain NumPy fixed-step implementation of the same model, measured
in one run.

    python benchmarks/stochastic_wall/bench_integrator.py [--quick]

(--quick: small sizes, a sanity run that writes nothing.)

(a) Exact integrator: force intervals per second on one core, from
    StochasticWall.run at a few T' (its "segments" count over wall time;
    node sampling and statistics included).
(b) NumPy: explicit Euler in time, vectorised over grains, with the stick
    rule (stuck while V' = 0 and T' <= P'(t), else
    V' <- max(V' + dt (T' - P'), 0)), P' linear between i.i.d. Mueth nodes
    drawn with dist.sample; int V' dt by the trapezoid rule. dt = k/2^j is
    refined until the time-averaged V' over a long path differs from the
    exact value on the same nodes (StochasticWall.integrate_path) by less
    than 1 %; its intervals per second at that step (node drawing included).
    As a consistency check the fixed-step limit is also extrapolated
    (Richardson, observed order) from the three finest steps tried: the exact
    value must agree with it. Where the exact reference and that limit
    disagree by more than the target, the step is also found by
    self-convergence (1 % from the extrapolated limit) and the comparison
    in (c) is made there, flagged in the table and the JSON.
(c) Ratio exact/NumPy of intervals per second at 1 % error.
(d) Wall time of the exact integrator for 50 T' in [0.05, 0.95] at 1 %
    relative standard error of V'_ave each: duration per T' chosen from a
    pilot run (standard error ~ 1/sqrt(duration x grains), 20 % margin),
    each T' short of the target run again with its own duration (again
    for any still short: near T' = 1 short pilot blocks underestimate the
    error); and the T' at which the target is hardest.

Writes benchmarks/results/stochastic_wall.json. Never pass/fail on time.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import best_time, write  # noqa: E402

from granular import dem  # noqa: E402

TARGET = 0.01  # relative error


def numpy_euler(T: float, nodes: np.ndarray, k: float, substeps: int) -> float:
    """Time-averaged V' over all grains (rows of ``nodes``) by explicit Euler
    with ``substeps`` steps per force interval, from rest."""
    G, n1 = nodes.shape
    dt = k / substeps
    V, Vn, P, integral = np.zeros(G), np.empty(G), np.empty(G), np.zeros(G)
    for j in range(n1 - 1):
        P0 = nodes[:, j]
        dP = nodes[:, j + 1] - P0
        for m in range(substeps):
            np.multiply(dP, m / substeps, out=P)
            P += P0
            # max(V + dt (T - P), 0) is the stick rule: a grain at rest with
            # T <= P stays at rest, any other moves (and stops at V = 0).
            np.subtract(T, P, out=Vn)
            Vn *= dt
            Vn += V
            np.maximum(Vn, 0.0, out=Vn)
            integral += V
            integral += Vn
            V, Vn = Vn, V
    return 0.5 * dt * integral.sum() / (G * (n1 - 1) * k)


def exact_on_nodes(wall: dem.StochasticWall, T: float, nodes: np.ndarray) -> float:
    k = wall.node_spacing
    return sum(wall.integrate_path(T, row)["V"] for row in nodes) / (nodes.shape[0] * (nodes.shape[1] - 1) * k)


def fixed_step(wall, T, grains, intervals, min_level, max_level, repeat, log):
    """Refine dt = k/2^j on one node set; time NumPy at the accepted step."""
    k, dist = wall.node_spacing, wall.distribution
    nodes = dist.sample(grains * (intervals + 1), seed=11, stream=0).reshape(grains, intervals + 1)
    ref = exact_on_nodes(wall, T, nodes)
    v, levels = [], []
    for j in range(max_level + 1):
        v.append(numpy_euler(T, nodes, k, 2**j))
        err = abs(v[-1] / ref - 1)
        levels.append({"level": j, "dt": k / 2**j, "V_ave": v[-1], "relative_error_vs_exact": err})
        log(f"    T' = {T}: dt = k/2^{j}: V'_ave = {v[-1]:.6g}, error vs exact {err:.2%}")
        if j >= min_level and any(lv["relative_error_vs_exact"] < TARGET for lv in levels):
            break
    # Richardson extrapolation with the observed order (the first-order
    # errors of Euler largely cancel in the time average over random slopes).
    order = float(np.clip(np.log2(abs((v[-3] - v[-2]) / (v[-2] - v[-1]))), 1.0, 3.0)) if len(v) > 2 else 1.0
    limit = v[-1] + (v[-1] - v[-2]) / (2**order - 1) if len(v) > 1 else v[-1]
    for lv in levels:
        lv["relative_error_vs_limit"] = abs(lv["V_ave"] / limit - 1)
    first = lambda key: next((lv["level"] for lv in levels if lv[key] < TARGET), None)  # noqa: E731
    j_exact, j_limit = first("relative_error_vs_exact"), first("relative_error_vs_limit")
    j_use = j_exact if j_exact is not None else j_limit

    def timed(g, n):  # node drawing included, as in the exact integrator
        fresh = dist.sample(g * (n + 1), seed=12, stream=0).reshape(g, n + 1)
        numpy_euler(T, fresh, k, 2**j_use)

    t = best_time(lambda: timed(grains, intervals), repeat=repeat) if j_use is not None else float("nan")
    # The same with as few grains as an exact run uses: NumPy's per-call cost shows.
    few = best_time(lambda: timed(64, intervals // 4), repeat=repeat) if j_use is not None else float("nan")
    return {
        "grains": grains,
        "intervals_per_grain": intervals,
        "V_ave_exact": ref,
        "fixed_step_limit": limit,
        "observed_order": order,
        "exact_vs_limit": ref / limit - 1,
        "levels": levels,
        "level_1pct_vs_exact": j_exact,
        "level_1pct_vs_limit": j_limit,
        "criterion": "exact" if j_exact is not None else "self-convergence",
        "dt": k / 2**j_use if j_use is not None else None,
        "intervals_per_s": grains * intervals / t if j_use is not None else None,
        "intervals_per_s_64_grains": 64 * (intervals // 4) / few if j_use is not None else None,
    }


def production(T, pilot, grains, log, margin=1.2):
    """Wall time for all T' at 1 % relative standard error of V'_ave: a pilot
    run, then each T' that needs it again with duration scaled by
    (error/target)^2 (times a margin), and once more for any still short."""
    one = MPI.COMM_SELF
    t0 = time.perf_counter()
    p = dem.StochasticWall().run(T, duration=pilot, grains=grains, comm=one)
    t_pilot = time.perf_counter() - t0
    rel = p.fields["V_mean_err"] / p.fields["V_mean"]
    duration, achieved = np.full(T.size, float(pilot)), rel.copy()
    segments, reruns = int(p.fields["segments"].sum()), 0
    t0 = time.perf_counter()
    for _ in range(5):
        for i in np.flatnonzero(achieved > TARGET):
            duration[i] *= margin * (achieved[i] / TARGET) ** 2
            r = dem.StochasticWall(seed=1 + i + reruns).run(
                [T[i]], duration=float(duration[i]), grains=grains, comm=one
            )
            achieved[i] = r.fields["V_mean_err"][0] / r.fields["V_mean"][0]
            segments += int(r.fields["segments"][0])
            reruns += 1
    t_run = time.perf_counter() - t0
    hard = int(np.argmax(duration))
    rate = segments / (t_pilot + t_run)
    log(f"  pilot {t_pilot:.2f} s, {reruns} longer runs {t_run:.2f} s, hardest T' = {T[hard]:.3f}")
    return {
        "T_prime": T.tolist(),
        "grains": grains,
        "pilot_duration": pilot,
        "margin": margin,
        "pilot_relative_error": rel.tolist(),
        "duration": duration.tolist(),
        "achieved_relative_error": achieved.tolist(),
        "segments": segments,
        "runs_after_pilot": reruns,
        "pilot_wall_time_s": t_pilot,
        "production_wall_time_s": t_run,
        "total_wall_time_s": t_pilot + t_run,
        "intervals_per_s": rate,
        # run() takes one duration for all T': that of the hardest one.
        "one_duration_estimate_s": T.size * duration.max() * grains / rate,
        "hardest_T_prime": float(T[hard]),
        "hardest_duration_x_grains": float(duration[hard] * grains),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="small sizes, a sanity run")
    args = ap.parse_args()
    quick = args.quick
    log = lambda s: print(s, flush=True)  # noqa: E731
    wall = dem.StochasticWall()
    Ts = (0.3, 0.6, 0.9)
    repeat = 1 if quick else 3

    log("(a) exact integrator")
    exact = {}
    for T in Ts:
        runs = []
        t = best_time(
            lambda: runs.append(wall.run([T], duration=2e3 if quick else 1e5, grains=64, comm=MPI.COMM_SELF)),
            repeat=repeat,
        )
        exact[T] = {
            "segments": int(runs[-1].fields["segments"][0]),
            "wall_time_s": t,
            "intervals_per_s": runs[-1].fields["segments"][0] / t,
        }
    log("(b) NumPy fixed step")
    grains, intervals, min_level, max_level = (512, 64, 3, 6) if quick else (4096, 256, 6, 10)
    numpy = {T: fixed_step(wall, T, grains, intervals, min_level, max_level, repeat, log) for T in Ts}
    T50 = np.linspace(0.05, 0.95, 10 if quick else 50)
    log(f"(d) {T50.size} values of T' at 1 %")
    prod = production(T50, 1e3 if quick else 5e3, 64, log)

    print()
    print(
        f"{'T_prime':>7s} {'exact [Mint/s]':>15s} {'numpy dt':>9s} {f'numpy, {grains} grains':>19s} "
        f"{'exact/numpy':>12s} {'numpy, 64 grains':>17s}  {'criterion':17s} {'exact vs fixed-step limit':>26s}"
    )
    cases = {}
    for T in Ts:
        e, n = exact[T], numpy[T]
        ratio = e["intervals_per_s"] / n["intervals_per_s"] if n["intervals_per_s"] else None
        cases[str(T)] = {"exact": e, "numpy": n, "ratio_exact_over_numpy": ratio}
        dt = f"k/{round(wall.node_spacing / n['dt'])}" if n["dt"] else "-"
        nr = f"{n['intervals_per_s'] / 1e6:19.2f}" if n["intervals_per_s"] else f"{'-':>19s}"
        rr = f"{ratio:12.2f}" if ratio else f"{'-':>12s}"
        nf = f"{n['intervals_per_s_64_grains'] / 1e6:17.2f}" if n["intervals_per_s"] else f"{'-':>17s}"
        print(
            f"{T:7.2f} {e['intervals_per_s'] / 1e6:15.2f} {dt:>9s} {nr} {rr} {nf}  {n['criterion']:17s} "
            f"{n['exact_vs_limit']:+26.2%}"
        )
    print(
        f"\n{len(prod['T_prime'])} values of T' at 1 % (exact, one core): "
        f"{prod['total_wall_time_s']:.1f} s (pilot {prod['pilot_wall_time_s']:.1f} s + "
        f"{prod['runs_after_pilot']} longer runs {prod['production_wall_time_s']:.1f} s, "
        f"{prod['segments'] / 1e6:.0f} M intervals; "
        f"one common duration ~{prod['one_duration_estimate_s']:.0f} s); achieved max relative error "
        f"{max(prod['achieved_relative_error']):.2%}; hardest T' = {prod['hardest_T_prime']:.3f} "
        f"(duration x grains = {prod['hardest_duration_x_grains']:.3g})"
    )
    if quick:
        print("(--quick: sanity run, nothing written)")
        return
    path = write(
        "stochastic_wall",
        {
            "target_relative_error": TARGET,
            "threads": 1,
            "model": wall.parameters(),
            "note": "intervals = force-node intervals (segments) integrated, in M/s in the table; ratio > 1: "
            "the exact integrator is faster at equal accuracy (NumPy vectorised over its grains; "
            "also timed with 64 grains, as many as the exact runs use)",
            "cases": cases,
            "fifty_T_prime_at_1pct": prod,
        },
    )
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
