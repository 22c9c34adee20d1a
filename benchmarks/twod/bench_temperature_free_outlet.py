"""Does the granular-temperature silo (granular.Silo, Table 3.1) sustain a
free discharge? The steady imposed-velocity state, then the outlet made
traction-free (momentum inertia on) and the flow followed in time: the
discharge rate and theta over the outlet at each step. This is the
evidence behind Silo(outlet="free") being refused.

    python benchmarks/twod/bench_temperature_free_outlet.py [--quick] [--out DIR]

Writes DIR/twod_temperature_free_outlet.json (DIR defaulting to
benchmarks/results; with --quick only where --out is given). Never
pass/fail on time.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import numpy as np

    import granular
    from granular.errors import SolverError
    from granular.flow2d import StokesFlow2D, StressFree

    cells = (8, 40) if args.quick else (16, 80)
    t_end = 2.0 if args.quick else 11.0
    silo = granular.Silo(cells=cells)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        imposed = silo.solve(levels=1, progress=False)
    rho = silo.model._params["rho"]
    flow = StokesFlow2D(
        silo.grid,
        silo.model,
        {**silo._boundary(silo.outlet_velocity), "south": StressFree()},
        body_force=(0.0, -rho * silo.g),
        theta_boundary={"north": silo.inflow_theta},
        initial_theta=silo.inflow_theta,
        inertia=True,
        options_prefix="free_outlet_",
    )
    flow.set_state(silo.flow.state())
    t, dt, history = 0.0, 0.05, []
    t0 = time.perf_counter()
    while t < t_end and len(history) < 400:
        saved = flow.state()
        try:
            rep = flow.step(dt)
        except SolverError:
            flow.set_state(saved)
            dt *= 0.5
            if dt < 1e-5:
                break
            continue
        t += dt
        theta_outlet = float(np.exp(flow.state()[0, :, 3]).mean())
        history.append(
            {
                "t": t,
                "discharge_rate": 2 * math.pi * rho * flow.side_flux("south"),
                "outlet_theta": theta_outlet,
                "newton_iterations": rep["newton_iterations"],
            }
        )
        print(f"t = {t:7.3f} s  rate {history[-1]['discharge_rate']:.5f} kg/s  theta {theta_outlet:.3f}", flush=True)
        dt = min(1.3 * dt, 1.0)
    q = [h["discharge_rate"] for h in history]
    out = {
        "cells": list(cells),
        "imposed_discharge_rate": imposed.diagnostics["discharge_rate"],
        "history": history,
        "rate_first": q[0] if q else None,
        "rate_last": q[-1] if q else None,
        "monotone_decrease": bool(q) and all(b <= a for a, b in zip(q, q[1:])),
        "time_s": time.perf_counter() - t0,
    }
    print(
        f"rate {out['rate_first']:.4g} -> {out['rate_last']:.4g} kg/s over {t:.3g} s "
        f"(imposed {out['imposed_discharge_rate']:.4g}); falling throughout: {out['monotone_decrease']}"
    )
    if args.quick and args.out is None:
        return
    out["load_average_1min"] = os.getloadavg()[0]
    print("wrote", common.write("twod_temperature_free_outlet", out, args.out))


if __name__ == "__main__":
    main()
