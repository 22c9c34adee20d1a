"""Command line: ``granular <command> ...`` (also ``python -m granular``).

Commands: ``info``, ``materials``, ``laws``, ``run FILE`` (a TOML scene
file), ``sweep FILE`` (a TOML sweep file; runs under mpirun), ``bench``.
Bad input (a scene file that does not follow its schema, values a scene
rejects) prints ``granular <command>: <message>`` and exits with status 2;
a solver or library failure (granular.GranularError) or a file that cannot
be written exits with status 1. The arguments are parsed strictly: an
unknown ``--flag`` (a misspelt ``--ouput``) is an error (status 2), never
handed on. PETSc takes its options with a single dash (``granular run
scene.toml -snes_monitor -silo_ksp_type gmres``: a name, then its value if
one follows) or everything after ``--`` (``granular run scene.toml --
-snes_monitor``); see granular._runtime. ``granular --version`` prints the
version.

The output paths of a scene or sweep file (``[output] file`` and ``plot``,
``[sweep] output``) must lie inside the working directory (symbolic links
and ``..`` resolved) unless ``--allow-outside`` is given; paths given on the
command line (``--output``, ``--plot``) may lie anywhere. No output may be
the scene file itself or a symbolic link (see granular.io.scene_file.check_output).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, Callable, Dict, List, Optional, Tuple


def _parser() -> argparse.ArgumentParser:
    import granular

    parser = argparse.ArgumentParser(
        prog="granular",
        description="Dense granular flow simulation",
        epilog="PETSc options: single-dash (-snes_monitor) or after '--'",
    )
    parser.add_argument("--version", action="version", version=f"granular {granular.__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="versions and configuration of the native stack")
    laws = sub.add_parser("laws", help="evaluate and plot the constitutive laws of a material")
    laws.add_argument("--material", default="glass_beads", help="one of: %(choices)s")
    laws.add_argument("--out", default="results", help="output folder (default: %(default)s)")
    sub.add_parser("materials", help="list the named materials")
    run = sub.add_parser("run", help="solve the scene of a TOML scene file and save its Result")
    run.add_argument("file", help="scene file (examples/scenes/*.toml)")
    run.add_argument("--output", help="HDF5 file of the Result (default: [output] file)")
    run.add_argument("--plot", help="PNG figure of the profiles (default: [output] plot)")
    run.add_argument("--check", action="store_true", help="check the file only; solve nothing")
    run.add_argument(
        "--allow-outside", action="store_true", help="let the file's [output] paths lie outside the working directory"
    )
    sweep = sub.add_parser("sweep", help="run the parameter sweep of a TOML sweep file (mpirun spreads it)")
    sweep.add_argument("file", help="sweep file (examples/scenes/sweep_*.toml)")
    sweep.add_argument("--output", help="HDF5 file of the sweep (default: [sweep] output)")
    sweep.add_argument("--check", action="store_true", help="check the file only; run nothing")
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    sweep.add_argument(
        "--allow-outside", action="store_true", help="let the file's [sweep] output lie outside the working directory"
    )
    sweep.add_argument(
        "--fresh", action="store_true", help="start the sweep file anew (its cases are deleted) instead of resuming it"
    )
    bench = sub.add_parser("bench", help="work-precision benchmark of the solvers")
    bench.add_argument("--out", default="results/bench", help="output folder (default: %(default)s)")
    bench.add_argument("--quick", action="store_true", help="a small, fast version")
    return parser


def _rank() -> int:
    from mpi4py import MPI

    return MPI.COMM_WORLD.Get_rank()


def _say(*lines: str) -> None:
    """Print on rank 0 alone: under mpirun every rank runs the command."""
    if _rank() == 0:
        for line in lines:
            print(line)


def _format(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def _info(args: argparse.Namespace) -> int:
    import granular

    print(json.dumps(granular.info(), indent=2))
    return 0


def _materials(args: argparse.Namespace) -> int:
    import granular

    for name in granular.materials.names():
        print(f"{name:24s} {granular.materials.get(name).description}")
    return 0


def _laws(args: argparse.Namespace) -> int:
    from granular.laws_report import run

    run(args.material, args.out)
    return 0


def _run(args: argparse.Namespace) -> int:
    import dataclasses

    from granular import io
    from granular.io.scene_file import check_output

    spec = io.read_scene(args.file)
    for key, given, in_file in (("output", args.output, spec.output), ("plot", args.plot, spec.plot)):
        if given is not None:  # the user's own choice: anywhere
            check_output(given, spec.source, f"--{key}", allow_outside=True)
        elif in_file is not None:
            check_output(
                in_file, spec.source, f"[output] {'file' if key == 'output' else key}", allow_outside=args.allow_outside
            )
    changes = {k: v for k, v in (("output", args.output), ("plot", args.plot)) if v is not None}
    spec = dataclasses.replace(spec, **changes)
    if args.check:
        _say(f"{args.file}: a valid {spec.scene} scene file")
        return 0
    result = io.run(spec)
    written = io.write_outputs(spec, result)
    g = result.diagnostics
    _say(
        f"{spec.scene} from {args.file}",
        *(f"  {name:24s} {_format(g[name])}" for name in spec.schema.summary if name in g),
        *(f"wrote {path}" for path in written),
    )
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from granular import io
    from granular.io.scene_file import check_output

    spec = io.read_sweep(args.file)
    out = args.output or spec.output
    check_output(
        out,
        spec.source,
        "--output" if args.output else "[sweep] output",
        allow_outside=bool(args.output) or args.allow_outside,
    )
    if args.check:
        n = len(io.make_sweep(spec, out, progress=False).cases)
        _say(f"{args.file}: a valid sweep of {spec.scene}, {n} cases")
        return 0
    sweep, table = io.run_sweep(spec, out, progress=not args.no_progress, fresh=args.fresh)
    failed = table[table["status"] == "failed"]
    columns = sweep.names + ["status"] + [c for c in spec.schema.summary if c in table and c != "solve_time"][:4]
    _say(
        f"sweep of {spec.scene} from {args.file}: {len(table)} cases, {len(table) - len(failed)} ok, "
        f"{len(failed)} failed -> {out}",
        table[columns].to_string(index=False, float_format=lambda x: f"{x:.4g}"),
        *(f"failed: {dict(zip(sweep.names, row[sweep.names]))}: {row['error']}" for _, row in failed.iterrows()),
    )
    return 0


def _bench(args: argparse.Namespace) -> int:
    import importlib
    from pathlib import Path

    try:  # written separately; an installation may lack it
        workprecision = importlib.import_module("granular.study.workprecision")
    except ImportError as err:
        missing = getattr(err, "name", None) == "granular.study.workprecision"
        raise ValueError(
            "the work-precision benchmark (granular.study.workprecision) is not part of this installation"
            if missing
            else f"cannot import granular.study.workprecision: {err}"
        ) from None
    workprecision.run(Path(args.out), quick=args.quick)
    _say(f"wrote the work-precision benchmark to {args.out}")
    return 0


COMMANDS: Dict[str, Callable[[argparse.Namespace], int]] = {
    "info": _info,
    "materials": _materials,
    "laws": _laws,
    "run": _run,
    "sweep": _sweep,
    "bench": _bench,
}


def _petsc_split(parser: argparse.ArgumentParser, argv: Optional[List[str]]) -> Tuple[List[str], List[str]]:
    """(PETSc's arguments, the command's) of ``argv`` (default sys.argv[1:]);
    a malformed PETSc option is a usage error (status 2)."""
    from granular import _runtime

    try:
        return _runtime.split_arguments(sys.argv[1:] if argv is None else argv, keep=("-h",))
    except ValueError as err:
        parser.error(str(err))
        raise  # parser.error exits


def main(argv: Optional[List[str]] = None) -> int:
    parser = _parser()
    petsc, own = _petsc_split(parser, argv)
    args = parser.parse_args(own)  # strict: an unknown --flag is an error

    import granular

    if argv is not None:  # not the process's command line: PETSc has not seen these options
        from granular import _cpp, _runtime

        for name, value in _runtime.option_pairs(petsc):
            _cpp.core.set_option(name, value)

    try:
        return COMMANDS[args.command](args)
    except ValueError as err:  # bad input, SceneFileError among it: the message says what and where
        code, message = 2, str(err)
    except granular.GranularError as err:  # the solver or a library failed on valid input
        code, message = 1, f"{type(err).__name__}: {err}"
    except OSError as err:  # e.g. an output folder that cannot be written
        code, message = 1, f"{type(err).__name__}: {err}"
    if _rank() == 0:  # every rank failed alike; one report
        print(f"granular {args.command}: {message}", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
