"""Kinds of values in scene files and the checks that give the messages.

A *kind* checks one TOML value and returns it in the form the scenes take
(TOML integers become floats where a number is expected). A check that fails
raises :class:`Invalid` with a message naming where the value sits
(``[parameters] half_width``) and what was expected; the readers add the
file's name and raise :class:`SceneFileError`.

The checks never recurse into a value deeper than the schema goes, and
values are quoted through :mod:`reprlib`, so a huge or deeply nested value
in a malformed file gives a short message, not a long one or a
RecursionError.
"""

from __future__ import annotations

import difflib
import math
import reprlib
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Tuple


class SceneFileError(ValueError):
    """A scene or sweep file that cannot be read, is not valid TOML, does not
    follow the schema, or holds values the scene rejects. The message names
    the file, the section and the key."""


class Invalid(Exception):
    """A check failed; the message lacks only the file's name."""


_quote = reprlib.Repr()
_quote.maxstring, _quote.maxother, _quote.maxlist, _quote.maxdict, _quote.maxlevel = 60, 60, 6, 4, 2


def show(value: Any) -> str:
    """A short quotation of a value, with its type: ``str 'abc'``."""
    return f"{type(value).__name__} {_quote.repr(value)}"


def key_name(key: Any) -> str:
    return _quote.repr(key)


def section_name(section: str) -> str:
    return f"[{section}]" if section else "the top level"


def in_section(section: str) -> str:
    return f"in [{section}]" if section else "at the top level"


def missing_key(key: str, section: str, expected: str) -> "Invalid":
    return Invalid(f"missing key {key!r} {in_section(section)} ({expected})")


def where(section: str, key: str) -> str:
    return f"[{section}] {key}" if section else key


def subsection(section: str, key: str) -> str:
    """The dotted name of a nested table, as in a TOML header."""
    return f"{section}.{key}" if section else key


class Kind:
    """Base of the kinds. ``check(value, section, key)`` returns the checked
    value; ``section`` is the dotted name of the table holding it ("" at the
    top level), ``key`` its key there."""

    expected: str = "a value"

    def takes(self, value: Any) -> bool:
        """Whether the value has the Python type this kind reads (AnyOf)."""
        raise NotImplementedError

    def check(self, value: Any, section: str, key: str) -> Any:
        raise NotImplementedError

    def _wrong_type(self, value: Any, section: str, key: str) -> Invalid:
        return Invalid(f"{where(section, key)}: expected {self.expected}, got {show(value)}")


def _interval(lo: float, hi: float, lo_open: bool, hi_open: bool) -> str:
    def end(x: float) -> str:
        return "inf" if x == math.inf else "-inf" if x == -math.inf else f"{x:g}"

    return f"{'(' if lo_open else '['}{end(lo)}, {end(hi)}{')' if hi_open else ']'}"


