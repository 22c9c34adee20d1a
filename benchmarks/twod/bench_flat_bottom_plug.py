"""Why the flat-bottomed silo (granular.FlatBottomSilo, Table 3.2) shows no
plug high up: the wall's shear band at z = 0.75 H (95 % and 99 % of the axis
velocity, in grains), theta and the viscosity on the axis and at the wall,
for the default silo and with one ingredient changed at a time: the
viscosity cap, the inflow theta, a Navier-slip wall instead of no slip, a
smaller conductivity k_0, a faster discharge.

    python benchmarks/twod/bench_flat_bottom_plug.py [--quick] [--out DIR]

Writes DIR/twod_flat_bottom_plug.json (DIR defaulting to
benchmarks/results; with --quick only where --out is given). Never
pass/fail on time.
"""

from __future__ import annotations

import argparse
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
    from granular.flow2d import NavierSlip, StressFree, Symmetry
    from granular.scenes.flat_bottom_silo import FlatBottomSilo

    class SlipWall(FlatBottomSilo):
        def _boundary(self, V):
            return {
                "west": Symmetry(),
                "east": NavierSlip(self.material.d),
                "south": self._bottom(V),
                "north": StressFree(),
            }

    m = granular.materials.get("silo_flat_bottom")

    def conductivity(k0):
        return {"material": m.replace(temperature={**m.temperature, "k_0": k0})}

    cases = {
        "default": (FlatBottomSilo, {}),
        "viscosity_max 1e8": (FlatBottomSilo, {"viscosity_max": 1e8, "ramp_viscosity_max": 1e9}),
        "inflow_theta 0.2": (FlatBottomSilo, {"inflow_theta": 0.2}),
        "inflow_theta 1.0": (FlatBottomSilo, {"inflow_theta": 1.0}),
        "Navier slip wall, 1 d": (SlipWall, {}),
        "k_0 0.1": (FlatBottomSilo, conductivity(0.1)),
        "k_0 0.01": (FlatBottomSilo, conductivity(0.01)),
        "orifice_velocity 0.5": (FlatBottomSilo, {"orifice_velocity": 0.5}),
    }
    if args.quick:
        cases = {k: cases[k] for k in ("default", "orifice_velocity 0.5")}
    cells = (2, 6, 40) if args.quick else (4, 12, 80)
    out = {"cells": list(cells), "height_fraction": 0.75, "cases": {}}
    for name, (cls, kw) in cases.items():
        t0 = time.perf_counter()
        silo = cls(cells=cells, **kw)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = silo.solve(progress=False, levels=1)
        z = r["band_z"]
        k = int(np.argmin(np.abs(z - 0.75 * silo.height)))
        j = int(np.argmin(np.abs(r["y"][:, 0] - 0.75 * silo.height)))
        rec = {
            "band_95_d": float(r["shear_band_width_95"][k]),
            "band_99_d": float(r["shear_band_width_99"][k]),
            "theta_axis": float(r["theta"][j, 0]),
            "theta_wall": float(r["theta"][j, -1]),
            "viscosity_axis": float(r["viscosity"][j, 0]),
            "viscosity_wall": float(r["viscosity"][j, -1]),
            "mean_descent_velocity": r.diagnostics["mean_descent_velocity"],
            "time_s": time.perf_counter() - t0,
        }
        out["cases"][name] = rec
        print(
            f"{name:24s} band 95 % {rec['band_95_d']:5.1f} d, 99 % {rec['band_99_d']:5.1f} d; theta axis "
            f"{rec['theta_axis']:.3f} wall {rec['theta_wall']:.3f}; viscosity contrast "
            f"{rec['viscosity_axis'] / rec['viscosity_wall']:.3g}",
            flush=True,
        )
    if args.quick and args.out is None:
        return
    out["load_average_1min"] = os.getloadavg()[0]
    print("wrote", common.write("twod_flat_bottom_plug", out, args.out))


if __name__ == "__main__":
    main()
