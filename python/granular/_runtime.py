"""Process-wide set-up: MPI through mpi4py, then PETSc on top of it.

mpi4py initialises MPI when imported; PETSc is then initialised once on
``MPI.COMM_WORLD`` (handed over as a Fortran handle) with the PETSc options
of the command line, so that they take effect, and finalised at exit, before
mpi4py finalises MPI (atexit runs in reverse order of registration).

Which command-line arguments PETSc gets (:func:`split_arguments`): if the
command line holds a ``--``, everything after the first one and nothing
before it, at start-up (``python study.py --out results -- -snes_monitor
-log_view``); otherwise the PETSc-style options, a single ``-`` then a letter
(``-silo_snes_monitor``, not a number such as ``-1``), each with the argument
after it when that one is not an option itself (its value: ``-silo_ksp_type
gmres``, ``-silo_snes_rtol -1e-8``), but only those the program recognises:
an option reaches PETSc when a solver whose options prefix begins its name
is made (:func:`claim_options`: ``-silo_snes_monitor`` with the Silo's
``silo_`` solver), or when the program asks for it by name
(``granular.get_option``). Others (``-log_view :file``, a script's own
``-o out``) never do without the ``--``. Arguments of the program's own
(``--out results``, ``input.toml``) never reach PETSc unless they follow a
``--``. An option name with white space or a NUL in it, or arguments after
``--`` that do not begin with an option name, raise ValueError.
``GRANULAR_PETSC_ARGV`` set to 0, false, no or off (any case) keeps the whole
command line away from PETSc (1, true, yes, on or unset: the rule above; any
other value is a ValueError naming the variable); ``PETSC_OPTIONS`` works
in every case.

On more than one rank, an uncaught exception aborts the whole job
(``MPI_Abort``, as ``python -m mpi4py`` does) once its traceback is printed:
otherwise the other ranks would wait forever in their next collective call.
So does an exit with a non-zero status (``sys.exit(1)``, argparse's errors)
that ends the program on one rank, before PETSc and MPI are finalised (a
rank left in a collective call would never return); an exit with status 0
(or None) stays an ordinary exit. Exits through ``sys.exit`` are seen (the
function is wrapped, on more than one rank only); a ``raise SystemExit(n)``
of the program's own is not.
"""

from __future__ import annotations

import atexit
import dis
import os
import sys
import threading
from typing import Any, Iterable, List, Optional, Sequence, Tuple

from mpi4py import MPI

from granular import _cpp

#: Spellings of GRANULAR_PETSC_ARGV (compared without case and surrounding blanks).
FALSE_WORDS = ("0", "false", "no", "off")
TRUE_WORDS = ("1", "true", "yes", "on")
#: Where the program's arguments end and PETSc's begin.
MARKER = "--"


def argv_to_petsc(environ: Optional[Any] = None) -> bool:
    """Whether PETSc gets the command line's PETSc options: the value of
    GRANULAR_PETSC_ARGV (unset or empty: True); ValueError for a value that
    is neither true nor false."""
    raw = (os.environ if environ is None else environ).get("GRANULAR_PETSC_ARGV")
    if raw is None or not raw.strip():
        return True
    word = raw.strip().lower()
    if word in FALSE_WORDS:
        return False
    if word in TRUE_WORDS:
        return True
    raise ValueError(
        f"GRANULAR_PETSC_ARGV = {raw!r} is not a truth value: set it to one of "
        f"{', '.join(FALSE_WORDS)} (keep the command line away from PETSc) or "
        f"{', '.join(TRUE_WORDS)} (the default)"
    )


def _number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _names_option(token: str, dashes: int) -> bool:
    """``token`` is an option name: one dash (or, with dashes=2, two) then a
    letter, and not a number (``-inf``, ``-1e3``), as PETSc tells names from values."""
    body = token[2:] if dashes == 2 and token.startswith("--") else token[1:]
    return token.startswith("-") and body[:1].isascii() and body[:1].isalpha() and not _number(token)


def _check_name(token: str, where: str) -> None:
    bad = "a NUL character" if "\0" in token else "white space" if any(c.isspace() for c in token) else None
    if bad is not None:
        raise ValueError(
            f"PETSc option name {token!r} ({where}) contains {bad}: an option name is a '-' "
            "then letters, digits and '_' (its value goes in the next argument)"
        )


