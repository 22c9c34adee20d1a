"""Checks that the ranks of a communicator agree before a collective call.

A collective entry point (a 2D solver's construction, a boundary change, a
sweep) given different parameters on different ranks either waits forever
(the ranks build differently sized objects and wait in different
collectives) or silently mixes the ranks' inputs into one answer.
:func:`require_same_on_all_ranks` compares a hash of a canonical encoding
of the values across the ranks with one small allreduce and raises
ValueError, on every rank, naming each parameter that differs.

Canonical encoding: numbers by value (2 and 2.0 agree; NaN agrees with
NaN), strings, bytes, None, sequences (lists and tuples alike), mappings
and sets (in sorted order), NumPy arrays (dtype, shape, bytes), enums by
name, dataclasses by their fields, objects with ``describe()`` or
``as_dict()`` (granular's models, materials, grids) by what those return,
functions by their qualified name. Other objects whose repr() shows a
memory address cannot be compared (TypeError).
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import math
from typing import Any, Mapping

import numpy as np

#: Deepest nesting of containers the encoding follows.
_MAX_DEPTH = 32


def _encode(value: Any, out: list, depth: int = 0) -> None:
    """Append the canonical encoding of ``value`` to ``out`` (a list of bytes)."""
    if depth > _MAX_DEPTH:
        raise TypeError(f"nested more than {_MAX_DEPTH} levels deep")
    if isinstance(value, np.generic) and not isinstance(value, np.void):
        value = value.item()
    if value is None:
        out.append(b"N")
    elif isinstance(value, bool):
        out.append(b"T" if value else b"F")
    elif isinstance(value, int):
        out.append(b"i%d;" % value)
    elif isinstance(value, float):
        if math.isfinite(value) and value == int(value) and abs(value) < 2.0**63:
            out.append(b"i%d;" % int(value))  # 2.0 agrees with 2
        else:
            out.append(b"f" + value.hex().encode() + b";")
    elif isinstance(value, complex):
        out.append(b"c")
        _encode(value.real, out, depth + 1)
        _encode(value.imag, out, depth + 1)
    elif isinstance(value, str):
        data = value.encode("utf-8", "surrogatepass")
        out.append(b"s%d:" % len(data) + data)
    elif isinstance(value, (bytes, bytearray, memoryview)):
        data = bytes(value)
        out.append(b"y%d:" % len(data) + data)
    elif isinstance(value, np.ndarray):
        if value.dtype.hasobject:
            out.append(b"A" + repr(value.shape).encode())
            _encode(value.tolist(), out, depth + 1)
        else:
            arr = np.ascontiguousarray(value)
            data = arr.reshape(-1).view(np.uint8).tobytes()
            out.append(b"a" + arr.dtype.str.encode() + repr(arr.shape).encode() + b"%d:" % len(data) + data)
    elif isinstance(value, enum.Enum):
        out.append(b"e" + type(value).__qualname__.encode() + b"." + value.name.encode() + b";")
    elif isinstance(value, Mapping):
        items = []
        for k, v in value.items():
            key: list = []
            _encode(k, key, depth + 1)
            items.append((b"".join(key), v))
        items.sort(key=lambda kv: kv[0])
        out.append(b"d%d:" % len(items))
        for key_bytes, v in items:
            out.append(key_bytes)
            _encode(v, out, depth + 1)
    elif isinstance(value, (list, tuple)):
        out.append(b"l%d:" % len(value))
        for v in value:
            _encode(v, out, depth + 1)
    elif isinstance(value, (set, frozenset)):
        encoded = []
        for v in value:
            one: list = []
            _encode(v, one, depth + 1)
            encoded.append(b"".join(one))
        out.append(b"S%d:" % len(encoded) + b"".join(sorted(encoded)))
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        out.append(b"D" + type(value).__qualname__.encode() + b";")
        _encode({f.name: getattr(value, f.name) for f in dataclasses.fields(value)}, out, depth + 1)
    elif callable(getattr(value, "describe", None)) and not isinstance(value, type):
        out.append(b"O" + type(value).__qualname__.encode() + b";")
        _encode(value.describe(), out, depth + 1)
    elif callable(getattr(value, "as_dict", None)) and not isinstance(value, type):
        out.append(b"O" + type(value).__qualname__.encode() + b";")
        _encode(value.as_dict(), out, depth + 1)
    elif callable(value):
        # Functions compare by name: their code and closures cannot be
        # compared across processes.
        name = f"{getattr(value, '__module__', '')}.{getattr(value, '__qualname__', type(value).__qualname__)}"
        out.append(b"C" + name.encode() + b";")
    else:
        text = repr(value)
        if " at 0x" in text:
            raise TypeError(
                f"a {type(value).__qualname__} has no canonical form (its repr shows a memory "
                "address); compare plain values"
            )
        out.append(b"r" + type(value).__qualname__.encode() + b":" + text.encode("utf-8", "surrogatepass"))


def canonical_hash(value: Any) -> int:
    """A 62-bit hash of the canonical encoding of ``value`` (equal on every
    process for equal values)."""
    out: list = []
    _encode(value, out)
    return int.from_bytes(hashlib.sha256(b"".join(out)).digest()[:8], "little") >> 2


def _short(value: Any, limit: int = 200) -> str:
    try:
        text = repr(value)
    except Exception:  # a repr that fails must not hide the real error
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def require_all_same(comm: Any, values: Mapping[str, Any]) -> None:
    """Raise ValueError on every rank of ``comm`` (default COMM_WORLD) if
    some of ``values`` (name -> value) differ between the ranks; one
    allreduce for all of them. Collective: every rank must call it with the
    same names. Nothing is communicated on one rank."""
    from mpi4py import MPI

    if comm is None:
        comm = MPI.COMM_WORLD
    size = comm.Get_size()
    if size == 1:
        return
    names = list(values)
    hashes, failure = [], None
    for name in names:
        try:
            hashes.append(canonical_hash(values[name]))
        except Exception as err:  # noqa: BLE001 - any failure must reach the other ranks
            # The other ranks learn of it through the reduction and raise
            # too: a rank raising alone would leave them waiting.
            failure = f"{name} cannot be compared across the ranks: {type(err).__name__}: {err}"
            break
    hashes += [0] * (len(names) - len(hashes))
    # One MIN reduction gives the least hash, (negated) the largest, and
    # whether a rank failed (-1).
    local = np.array(hashes + [-h for h in hashes] + [-1 if failure else 0], dtype=np.int64)
    reduced = np.empty_like(local)
    comm.Allreduce(local, reduced, op=MPI.MIN)
    k = len(names)
    if reduced[-1] != 0:
        raise TypeError(
            failure or "a parameter cannot be compared across the ranks: see the error on the rank that failed"
        )
    differ = [n for i, n in enumerate(names) if reduced[i] != -reduced[k + i]]
    if differ:
        rank = comm.Get_rank()
        mine = ", ".join(f"{n} = {_short(values[n])}" for n in differ)
        raise ValueError(
            f"the {size} ranks of the communicator were given different values of "
            f"{', '.join(differ)}: a collective call needs the same on every rank (rank {rank} has "
            f"{mine})"
        )


def require_same_on_all_ranks(comm: Any, name: str, value: Any) -> None:
    """Raise ValueError on every rank of ``comm`` (default COMM_WORLD),
    naming ``name``, if ``value`` differs between the ranks. Collective."""
    require_all_same(comm, {name: value})


__all__ = ["require_same_on_all_ranks", "require_all_same", "canonical_hash"]


def raise_on_all_ranks(comm: Any, error: BaseException | None) -> None:
    """Collective: after work shared out over the ranks, raise on every rank
    if any rank's share failed (``error``: that rank's exception or None),
    so that no rank goes on into a collective the failed one never reaches.
    The failing rank re-raises its own exception; the others an exception
    of the same type (when it is built from a message; GranularError
    otherwise) naming the rank."""
    from granular.errors import GranularError

    failures = comm.allgather(None if error is None else (type(error), str(error)))
    if error is not None:
        raise error
    for rank, failure in enumerate(failures):
        if failure is None:
            continue
        kind, message = failure
        text = f"on rank {rank}: {message}"
        try:
            other = kind(text)
        except Exception:  # a type not built from one message
            other = GranularError(f"{kind.__name__} {text}")
        raise other
