"""Many solves of one scene at once: the table a batch solve returns.

``scene.solve_many(flow_rate=values)`` solves the scene at every value in
one native loop and returns a :class:`BatchResult`: per solved case its
diagnostics (one array each) and profiles (one row each), and per failed
case its error, so that a sweep of thousands of cases costs little more
than the native solves themselves.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Tuple

import numpy as np


@dataclass(frozen=True)
class BatchResult:
    """The solves of one scene at many values of one parameter.

    parameter: the name of the imposed quantity (e.g. "flow_rate");
    values: the values solved (the cases that converged, in the order given);
    grid: the grid of the profiles (e.g. {"y": faces}), shared by every case;
    fields: name -> array (cases, grid points), one row per solved case;
    diagnostics: name -> array (cases,);
    failed: value -> the error it raised ("NegativeSlipError: ...");
    meta: the scene's description and what ran.
    """

    parameter: str
    values: np.ndarray
    grid: Dict[str, np.ndarray]
    fields: Dict[str, np.ndarray]
    diagnostics: Dict[str, np.ndarray]
    failed: Dict[float, str] = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.values.size)

    def __getitem__(self, name: str) -> np.ndarray:
        """A field (cases, points) or a diagnostic (cases,) by name."""
        if name in self.fields:
            return self.fields[name]
        if name in self.diagnostics:
            return self.diagnostics[name]
        raise KeyError(f"{name!r} is neither a field ({sorted(self.fields)}) nor a diagnostic")

    @property
    def shape(self) -> Tuple[int, int]:
        """(solved cases, grid points)."""
        first = next(iter(self.grid.values()))
        return int(self.values.size), int(first.size)

    def to_dataframe(self):
        """The diagnostics as a pandas DataFrame, one row per solved case,
        indexed by the imposed value (index named "imposed_<parameter>":
        a diagnostic may bear the parameter's own name; pandas needed)."""
        import pandas as pd

        index = pd.Index(self.values, name=f"imposed_{self.parameter}")
        return pd.DataFrame({k: np.asarray(v) for k, v in self.diagnostics.items()}, index=index)


__all__ = ["BatchResult"]