def split_arguments(args: Sequence[str], keep: Iterable[str] = ()) -> Tuple[List[str], List[str]]:
    """(PETSc's arguments, the program's) of the command-line arguments
    ``args`` (sys.argv[1:]), by the rule of the module's docstring.
    Arguments in ``keep`` (a program's own single-dash flags, such as
    ``-h``) stay the program's."""
    args, keep = [str(a) for a in args], set(keep)
    for token in args:
        if "\0" in token:
            raise ValueError(f"the command-line argument {token!r} contains a NUL character")
    if MARKER in args:
        at = args.index(MARKER)
        own, petsc = args[:at], args[at + 1 :]
        if petsc and not (petsc[0].startswith("-") and not _number(petsc[0])):
            raise ValueError(
                f"the arguments after '{MARKER}' go to PETSc and must begin with an option "
                f"name ('-snes_monitor', '-ksp_type gmres'), got {petsc[0]!r}"
            )
        for token in petsc:
            if token.startswith("-") and not _number(token):
                if not _names_option(token, dashes=2):
                    raise ValueError(f"{token!r} (after '{MARKER}') is not a PETSc option name: a '-' then a letter")
                _check_name(token, f"after '{MARKER}'")
        return petsc, own
    petsc, own, i = [], [], 0
    while i < len(args):
        token = args[i]
        if token not in keep and _names_option(token, dashes=1):
            _check_name(token, "on the command line")
            petsc.append(token)
            following = args[i + 1] if i + 1 < len(args) else None
            if following is not None and not (
                following.startswith("--") or following in keep or _names_option(following, dashes=1)
            ):
                petsc.append(following)  # its value
                i += 1
        else:
            own.append(token)
        i += 1
    return petsc, own


def option_pairs(petsc: Sequence[str]) -> List[Tuple[str, str]]:
    """(name, value) of PETSc arguments as :func:`split_arguments` gives
    them ('' for a bare flag), to set once PETSc runs."""
    out: List[Tuple[str, str]] = []
    for token in petsc:
        if token.startswith("-") and not _number(token):
            out.append(("-" + token.lstrip("-"), ""))
        elif out and out[-1][1] == "":
            out[-1] = (out[-1][0], token)
    return out


#: The command line's PETSc-style options without a ``--``: (name, value)
#: pairs waiting for a solver (or a request) that recognises them.
_PENDING: List[Tuple[str, str]] = []


def _petsc_args() -> list[str]:
    """argv of PetscInitialize: the program's name, then the arguments after
    a ``--``; the PETSc-style options of a command line without one wait
    in _PENDING for :func:`claim_options`."""
    if not argv_to_petsc():
        return ["granular"]
    argv = list(getattr(sys, "argv", []) or [])
    petsc, _ = split_arguments(argv[1:])
    if MARKER in argv[1:]:
        return [sys.executable or "python"] + petsc
    _PENDING[:] = option_pairs(petsc)
    return [sys.executable or "python"]


def claim_options(prefix: str, name: Optional[str] = None) -> None:
    """Hands PETSc the command line's waiting options (see the module's
    docstring) that the program recognises: with ``name``, the one option
    ``-<prefix><name>``; without, every option beginning ``-<prefix>`` (a
    solver of that options prefix is being made; an empty prefix claims
    none). Each is set once, in PETSc's options database."""
    if not _PENDING:
        return
    exact = None if name is None else "-" + prefix + name.lstrip("-")
    if exact is None and not prefix:
        return
    left = []
    for option, value in _PENDING:
        if option == exact or (exact is None and option.startswith("-" + prefix)):
            _cpp.core.set_option(option, value)
        else:
            left.append((option, value))
    _PENDING[:] = left


def pending_options() -> List[str]:
    """The command line's PETSc-style options no solver has claimed yet."""
    return [name for name, _ in _PENDING]


def _abort_on_uncaught_exception(exc_type, exc, tb, _previous=None) -> None:
    """sys.excepthook on more than one rank: print the traceback (through the
    hook that was in place), then abort every rank of the job."""
    world = MPI.COMM_WORLD
    try:
        (_previous or sys.__excepthook__)(exc_type, exc, tb)
        print(
            f"granular: uncaught {exc_type.__name__} on rank {world.Get_rank()} of {world.Get_size()}: "
            "aborting the MPI job (MPI_Abort)",
            file=sys.stderr,
            flush=True,
        )
    finally:
        world.Abort(130 if issubclass(exc_type, KeyboardInterrupt) else 1)


