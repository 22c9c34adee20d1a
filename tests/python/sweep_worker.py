"""A sweep run under mpirun by test_sweep_killed.py: case i writes
computed_<i>; cases i >= BLOCK_FROM wait, after writing blocked_<i>, until
a file `release` appears in the folder (so that a first run can be killed
while they wait). A run killed records the cases it was running as failed
(their process died) on the next run, which runs them again here
(retry_failed: the kill was not theirs)."""

import sys
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

import granular
from granular.study import Sweep

BLOCK_FROM = 4


def main(folder: Path) -> None:
    def case(i: int) -> granular.Result:
        (folder / f"computed_{i}").write_text("")
        if i >= BLOCK_FROM:
            (folder / f"blocked_{i}").write_text("")
            while not (folder / "release").exists():
                time.sleep(0.05)
        return granular.Result({"x": np.full(3, float(i))}, diagnostics={"square": float(i * i)})

    table = Sweep(case, {"i": list(range(8))}, folder / "sweep.h5", progress=False, retry_failed=True).run()
    if MPI.COMM_WORLD.rank == 0:
        print("cases", len(table), "ok", int((table["status"] == "ok").sum()))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
