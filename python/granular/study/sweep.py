"""Parameter sweeps: many cases, spread over MPI ranks, resumable from one HDF5 file.

The file of a sweep::

    /                  attrs: format="granular.sweep", format_version=1,
                              parameters (JSON list of the parameter names)
    /cases/<key>       attrs: parameters (JSON), status ("ok"/"failed"),
                              time [s], rank; failed cases: error_type, error
    /cases/<key>/...   ok cases: meta, grid, fields, diagnostics, history
                       laid out as :meth:`granular.Result.save` writes them

``<key>`` is the first 16 hex digits of the SHA-1 of the case's parameters as
sorted JSON. ``status`` is written last: a group without it (a write cut
short) is dropped and its case run again.
"""

from __future__ import annotations

import builtins
import hashlib
import inspect
import itertools
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Dict, List, Mapping, Sequence, Set, Union

import h5py
import numpy as np

from granular._collective import require_all_same
from granular.result import PathLike, Result, _value

if TYPE_CHECKING:  # pandas and tqdm load on first use, not at `import granular`
    import pandas as pd

FORMAT = "granular.sweep"
FORMAT_VERSION = 1
#: Columns of the table besides the parameters and the diagnostics.
STATUS_COLUMNS = ("status", "error", "time")

Parameters = Union[Mapping[str, Sequence[Any]], Sequence[Mapping[str, Any]]]


def case_key(case: Mapping[str, Any]) -> str:
    """The stable short key of a case: SHA-1 of its sorted JSON, 16 hex digits."""
    text = json.dumps(dict(case), sort_keys=True, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _scalar(name: str, value: Any) -> Any:
    if isinstance(value, np.generic):
        value = value.item()
    if value is not None and not isinstance(value, (bool, int, float, str)):
        raise ValueError(f"parameter {name!r} has value {value!r} of type {type(value).__name__}; "
                         "expected a JSON scalar (int, float, bool, str or None)")
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"parameter {name!r} has value {value!r}; values must be finite")
    return value


def _check_names(names: Sequence[Any]) -> List[str]:
    if not names:
        raise ValueError("a sweep needs at least one parameter")
    for name in names:
        if not (isinstance(name, str) and name.isidentifier()):
            raise ValueError(f"parameter name {name!r} is not a Python identifier")
    return list(names)


def _cases(parameters: Parameters) -> List[Dict[str, Any]]:
    """The cases of a grid (Cartesian product, last name fastest) or of a list."""
    if isinstance(parameters, Mapping):
        names = _check_names(list(parameters))
        values = []
        for name in names:
            seq = parameters[name]
            if isinstance(seq, (str, bytes, Mapping)) or not hasattr(seq, "__iter__"):
                raise ValueError(f"parameter {name!r}: expected a sequence of values, got {seq!r}")
            seq = [_scalar(name, v) for v in seq]
            if not seq:
                raise ValueError(f"parameter {name!r} has no values")
            values.append(seq)
        cases = [dict(zip(names, combo)) for combo in itertools.product(*values)]
    else:  # a list of cases
        cases = list(parameters)
        if not cases or not all(isinstance(c, Mapping) for c in cases):
            raise ValueError("parameters must be a dict name -> values or a non-empty list of dicts")
        names = _check_names(list(cases[0]))
        for i, case in enumerate(cases):
            if set(case) != set(names):
                raise ValueError(f"case {i} has parameters {sorted(case)}; case 0 has {sorted(names)}")
        cases = [{n: _scalar(n, c[n]) for n in names} for c in cases]
    seen: Set[str] = set()
    for case in cases:
        if case_key(case) in seen:
            raise ValueError(f"case {case} appears more than once")
        seen.add(case_key(case))
    return cases


def _write_result(group: h5py.Group, parts: Mapping[str, Mapping[str, Any]]) -> None:
    """Write a Result (as :meth:`Result.to_dict` gives it) into a group."""
    group.create_group("meta", track_order=True).attrs.update(
        {key: json.dumps(value) for key, value in parts["meta"].items()})
    for name in ("grid", "fields", "history"):
        sub = group.create_group(name, track_order=True)
        for field, arr in parts[name].items():
            sub.create_dataset(field, data=arr)
    diag = group.create_group("diagnostics", track_order=True)
    for name, value in parts["diagnostics"].items():
        if isinstance(value, np.ndarray):
            diag.create_dataset(name, data=value)
        else:
            diag.attrs[name] = value


def _read_result(group: h5py.Group) -> Result:
    def arrays(name: str) -> Dict[str, np.ndarray]:
        return {n: np.asarray(d[()]) for n, d in group[name].items()} if name in group else {}
    diagnostics = {n: _value(v) for n, v in group["diagnostics"].attrs.items()}
    diagnostics.update(arrays("diagnostics"))
    meta = {k: json.loads(v) for k, v in group["meta"].attrs.items()}
    return Result(arrays("fields"), arrays("grid"), diagnostics, arrays("history"), meta)


