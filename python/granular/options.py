"""PETSc options from Python.

Every PETSc object that granular creates has an options prefix (for example
``silo_`` for the silo's nonlinear solver), so that options can be set per
solver::

    granular.set_options({"snes_rtol": 1e-10, "ksp_type": "gmres"}, prefix="silo_")

Options on the command line (``python study.py -silo_snes_monitor``) and in
the ``PETSC_OPTIONS`` environment variable are read as PETSc always does.
"""

from __future__ import annotations

from typing import Any, Mapping

from granular import _cpp


def _full_name(name: str, prefix: str) -> str:
    if not isinstance(name, str) or not name.strip("-"):
        raise ValueError(f"option name must be a non-empty string, got {name!r}")
    if prefix and not isinstance(prefix, str):
        raise ValueError(f"prefix must be a string, got {prefix!r}")
    if prefix.startswith("-"):
        raise ValueError(f"prefix {prefix!r} must not start with '-'")
    return "-" + prefix + name.lstrip("-")


def _to_text(value: Any) -> str:
    if value is None or value is True:
        return ""  # a bare flag
    if value is False:
        return "false"
    return str(value)


def set_options(options: Mapping[str, Any], prefix: str = "") -> None:
    """Set PETSc options from a dict, each name scoped by ``prefix``.

    ``True`` or ``None`` sets a bare flag (``-snes_monitor``); other values are
    converted with ``str``.
    """
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a mapping of name to value, got {type(options).__name__}")
    for name, value in options.items():
        _cpp.core.set_option(_full_name(name, prefix), _to_text(value))


def get_option(name: str, prefix: str = "", type: type = str) -> Any:
    """The value of a PETSc option, or None if unset.

    ``type`` is ``str`` (the text; '' for a bare flag), ``int`` or ``float``;
    a value that does not parse as the type raises
    :class:`granular.PETScError` with PETSc's message.
    """
    full = _full_name(name, prefix)
    from granular import _runtime

    _runtime.claim_options("", full)  # asked for by name: the command line's, if given there
    if type is str:
        return _cpp.core.get_option(full)
    if type is int:
        return _cpp.core.get_int_option(full)
    if type is float:
        return _cpp.core.get_real_option(full)
    raise ValueError(f"type = {type!r} is not one of str, int, float")


def clear_options(names, prefix: str = "") -> None:
    """Remove options (an iterable of names, each scoped by ``prefix``)."""
    if isinstance(names, str):
        names = [names]
    for name in names:
        _cpp.core.clear_option(_full_name(name, prefix))


__all__ = ["set_options", "get_option", "clear_options"]
