"""Parameter sweeps: many cases, spread over MPI ranks, resumable from one HDF5 file.

The file of a sweep::

    /                  attrs: format="granular.sweep", format_version=1,
                              parameters (JSON list of the parameter names),
                              inputs (JSON: name -> {hash, value} of the
                              fixed inputs and the granular version)
    /cases/<key>       attrs: parameters (JSON), status ("ok"/"failed"),
                              time [s], rank; ok cases: checksum (SHA-256 of
                              the Result, granular.result.checksum); failed
                              cases: error_type, error (and died_with: JSON
                              keys, for error_type "ProcessDied")
    /cases/<key>/...   ok cases: meta, grid, fields, diagnostics, history
                       laid out as :meth:`granular.Result.save` writes them
                       (arrays with Fletcher-32 checksums)

``<key>`` is the first 16 hex digits of the SHA-1 of the case's parameters as
sorted JSON. ``status`` is written last: a group without it (a write cut
short) is dropped and its case run again. Beside the file, ``<file>.lock``
is locked by the run that writes it and names the cases running (see
:class:`Sweep`). The readers (:meth:`Sweep.table`, :meth:`Sweep.load_case`,
resuming) read the file within the bounds granular.load keeps, checking the
checksums: a damaged file raises CorruptFileError naming it.
"""

from __future__ import annotations

import builtins
import contextlib
import errno
import hashlib
import inspect
import itertools
import json
import math
import os
import sys
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Dict, Iterator, List, Mapping, Optional, Sequence, Set, Tuple, Union

import h5py
import numpy as np

from granular._collective import canonical_hash, require_all_same
from granular._progress import progress_bar
from granular.errors import CorruptFileError
from granular.result import PathLike, Result, _check_global_heaps, _Reader, _Refused, _value, checksum, write_dataset

if TYPE_CHECKING:  # pandas and tqdm load on first use, not at `import granular`
    import pandas as pd

FORMAT = "granular.sweep"
FORMAT_VERSION = 1
#: Columns of the table besides the parameters and the diagnostics.
STATUS_COLUMNS = ("status", "error", "time")
#: The lock file of a sweep file ``f`` is ``f`` + LOCK_SUFFIX.
LOCK_SUFFIX = ".lock"
#: error_type of a case whose process died while it ran.
DIED = "ProcessDied"
#: The name under which the fingerprint of a sweep's inputs holds the granular version.
VERSION_INPUT = "granular version"

Parameters = Union[Mapping[str, Sequence[Any]], Sequence[Mapping[str, Any]]]
#: The most cases a sweep may have: its cases, keys and table are held in
#: memory (about 1 kB a case), and more would not run in any useful time.
MAX_CASES = 1_000_000


