"""Shared helpers of the benchmarks: timing and the JSON record (machine,
commit) written under benchmarks/results/."""

from __future__ import annotations

import json
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Optional

RESULTS = Path(__file__).resolve().parent / "results"


def best_time(fn, repeat: int = 7, number: int = 1) -> float:
    """Best wall time of ``number`` calls, over ``repeat`` trials (the best
    is the least disturbed by other load on a shared machine)."""
    fn()  # warm up
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


# machine() and commit() are shared with granular's own studies (granular
# bench); imported on use, as before, so that importing this module does not
# start MPI and PETSc.
def machine() -> dict:
    from granular.study import _provenance

    return _provenance.machine()


def commit() -> str:
    from granular.study import _provenance

    return _provenance.commit(Path(__file__).resolve().parents[1])


def write(name: str, payload: dict, directory: Optional[Path] = None) -> Path:
    """benchmarks/results/<name>.json (or in ``directory``), with the date,
    commit, machine and package provenance."""
    directory = RESULTS if directory is None else Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    import granular

    record = {
        "benchmark": name,
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "commit": commit(),
        "machine": machine(),
        "granular": granular.info(),
        **payload,
    }
    path = directory / f"{name}.json"
    path.write_text(json.dumps(record, indent=2) + "\n")
    return path
