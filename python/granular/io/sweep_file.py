"""Sweep files: one scene over a grid or a list of cases, run by
:class:`granular.study.Sweep` into one HDF5 file.

::

    [sweep]
    scene = "VerticalChute"
    output = "results/sweep_vertical_chute.h5"   # the Sweep's file
    retry_failed = false                          # optional
    [sweep.parameters]                            # fixed constructor keywords
    wall = "coulomb"
    wall_friction = 0.53
    [sweep.solve]                                 # fixed solve keywords
    [sweep.grid]                                  # Cartesian product, last fastest
    half_width = [0.01, 0.02]
    flow_rate = [60.0, 150.0]

or, instead of ``[sweep.grid]``, explicit cases with the same keys::

    [[sweep.cases]]
    half_width = 0.01
    flow_rate = 60.0

A swept key is any constructor or solve keyword of the scene that takes a
number or a string (tables, e.g. wall laws, cannot be swept: Sweep keys its
cases by JSON scalars); each swept value is checked like the fixed ones.
A sweep of more than ``granular.study.sweep.MAX_CASES`` cases (the product
of the grid's arrays' lengths, counted before any case is built) is
refused.

The fixed inputs (the scene, every key of ``[sweep.parameters]`` and
``[sweep.solve]``) are recorded in the sweep's HDF5 file: resuming it after
one of them changed is refused, naming what differs (``fresh=True``, or
``granular sweep --fresh``, starts it anew; another output file keeps both).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Tuple

from granular.io.catalog import SCENES, SceneSchema
from granular.io.scene_file import (
    PathLike,
    SceneSpec,
    check_one_of,
    check_output,
    check_sections,
    load_toml,
    make_scene,
    read_bytes,
)
from granular.io.schema import Boolean, Invalid, SceneFileError, Text, missing_key, show, unknown_key, where

SWEEP_KEYS = ("scene", "parameters", "solve", "grid", "cases", "output", "retry_failed")


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep file. ``grid`` (name -> values) or ``cases`` (a list
    of name -> value) is set, the other is None; values are checked."""

    scene: str
    output: str
    parameters: Dict[str, Any] = field(default_factory=dict)
    solve: Dict[str, Any] = field(default_factory=dict)
    grid: Optional[Dict[str, List[Any]]] = None
    cases: Optional[List[Dict[str, Any]]] = None
    retry_failed: bool = False
    source: str = "<string>"

    @property
    def schema(self) -> SceneSchema:
        return SCENES[self.scene]

    @property
    def names(self) -> List[str]:
        """The swept keys."""
        return list(self.grid) if self.grid is not None else list(self.cases[0])

    def case(self, values: Mapping[str, Any]) -> SceneSpec:
        """The scene spec of one case: the fixed keywords and its swept values."""
        params, solve = dict(self.parameters), dict(self.solve)
        for name, value in values.items():
            (params if name in self.schema.parameters else solve)[name] = value
        return SceneSpec(self.scene, params, solve, source=self.source)


def _swept(schema: SceneSchema, value: Any, name: str, section: str, key: str) -> Any:
    if isinstance(value, (dict, list)):
        raise Invalid(
            f"{where(section, key)}: a swept value must be a number or a string (tables and "
            f"arrays cannot be swept), got {show(value)}"
        )
    return schema.field_of(name).kind.check(value, section, key)


def _check_name(schema: SceneSchema, name: Any, section: str, fixed: Mapping[str, Any]) -> None:
    allowed = list(schema.parameters) + list(schema.solve)
    if name not in allowed:
        raise unknown_key(name, section, allowed, note=f" (keywords of {schema.cls.__name__})")
    if name in fixed:
        raise Invalid(
            f"[{section}] {name} is swept and also fixed in [sweep.parameters] or [sweep.solve]: give it in one place"
        )


def _check_grid(schema: SceneSchema, grid: Any, fixed: Mapping[str, Any]) -> Dict[str, List[Any]]:
    from granular.study import case_key
    from granular.study.sweep import grid_size

    if not isinstance(grid, dict):
        raise Invalid(f"[sweep.grid] must be a table of arrays, got {show(grid)}")
    if not grid:
        raise Invalid("[sweep.grid] is empty: give at least one key with its array of values")
    # The number of cases (the product of the arrays' lengths) before any
    # value is checked or any case built.
    try:
        grid_size({name: len(values) for name, values in grid.items() if isinstance(values, list)})
    except ValueError as err:
        raise Invalid(f"[sweep.grid]: {err}") from None
    out = {}
    for name, values in grid.items():
        _check_name(schema, name, "sweep.grid", fixed)
        if not isinstance(values, list) or not values:
            raise Invalid(f"[sweep.grid] {name}: expected a non-empty array of values, got {show(values)}")
        checked = [_swept(schema, v, name, "sweep.grid", f"{name}[{i}]") for i, v in enumerate(values)]
        keys = [case_key({name: v}) for v in checked]
        for i, k in enumerate(keys):
            if k in keys[:i]:
                raise Invalid(f"[sweep.grid] {name}[{i}] = {checked[i]!r} appears more than once")
        out[name] = checked
    return out