def case_key(case: Mapping[str, Any]) -> str:
    """The stable short key of a case: SHA-1 of its sorted JSON, 16 hex digits."""
    text = json.dumps(dict(case), sort_keys=True, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _scalar(name: str, value: Any) -> Any:
    if isinstance(value, np.generic):
        value = value.item()
    if value is not None and not isinstance(value, (bool, int, float, str)):
        raise ValueError(
            f"parameter {name!r} has value {value!r} of type {type(value).__name__}; "
            "expected a JSON scalar (int, float, bool, str or None)"
        )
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


def too_many_cases(count: int, how: str) -> ValueError:
    """The error of a sweep of ``count`` cases, above MAX_CASES; ``how``
    says how they are counted."""
    shown = f"{count}" if count < 10**15 else f"{count:.3e}"
    return ValueError(
        f"the sweep has {shown} cases ({how}), more than the limit of {MAX_CASES} cases "
        "(granular.study.sweep.MAX_CASES): sweep fewer values, or split the sweep into several"
    )


def grid_size(lengths: Mapping[str, int]) -> int:
    """The cases of a grid of parameters with these numbers of values (their
    product); ValueError above MAX_CASES, naming each parameter's count."""
    count = math.prod(lengths.values())
    if count > MAX_CASES:
        raise too_many_cases(count, "the product of " + " x ".join(f"{n} {k}" for k, n in lengths.items()))
    return count


def _length(seq: Any) -> Optional[int]:
    """len(seq); None for an iterable without a length (a generator)."""
    if isinstance(seq, range):  # exact, also beyond sys.maxsize (where len() overflows)
        return max(0, (seq.stop - seq.start + seq.step - (1 if seq.step > 0 else -1)) // seq.step)
    try:
        return len(seq)
    except OverflowError:  # more than any list holds
        return sys.maxsize + 1
    except TypeError:
        return None


def _bounded(seq: Any) -> List[Any]:
    """The items of a sequence or an iterable, refused (before it is listed)
    when there are more than MAX_CASES of them."""
    n = _length(seq)
    if n is None:  # an iterator: read no more than the limit allows
        items = list(itertools.islice(seq, MAX_CASES + 1))
        if len(items) > MAX_CASES:
            raise too_many_cases(MAX_CASES + 1, "at least: an iterable of more values than that")
        return items
    if n > MAX_CASES:
        raise too_many_cases(n, "values of one parameter")
    return list(seq)


def _cases(parameters: Parameters) -> List[Dict[str, Any]]:
    """The cases of a grid (Cartesian product, last name fastest) or of a
    list; ValueError for more than MAX_CASES, counted before any case is
    built."""
    if isinstance(parameters, Mapping):
        names = _check_names(list(parameters))
        for name in names:
            seq = parameters[name]
            if isinstance(seq, (str, bytes, Mapping)) or not hasattr(seq, "__iter__"):
                raise ValueError(f"parameter {name!r}: expected a sequence of values, got {seq!r}")
        # The product's size from the lengths first, so that a few long
        # ranges are refused before one case (or one value) is listed.
        lengths = {name: _length(parameters[name]) for name in names}
        grid_size({name: n for name, n in lengths.items() if n is not None})
        values = []
        for name in names:
            seq = [_scalar(name, v) for v in _bounded(parameters[name])]
            if not seq:
                raise ValueError(f"parameter {name!r} has no values")
            values.append(seq)
        grid_size({name: len(seq) for name, seq in zip(names, values)})
        cases = [dict(zip(names, combo)) for combo in itertools.product(*values)]
    else:  # a list of cases
        cases = _bounded(parameters)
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
    """Write a Result (as :meth:`Result.to_dict` gives it) into a group, its
    arrays with their units and Fletcher-32 checksums (as Result.save)."""
    group.create_group("meta", track_order=True).attrs.update(
        {key: json.dumps(value) for key, value in parts["meta"].items()}
    )
    for name in ("grid", "fields", "history"):
        sub = group.create_group(name, track_order=True)
        for field, arr in parts[name].items():
            write_dataset(sub, field, arr)
    diag = group.create_group("diagnostics", track_order=True)
    for name, value in parts["diagnostics"].items():
        if isinstance(value, np.ndarray):
            write_dataset(diag, name, value)
        else:
            diag.attrs[name] = value


def _text(value: Any) -> Any:
    return value.decode(errors="replace") if isinstance(value, bytes) else _value(value)


def _shown(value: Any, limit: int = 200) -> str:
    try:
        text = json.dumps(value, sort_keys=True, default=repr)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def fingerprint(inputs: Mapping[str, Any]) -> Dict[str, Dict[str, str]]:
    """name -> {"hash", "value"} of the fixed inputs of a sweep, with the
    granular version: what its file records and what resuming compares. The
    hash is granular._collective.canonical_hash (equal values, equal hash:
    numbers, strings, lists, dicts, arrays, granular's materials and laws);
    ValueError for a value it cannot encode."""
    import granular

    if not isinstance(inputs, Mapping):
        raise ValueError(f"inputs must be a dict name -> value, got {type(inputs).__name__}")
    out: Dict[str, Dict[str, str]] = {}
    for name, value in {VERSION_INPUT: granular.__version__, **dict(inputs)}.items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"inputs: names must be non-empty strings, got {name!r}")
        try:
            digest = canonical_hash(value)
        except TypeError as err:
            raise ValueError(
                f"inputs[{name!r}] = {_shown(value)} cannot be recorded: {err}; give values "
                "that compare by content (numbers, strings, lists, dicts, arrays, materials)"
            ) from None
        out[name] = {"hash": f"{digest:016x}", "value": _shown(value)}
    return out


def _differences(stored: Mapping[str, Any], current: Mapping[str, Any]) -> List[str]:
    """What differs between two fingerprints, one line per input."""
    lines = []
    for name in list(current) + [n for n in stored if n not in current]:
        old, new = stored.get(name), current.get(name)
        if not isinstance(old, Mapping):
            lines.append(f"{name}: not recorded in the file, now {new['value']}")
        elif new is None:
            lines.append(f"{name}: {old.get('value')} in the file, not given now")
        elif old.get("hash") != new["hash"]:
            lines.append(f"{name}: {old.get('value')} in the file, now {new['value']}")
    return lines


class _SweepLock:
    """The exclusive lock of a sweep file: an flock on ``<file>.lock``
    (:data:`LOCK_SUFFIX`) held by rank 0 for a whole run, which also tells
    which cases are running. Its text (JSON): the holder's ``pid``, ``host``,
    ``since`` and ``running`` (key, parameters and rank of each case of the
    round in progress), rewritten and fsync'ed before each round. The file
    is removed when the run ends in Python (normally or by an exception); a
    process that dies leaves it, with its lock released: the next run finds
    there what was running then (:attr:`previous`)."""

    def __init__(self, sweep_path: Path) -> None:
        self.sweep_path = sweep_path
        self.path = sweep_path.with_name(sweep_path.name + LOCK_SUFFIX)
        self.fd: Optional[int] = None
        self.previous: Optional[Dict[str, Any]] = None
        self.since = datetime.now(timezone.utc).isoformat(timespec="seconds")

    def _read(self, fd: int) -> Optional[Dict[str, Any]]:
        try:
            data = json.loads(os.pread(fd, 1 << 20, 0).decode("utf-8"))
        except (OSError, ValueError):
            return None
        return data if isinstance(data, dict) else None

    def acquire(self) -> "_SweepLock":
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0), 0o644)
            except OSError as err:
                if err.errno == errno.ELOOP:
                    raise OSError(
                        err.errno, f"the lock file {self.path} of {self.sweep_path} is a symbolic link; remove it"
                    ) from None
                raise
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = self._read(fd) or {}
                os.close(fd)
                who = (
                    (
                        f"process {holder.get('pid', '?')} on host {holder.get('host', '?')}, since "
                        f"{holder.get('since', '?')}"
                    )
                    if holder
                    else "its holder did not say who it is"
                )
                raise BlockingIOError(
                    f"{self.sweep_path} is in use: another sweep holds its lock {self.path} "
                    f"({who}); wait for it to finish, or give this sweep another file"
                ) from None
            except BaseException:
                os.close(fd)
                raise
            opened = os.fstat(fd)
            try:
                now = os.stat(self.path, follow_symlinks=False)
            except FileNotFoundError:
                now = None
            if now is None or (now.st_ino, now.st_dev) != (opened.st_ino, opened.st_dev):
                os.close(fd)  # removed by the holder that just finished: lock the new one
                continue
            self.fd = fd
            self.previous = self._read(fd)
            self.write([])
            return self

    def write(self, running: Sequence[Mapping[str, Any]]) -> None:
        import socket

        data = json.dumps(
            {"pid": os.getpid(), "host": socket.gethostname(), "since": self.since, "running": list(running)}
        ).encode()
        os.ftruncate(self.fd, 0)
        os.pwrite(self.fd, data, 0)
        os.fsync(self.fd)

    def release(self, keep_running: bool = False) -> None:
        """Remove the lock file and unlock; ``keep_running``: leave the
        file, so that the next run records its running cases as died."""
        if self.fd is None:
            return
        try:
            if not keep_running:
                with contextlib.suppress(OSError):
                    opened, now = os.fstat(self.fd), os.stat(self.path, follow_symlinks=False)
                    if (now.st_ino, now.st_dev) == (opened.st_ino, opened.st_dev):
                        os.unlink(self.path)  # still locked: nobody else holds this file
        finally:
            os.close(self.fd)
            self.fd = None


