"""Studies of many cases: parameter sweeps spread over MPI ranks (:class:`Sweep`);
speed against accuracy of every solver (:mod:`workprecision`)."""

from granular.study import stability as stability
from granular.study import workprecision
from granular.study.sweep import FORMAT, FORMAT_VERSION, Sweep, case_key

__all__ = ["Sweep", "case_key", "FORMAT", "FORMAT_VERSION", "workprecision"]