@dataclass(frozen=True)
class Number(Kind):
    """A finite real number (TOML float or integer, not a boolean) in a
    range; ``allow_inf`` also accepts +inf (e.g. a disabled cap)."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = True
    hi_open: bool = True
    unit: str = ""
    allow_inf: bool = False

    @property
    def expected(self) -> str:
        text = "a number"
        if self.lo > -math.inf or self.hi < math.inf or self.allow_inf:
            text += " in " + _interval(self.lo, self.hi, self.lo_open, self.hi_open and not self.allow_inf)
        return text + (f" {self.unit}" if self.unit else "")

    def takes(self, value: Any) -> bool:
        return isinstance(value, (int, float)) and not isinstance(value, bool)

    def check(self, value: Any, section: str, key: str) -> float:
        if not self.takes(value):
            raise self._wrong_type(value, section, key)
        try:
            x = float(value)
        except OverflowError:  # a TOML integer beyond the float range
            x = math.copysign(math.inf, value)
        if x == math.inf and self.allow_inf:
            return x
        inside = (
            math.isfinite(x)
            and (x > self.lo if self.lo_open else x >= self.lo)
            and (x < self.hi if self.hi_open else x <= self.hi)
        )
        if not inside:
            raise Invalid(f"{where(section, key)} = {_quote.repr(value)} is outside its valid range: {self.expected}")
        return x


@dataclass(frozen=True)
class Integer(Kind):
    """A TOML integer in [lo, hi] (a float such as 400.0 is refused: the
    scenes take counts)."""

    lo: int = -(2**63)
    hi: int = 2**63 - 1

    @property
    def expected(self) -> str:
        return f"an integer in [{self.lo}, {self.hi}]"

    def takes(self, value: Any) -> bool:
        return isinstance(value, int) and not isinstance(value, bool)

    def check(self, value: Any, section: str, key: str) -> int:
        if not self.takes(value):
            raise self._wrong_type(value, section, key)
        if not self.lo <= value <= self.hi:
            raise Invalid(f"{where(section, key)} = {_quote.repr(value)} is outside its valid range: {self.expected}")
        return int(value)


@dataclass(frozen=True)
class Boolean(Kind):
    expected = "a boolean (true or false)"

    def takes(self, value: Any) -> bool:
        return isinstance(value, bool)

    def check(self, value: Any, section: str, key: str) -> bool:
        if not self.takes(value):
            raise self._wrong_type(value, section, key)
        return value


@dataclass(frozen=True)
class Text(Kind):
    """A non-empty string without NUL characters (a file name)."""

    expected: str = "a non-empty string"

    def takes(self, value: Any) -> bool:
        return isinstance(value, str)

    def check(self, value: Any, section: str, key: str) -> str:
        if not self.takes(value) or not value or "\0" in value:
            raise self._wrong_type(value, section, key)
        return value


@dataclass(frozen=True)
class Choice(Kind):
    """One of a fixed set of strings."""

    choices: Tuple[str, ...] = ()

    @property
    def expected(self) -> str:
        return "one of " + ", ".join(repr(c) for c in self.choices)

    def takes(self, value: Any) -> bool:
        return isinstance(value, str)

    def check(self, value: Any, section: str, key: str) -> str:
        if not self.takes(value):
            raise Invalid(f"{where(section, key)}: expected a string, {self.expected}; got {show(value)}")
        if value not in self.choices:
            raise Invalid(
                f"{where(section, key)} = {_quote.repr(value)} is not {self.expected}{_hint(value, self.choices)}"
            )
        return value


@dataclass(frozen=True)
class NumberList(Kind):
    """A TOML array of numbers of one kind, at least ``min_len`` long."""

    item: Number = Number()
    min_len: int = 1

    @property
    def expected(self) -> str:
        return f"an array of at least {self.min_len} numbers, each {self.item.expected}"

    def takes(self, value: Any) -> bool:
        return isinstance(value, list)

    def check(self, value: Any, section: str, key: str) -> List[float]:
        if not self.takes(value) or len(value) < self.min_len:
            raise self._wrong_type(value, section, key)
        return [self.item.check(v, section, f"{key}[{i}]") for i, v in enumerate(value)]


@dataclass(frozen=True)
class Field:
    """A key of a table: its kind, whether it must be given, and how its
    checked value becomes the argument the scene takes (e.g. a material name
    becomes a Material); None passes it unchanged."""

    kind: Kind
    required: bool = False
    build: Optional[Callable[[Any], Any]] = None


@dataclass(frozen=True)
class Table(Kind):
    """A TOML table with known keys; unknown keys are errors."""

    fields: Mapping[str, Field] = field(default_factory=dict)
    what: str = "a table"

    @property
    def expected(self) -> str:
        return f"{self.what} with keys {', '.join(self.fields)}"

    def takes(self, value: Any) -> bool:
        return isinstance(value, dict)

    def check(self, value: Any, section: str, key: str) -> Dict[str, Any]:
        return check_table(value, subsection(section, key), self.fields)


@dataclass(frozen=True)
class Names(Kind):
    """A TOML table of free names (e.g. wall surfaces), each to a value of
    one kind."""

    value: Kind = Number()
    what: str = "a table of names"

    @property
    def expected(self) -> str:
        return f"{self.what}, each {self.value.expected}"

    def takes(self, value: Any) -> bool:
        return isinstance(value, dict)

    def check(self, value: Any, section: str, key: str) -> Dict[str, Any]:
        if not self.takes(value):
            raise self._wrong_type(value, section, key)
        inner = subsection(section, key)
        return {k: self.value.check(v, inner, key_name(k)) for k, v in value.items()}


@dataclass(frozen=True)
class Tagged(Kind):
    """A table whose ``tag`` key picks one of several sets of keys (e.g. the
    class of a wall law, then its constants)."""

    tag: str = "kind"
    variants: Mapping[str, Mapping[str, Field]] = field(default_factory=dict)
    what: str = "a table"

    @property
    def expected(self) -> str:
        return f"{self.what} with {self.tag} = " + " or ".join(repr(v) for v in self.variants)

    def takes(self, value: Any) -> bool:
        return isinstance(value, dict)

    def check(self, value: Any, section: str, key: str) -> Dict[str, Any]:
        if not self.takes(value):
            raise self._wrong_type(value, section, key)
        inner, names = subsection(section, key), Choice(tuple(self.variants))
        if self.tag not in value:
            raise missing_key(self.tag, inner, names.expected)
        name = names.check(value[self.tag], inner, self.tag)
        fields = {self.tag: Field(Choice((name,))), **self.variants[name]}
        return check_table(value, inner, fields, note=f" ({self.tag} = {name!r})")


@dataclass(frozen=True)
class AnyOf(Kind):
    """One of several kinds, told apart by the Python type of the value (a
    string or a table, say), so that the message is the matching kind's."""

    kinds: Tuple[Kind, ...] = ()

    @property
    def expected(self) -> str:
        return " or ".join(k.expected for k in self.kinds)

    def takes(self, value: Any) -> bool:
        return any(k.takes(value) for k in self.kinds)

    def check(self, value: Any, section: str, key: str) -> Any:
        for kind in self.kinds:
            if kind.takes(value):
                return kind.check(value, section, key)
        raise self._wrong_type(value, section, key)


