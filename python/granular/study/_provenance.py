"""Where a measurement was made: the machine and the git commit of the
source tree, recorded next to benchmark and study figures."""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path
from typing import Sequence, Union


def machine() -> dict:
    """Node name, CPU model, core count, Python version and platform."""
    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "node": platform.node(),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "system": platform.platform(),
    }


def commit(root: Union[str, Path], exclude: Sequence[str] = ("benchmarks/results",)) -> str:
    """HEAD of the git work tree at ``root``, with "-dirty" when tracked
    files other than those under ``exclude`` are modified ("unknown" when
    git cannot be run)."""
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True)
        # The figures themselves do not make the code dirty.
        dirty = subprocess.run(
            [
                "git",
                "-C",
                str(root),
                "status",
                "--porcelain",
                "--untracked-files=no",
                "--",
                ".",
                *(f":!{path}" for path in exclude),
            ],
            capture_output=True,
            text=True,
        ).stdout.strip()
        return out.stdout.strip() + ("-dirty" if dirty else "")
    except OSError:
        return "unknown"


__all__ = ["machine", "commit"]
