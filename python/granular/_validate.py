"""One catalogue of the public parameters' types and valid ranges, and the
checks that use it.

The constructors of the scenes, laws and materials check their arguments
against the specs here (:func:`arguments`), and the scene-file schema
(:mod:`granular.io.catalog`) builds its TOML kinds from the same specs, so
that a range is stated once: ``InclinedChute(g=-9.81)`` and ``g = -9.81`` in
a scene file are refused alike, with the same range.

What the specs say
------------------
* types: a real number is an int or float (NumPy's too), never a bool or a
  string; a count is an int (``cells=400.0`` and ``grains=2.7`` are refused,
  not truncated). A wrong type raises
  :class:`granular.errors.ParameterTypeError` (a TypeError and a
  ValueError), a value outside its range ValueError; both name the
  parameter, the value and the valid range.
* finiteness: NaN is never valid; +inf only where a spec allows it (a
  disabled viscosity cap).
* ranges that keep the arithmetic finite: the dimensional quantities of the
  scenes are bounded away from 0 and from overflow (grain diameters from
  0.1 um to 10 m, gravity from 1e-6 to 1e5 m/s^2, velocities up to 1 km/s,
  pressures up to 1 TPa, a Coulomb wall's friction from 1e-3), and lengths
  are bounded in grains (:func:`grains`): at least MIN_GRAINS across the
  resolved direction of a scene (below it the continuum model is
  meaningless), at most MAX_GRAINS. The laws' constants are of magnitude
  1e-30 to 1e30, their exponents at most 100.
* memory: the cells of a scene or of a 2D solver are refused up front
  (ValueError naming ``cells``) when the memory the solve needs
  (:func:`solve_memory_2d`, :func:`solve_memory_1d`: measured bytes per
  cell, generously) is more than the machine has available
  (:func:`available_memory`; under MPI the least over the ranks).
* calibration: a mu(I) scene whose inertial number exceeds
  CALIBRATED_I_MAX warns (:class:`granular.errors.CalibrationWarning`).

Relations between parameters (mu_2 > mu_s, phi_min < phi_max, an outlet
inside its silo, z0 at most the depth) are checked by the constructors
after the single values; the scene-file schema cannot state them, and the
scene's ValueError names the file.

The laws' pointwise functions check their inputs and outputs through
:func:`law_value` and :func:`law_derivatives`: a string or NaN input is
refused naming it, and an output that is not finite (an overflow) raises
ValueError naming the inputs where it happened, so that a law never returns
NaN or inf.
"""

from __future__ import annotations

import math
import numbers
import os
import re
import reprlib
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from granular.errors import CalibrationWarning, ParameterTypeError

INF = math.inf

#: The fewest grains across the resolved direction of a scene (a channel's
#: width, a layer's depth, a cell's height, an orifice's diameter): below
#: it a continuum description is meaningless.
MIN_GRAINS = 4.0
#: The most grains a length of a scene may span (keeps the stresses, which
#: grow with the length, far from overflow).
MAX_GRAINS = 1e9
#: The largest inertial number of the data mu(I) is calibrated on (dense
#: flows, GDR MiDi 2004; MODELS 2.1): above it a scene warns.
CALIBRATED_I_MAX = 1.0

_quote = reprlib.Repr()
_quote.maxstring, _quote.maxother, _quote.maxlist, _quote.maxtuple = 60, 60, 6, 6


def show(value: Any) -> str:
    """A short repr of a value for a message."""
    try:
        return _quote.repr(value)
    except Exception:  # a repr that fails must not hide the real error
        return f"<{type(value).__name__}>"


def _end(x: float) -> str:
    return "inf" if x == INF else "-inf" if x == -INF else f"{x:g}"


def interval(lo: float, hi: float, lo_open: bool = True, hi_open: bool = True) -> str:
    """``(0, inf)``, ``[0, 1]``: the bracket shows whether an end belongs."""
    return f"{'(' if lo_open or lo == -INF else '['}{_end(lo)}, {_end(hi)}{')' if hi_open or hi == INF else ']'}"