class Sweep:
    """Run ``run(**case)`` for every case of ``parameters``, storing each in ``path``.

    Parameters
    ----------
    run: takes a case's parameters as keyword arguments, returns a Result.
        If it has a parameter named ``comm``, it is given the communicator
        of its case: MPI.COMM_SELF in mode "cases", ``comm`` in mode
        "collective".
    parameters: a dict name -> values (the Cartesian product, the last name
        varying fastest) or a list of dicts (explicit cases with the same
        names). Values are JSON scalars.
    path: the sweep's HDF5 file (its parent is made on demand). An existing
        sweep file is resumed: its finished cases are not run again.
    comm: the communicator to spread cases over (default MPI.COMM_WORLD).
    progress: a progress bar on rank 0 (stderr).
    retry_failed: run again the cases that failed in an earlier run.
    mode: "cases" (default): each case on one rank, on its own
        communicator, the cases dealt out round-robin; "collective": one
        large case at a time on all the ranks of ``comm`` (every rank calls
        ``run``; rank 0's Result is recorded, each case as it finishes).
    """

    def __init__(self, run: Callable[..., Result], parameters: Parameters, path: PathLike,
                 comm: Any = None, progress: bool = True, retry_failed: bool = False,
                 mode: str = "cases") -> None:
        from mpi4py import MPI

        if comm is None:
            comm = MPI.COMM_WORLD
        if mode not in ("cases", "collective"):
            raise ValueError(f"mode = {mode!r} is not one of 'cases', 'collective'")
        self.mode = mode
        self.case_comm = MPI.COMM_SELF if mode == "cases" else comm
        try:
            self.takes_comm = "comm" in inspect.signature(run).parameters
        except (TypeError, ValueError):  # builtins without a signature
            self.takes_comm = False
        self.run_case, self.comm, self.path = run, comm, Path(path)
        self.progress, self.retry_failed = bool(progress), bool(retry_failed)
        self.cases: List[Dict[str, Any]] = _cases(parameters)
        self.names: List[str] = list(self.cases[0])
        self.keys: List[str] = [case_key(c) for c in self.cases]

    def _root(self, fn: Callable[[], Any]) -> Any:
        """fn() on rank 0, its value broadcast; if it fails, every rank raises."""
        value = failure = None
        if self.comm.Get_rank() == 0:
            try:
                value = fn()
            except Exception as err:
                failure = err
        message = None if failure is None else (type(failure).__name__, str(failure))
        value, message = self.comm.bcast((value, message), root=0)
        if failure is not None:
            raise failure
        if message is not None:
            cls = getattr(builtins, message[0], None)
            cls = cls if isinstance(cls, type) and issubclass(cls, Exception) else RuntimeError
            raise cls(f"on rank 0: {message[1]} ({message[0]})")
        return value

    def _check(self, f: h5py.File) -> None:  # an existing file
        fmt = f.attrs.get("format")
        if (fmt.decode() if isinstance(fmt, bytes) else fmt) != FORMAT:
            raise ValueError(f"{self.path} is not a granular sweep (format attribute {fmt!r}, "
                             f"expected {FORMAT!r})")
        if int(f.attrs.get("format_version", 0)) > FORMAT_VERSION:
            raise ValueError(f"{self.path} has sweep format version {f.attrs['format_version']}; "
                             f"this granular reads up to {FORMAT_VERSION}")
        names = json.loads(f.attrs["parameters"])
        if set(names) != set(self.names):
            raise ValueError(f"{self.path} holds a sweep over parameters {names}, not {self.names}")

    def _prepare(self) -> Set[str]:
        """Create or check the file; the keys of the cases not to run again."""
        if self.path.exists():
            if not h5py.is_hdf5(self.path):
                raise ValueError(f"{self.path} is not a granular sweep (not an HDF5 file)")
            with h5py.File(self.path, "r") as f:
                self._check(f)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with h5py.File(self.path, "a", track_order=True) as f:
            if "format" not in f.attrs:
                f.attrs.update(format=FORMAT, format_version=FORMAT_VERSION,
                               parameters=json.dumps(self.names))
            cases = f.require_group("cases")
            for key in [k for k in cases if "status" not in cases[k].attrs]:
                del cases[key]  # a write cut short
            return {k for k in cases if not self.retry_failed or cases[k].attrs["status"] == "ok"}

    def _compute(self, index: int) -> Dict[str, Any]:
        record: Dict[str, Any] = {"key": self.keys[index], "case": self.cases[index],
                                  "rank": self.comm.Get_rank()}
        t0 = time.perf_counter()
        try:
            extra = {"comm": self.case_comm} if self.takes_comm else {}
            result = self.run_case(**self.cases[index], **extra)
            if not isinstance(result, Result):
                raise TypeError(f"run returned {type(result).__name__}, expected a granular.Result")
            record.update(status="ok", result=result.to_dict())
        except Exception as err:  # recorded; KeyboardInterrupt and SystemExit pass
            record.update(status="failed", error_type=type(err).__name__, error=str(err))
        record["time"] = time.perf_counter() - t0
        return record

    def _store(self, records: Sequence[Dict[str, Any]]) -> None:
        with h5py.File(self.path, "a") as f:
            cases = f["cases"]
            for rec in records:
                if rec["key"] in cases:
                    del cases[rec["key"]]  # a failed case run again
                g = cases.create_group(rec["key"], track_order=True)
                g.attrs.update(parameters=json.dumps(rec["case"]), time=rec["time"], rank=rec["rank"])
                if rec["status"] == "ok":
                    _write_result(g, rec["result"])
                else:
                    g.attrs.update(error_type=rec["error_type"], error=rec["error"])
                g.attrs["status"] = rec["status"]  # last: marks the case complete
            f.flush()

    def run(self) -> "pd.DataFrame":
        """Run the cases not yet in the file; the table of all cases (every rank).

        Collective over ``comm``; every rank must be given the same cases
        (ValueError on every rank otherwise). In mode "cases" the cases go
        round-robin to the ranks; after each round of ``comm.size`` cases
        rank 0 gathers them and appends them to the file, so a sweep killed
        half-way loses at most the running round. In mode "collective" every case runs on all ranks
        and is appended when it finishes.
        """
        # Ranks given different cases would deal them out differently and
        # wait in different rounds: refuse on every rank.
        require_all_same(self.comm, {"the sweep's cases": self.keys, "mode": self.mode,
                                     "retry_failed": self.retry_failed})
        # Every rank must have closed the file (e.g. after reading a table)
        # before rank 0 opens it to write: HDF5 locks it.
        self.comm.Barrier()
        done = self._root(self._prepare)
        todo = [i for i, k in enumerate(self.keys) if k not in done]
        rank, size = self.comm.Get_rank(), self.comm.Get_size()
        from tqdm import tqdm

        bar = tqdm(total=len(self.cases), initial=len(self.cases) - len(todo), unit="case",
                   desc="sweep", file=sys.stderr, disable=not self.progress or rank != 0)
        if self.mode == "collective":
            rank, size = 0, 1  # every rank runs every case; rank 0 records its own
        try:
            for start in range(0, len(todo), size):
                batch = todo[start:start + size]
                record = self._compute(batch[rank]) if rank < len(batch) else None
                records = [record] if self.mode == "collective" else self.comm.gather(record, root=0)
                self._root(lambda: self._store([r for r in records if r is not None]))
                bar.update(len(batch))
        finally:
            bar.close()
        return self._root(self.table)

    def table(self) -> "pd.DataFrame":
        """The table of the cases, in case order, read from the file (any rank).

        Columns: the parameters, status ("ok", "failed" or "pending" when not
        yet run), error ("Type: message" of failed cases), time [s], then every
        scalar diagnostic (prefixed "result_" when its name is taken).
        """
        reserved, rows = set(self.names) | set(STATUS_COLUMNS), []
        with h5py.File(self.path, "r") as f:
            cases = f["cases"]
            for key, case in zip(self.keys, self.cases):
                row: Dict[str, Any] = dict(case, status="pending", error=None, time=math.nan)
                g = cases.get(key)
                if g is not None and "status" in g.attrs:
                    a = g.attrs
                    row.update(status=a["status"], time=float(a["time"]))
                    if a["status"] == "failed":
                        row["error"] = f"{a['error_type']}: {a['error']}"
                    else:
                        for name, value in g["diagnostics"].attrs.items():
                            row[f"result_{name}" if name in reserved else name] = _value(value)
                rows.append(row)
        import pandas as pd

        return pd.DataFrame(rows)  # columns in first-seen order

    def load_case(self, key: str) -> Result:
        """The Result of a finished case by its key (any rank); KeyError for a
        case not in the file, ValueError with its error for a failed one."""
        with h5py.File(self.path, "r") as f:
            g = f["cases"].get(key)
            if g is None or "status" not in g.attrs:
                raise KeyError(f"case {key!r} is not in {self.path}")
            if g.attrs["status"] != "ok":
                raise ValueError(f"case {g.attrs['parameters']} failed: "
                                 f"{g.attrs['error_type']}: {g.attrs['error']}")
            return _read_result(g)

    def result(self, **parameters: Any) -> Result:
        """The Result of the case with these parameters (see :meth:`load_case`)."""
        if set(parameters) != set(self.names):
            raise ValueError(f"give the parameters {self.names}, got {sorted(parameters)}")
        return self.load_case(case_key({n: _scalar(n, v) for n, v in parameters.items()}))


__all__ = ["Sweep", "case_key", "FORMAT", "FORMAT_VERSION"]
