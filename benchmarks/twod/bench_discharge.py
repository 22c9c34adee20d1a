"""Free silo discharge (granular.SiloDischarge: mu(I) with inertia, a
traction-free orifice, the top kept full): the discharge rate against the
orifice size in both geometries with Beverloo's law fitted (the exponent
free and at 3/2 planar, 5/2 axisymmetric), the rate under grid refinement
and under the regularisation, and against the fill height (Janssen
screening: no dependence once the fill exceeds about two silo widths).

    python benchmarks/twod/bench_discharge.py [--quick] [--out DIR]

Writes DIR/twod_discharge.json and twod_discharge.png (DIR defaulting to
benchmarks/results; with --quick only where --out is given). Never
pass/fail on time.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import granular

    cells = (4, 6, 20) if args.quick else (8, 16, 48)
    d = granular.materials.get("glass_beads").d
    sizes_d = [3, 4, 5, 6, 8, 10] if not args.quick else [3, 4, 6, 8]
    out: dict = {"cells": list(cells), "grain_size": d, "sweeps": {}}

    for geometry in ("planar", "axisymmetric"):
        t0 = time.perf_counter()
        r = granular.SiloDischarge(geometry=geometry, cells=cells).sweep_orifice(
            [k * d for k in sizes_d], progress=False
        )
        out["sweeps"][geometry] = {
            "orifice_sizes_d": [2 * k for k in sizes_d],
            "discharge_rates": r["discharge_rates"].tolist(),
            "froude_numbers": r["froude_numbers"].tolist(),
            "free_fall_arch_heights_over_D": (r["free_fall_arch_heights"] / r["orifice_sizes"]).tolist(),
            **r.diagnostics,
            "time_s": time.perf_counter() - t0,
        }
        s = out["sweeps"][geometry]
        print(
            f"{geometry}: exponent {s.get('fitted_exponent', float('nan')):.3f} +- "
            f"{s.get('fitted_exponent_err', float('nan')):.3f}, C {s.get('beverloo_C', float('nan')):.3f}, "
            f"k {s.get('beverloo_k', float('nan')):.3f} ({s['time_s']:.0f} s)",
            flush=True,
        )

    # The rate under refinement (the default orifice of 10 d).
    grids = [(3, 6, 18), (6, 12, 36), (12, 24, 72)] if not args.quick else [(3, 6, 18), (6, 12, 36)]
    refinement = []
    for c in grids:
        t0 = time.perf_counter()
        r = granular.SiloDischarge(cells=c).solve(progress=False)
        refinement.append(
            {
                "cells": list(c),
                "discharge_rate": r.diagnostics["discharge_rate"],
                "free_fall_arch_height": r.diagnostics["free_fall_arch_height"],
                "time_s": time.perf_counter() - t0,
            }
        )
        print(f"refinement {c}: Q {refinement[-1]['discharge_rate']:.6g} kg/(m s)", flush=True)
    q = [x["discharge_rate"] for x in refinement]
    out["refinement"] = {"runs": refinement}
    if len(q) >= 3 and (q[1] - q[0]) * (q[2] - q[1]) > 0:
        out["refinement"]["observed_order"] = math.log(abs(q[1] - q[0]) / abs(q[2] - q[1])) / math.log(2.0)
    out["refinement"]["relative_change_last_two"] = abs(q[-1] - q[-2]) / abs(q[-1])

    # The regularisation: floor and cap by factors of 10 around the defaults.
    base = granular.SiloDischarge(cells=cells)
    reg = []
    for f_min, f_max in ((1.0, 1.0), (0.1, 1.0), (1.0, 10.0)):
        s = granular.SiloDischarge(
            cells=cells, viscosity_min=f_min * base.viscosity_min, viscosity_max=f_max * base.viscosity_max
        )
        r = s.solve(progress=False)
        reg.append(
            {
                "viscosity_min": s.viscosity_min,
                "viscosity_max": s.viscosity_max,
                **{"discharge_rate": r.diagnostics["discharge_rate"]},
            }
        )
        print(
            f"regularisation eta_min {s.viscosity_min:.3g}, eta_max {s.viscosity_max:.3g}: "
            f"Q {reg[-1]['discharge_rate']:.6g}"
        )
    out["regularisation"] = reg

    # The fill height in silo widths 2 R.
    width = 2 * base.radius
    heights = []
    for k in (0.5, 1.0, 2.0, 3.0) if not args.quick else (0.5, 1.0, 2.0):
        n_z = max(8, int(round(cells[2] * k * width / base.height)))
        r = granular.SiloDischarge(cells=(cells[0], cells[1], n_z), height=k * width).solve(progress=False)
        heights.append({"height_over_width": k, "cells_z": n_z, "discharge_rate": r.diagnostics["discharge_rate"]})
        print(f"fill height {k} widths: Q {heights[-1]['discharge_rate']:.6g}", flush=True)
    out["fill_height"] = heights

    if args.quick and args.out is None:
        return
    out["load_average_1min"] = os.getloadavg()[0]
    path = common.write("twod_discharge", out, args.out)
    print("wrote", path)
    plot(out, path.with_suffix(".png"))


def plot(out: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for geometry, marker in (("planar", "o"), ("axisymmetric", "s")):
        s = out["sweeps"][geometry]
        D = np.array(s["orifice_sizes_d"], float)
        q = np.array(s["discharge_rates"])
        ax[0].loglog(D, q / q[-1], marker, label=f"{geometry}: exponent {s.get('fitted_exponent', float('nan')):.2f}")
        n = 1.5 if geometry == "planar" else 2.5
        k = s.get("beverloo_k", 0.0)
        Df = np.linspace(D.min(), D.max(), 50)
        ax[0].loglog(Df, ((Df - k) / (D[-1] - k)) ** n, "-", lw=0.8, color=ax[0].lines[-1].get_color())
    ax[0].set_xlabel("orifice size D_o / d")
    ax[0].set_ylabel("Q / Q(largest orifice)")
    ax[0].set_title("discharge rate against orifice (lines: Beverloo fit)")
    ax[0].legend(fontsize=8)
    h = out["fill_height"]
    ax[1].plot([x["height_over_width"] for x in h], [x["discharge_rate"] for x in h], "o-")
    ax[1].set_xlabel("fill height / silo width")
    ax[1].set_ylabel("Q [kg/(m s)] (planar)")
    ax[1].set_ylim(0, 1.2 * max(x["discharge_rate"] for x in h))
    ax[1].set_title("rate against fill height")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print("wrote", path)


if __name__ == "__main__":
    main()
