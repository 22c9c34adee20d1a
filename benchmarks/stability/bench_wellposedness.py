"""Well-posedness of incompressible mu(I), the full-size stability maps:
transient linearised runs (granular.study.stability) for glass beads (Jop's
mu(I), thesis Table 2.1) and the partially regularised law with the same
constants, six base inertial numbers per decade from 1e-3 to ~3, grids
N = 16, 32, 64, 128.

    python benchmarks/stability/bench_wellposedness.py [--quick]

(--quick: the example's sizes, a sanity run that writes nothing.)

Writes benchmarks/results/stability.json (the maps' numbers, the theory's
and the runs' boundaries, wall time per map, machine, commit) and
benchmarks/results/stability/stability_map.png. Never pass/fail on time.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import RESULTS, write  # noqa: E402

import granular  # noqa: E402
from granular import rheology  # noqa: E402
from granular.study import stability  # noqa: E402

TITLES = {"mu_i": "mu(I), glass beads", "partially_regularised": "partially regularised mu(I)"}
REPRESENTATIVE = [("mu_i", 1e-3), ("mu_i", 0.1), ("mu_i", 2.0), ("partially_regularised", 1e-3)]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    per_decade, grids = (3, (16, 32, 64)) if args.quick else (6, (16, 32, 64, 128))
    I = 10.0 ** (-3 + np.arange(3.5 * per_decade) / per_decade)
    jop = granular.materials.get("glass_beads").mu_i()
    laws = {"mu_i": jop, "partially_regularised": rheology.PartiallyRegularizedMuI(jop.mu_s, jop.mu_2, jop.I_0)}
    maps, seconds = {}, {}
    for key, law in laws.items():
        t0 = time.perf_counter()
        maps[key] = stability.stability_map(law, I, grids)
        seconds[key] = time.perf_counter() - t0
        print(f"{key}: {seconds[key]:.1f} s; theory edges {maps[key].theory_edges()}, runs {maps[key].numeric_edges()}")
    if args.quick:
        return
    png = stability.plot_maps(maps, RESULTS / "stability" / "stability_map.png", REPRESENTATIVE, TITLES)
    path = write(
        "stability",
        {
            "seconds": seconds,
            "figure": str(png.relative_to(RESULTS.parent.parent)),
            "maps": {k: m.as_dict() for k, m in maps.items()},
        },
    )
    print(f"-> {path}, {png}")


if __name__ == "__main__":
    main()
