"""What a user waits for before any work: `import granular` in a fresh
serial process (MPI and PETSc initialised), timed whole-process and in
process, with the share of its parts from `python -X importtime`.

    python benchmarks/startup/bench_import.py [--repeats 15] [--out DIR]

Writes DIR/startup.json (DIR defaulting to benchmarks/results). The minimum
and the median of the repeats are reported; the machine is shared and
noisy. Never pass/fail on time.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402

#: The parts reported from -X importtime (cumulative microseconds).
PARTS = ("numpy", "mpi4py.MPI", "granular._cpp", "granular._runtime", "granular")


def clean_env() -> dict:
    """A serial process of its own (no launcher's variables)."""
    return {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}


def whole_process(code: str) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, env=clean_env(), capture_output=True)
    return time.perf_counter() - t0


def in_process() -> float:
    code = "import time; t = time.perf_counter(); import granular; print(time.perf_counter() - t)"
    out = subprocess.run([sys.executable, "-c", code], check=True, env=clean_env(), capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def parts() -> dict:
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", "import granular"],
        check=True,
        env=clean_env(),
        capture_output=True,
        text=True,
    )
    found = {}
    for line in out.stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        _, cumulative, name = (x.strip() for x in line[len("import time:") :].split("|"))
        if name in PARTS and name not in found:
            found[name] = int(cumulative) * 1e-6
    return found


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    bare = [whole_process("pass") for _ in range(args.repeats)]
    whole = [whole_process("import granular") for _ in range(args.repeats)]
    inside = [in_process() for _ in range(args.repeats)]
    p = parts()
    rec = {
        "repeats": args.repeats,
        "python_alone_s": {"min": min(bare), "median": statistics.median(bare)},
        "whole_process_s": {"min": min(whole), "median": statistics.median(whole)},
        "import_in_process_s": {"min": min(inside), "median": statistics.median(inside)},
        "importtime_cumulative_s": p,
        "load_average_1min": os.getloadavg()[0],
    }
    print(
        f"import granular: {rec['import_in_process_s']['min']:.3f} s in process (median "
        f"{rec['import_in_process_s']['median']:.3f}); whole process {rec['whole_process_s']['min']:.3f} s "
        f"(python alone {rec['python_alone_s']['min']:.3f} s)"
    )
    print("  -X importtime: " + ", ".join(f"{k} {v:.3f} s" for k, v in p.items()))
    print("wrote", common.write("startup", rec, args.out))


if __name__ == "__main__":
    main()