@contextlib.contextmanager
def _reading(path: Path) -> Iterator[_Reader]:
    """The sweep file read as :func:`granular.load` reads a result: its
    global heaps walked first (HDF5 loops forever on some damaged ones),
    then every count and size bounded by the file's (granular.result._Reader)
    and links refused. Any error inside (HDF5's, a decoding error) becomes
    CorruptFileError naming the file: the body raises nothing of its own."""
    if not path.is_file():
        raise FileNotFoundError(f"no granular sweep at {path}")
    if not h5py.is_hdf5(path):
        raise ValueError(f"{path} is not a granular sweep (not an HDF5 file)")
    size = path.stat().st_size
    try:
        _check_global_heaps(path, size)
        with h5py.File(path, "r") as f:
            yield _Reader(f, path, size)
    except CorruptFileError:
        raise
    except Exception as err:  # HDF5's own complaints, decoding errors, ...
        raise CorruptFileError(path, f"{type(err).__name__}: {err}") from err


def _member(reader: _Reader, group: Any, name: str, where: str) -> Any:
    """The group ``name`` of ``group`` (a hard link), or None if absent."""
    if name not in group:
        return None
    link = group.get(name, getlink=True)
    obj = group[name]
    if not isinstance(link, h5py.HardLink) or not isinstance(obj, h5py.Group):
        raise reader.corrupt(f"{where}/{name} is not a group of the file")
    return obj