def _real(value: Any) -> Optional[float]:
    """The float of a real number (int, float, NumPy scalar or 0-d array;
    not a bool); None for anything else. Integers beyond the float range
    become +-inf."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return None
    try:
        return float(value)
    except OverflowError:
        return INF if value > 0 else -INF
    except (TypeError, ValueError):
        return None


def _integer(value: Any) -> Optional[int]:
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iu":
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        return None
    return int(value)


def wrong_type(name: str, value: Any, expected: str) -> ParameterTypeError:
    return ParameterTypeError(f"{name} = {show(value)} has type {type(value).__name__}; expected {expected}")


# -- specs ----------------------------------------------------------------
class Spec:
    """Base of the specs: ``check(name, value)`` returns the value in the
    form the code takes (a float, an int, a tuple) or raises naming it."""

    @property
    def expected(self) -> str:
        raise NotImplementedError

    def takes(self, value: Any) -> bool:
        """Whether the value has a type this spec reads (AnyOf)."""
        raise NotImplementedError

    def check(self, name: str, value: Any) -> Any:
        raise NotImplementedError


@dataclass(frozen=True)
class Real(Spec):
    """A real number in a range; NaN never, +inf only with ``allow_inf``.
    ``why``: appended to a range error (what the range keeps)."""

    lo: float = -INF
    hi: float = INF
    lo_open: bool = True
    hi_open: bool = True
    unit: str = ""
    allow_inf: bool = False
    why: str = ""

    @property
    def range(self) -> str:
        text = interval(self.lo, self.hi, self.lo_open, self.hi_open and not self.allow_inf)
        return text + (f" {self.unit}" if self.unit else "")

    @property
    def expected(self) -> str:
        return f"a real number in {self.range}"

    def takes(self, value: Any) -> bool:
        return _real(value) is not None

    def contains(self, x: float) -> bool:
        if x == INF and self.allow_inf and self.hi == INF:
            return True
        return (
            math.isfinite(x)
            and (x > self.lo if self.lo_open else x >= self.lo)
            and (x < self.hi if self.hi_open else x <= self.hi)
        )

    def check(self, name: str, value: Any) -> float:
        x = _real(value)
        if x is None:
            raise wrong_type(name, value, self.expected)
        if not self.contains(x):
            raise ValueError(
                f"{name} = {show(value)} is outside its valid range {self.range}"
                + (f" ({self.why})" if self.why else "")
            )
        return x


@dataclass(frozen=True)
class Integer(Spec):
    """An integer (a count) in [lo, hi]; a float, even 400.0, is refused."""

    lo: int = -(2**63)
    hi: int = 2**63 - 1
    why: str = ""

    @property
    def range(self) -> str:
        return f"[{self.lo}, {self.hi}]"

    @property
    def expected(self) -> str:
        return f"an integer in {self.range}"

    def takes(self, value: Any) -> bool:
        return _integer(value) is not None

    def check(self, name: str, value: Any) -> int:
        n = _integer(value)
        if n is None:
            rounded = " (a count: a non-integer is not rounded)" if _real(value) is not None else ""
            raise wrong_type(name, value, self.expected + rounded)
        if not self.lo <= n <= self.hi:
            raise ValueError(
                f"{name} = {n} is outside its valid range {self.range}" + (f" ({self.why})" if self.why else "")
            )
        return n


@dataclass(frozen=True)
class Choice(Spec):
    """One of a fixed set of strings."""

    choices: Tuple[str, ...] = ()

    @property
    def expected(self) -> str:
        return "one of " + ", ".join(repr(c) for c in self.choices)

    def takes(self, value: Any) -> bool:
        return isinstance(value, str)

    def check(self, name: str, value: Any) -> str:
        if not isinstance(value, str):
            raise wrong_type(name, value, self.expected)
        if value not in self.choices:
            raise ValueError(f"{name} = {show(value)} is not {self.expected}")
        return value


@dataclass(frozen=True)
class Flag(Spec):
    """A bool (not 0 or 1)."""

    expected = "a bool (True or False)"

    def takes(self, value: Any) -> bool:
        return isinstance(value, (bool, np.bool_))

    def check(self, name: str, value: Any) -> bool:
        if not self.takes(value):
            raise wrong_type(name, value, self.expected)
        return bool(value)


@dataclass(frozen=True)
class Text(Spec):
    """A string (non-empty unless ``empty``)."""

    empty: bool = False

    @property
    def expected(self) -> str:
        return "a string" if self.empty else "a non-empty string"

    def takes(self, value: Any) -> bool:
        return isinstance(value, str)

    def check(self, name: str, value: Any) -> str:
        if not isinstance(value, str):
            raise wrong_type(name, value, self.expected)
        if not value and not self.empty:
            raise ValueError(f"{name} = '' is empty; expected {self.expected}")
        return value


@dataclass(frozen=True)
class AnyOf(Spec):
    """One of several specs, told apart by the type of the value (a number
    or a string, say): the first that takes it checks it."""

    specs: Tuple[Spec, ...] = ()

    @property
    def expected(self) -> str:
        return " or ".join(s.expected for s in self.specs)

    def takes(self, value: Any) -> bool:
        return any(s.takes(value) for s in self.specs)

    def check(self, name: str, value: Any) -> Any:
        for spec in self.specs:
            if spec.takes(value):
                try:
                    return spec.check(name, value)
                except ParameterTypeError:
                    raise
                except ValueError as err:
                    if len(self.specs) == 1:
                        raise
                    raise ValueError(f"{err}; expected {self.expected}") from None
        raise wrong_type(name, value, self.expected)


@dataclass(frozen=True)
class Maybe(Spec):
    """None (a default the code fills in) or a value of ``spec``."""

    spec: Spec = Real()

    @property
    def expected(self) -> str:
        return f"None or {self.spec.expected}"

    def takes(self, value: Any) -> bool:
        return value is None or self.spec.takes(value)

    def check(self, name: str, value: Any) -> Any:
        return None if value is None else self.spec.check(name, value)


@dataclass(frozen=True)
class Counts(Spec):
    """A fixed number of counts, e.g. the (radial, vertical) cells of a 2D
    grid: a tuple or list of integers, each of its own spec."""

    labels: Tuple[str, ...] = ()
    items: Tuple[Integer, ...] = ()

    @property
    def expected(self) -> str:
        parts = ", ".join(f"{label} {item.range}" for label, item in zip(self.labels, self.items))
        return f"{len(self.labels)} integers ({parts})"

    def takes(self, value: Any) -> bool:
        return isinstance(value, (tuple, list, np.ndarray))

    def check(self, name: str, value: Any) -> Tuple[int, ...]:
        if not self.takes(value) or len(value) != len(self.items):
            raise wrong_type(name, value, self.expected)
        return tuple(
            item.check(f"{name}[{i}] ({label})", v)
            for i, (label, item, v) in enumerate(zip(self.labels, self.items, value))
        )


@dataclass(frozen=True)
class Fractions(Spec):
    """A continuation ramp: a non-empty sequence of fractions in (0, 1]
    ending at 1 (``increasing``: strictly increasing)."""

    increasing: bool = False

    @property
    def expected(self) -> str:
        return (
            "a non-empty sequence of " + ("increasing " if self.increasing else "") + "fractions in (0, 1] ending at 1"
        )

    def takes(self, value: Any) -> bool:
        return isinstance(value, (tuple, list, np.ndarray))

    def check(self, name: str, value: Any) -> list:
        if not self.takes(value):
            raise wrong_type(name, value, self.expected)
        out = []
        for i, v in enumerate(value):
            x = _real(v)
            if x is None:
                raise wrong_type(f"{name}[{i}]", v, "a fraction in (0, 1]")
            out.append(x)
        if (
            not out
            or out[-1] != 1.0
            or any(not (0.0 < f <= 1.0) for f in out)
            or (self.increasing and any(b <= a for a, b in zip(out, out[1:])))
        ):
            raise ValueError(f"{name} = {show(value)}: {self.expected} are needed")
        return out


@dataclass(frozen=True)
class Instance(Spec):
    """An object of a class (or None with ``optional``); ``what`` names it."""

    cls: Any = object
    what: str = "an object"
    optional: bool = False

    @property
    def expected(self) -> str:
        return self.what + (" or None" if self.optional else "")

    def takes(self, value: Any) -> bool:
        return (value is None and self.optional) or isinstance(value, self._classes())

    def _classes(self):
        return self.cls() if callable(self.cls) and not isinstance(self.cls, type) else self.cls

    def check(self, name: str, value: Any) -> Any:
        if not self.takes(value):
            raise ParameterTypeError(f"{name} must be {self.expected}, got {type(value).__name__} {show(value)}")
        return value


def check(spec: Spec, name: str, value: Any) -> Any:
    """``spec.check(name, value)``."""
    return spec.check(name, value)


def arguments(specs: Mapping[str, Spec], values: Mapping[str, Any]) -> Dict[str, Any]:
    """Each value checked against the spec of its name (in the order of
    ``values``); the checked values by name. A name without a spec is an
    error in the caller (KeyError)."""
    return {name: specs[name].check(name, value) for name, value in values.items()}


def real(
    name: str, value: Any, lo: float = -INF, hi: float = INF, lo_open: bool = True, hi_open: bool = True, unit: str = ""
) -> float:
    """A one-off real number check (for ranges that depend on other values)."""
    return Real(lo, hi, lo_open, hi_open, unit).check(name, value)


def grains(name: str, length: float, d: float, what: str, factor: float = 1.0, least: float = MIN_GRAINS) -> None:
    """Refuse a length of a scene that spans fewer than ``least`` or more
    than MAX_GRAINS grain diameters d. ``factor``: the extent the length
    stands for over the length (2 for a half-width or a radius); ``what``
    names that extent ("the channel's width 2 half_width")."""
    extent = factor * length
    if extent < least * d:
        raise ValueError(
            f"{name} = {show(length)} m is too small for grains of d = {d:g} m: {what} is "
            f"{extent / d:.3g} d, below the {least:g} grains a continuum description needs "
            f"({name} >= {least / factor:g} d = {least * d / factor:.4g} m)"
        )
    if extent > MAX_GRAINS * d:
        raise ValueError(
            f"{name} = {show(length)} m is outside its valid range for grains of d = {d:g} m: "
            f"{what} is {extent / d:.3g} d, above {MAX_GRAINS:g} d"
        )


def warn_uncalibrated(scene: str, I_max: float, stacklevel: int = 3) -> None:
    """CalibrationWarning when a mu(I) scene's largest inertial number is
    above CALIBRATED_I_MAX."""
    if I_max > CALIBRATED_I_MAX:
        warnings.warn(
            f"{scene}: the inertial number reaches I = {I_max:.3g}, above I = {CALIBRATED_I_MAX:g}, the "
            "upper end of the dense flows mu(I) is calibrated on (MODELS 2.1): the profile is the "
            "law's extrapolation, not a validated prediction",
            CalibrationWarning,
            stacklevel=stacklevel,
        )


# -- memory -----------------------------------------------------------------
#: Bytes a 2D solve (StokesFlow2D: Jacobian, MUMPS's LU factors, Newton's
#: vectors) takes per cell and per unknown squared: MEMORY_2D_BASE +
#: MEMORY_2D_LOG2 log2(cells) (the nested-dissection fill of a 2D grid grows
#: as N log N). Measured peak resident memory, one rank: 18-23 kB per cell
#: with 3 unknowns (Newtonian, 4096 to 65536 cells), 42-49 kB with 4 (the
#: temperature model, 8192 to 32768 cells); these constants give 1.3 to 1.7
#: times that.
MEMORY_2D_BASE = 400.0
MEMORY_2D_LOG2 = 250.0
#: Bytes a 2D grid (StructuredGrid2D: vertices, centroids, volumes, face
#: geometry, in NumPy and in the native grid) takes per cell, generously.
MEMORY_GRID_2D = 512.0
#: Bytes a 1D solve (banded Newton or IDA: the band of the Jacobian, its
#: factors and the profiles) takes per cell and per unknown: measured 140 to
#: 310 bytes per cell in all, for up to 3 unknowns.
MEMORY_1D = 256.0


def _size(n: float) -> str:
    """``3.2e+13 bytes (32 TB)``."""
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n:.3g} bytes ({n / scale:.3g} {unit})"
    return f"{n:.0f} bytes"


def solve_memory_2d(cells: int, unknowns: int) -> float:
    """The bytes a 2D solve on ``cells`` cells with ``unknowns`` per cell
    (3: u, v, p; 4 with the temperature) needs, with its grid; generous."""
    n = max(int(cells), 2)
    return n * (unknowns * unknowns * (MEMORY_2D_BASE + MEMORY_2D_LOG2 * math.log2(n)) + MEMORY_GRID_2D)


def solve_memory_1d(cells: int, unknowns: int = 3) -> float:
    """The bytes a 1D solve on ``cells`` cells with ``unknowns`` per cell
    needs; generous."""
    return max(int(cells), 1) * unknowns * MEMORY_1D


def _meminfo(key: str) -> Optional[int]:
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _cgroup_room() -> Optional[int]:
    """What a cgroup memory limit leaves (limit - usage), if there is one."""
    for limit_file, usage_file in (
        ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
        ("/sys/fs/cgroup/memory/memory.limit_in_bytes", "/sys/fs/cgroup/memory/memory.usage_in_bytes"),
    ):
        try:
            with open(limit_file) as f:
                text = f.read().strip()
            if text == "max":
                return None
            limit = int(text)
            with open(usage_file) as f:
                usage = int(f.read().strip())
        except (OSError, ValueError):
            continue
        if limit < 2**60:  # cgroup v1 writes a huge number for no limit
            return max(limit - usage, 0)
    return None


def available_memory(comm: Any = None) -> int:
    """The bytes this machine can give a solve now: /proc/meminfo's
    MemAvailable (else the physical memory, sysconf), less under a cgroup
    limit. With ``comm`` (an MPI communicator), the least over its ranks:
    one small allreduce, collective."""
    room = _meminfo("MemAvailable")
    if room is None:
        try:
            room = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            room = 2**62  # unknown: the estimate is not compared
    cgroup = _cgroup_room()
    if cgroup is not None:
        room = min(room, cgroup)
    if comm is not None and comm.Get_size() > 1:
        from mpi4py import MPI

        room = comm.allreduce(int(room), op=MPI.MIN)
    return int(room)


def require_memory(name: str, value: Any, estimate: float, what: str, comm: Any = None) -> None:
    """Refuse (ValueError naming ``name`` and its value) a size whose memory
    ``estimate`` [bytes] is more than the available memory
    (:func:`available_memory`; with ``comm``, the least over its ranks,
    collective: every rank raises alike). ``what`` names the work ("a 2D
    solve of 64 x 320 cells with 4 unknowns per cell")."""
    room = available_memory(comm)
    if estimate > room:
        raise ValueError(
            f"{name} = {show(value)} is too large for this machine: {what} needs about "
            f"{_size(estimate)} of memory, more than the {_size(room)} available; use fewer cells"
        )


def require_memory_2d(name: str, value: Any, cells: int, unknowns: int, comm: Any = None) -> None:
    """:func:`require_memory` for a 2D solve of ``cells`` cells in all;
    collective over ``comm`` (default MPI.COMM_WORLD, as the 2D solvers)."""
    if comm is None:
        from mpi4py import MPI

        comm = MPI.COMM_WORLD
    require_memory(
        name,
        value,
        solve_memory_2d(cells, unknowns),
        f"a 2D solve of {cells} cells with {unknowns} unknowns per cell",
        comm,
    )


def require_memory_1d(name: str, value: Any, cells: int, unknowns: int = 3) -> None:
    """:func:`require_memory` for a 1D solve (local to the process: the 1D
    scenes are not collective)."""
    require_memory(
        name, value, solve_memory_1d(cells, unknowns), f"a 1D solve of {cells} cells with {unknowns} unknowns per cell"
    )


# -- the laws' pointwise functions ------------------------------------------
def law_inputs(inputs: Mapping[str, Any]) -> Tuple[Tuple[str, ...], Tuple[np.ndarray, ...]]:
    """The named inputs of a law as float64 arrays broadcast together;
    ParameterTypeError for a string, bool or other non-number, ValueError
    for NaN or shapes that do not broadcast, each naming the input."""
    names, arrays = tuple(inputs), []
    for name, value in inputs.items():
        arr = value if isinstance(value, np.ndarray) else None
        if arr is None:
            if isinstance(value, (bool, np.bool_, str, bytes)) or value is None:
                raise wrong_type(name, value, "a number or an array of numbers")
            try:
                arr = np.asarray(value)
            except (TypeError, ValueError) as err:
                raise ParameterTypeError(
                    f"{name} = {show(value)} is not a number or an array of numbers ({err})"
                ) from None
        if arr.dtype.kind not in "iuf":
            if arr.dtype.kind == "O":
                try:
                    arr = arr.astype(np.float64)
                except OverflowError:
                    raise ValueError(f"{name} = {show(value)} is outside the range of double precision") from None
                except (TypeError, ValueError):
                    arr = None
            if arr is None or arr.dtype.kind not in "iuf":
                raise wrong_type(name, value, "a number or an array of real numbers")
        try:
            arr = arr.astype(np.float64, copy=False)
        except OverflowError:  # Python integers beyond the float range
            raise ValueError(f"{name} = {show(value)} is outside the range of double precision") from None
        if np.isnan(arr).any():
            raise ValueError(
                f"{name} = {show(value)} is not a number (NaN)"
                if arr.ndim == 0
                else f"{name} holds NaN at {int(np.isnan(arr).sum())} of {arr.size} points"
            )
        arrays.append(arr)
    try:
        arrays = np.broadcast_arrays(*arrays)
    except ValueError:
        raise ValueError(
            f"the inputs {', '.join(names)} have shapes "
            f"{', '.join(str(a.shape) for a in arrays)}, which do not broadcast together"
        ) from None
    return names, tuple(arrays)


def _point(names: Sequence[str], arrays: Sequence[np.ndarray], flat_index: int) -> str:
    return ", ".join(f"{n} = {a.reshape(-1)[flat_index]:.6g}" for n, a in zip(names, arrays))


def law_evaluate(
    fn: Callable, inputs: Mapping[str, Any], rows: Optional[slice] = None, what: Optional[str] = None
) -> Tuple[np.ndarray, ...]:
    """Call the native pointwise ``fn`` on the checked, broadcast inputs;
    one array per output row, the rows in ``rows`` (default all) checked to
    be finite."""
    names, arrays = law_inputs(inputs)
    shape = arrays[0].shape if arrays else ()
    flat = [np.ascontiguousarray(a).reshape(-1) for a in arrays]
    label = what or getattr(fn, "__name__", "the law")
    try:
        out = np.asarray(fn(*flat))
    except ValueError as err:
        # A refusal in terms of the law's own quantities (mu* = tau/p, an
        # intermediate that overflowed): said in terms of the inputs too.
        text = str(err)
        if not any(re.search(rf"(?<![A-Za-z0-9_]){re.escape(n)}(?![A-Za-z0-9_])", text) for n in names):
            raise ValueError(f"{label} cannot be evaluated at these {', '.join(names)}: {text}") from None
        raise
    outs = tuple(out[k].reshape(shape) for k in range(out.shape[0]))
    for k in range(out.shape[0])[rows if rows is not None else slice(None)]:
        row = out[k]
        bad = ~np.isfinite(row)
        if bad.any():
            i = int(np.argmax(bad))
            kind = "NaN" if np.isnan(row[i]) else "infinite"
            part = "" if k == 0 or what else f" (derivative {k})"
            raise ValueError(
                f"{label}{part} is {kind} at {_point(names, flat, i)}: the inputs are outside the "
                "range where it is finite in double precision"
            )
    return outs


def _scalar_or_array(x: np.ndarray):
    return float(x) if x.ndim == 0 else x


def law_value(fn: Callable, what: Optional[str] = None, **inputs: Any):
    """The value (first output) of the native ``fn`` on checked inputs: a
    float for scalar inputs, an array otherwise; never NaN or inf."""
    return _scalar_or_array(law_evaluate(fn, inputs, slice(0, 1), what)[0])


def law_derivatives(fn: Callable, what: Optional[str] = None, **inputs: Any) -> tuple:
    """The derivative outputs of ``fn`` (all rows but the first) on checked
    inputs; never NaN or inf."""
    outs = law_evaluate(fn, inputs, slice(1, None), what)
    return tuple(_scalar_or_array(x) for x in outs[1:])


# -- the catalogue ----------------------------------------------------------
def _positive(unit: str = "", why: str = "") -> Real:
    return Real(0.0, INF, unit=unit, why=why)


def _non_negative(unit: str = "") -> Real:
    return Real(0.0, INF, lo_open=False, unit=unit)


def _closed(lo: float, hi: float, unit: str = "", why: str = "") -> Real:
    return Real(lo, hi, lo_open=False, hi_open=False, unit=unit, why=why)


def _friction_law():
    from granular.rheology.friction import FrictionLaw

    return FrictionLaw


def _wall_law():
    from granular.rheology.wall_laws import WallLaw

    return WallLaw


def _regularization():
    from granular.rheology.regularization import Regularization

    return Regularization


def _temperature_function():
    from granular.rheology.temperature import TemperatureFunction

    return TemperatureFunction


def _ergun():
    from granular.rheology.gas import ErgunLaw

    return ErgunLaw


def _material():
    from granular.materials import Material

    return Material


#: A law's constants: finite, of magnitude 1e-30 to 1e30 (zero where a
#: constant may vanish), exponents up to 100: the products and powers a law
#: forms of them stay within double precision.
CONSTANT = _closed(1e-30, 1e30)
CONSTANT_OR_ZERO = _closed(0.0, 1e30)
EXPONENT = Real(0.0, 100.0, hi_open=False)
EXPONENT_OR_ZERO = _closed(0.0, 100.0)


def _constant(unit: str) -> Real:
    return _closed(1e-30, 1e30, unit)


POSITIVE = _positive()
NON_NEGATIVE = _non_negative()
FRICTION = CONSTANT
FRACTION = Real(0.0, 1.0, hi_open=False)
LENGTH = _positive("m")
ANGLE = Real(0.0, 90.0, unit="deg")
GRAVITY = _closed(1e-6, 1e5, "m/s^2", "from microgravity to a centrifuge")
GRADING = _closed(0.0, 10.0)
SOLID_FRACTION = FRACTION
CELLS = Integer(4, 1_000_000, why="a 1D grid")
GRID_CELLS = 4096  # the most cells of a 2D grid along one direction
VELOCITY = _closed(1e-9, 1e3, "m/s")
PRESSURE = _closed(1e-6, 1e12, "Pa")
TEMPERATURE = _closed(1e-12, 1e6, "m^2/s^2")
WALL_FRICTION = _closed(1e-3, 10.0, why="mu_w = tan of 0.06 to 84 deg")
SLIP_LENGTH_FACTOR = _closed(0.0, 1e4)
VISCOSITY_CAP = _closed(1e-6, 1e20, "Pa s")
REGULARIZATION = Instance(_regularization, "a granular.rheology.Regularization", optional=True)
WALL_LAW = Instance(_wall_law, "a granular.rheology.WallLaw")
FRICTION_LAW = Instance(_friction_law, "a granular.rheology.FrictionLaw")
MATERIAL = AnyOf((Text(), Instance(_material, "a granular.materials.Material")))
TEMPERATURE_FUNCTION = Instance(_temperature_function, "a granular.rheology.TemperatureFunction", optional=True)
INSULATED = Choice(("insulated",))

#: The constructor keywords of each law (and of the functions that build
#: laws), by class name.
LAWS: Dict[str, Dict[str, Spec]] = {
    "MuI": {"mu_s": FRICTION, "mu_2": FRICTION, "I_0": CONSTANT, "mu_inf": CONSTANT_OR_ZERO},
    "MuI.from_angles": {"static_deg": ANGLE, "limit_deg": ANGLE},
    "LinearMuI": {"mu_0": FRICTION, "b_mu": CONSTANT},
    "PartiallyRegularizedMuI": {
        "mu_s": FRICTION,
        "mu_2": FRICTION,
        "I_0": CONSTANT,
        "mu_inf": CONSTANT_OR_ZERO,
        "alpha": CONSTANT,
    },
    "well_posed_window": {
        "I_lo": CONSTANT,
        "I_hi": CONSTANT,
        "samples": Integer(2, 10_000_000, why="sample points of the criterion"),
    },
    "InertialRheology": {
        "law": FRICTION_LAW,
        "d": _constant("m"),
        "rho_p": _constant("kg/m^3"),
        "regularization": REGULARIZATION,
    },
    "LinearDilatancy": {"phi_max": FRACTION, "phi_min": Real(0.0, 1.0, lo_open=False), "slope": Maybe(CONSTANT)},
    "LinearDilatancy.from_porosity": {"eps_min": _closed(0.0, 1.0), "a": CONSTANT, "eps_max": _closed(0.0, 1.0)},
    "PhiClosure": {
        "law": FRICTION_LAW,
        "phi_max": FRACTION,
        "phi_min": Real(0.0, 1.0),
        "d": _constant("m"),
        "rho_p": _constant("kg/m^3"),
        "regularization": REGULARIZATION,
    },
    "Regularization": {
        "gd_min": _closed(0.0, 1e30, "1/s"),
        "eta_max": Real(1e-30, INF, lo_open=False, unit="Pa s", allow_inf=True),
        "cap_form": Choice(("hard", "smooth")),
    },
    "EyringTemperatureModel": {
        "rho": _constant("kg/m^3"),
        "d": _constant("m"),
        "eta_0": _constant("1/s"),
        "k_0": _constant("1/s"),
        "theta_star": _constant("m^2/s^2"),
        "mu": CONSTANT_OR_ZERO,
        "regularization": REGULARIZATION,
    },
    "PowerLawTemperatureFunction": {"prefactor": CONSTANT, "exponent": EXPONENT, "T_ref": _constant("m^2/s^2")},
    "PowerLawTemperatureFunction.dem_fitted": {"d": _constant("m"), "g": _constant("m/s^2"), "eta_0": CONSTANT},
    "BagnoldTemperatureFunction": {"T_ref": _constant("m^2/s^2"), "exponent": EXPONENT},
    "YieldStressModel": {
        "mu_y": FRICTION,
        "mu": FRICTION,
        "rho": _constant("kg/m^3"),
        "d": _constant("m"),
        "eta_0": CONSTANT,
        "k_0": CONSTANT,
        "f": TEMPERATURE_FUNCTION,
        "regularization": REGULARIZATION,
    },
    "ConstantWallFriction": {"mu_w": CONSTANT_OR_ZERO},
    "SaturatingWallFriction": {
        "mu_inf": CONSTANT,
        "c": CONSTANT,
        "zeta": EXPONENT,
        "c_2": Maybe(CONSTANT),
        "beta_t": Maybe(EXPONENT),
    },
    "TabulatedWallLaw": {"v": CONSTANT_OR_ZERO, "mu": CONSTANT_OR_ZERO, "theta": CONSTANT_OR_ZERO},  # per point
    "GeneralizedWallLaw": {
        "mu_pw": CONSTANT,
        "b1": EXPONENT_OR_ZERO,
        "c_I": CONSTANT_OR_ZERO,
        "b2": EXPONENT_OR_ZERO,
        "c_g": CONSTANT,
        "a": EXPONENT,
        "m": EXPONENT,
    },
    "ErgunLaw": {"eta_g": _constant("Pa s"), "rho_g": _closed(0.0, 1e30, "kg/m^3"), "d": _constant("m")},
    "fluidisation_gradient": {
        "rho_s": _constant("kg/m^3"),
        "rho_g": _closed(0.0, 1e30, "kg/m^3"),
        "eps": Real(0.0, 1.0, lo_open=False),
        "g": _constant("m/s^2"),
    },
    "wen_fan_peclet": {"reynolds": CONSTANT, "schmidt": CONSTANT},
    # The stochastic wall model (granular.dem), which wall laws are built from.
    # Counts up to a C int; the native run refuses a product beyond memory.
    "StochasticWall.run": {
        "duration": _closed(1e-6, 1e12),
        "grains": Integer(1, 2**31 - 1),
        "blocks": Integer(2, 2**31 - 1),
        "burn_in": Maybe(_closed(0.0, 1e12)),
        "progress": Flag(),
    },
}

#: The numeric fields of a Material (None: not printed in the sources).
MATERIAL_FIELDS: Dict[str, Spec] = {
    "d": Maybe(_closed(1e-7, 10.0, "m", "grains from 0.1 um to 10 m")),
    "rho_p": Maybe(_closed(1e-1, 1e5, "kg/m^3")),
    "mu_s": Maybe(FRICTION),
    "mu_2": Maybe(FRICTION),
    "I_0": Maybe(CONSTANT),
    "mu_0": Maybe(FRICTION),
    "b_mu": Maybe(CONSTANT),
    "phi_max": Maybe(FRACTION),
    "phi_min": Maybe(Real(0.0, 1.0, lo_open=False, hi_open=True)),
    "dilatancy_slope": Maybe(CONSTANT),
    "internal_friction_deg": Maybe(ANGLE),
    "repose_angle_deg": Maybe(ANGLE),
}
#: The granular-temperature constants of a Material (all five, or none).
MATERIAL_TEMPERATURE: Dict[str, Spec] = {
    k: LAWS["EyringTemperatureModel"][k] for k in ("rho", "eta_0", "k_0", "theta_star", "mu")
}
#: The yield-stress constants of a Material (mu_y and mu, optionally eta_0, k_0).
MATERIAL_YIELD_STRESS: Dict[str, Spec] = {k: LAWS["YieldStressModel"][k] for k in ("mu_y", "mu", "eta_0", "k_0")}
#: A wall friction angle of a Material [deg].
WALL_FRICTION_ANGLE = Real(0.0, 90.0, lo_open=False, unit="deg")

#: The constructor keywords of each scene (comm: an MPI communicator,
#: checked by mpi4py).
SCENES: Dict[str, Dict[str, Spec]] = {
    "VerticalChute": {
        "material": MATERIAL,
        "half_width": LENGTH,
        "geometry": Choice(("slot", "pipe")),
        "model": Choice(("mu_i", "phi_closure", "granular_temperature", "auto")),
        "wall": AnyOf((Choice(("coulomb", "no_slip", "navier", "perfect_slip")), WALL_LAW)),
        "wall_friction": Maybe(WALL_FRICTION),
        "slip_length_factor": SLIP_LENGTH_FACTOR,
        "solid_fraction": SOLID_FRACTION,
        "g": GRAVITY,
        "cells": CELLS,
        "grading": GRADING,
        "wall_temperature": Maybe(AnyOf((TEMPERATURE, INSULATED))),
        "regularization": REGULARIZATION,
        "temperature_root": Choice(("cold", "hot")),
    },
    "InclinedChute": {
        "material": MATERIAL,
        "depth": LENGTH,
        "angle": ANGLE,
        "z0": _non_negative("m"),
        "model": Choice(("mu_i", "phi_closure", "yield_stress")),
        "base": AnyOf((Choice(("no_slip", "navier", "coulomb", "perfect_slip")), WALL_LAW)),
        "slip_length_factor": SLIP_LENGTH_FACTOR,
        "solid_fraction": SOLID_FRACTION,
        "g": GRAVITY,
        "cells": Maybe(CELLS),
        "grading": GRADING,
        "base_energy": Choice(("insulated", "fixed")),
        "surface_energy": Choice(("insulated", "fixed")),
        "base_temperature": Real(0.0, 1e6, lo_open=False, hi_open=False, unit="m^2/s^2"),
        "surface_temperature": Real(0.0, 1e6, lo_open=False, hi_open=False, unit="m^2/s^2"),
        "regularization": REGULARIZATION,
        "temperature_floor": Real(0.0, 1e6, lo_open=False, hi_open=False, unit="m^2/s^2"),
        "temperature_function": TEMPERATURE_FUNCTION,
    },
    "ShearCellProfile": {
        "material": MATERIAL,
        "height": LENGTH,
        "gap": LENGTH,
        "velocity": VELOCITY,
        "pressure": PRESSURE,
        "sidewall": Instance(_wall_law, "a granular.rheology.WallLaw", optional=True),
        "lateral_ratio": Real(0.0, 10.0, hi_open=False),
        "solid_fraction": SOLID_FRACTION,
        "g": GRAVITY,
        "cells": CELLS,
        "model": Choice(("mu_i", "phi_closure", "granular_temperature", "auto")),
        "bottom_temperature": Maybe(TEMPERATURE),
        "top_temperature": AnyOf((TEMPERATURE, INSULATED)),
        "regularization": REGULARIZATION,
        "grading": GRADING,
    },
    "MovingBed": {
        "material": MATERIAL,
        "half_width": Maybe(LENGTH),
        "geometry": Choice(("slot", "pipe")),
        "wall": Maybe(AnyOf((WALL_FRICTION, WALL_LAW))),
        "gas": Instance(_ergun, "a granular.rheology.ErgunLaw", optional=True),
        "law": Choice(("linear", "jop")),
        "cells": Integer(8, 1_000_000, why="a 1D grid"),
        "grading": GRADING,
        "g": GRAVITY,
    },
    "Silo": {
        "material": MATERIAL,
        "radius": LENGTH,
        "cylinder_height": LENGTH,
        "hopper_half_angle_deg": ANGLE,
        "outlet_radius": LENGTH,
        "outlet_velocity": VELOCITY,
        "slip_length_factor": Real(0.0, 1e4, hi_open=False),
        "inflow_theta": TEMPERATURE,
        "viscosity_max": VISCOSITY_CAP,
        "cells": Counts(("radial", "vertical"), (Integer(4, GRID_CELLS), Integer(8, GRID_CELLS))),
        "grading": GRADING,
        "g": GRAVITY,
        "geometry": Choice(("axisymmetric", "planar")),
        "outlet": Choice(("imposed", "free")),
        "options_prefix": Text(empty=True),
    },
    "FlatBottomSilo": {
        "material": MATERIAL,
        "radius": Maybe(LENGTH),
        "height": Maybe(LENGTH),
        "orifice_radius": Maybe(LENGTH),
        "orifice_velocity": VELOCITY,
        "inflow_theta": TEMPERATURE,
        "viscosity_max": VISCOSITY_CAP,
        "ramp_viscosity_max": VISCOSITY_CAP,
        "cells": Counts(
            ("orifice", "outer radial", "vertical"),
            (Integer(2, GRID_CELLS), Integer(4, GRID_CELLS), Integer(8, GRID_CELLS)),
        ),
        "grading": GRADING,
        "grading_z": GRADING,
        "stagnant_fraction": Real(0.0, 1.0),
        "g": GRAVITY,
        "geometry": Choice(("axisymmetric", "planar")),
        "outlet": Choice(("imposed", "free")),
        "options_prefix": Text(empty=True),
    },
    "SiloDischarge": {
        "material": MATERIAL,
        "geometry": Choice(("planar", "axisymmetric")),
        "radius": Maybe(LENGTH),
        "height": Maybe(LENGTH),
        "orifice_radius": Maybe(LENGTH),
        "hopper_half_angle_deg": Maybe(Real(0.0, 90.0, lo_open=True, unit="deg")),
        "solid_fraction": SOLID_FRACTION,
        "wall_friction": Maybe(WALL_FRICTION),
        "viscosity_min": Maybe(VISCOSITY_CAP),
        "viscosity_max": Maybe(VISCOSITY_CAP),
        "shear_rate_min": Maybe(_closed(1e-12, 1e6, "1/s")),
        "pressure_smoothing": Maybe(_closed(1e-12, 1e9, "Pa")),
        "cells": Counts(
            ("orifice", "outer radial", "vertical"),
            (Integer(2, GRID_CELLS), Integer(2, GRID_CELLS), Integer(8, GRID_CELLS)),
        ),
        "grading": GRADING,
        "grading_z": GRADING,
        "g": GRAVITY,
        "options_prefix": Text(empty=True),
    },
    "VerticalChute2D": {
        "material": MATERIAL,
        "half_width": LENGTH,
        "height": Maybe(LENGTH),
        "slip_length_factor": Real(0.0, 1e4, hi_open=False),
        "wall_temperature": TEMPERATURE,
        "viscosity_max": VISCOSITY_CAP,
        "cells": Counts(("across", "along"), (Integer(4, GRID_CELLS), Integer(4, GRID_CELLS))),
        "grading": GRADING,
        "g": GRAVITY,
        "options_prefix": Text(empty=True),
    },
}

#: The keywords of each scene's solve (and of its other entry points).
SOLVE: Dict[str, Dict[str, Spec]] = {
    "VerticalChute": {
        "flow_rate": Maybe(_closed(1e-9, 1e9, "kg/(m s) (slot) or kg/s (pipe)")),
        "plug_velocity": Maybe(VELOCITY),
        "pressure": Maybe(PRESSURE),
    },
    "InclinedChute": {"initial": Maybe(TEMPERATURE)},
    "InclinedChute.transient": {
        "t_end": _closed(1e-12, 1e12, "s"),
        "outputs": Integer(2, 1_000_000),
        "relative_tolerance": Real(0.0, 1.0),
        "absolute_tolerance": POSITIVE,
        "stop_velocity": _closed(0.0, 1e3, "m/s"),
        "runaway_velocity": _closed(0.0, 1e6, "m/s"),
        "steady_rate": _closed(0.0, 1e6),
    },
    "ShearCellProfile": {},
    "MovingBed": {
        "froude": Maybe(_closed(1e-9, 1e6)),
        "solids_flow_rate": Maybe(_closed(1e-9, 1e9, "kg/(m s) (slot) or kg/s (pipe)")),
        "pressure_gradient": Maybe(_closed(0.0, 1e12, "Pa/m")),
        "gas_flow_rate": Maybe(_closed(1e-12, 1e9, "m^2/s (slot) or m^3/s (pipe)")),
    },
    "Silo": {"ramp": Maybe(Fractions()), "progress": Flag(), "levels": AnyOf((Integer(1, 64), Choice(("auto",))))},
    "Silo.discharge_onset": {
        "ramp_time": _closed(1e-9, 1e9, "s"),
        "duration": _closed(1e-9, 1e9, "s"),
        "steps": Integer(1, 1_000_000),
        "snapshots": Integer(2, 1_000_001),
        "progress": Flag(),
    },
    "FlatBottomSilo": {
        "ramp": Maybe(Fractions(increasing=True)),
        "progress": Flag(),
        "levels": AnyOf((Integer(1, 64), Choice(("auto",)))),
    },
    "SiloDischarge": {
        "first_step": Maybe(_closed(1e-12, 1e6, "s")),
        "max_steps": Integer(1, 1_000_000),
        "tolerance": _closed(1e-14, 1.0),
        "progress": Flag(),
    },
    "VerticalChute2D": {"pressure": PRESSURE, "ramp": Maybe(Fractions()), "progress": Flag()},
}


def material(value: Any, name: str = "material"):
    """A Material from a name of granular.materials or a Material;
    ParameterTypeError for anything else."""
    from granular import materials as _materials

    MATERIAL.check(name, value)
    return value if isinstance(value, _materials.Material) else _materials.get(value)


__all__ = [
    "Spec",
    "Real",
    "Integer",
    "Choice",
    "Flag",
    "Text",
    "AnyOf",
    "Maybe",
    "Counts",
    "Fractions",
    "Instance",
    "check",
    "arguments",
    "real",
    "grains",
    "warn_uncalibrated",
    "law_value",
    "law_derivatives",
    "law_evaluate",
    "law_inputs",
    "LAWS",
    "SCENES",
    "SOLVE",
    "MATERIAL_FIELDS",
    "MATERIAL_TEMPERATURE",
    "MATERIAL_YIELD_STRESS",
    "WALL_FRICTION_ANGLE",
    "MIN_GRAINS",
    "MAX_GRAINS",
    "CALIBRATED_I_MAX",
    "available_memory",
    "require_memory",
    "require_memory_1d",
    "require_memory_2d",
    "solve_memory_1d",
    "solve_memory_2d",
    "material",
    "show",
    "interval",
]