def _check_cases(schema: SceneSchema, cases: Any, fixed: Mapping[str, Any]) -> List[Dict[str, Any]]:
    from granular.study import case_key
    from granular.study.sweep import MAX_CASES, too_many_cases

    if not (isinstance(cases, list) and cases and all(isinstance(c, dict) for c in cases)):
        raise Invalid(f"[[sweep.cases]] must be a non-empty array of tables, got {show(cases)}")
    if len(cases) > MAX_CASES:
        raise Invalid(f"[[sweep.cases]]: {too_many_cases(len(cases), 'tables of [[sweep.cases]]')}")
    names = list(cases[0])
    if not names:
        raise Invalid("[[sweep.cases]] case 1 is empty: give the swept keys and their values")
    out, seen = [], set()
    for i, case in enumerate(cases, start=1):
        for name in case:
            _check_name(schema, name, "sweep.cases", fixed)
        if set(case) != set(names):
            raise Invalid(
                f"[[sweep.cases]] case {i} has keys {', '.join(map(str, case))}; case 1 has "
                f"{', '.join(names)}: every case gives the same keys"
            )
        checked = {n: _swept(schema, case[n], n, "sweep.cases", f"{n} (case {i})") for n in names}
        if case_key(checked) in seen:
            raise Invalid(f"[[sweep.cases]] case {i} repeats an earlier case: {checked}")
        seen.add(case_key(checked))
        out.append(checked)
    return out


def sweep_from_dict(data: Any, source: str = "<string>") -> SweepSpec:
    """Check a parsed sweep file; SceneFileError naming ``source`` if it is not one."""
    try:
        if not isinstance(data, dict):
            raise Invalid(f"a sweep file is a TOML table, got {show(data)}")
        if "sweep" not in data:
            hint = " (this is a scene file: run it with `granular run`)" if "scene" in data else ""
            raise Invalid(f"missing table [sweep]{hint}")
        for key in data:
            if key != "sweep":
                raise unknown_key(key, "", ["sweep"])
        table = data["sweep"]
        if not isinstance(table, dict):
            raise Invalid(f"[sweep] must be a table, got {show(table)}")
        for key in table:
            if key not in SWEEP_KEYS:
                raise unknown_key(key, "sweep", SWEEP_KEYS)
        checked = check_sections(table, "sweep")
        schema = SCENES[checked["scene"]]
        fixed = {**checked["parameters"], **checked["solve"]}
        if ("grid" in table) == ("cases" in table):
            raise Invalid(
                "[sweep]: give either [sweep.grid] (arrays, their product is swept) or "
                "[[sweep.cases]] (explicit cases), not " + ("both" if "grid" in table else "neither")
            )
        grid = _check_grid(schema, table["grid"], fixed) if "grid" in table else None
        cases = _check_cases(schema, table["cases"], fixed) if "cases" in table else None
        swept = list(grid) if grid is not None else list(cases[0])
        check_one_of(schema, list(checked["solve"]) + swept, "[sweep.solve] with the swept keys")
        if "output" not in table:
            raise missing_key("output", "sweep", "the sweep's HDF5 file")
        output: str = Text("a file name (the sweep's HDF5 file)").check(table["output"], "sweep", "output")
        retry = Boolean().check(table.get("retry_failed", False), "sweep", "retry_failed")
    except Invalid as err:
        raise SceneFileError(f"{source}: {err}") from None
    return SweepSpec(checked["scene"], output, checked["parameters"], checked["solve"], grid, cases, retry, source)


def parse_sweep(data: Any, source: str = "<string>") -> SweepSpec:
    """Check the text of a sweep file (see :func:`read_sweep`)."""
    return sweep_from_dict(load_toml(data, source), source)


def read_sweep(path: PathLike) -> SweepSpec:
    """Read and check a sweep file; runs nothing."""
    return parse_sweep(read_bytes(path), str(path))


class _CaseRunner:
    """``run(**case)`` for Sweep: builds and solves one case. The scene's
    errors pass unchanged, so that Sweep records them with their own type."""

    def __init__(self, spec: SweepSpec):
        self.spec = spec

    def __call__(self, **values: Any) -> Any:
        case = self.spec.case(values)
        scene = make_scene(case)
        return scene.solve(**case.schema.arguments(case.solve, case.schema.solve))


def sweep_inputs(spec: SweepSpec) -> Dict[str, Any]:
    """The fixed inputs of a sweep file's cases, by where they are given:
    the scene and each key of [sweep.parameters] and [sweep.solve] (the
    ``inputs`` of its granular.study.Sweep)."""
    inputs: Dict[str, Any] = {"[sweep] scene": spec.scene}
    for section, values in (("sweep.parameters", spec.parameters), ("sweep.solve", spec.solve)):
        inputs.update({f"[{section}] {name}": value for name, value in values.items()})
    return inputs


def make_sweep(
    spec: SweepSpec,
    output: Optional[PathLike] = None,
    progress: bool = True,
    comm: Any = None,
    fresh: bool = False,
    allow_outside: bool = True,
) -> Any:
    """The granular.study.Sweep of a spec (its file: ``output`` or the spec's,
    checked by granular.io.scene_file.check_output with ``allow_outside``),
    keyed on the fixed inputs (:func:`sweep_inputs`); ``fresh``: start its
    file anew (see Sweep)."""
    from granular.study import Sweep

    path = spec.output if output is None else output
    check_output(path, spec.source, "[sweep] output" if output is None else "output", allow_outside)
    return Sweep(
        _CaseRunner(spec),
        spec.grid if spec.grid is not None else spec.cases,
        path,
        comm=comm,
        progress=progress,
        retry_failed=spec.retry_failed,
        inputs=sweep_inputs(spec),
        fresh=fresh,
    )


def run_sweep(
    spec: SweepSpec,
    output: Optional[PathLike] = None,
    progress: bool = True,
    comm: Any = None,
    fresh: bool = False,
    allow_outside: bool = True,
) -> Tuple[Any, Any]:
    """Run the sweep (collective under MPI, as Sweep.run): (the Sweep, its table)."""
    sweep = make_sweep(spec, output, progress, comm, fresh=fresh, allow_outside=allow_outside)
    return sweep, sweep.run()


__all__ = ["SweepSpec", "read_sweep", "parse_sweep", "sweep_from_dict", "make_sweep", "run_sweep", "sweep_inputs"]