def _hint(key: Any, allowed: Iterable[str]) -> str:
    if not isinstance(key, str) or len(key) > 100:
        return ""
    close = difflib.get_close_matches(key, list(allowed), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def unknown_key(key: Any, section: str, allowed: Iterable[str], note: str = "") -> Invalid:
    allowed = list(allowed)
    return Invalid(
        f"unknown key {key_name(key)} {in_section(section)}{note}{_hint(key, allowed)}; "
        f"allowed keys: {', '.join(allowed) if allowed else '(none)'}"
    )


def check_table(value: Any, section: str, fields: Mapping[str, Field], note: str = "") -> Dict[str, Any]:
    """Check a table against its fields: a table, no unknown keys, the
    required keys present, each value of its kind. ``section`` is the
    table's dotted name ("parameters", "parameters.sidewall")."""
    if not isinstance(value, dict):
        raise Invalid(f"{section_name(section)} must be a table, got {show(value)}")
    for key in value:
        if key not in fields:
            raise unknown_key(key, section, fields, note)
    for key, f in fields.items():
        if f.required and key not in value:
            raise missing_key(key, section, f.kind.expected)
    return {key: fields[key].kind.check(v, section, key) for key, v in value.items()}


__all__ = [
    "SceneFileError",
    "Invalid",
    "Kind",
    "Number",
    "Integer",
    "Boolean",
    "Text",
    "Choice",
    "NumberList",
    "Field",
    "Table",
    "Names",
    "Tagged",
    "AnyOf",
    "check_table",
    "unknown_key",
    "show",
    "where",
    "subsection",
    "section_name",
    "in_section",
    "missing_key",
]
