"""Batch solves against one solve per value, measured in one run: the
vertical chute (mu(I), Coulomb slot, 200 cells) at N flow rates, by
VerticalChute.solve (a Result per case), by VerticalChute.solve_many (one
native loop, a BatchResult) and by the bare native call per case.

    python benchmarks/oned/bench_batch.py [--quick] [--out DIR]

Writes DIR/oned_batch.json (DIR defaulting to benchmarks/results; with
--quick only where --out is given): solves per second of each, best of
three trials, and the largest difference of the velocity between the
batch and the single solves. Never pass/fail on time.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402

import granular  # noqa: E402
from granular import _cpp  # noqa: E402


def best(fn, trials: int = 3) -> float:
    times = []
    for _ in range(trials):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    n = 200 if args.quick else 2000
    chute = granular.VerticalChute("glass_beads", half_width=0.01, wall="coulomb", wall_friction=0.3, cells=200)
    values = np.linspace(1.0, 40.0, n)
    problem = chute._native_problem()
    imposed = _cpp.fv.ChuteConstraint.flow_rate
    single = best(lambda: [chute.solve(flow_rate=q) for q in values])
    native = best(lambda: [_cpp.fv.solve_vertical_chute(problem, imposed, float(q)) for q in values])
    batch = best(lambda: chute.solve_many(flow_rate=values))
    b = chute.solve_many(flow_rate=values)
    check = values[:: max(n // 20, 1)]
    diff = max(
        float(np.max(np.abs(chute.solve(flow_rate=q)["u"] - b["u"][int(np.searchsorted(values, q))]))) for q in check
    )
    out = {
        "case": "VerticalChute glass_beads, Coulomb slot mu_w 0.3, b 0.01 m, 200 cells, flow rates 1-40 kg/(m s)",
        "cases": n,
        "solve_per_s": n / single,
        "solve_many_per_s": n / batch,
        "native_call_per_s": n / native,
        "solve_many_over_solve": single / batch,
        "velocity_difference_batch_vs_single": diff,
    }
    print(
        f"{n} cases: solve {out['solve_per_s']:.0f}/s, solve_many {out['solve_many_per_s']:.0f}/s "
        f"({out['solve_many_over_solve']:.1f}x), the native call alone {out['native_call_per_s']:.0f}/s; "
        f"velocity difference {diff:.1e}",
        flush=True,
    )
    if args.quick and args.out is None:
        return
    print("wrote", common.write("oned_batch", out, args.out))


if __name__ == "__main__":
    main()
