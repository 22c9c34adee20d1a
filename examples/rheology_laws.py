"""Evaluate the constitutive laws of a named material, save them to HDF5 and
plot them (a few seconds; also `granular laws`).

    python examples/rheology_laws.py [--material glass_beads] [--out results]

Runs the same under mpirun (one file, one plot, written by rank 0).
"""

import argparse

from granular.laws_report import run

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--material", default="glass_beads")
    parser.add_argument("--out", default="results")
    args, _ = parser.parse_known_args()
    run(args.material, args.out)
