"""Speed against accuracy of every solver: work-precision diagrams.

    python benchmarks/workprecision/bench_workprecision.py [--quick] [--cases NAME ...]

Runs granular.study.workprecision (the same as `granular bench`): every 1D
scene and model (vertical chute mu(I) against its closed form, the phi
closure and the granular-temperature model against Richardson references,
the inclined chute against Bagnold's profile, the shear-cell profile) and
the stochastic wall model against a long run; error against cost (median
wall time, solver counters) across resolutions, Newton tolerances and
methods, and the observed order of accuracy.

Writes benchmarks/results/workprecision.json (machine and commit included)
and the charts, one PNG per case and summary.png, under
benchmarks/results/workprecision/. --quick: the few-resolution version the
tests run, a sanity run written to a temporary folder (nothing under
benchmarks/results). Never pass/fail on time.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import RESULTS  # noqa: E402

from granular.study import workprecision  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="few resolutions (the tests' version)")
    ap.add_argument("--cases", nargs="+", choices=workprecision.CASES, help="only these cases")
    args = ap.parse_args()
    out = Path(tempfile.mkdtemp(prefix="workprecision_")) if args.quick else RESULTS / "workprecision"
    json_path = out / "workprecision.json" if args.quick else RESULTS / "workprecision.json"
    record = workprecision.run(
        out, quick=args.quick, cases=args.cases, json_path=json_path, source_tree=RESULTS.parents[1]
    )
    print()
    print(f"{'case':28s} {'line':44s} {'observed':>9s} {'expected':>9s}  reference")
    for case_name, case in record["cases"].items():
        for label, line in case["lines"].items():
            order = line["observed_order"]
            print(
                f"{case_name:28s} {label:44s} {'-' if order is None else f'{order:9.2f}':>9s} "
                f"{case['expected_order']:9g}  {case['reference']['kind']}"
            )
    print(f"\nwrote {json_path} and the charts under {out}/ ({record['total_time_s']:.0f} s)")


if __name__ == "__main__":
    main()
