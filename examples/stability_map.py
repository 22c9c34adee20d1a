"""Where methods fail: incompressible mu(I) outside its well-posed window
(MODELS 2.8), charted as stability maps.

    python examples/stability_map.py [--out results/stability] [--quick]

For glass beads (Jop's mu(I), thesis Table 2.1) and the partially
regularised law of Barker & Gray (2017) with the same constants, runs the
equations linearised about uniform simple shear (granular.study.stability)
from grid-scale noise, at base inertial numbers I0 from 1e-3 to ~3 on
N x N grids, N = 16, 32, 64, 128 (--quick: N = 16 and 32, 3 values of I0
per decade instead of 6). Where the law is ill posed the growth rate rises
like N^2 under refinement; where it is well posed it converges. The I0
where that changes is compared with the roots of the criterion Q(I0) = 0.

Writes stability_map.png (the maps, the theory's boundaries, growth against
N at four I0) and stability_map.json (all the numbers). Under mpirun rank 0
does the work.
"""

import argparse
from pathlib import Path

import numpy as np
from mpi4py import MPI

import granular
from granular import rheology
from granular.study import stability

TITLES = {"mu_i": "mu(I), glass beads", "partially_regularised": "partially regularised mu(I)"}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="results/stability")
    parser.add_argument(
        "--quick",
        action="store_true",
        help="N = 16 and 32, 3 values of I0 per decade, for the tests "
        "(a few seconds; the full run, N to 128, about 15 minutes on one core)",
    )
    args, _ = parser.parse_known_args()
    if MPI.COMM_WORLD.Get_rank() != 0:
        return
    per_decade, grids = (3, (16, 32)) if args.quick else (6, (16, 32, 64, 128))
    I = 10.0 ** (-3 + np.arange(3.5 * per_decade) / per_decade)  # 1e-3 .. ~3
    jop = granular.materials.get("glass_beads").mu_i()
    laws = {"mu_i": jop, "partially_regularised": rheology.PartiallyRegularizedMuI(jop.mu_s, jop.mu_2, jop.I_0)}
    maps = {key: stability.stability_map(law, I, grids) for key, law in laws.items()}

    out = Path(args.out)
    json_path = stability.save_json(maps, out / "stability_map.json")
    png = stability.plot_maps(
        maps,
        out / "stability_map.png",
        titles=TITLES,
        representative=[("mu_i", 1e-3), ("mu_i", 0.1), ("mu_i", 2.0), ("partially_regularised", 1e-3)],
    )
    print(f"stability map: glass beads, I0 = {I[0]:.3g} .. {I[-1]:.3g} ({I.size} values), grids N = {grids}")
    for key, smap in maps.items():
        print(
            f"  {TITLES[key]}: theory (Q = 0) at I0 = {[round(e, 4) for e in smap.theory_edges()]}; "
            f"runs: growth rises with N across {[tuple(round(x, 4) for x in b) for b in smap.numeric_edges()]}"
        )
        for c in smap.comparison():
            print(f"    edge {c['theory']:.4g}: runs {c['numeric']:.4g}, {c['steps']:.2f} I-grid steps away")
        for I0 in (1e-3, 0.1, 2.0):
            i = int(np.argmin(np.abs(np.log(smap.I / I0))))
            rates = ", ".join(f"{g:.3g}" for g in smap.growth[i])
            print(f"    I0 = {smap.I[i]:.3g} (Q = {smap.Q[i]:+.3f}): growth rate / gd0 at N = {grids}: {rates}")
    print(f"  -> {png}, {json_path}")


if __name__ == "__main__":
    main()