def install_excepthook() -> bool:
    """On more than one rank of COMM_WORLD, make an uncaught exception abort
    the job (see the module's docstring); on one rank, and in interactive
    sessions (where an exception at the prompt is not fatal), leave
    sys.excepthook as it is. Returns whether the hook is installed; doing it
    again does nothing."""
    if MPI.COMM_WORLD.Get_size() == 1 or hasattr(sys, "ps1") or sys.flags.interactive:
        return False
    current = sys.excepthook
    if getattr(current, "_granular_abort", False):
        return True

    def hook(exc_type, exc, tb):
        _abort_on_uncaught_exception(exc_type, exc, tb, current)

    hook._granular_abort = True  # type: ignore[attr-defined]
    sys.excepthook = hook
    return True


class _ExitWatch:
    """Sees whether the program ends, on this rank, by a ``sys.exit`` with
    a non-zero status (see the module's docstring), to abort the job then.

    ``sys.exit`` is wrapped to keep the last SystemExit it raised (main
    thread). At exit, that one ended the program if the outermost frame of
    the main thread (the script's, found when granular was imported) did not
    return normally and the SystemExit was either never caught or caught
    (by a ``with`` or ``finally``) in a frame that did not return normally
    either: a SystemExit caught and handled (pytest.raises, an argparse
    caller) leaves it returning, and the program goes on."""

    def __init__(self) -> None:
        self.last: Optional[BaseException] = None
        self.bottom = None
        self.real_exit = None

    def install(self) -> bool:
        if threading.current_thread() is not threading.main_thread():
            return False
        frame = sys._getframe()
        while frame.f_back is not None:
            frame = frame.f_back
        self.bottom, self.real_exit = frame, sys.exit
        watch = self

        def exit(*status: Any) -> None:  # noqa: A001 (sys.exit's own name)
            error = SystemExit(*status)
            if threading.current_thread() is threading.main_thread():
                watch.last = error
            raise error

        exit.__doc__ = getattr(sys.exit, "__doc__", None)
        exit._granular_exit = True  # type: ignore[attr-defined]
        sys.exit = exit
        return True

    @staticmethod
    def _returned(frame: Any) -> bool:
        """Whether a frame that ran ended by returning (not by an exception)."""
        code, at = frame.f_code.co_code, frame.f_lasti
        return 0 <= at < len(code) and dis.opname[code[at]] in ("RETURN_VALUE", "RETURN_CONST")

    def status(self) -> int:
        """The exit status of the ``sys.exit`` that ends the program, or 0."""
        error = self.last
        if error is None or self.bottom is None or self._returned(self.bottom):
            return 0
        tb = error.__traceback__
        if tb is not None and self._returned(tb.tb_frame):
            return 0  # caught and handled; the program ended otherwise
        code = error.code
        if code is None:
            return 0
        if not isinstance(code, int):
            return 1  # Python prints the message and exits with 1
        return code % 256  # the status the system reports

    def at_exit(self) -> None:
        """atexit (before PETSc and MPI are finalised): abort the job if
        the program ends on this rank with a non-zero status."""
        code = self.status()
        if code == 0:
            return
        world = MPI.COMM_WORLD
        try:
            for stream in (sys.stdout, sys.stderr):
                try:
                    stream.flush()
                except Exception:  # a closed or absent stream
                    pass
            print(
                f"granular: exit status {code} (sys.exit) on rank {world.Get_rank()} of {world.Get_size()}: "
                "aborting the MPI job (MPI_Abort), whose other ranks would wait for this one forever",
                file=sys.stderr,
                flush=True,
            )
        finally:
            world.Abort(code)


_EXIT_WATCH = _ExitWatch()


def watch_exit() -> bool:
    """On more than one rank of COMM_WORLD (not in interactive sessions),
    make a non-zero ``sys.exit`` that ends the program abort the job (see
    the module's docstring). Registered with atexit after PETSc's
    finalisation, so that it runs before it. Returns whether it is
    installed; doing it again does nothing."""
    if getattr(sys.exit, "_granular_exit", False):
        return True
    if MPI.COMM_WORLD.Get_size() == 1 or hasattr(sys, "ps1") or sys.flags.interactive:
        return False
    if not _EXIT_WATCH.install():
        return False
    atexit.register(_EXIT_WATCH.at_exit)
    return True


def initialize() -> None:
    install_excepthook()
    if _cpp.core.is_initialized():
        return
    _cpp.core.initialize(MPI.COMM_WORLD.py2f(), _petsc_args())
    atexit.register(_cpp.core.finalize)
    watch_exit()  # after finalize: atexit runs it first


def comm_world() -> MPI.Comm:
    return MPI.COMM_WORLD