def _cases_of(reader: _Reader) -> Dict[str, Tuple[Any, Dict[str, Any]]]:
    """key -> (group, attributes) of the cases of the file, read within bounds."""
    cases = _member(reader, reader.f, "cases", "")
    if cases is None:
        return {}
    out = {}
    for key, g in reader.members(cases, "/cases"):
        if not isinstance(g, h5py.Group):
            raise reader.corrupt(f"/cases/{key} is a {type(g).__name__}, not a group")
        out[key] = (g, {n: _text(v) for n, v in reader.attrs(g, f"/cases/{key}").items()})
    return out


def _case_result(reader: _Reader, g: Any, attrs: Mapping[str, Any], key: str) -> Result:
    """The Result of an ok case, checked as granular.load checks a file
    (Fletcher-32 on the arrays, the SHA-256 ``checksum`` of the case)."""
    try:
        return _Reader(g, reader.path, reader.size).result(attrs)
    except _Refused as err:  # no checksum (an earlier granular) and not a valid Result
        raise reader.corrupt(f"case {key}: {err}") from None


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
    progress: a progress bar over the cases on rank 0 (stderr, drawn only
        when it is a terminal; granular._progress).
    retry_failed: run again the cases that failed in an earlier run (those
        whose process died among them).
    mode: "cases" (default): each case on one rank, on its own
        communicator, the cases dealt out round-robin; "collective": one
        large case at a time on all the ranks of ``comm`` (every rank calls
        ``run``; rank 0's Result is recorded, each case as it finishes).
    inputs: the fixed inputs that determine the cases besides their
        parameters (the scene's other parameters, the solve arguments, the
        material: ``{"wall_friction": 0.53, "material": material}``), as a
        dict name -> value. The file records them with the granular version
        (:func:`fingerprint`); resuming a file whose record differs is
        refused (ValueError naming each difference), for its results would
        not be those of this sweep. Sweep files (granular.io.run_sweep)
        give theirs.
    fresh: start the file anew: its cases are deleted (the file must be a
        granular sweep), instead of resuming it.

    A run holds an exclusive lock on ``<path>.lock`` (a second run on the
    same file raises BlockingIOError naming the process that holds it) and
    notes there the cases it is running, before it runs them: if the
    process dies with them (a crash, os._exit, a kill), the next run
    records them as failed (error_type "ProcessDied") and skips them,
    unless ``retry_failed``. Cases that ran at the same time on other ranks
    are recorded so too (which one crashed cannot be told); retried, each
    of them runs alone.
    """

    def __init__(
        self,
        run: Callable[..., Result],
        parameters: Parameters,
        path: PathLike,
        comm: Any = None,
        progress: bool = True,
        retry_failed: bool = False,
        mode: str = "cases",
        inputs: Optional[Mapping[str, Any]] = None,
        fresh: bool = False,
    ) -> None:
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
        self.progress, self.retry_failed, self.fresh = bool(progress), bool(retry_failed), bool(fresh)
        self.cases: List[Dict[str, Any]] = _cases(parameters)
        self.names: List[str] = list(self.cases[0])
        self.keys: List[str] = [case_key(c) for c in self.cases]
        self.inputs: Dict[str, Dict[str, str]] = fingerprint(inputs or {})
        self._lock: Optional[_SweepLock] = None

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

    def _refusal(self, root: Mapping[str, Any]) -> Optional[str]:
        """Why an existing file cannot be resumed by this sweep (its root
        attributes), or None."""
        fmt = root.get("format")
        if fmt != FORMAT:
            return f"{self.path} is not a granular sweep (format attribute {fmt!r}, expected {FORMAT!r})"
        try:
            version = int(root.get("format_version", 0))
        except (TypeError, ValueError):
            version = None
        if version is None or version > FORMAT_VERSION:
            return (
                f"{self.path} has sweep format version {root.get('format_version')!r}; this granular reads "
                f"up to {FORMAT_VERSION}"
            )
        if self.fresh:
            return None
        names = json.loads(root["parameters"])
        if set(names) != set(self.names):
            return f"{self.path} holds a sweep over parameters {names}, not {self.names}"
        anew = (
            "; to start it anew (deleting its cases) pass fresh=True (granular sweep --fresh), "
            "or give this sweep another file"
        )
        if "inputs" not in root:
            return (
                f"{self.path} does not record the inputs its cases were computed with (an earlier "
                f"granular wrote it): they cannot be checked against this sweep's{anew}"
            )
        stored = json.loads(root["inputs"])
        diffs = _differences(stored if isinstance(stored, dict) else {}, self.inputs)
        if diffs:
            return (
                f"{self.path} was computed with other inputs than this sweep's, so its results are not "
                "this sweep's: " + "; ".join(diffs) + anew
            )
        return None

    def _prepare(self) -> Tuple[Set[str], Set[str]]:
        """Create or check the file (rank 0, holding the lock); (the keys of
        the cases not to run again, those of the cases to run alone)."""
        died = list((self._lock.previous or {}).get("running") or []) if self._lock is not None else []
        if self.path.exists() or self.path.is_symlink():
            with _reading(self.path) as reader:
                refusal = self._refusal({n: _text(v) for n, v in reader.attrs(reader.f, "/").items()})
                if refusal is None:
                    _cases_of(reader)  # every case's attributes read within bounds
            if refusal is not None:
                raise ValueError(refusal)
            if self.fresh:
                self.path.unlink()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with h5py.File(self.path, "a", track_order=True) as f:
            if "format" not in f.attrs:
                f.attrs.update(
                    format=FORMAT,
                    format_version=FORMAT_VERSION,
                    parameters=json.dumps(self.names),
                    inputs=json.dumps(self.inputs),
                )
            cases = f.require_group("cases")
            for key in [k for k in cases if "status" not in cases[k].attrs]:
                del cases[key]  # a write cut short
            self._record_deaths(cases, died)
            alone = set()
            for key in cases:
                a = cases[key].attrs
                if self.retry_failed and a.get("error_type") == DIED and json.loads(a.get("died_with", "[]")):
                    alone.add(key)
            done = {k for k in cases if not self.retry_failed or cases[k].attrs["status"] == "ok"}
            return done, alone

    def _record_deaths(self, cases: h5py.Group, running: Sequence[Any]) -> None:
        """Record as failed the cases a run whose process died was running
        (from its lock file), unless they were stored since."""
        entries = [
            e
            for e in running
            if isinstance(e, Mapping) and isinstance(e.get("key"), str) and isinstance(e.get("parameters"), Mapping)
        ]
        for entry in entries:
            key = entry["key"]
            if key in cases:
                if cases[key].attrs.get("status") == "ok":
                    continue  # finished (stored) before the process died
                del cases[key]  # a failed case run again, and died this time
            others = [e["parameters"] for e in entries if e["key"] != key]
            error = (
                "the process died while running this case (a crash such as a segmentation fault, os._exit, or a kill)"
            )
            if others:
                error += (
                    f", or while one of the {len(others)} cases running at the same time on other ranks "
                    f"did ({'; '.join(json.dumps(o, sort_keys=True) for o in others)}): which one cannot be "
                    "told"
                )
            error += "; it is skipped: retry_failed=True runs it again" + (", alone" if others else "")
            g = cases.create_group(key, track_order=True)
            g.attrs.update(
                parameters=json.dumps(dict(entry["parameters"])),
                time=math.nan,
                rank=int(entry.get("rank", 0)),
                error_type=DIED,
                error=error,
                died_with=json.dumps([e["key"] for e in entries if e["key"] != key]),
            )
            g.attrs["status"] = "failed"  # last, as for every case

    def _running(self, batch: Sequence[int]) -> List[Dict[str, Any]]:
        return [
            {"key": self.keys[i], "parameters": self.cases[i], "rank": 0 if self.mode == "collective" else r}
            for r, i in enumerate(batch)
        ]

    def _batches(self, done: Set[str], alone: Set[str], size: int) -> List[List[int]]:
        """The rounds of the cases to run: ``size`` cases each, in case
        order; those in ``alone`` in a round of their own."""
        batches: List[List[int]] = []
        current: List[int] = []
        for i, key in enumerate(self.keys):
            if key in done:
                continue
            if key in alone:
                batches.append([i])
                continue
            current.append(i)
            if len(current) == size:
                batches.append(current)
                current = []
        if current:
            batches.append(current)
        return batches

    def _compute(self, index: int) -> Dict[str, Any]:
        record: Dict[str, Any] = {"key": self.keys[index], "case": self.cases[index], "rank": self.comm.Get_rank()}
        t0 = time.perf_counter()
        try:
            extra = {"comm": self.case_comm} if self.takes_comm else {}
            result = self.run_case(**self.cases[index], **extra)
            if not isinstance(result, Result):
                raise TypeError(f"run returned {type(result).__name__}, expected a granular.Result")
            record.update(status="ok", result=result.to_dict(), checksum=checksum(result))
        except Exception as err:  # recorded; KeyboardInterrupt and SystemExit pass
            record.update(status="failed", error_type=type(err).__name__, error=str(err))
        record["time"] = time.perf_counter() - t0
        return record

    def _store(self, records: Sequence[Dict[str, Any]], running: Sequence[int] = ()) -> None:
        """Append finished cases to the file, then note the next round as running."""
        if records:
            with h5py.File(self.path, "a") as f:
                cases = f["cases"]
                for rec in records:
                    if rec["key"] in cases:
                        del cases[rec["key"]]  # a failed case run again
                    g = cases.create_group(rec["key"], track_order=True)
                    g.attrs.update(parameters=json.dumps(rec["case"]), time=rec["time"], rank=rec["rank"])
                    if rec["status"] == "ok":
                        _write_result(g, rec["result"])
                        g.attrs["checksum"] = rec["checksum"]
                    else:
                        g.attrs.update(error_type=rec["error_type"], error=rec["error"])
                    g.attrs["status"] = rec["status"]  # last: marks the case complete
                f.flush()
        if self._lock is not None:
            self._lock.write(self._running(running))

    def _acquire(self) -> None:
        self._lock = _SweepLock(self.path).acquire()

    def run(self) -> "pd.DataFrame":
        """Run the cases not yet in the file; the table of all cases (every rank).

        Collective over ``comm``; every rank must be given the same cases
        (ValueError on every rank otherwise). In mode "cases" the cases go
        round-robin to the ranks; after each round of ``comm.size`` cases
        rank 0 gathers them and appends them to the file, so a sweep killed
        half-way loses at most the running round. In mode "collective" every case runs on all ranks
        and is appended when it finishes. See the class's docstring for
        the lock, the cases whose process died and the inputs checked.
        """
        # Ranks given different cases would deal them out differently and
        # wait in different rounds: refuse on every rank.
        require_all_same(
            self.comm,
            {
                "the sweep's cases": self.keys,
                "mode": self.mode,
                "retry_failed": self.retry_failed,
                "fresh": self.fresh,
                # By hash: the values shown may hold object addresses.
                "inputs": {name: entry["hash"] for name, entry in self.inputs.items()},
            },
        )
        # Every rank must have closed the file (e.g. after reading a table)
        # before rank 0 opens it to write: HDF5 locks it.
        self.comm.Barrier()
        self._root(self._acquire)
        exiting = False
        try:
            done, alone = self._root(self._prepare)
            rank, size = self.comm.Get_rank(), self.comm.Get_size()
            if self.mode == "collective":
                rank, size = 0, 1  # every rank runs every case; rank 0 records its own
            batches = self._batches(done, alone, size)
            bar = progress_bar(
                len(self.cases),
                "sweep",
                unit="case",
                enabled=self.progress,
                comm=self.comm,
                initial=len(self.cases) - sum(map(len, batches)),
            )
            try:
                if batches:
                    self._root(lambda: self._store([], batches[0]))
                for k, batch in enumerate(batches):
                    record = self._compute(batch[rank]) if rank < len(batch) else None
                    records = [record] if self.mode == "collective" else self.comm.gather(record, root=0)
                    following = batches[k + 1] if k + 1 < len(batches) else []
                    self._root(lambda: self._store([r for r in records if r is not None], following))
                    bar.update(len(batch))
            finally:
                bar.close()
        except SystemExit:
            exiting = True  # a case ended the process: its next run records it as failed
            raise
        finally:
            if self._lock is not None:
                self._lock.release(keep_running=exiting)
                self._lock = None
        return self._root(self.table)

    def table(self) -> "pd.DataFrame":
        """The table of the cases, in case order, read from the file (any rank).

        Columns: the parameters, status ("ok", "failed" or "pending" when not
        yet run), error ("Type: message" of failed cases), time [s], then every
        scalar diagnostic (prefixed "result_" when its name is taken). The
        file is read as granular.load reads a result: a damaged one raises
        CorruptFileError naming it.
        """
        reserved, rows = set(self.names) | set(STATUS_COLUMNS), []
        with _reading(self.path) as reader:
            cases = _cases_of(reader)
            for key, case in zip(self.keys, self.cases):
                row: Dict[str, Any] = dict(case, status="pending", error=None, time=math.nan)
                g, a = cases.get(key, (None, {}))
                if g is not None and "status" in a:
                    row.update(status=a["status"], time=float(a["time"]))
                    if a["status"] == "failed":
                        row["error"] = f"{a['error_type']}: {a['error']}"
                    else:
                        diagnostics = _member(reader, g, "diagnostics", f"/cases/{key}")
                        if diagnostics is not None:
                            for name, value in reader.attrs(diagnostics, f"/cases/{key}/diagnostics").items():
                                row[f"result_{name}" if name in reserved else name] = _text(value)
                rows.append(row)
        import pandas as pd

        return pd.DataFrame(rows)  # columns in first-seen order

    def load_case(self, key: str) -> Result:
        """The Result of a finished case by its key (any rank); KeyError for a
        case not in the file, ValueError with its error for a failed one,
        CorruptFileError (naming the file) for a damaged one."""
        with _reading(self.path) as reader:
            g, a = _cases_of(reader).get(key, (None, {}))
            found = g is not None and "status" in a
            result = _case_result(reader, g, a, key) if found and a["status"] == "ok" else None
        if not found:
            raise KeyError(f"case {key!r} is not in {self.path}")
        if result is None:
            raise ValueError(f"case {a['parameters']} failed: {a['error_type']}: {a['error']}")
        return result

    def result(self, **parameters: Any) -> Result:
        """The Result of the case with these parameters (see :meth:`load_case`)."""
        if set(parameters) != set(self.names):
            raise ValueError(f"give the parameters {self.names}, got {sorted(parameters)}")
        return self.load_case(case_key({n: _scalar(n, v) for n, v in parameters.items()}))


__all__ = ["Sweep", "MAX_CASES", "case_key", "fingerprint", "FORMAT", "FORMAT_VERSION", "LOCK_SUFFIX", "DIED"]
