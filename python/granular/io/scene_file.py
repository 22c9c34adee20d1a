"""Scene files: one scene, its operating point and its outputs, in TOML.

::

    scene = "VerticalChute"          # or another of granular.io.catalog.SCENES
    [parameters]                     # keywords of the scene's constructor
    material = "glass_beads"
    half_width = 0.02
    wall = "coulomb"
    wall_friction = 0.53
    [solve]                          # keywords of scene.solve()
    flow_rate = 80.0
    [output]                         # optional
    file = "results/vertical_chute.h5"
    plot = "results/vertical_chute.png"

:func:`read_scene` checks the file against the scene's schema
(:mod:`granular.io.catalog`) and returns a :class:`SceneSpec` without
building anything; :func:`build` makes the scene, :func:`run` solves it and
:func:`write_outputs` saves the Result (and the plot). Every problem with a
file raises :class:`SceneFileError` naming the file, the section and the
key. Output paths are relative to the working directory, as on the command
line; :func:`check_output` refuses to write over the scene file itself or
through a symbolic link, and (``allow_outside=False``, what ``granular run``
and ``granular sweep`` do with the paths of a file unless given
``--allow-outside``) outside the working directory.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Union

from granular.io.catalog import SCENE_NAMES, SCENES, SceneSchema
from granular.io.schema import Field, Invalid, SceneFileError, Text, check_table, missing_key, show, unknown_key

PathLike = Union[str, "Path"]
TOP_KEYS = ("scene", "parameters", "solve", "output")
OUTPUT = {"file": Field(Text("a file name (the HDF5 Result)")), "plot": Field(Text("a file name (a PNG figure)"))}


@dataclass(frozen=True)
class SceneSpec:
    """A checked scene file: the scene's name, the checked TOML values of
    its constructor and solve keywords (tables not yet turned into objects),
    the output paths (None: not written) and where it came from."""

    scene: str
    parameters: Dict[str, Any] = field(default_factory=dict)
    solve: Dict[str, Any] = field(default_factory=dict)
    output: Optional[str] = None
    plot: Optional[str] = None
    source: str = "<string>"

    @property
    def schema(self) -> SceneSchema:
        return SCENES[self.scene]


def load_toml(data: Union[bytes, str], source: str) -> Dict[str, Any]:
    """Parse TOML text (bytes are decoded as UTF-8); SceneFileError if it is
    not text or not TOML (tomllib's message carries the line and column)."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ModuleNotFoundError:
            raise SceneFileError(
                f"{source}: reading TOML needs Python >= 3.11 (tomllib) or the tomli package"
            ) from None
    if isinstance(data, bytes):
        try:
            data = data.decode("utf-8-sig")
        except UnicodeDecodeError as err:
            raise SceneFileError(f"{source}: not UTF-8 text (byte {err.start}: {err.reason})") from None
    try:
        return tomllib.loads(data)
    except RecursionError:  # tomllib recurses into nested arrays and inline tables
        raise SceneFileError(f"{source}: invalid TOML: arrays or tables nested too deeply") from None
    except ValueError as err:  # TOMLDecodeError, and any other refusal of the text
        raise SceneFileError(f"{source}: invalid TOML: {err}") from None


def read_bytes(path: PathLike) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError as err:
        raise SceneFileError(f"{path}: cannot read the file: {err.strerror or err}") from None


def check_sections(data: Mapping[str, Any], prefix: str = "") -> Dict[str, Any]:
    """Check ``scene``, ``parameters`` and ``solve`` of a scene (or of a
    sweep's table, with ``prefix`` "sweep"); the checked values by key."""
    if "scene" not in data:
        raise missing_key("scene", prefix, SCENE_NAMES.expected)
    scene = SCENE_NAMES.check(data["scene"], prefix, "scene")
    schema = SCENES[scene]
    dotted = (prefix + ".") if prefix else ""
    out: Dict[str, Any] = {"scene": scene}
    for name, fields in (("parameters", schema.parameters), ("solve", schema.solve)):
        out[name] = check_table(data.get(name, {}), dotted + name, fields, note=f" of {scene}")
    return out


def check_one_of(schema: SceneSchema, given: Any, section: str) -> None:
    """The solve keys of which exactly one must be given (e.g. the imposed
    flow rate, plug velocity or pressure of a vertical chute), in each of
    the schema's groups."""
    for group in schema.groups:
        chosen = sorted(set(given) & set(group))
        if len(chosen) != 1:
            raise Invalid(f"{section}: give exactly one of {', '.join(group)} (got {', '.join(chosen) or 'none'})")


def scene_from_dict(data: Any, source: str = "<string>") -> SceneSpec:
    """Check a parsed scene file; SceneFileError naming ``source`` if it is not one."""
    try:
        if not isinstance(data, dict):
            raise Invalid(f"a scene file is a TOML table, got {show(data)}")
        if "sweep" in data:
            raise Invalid(
                "this is a sweep file ([sweep]); run it with `granular sweep`, or give "
                f"the top-level keys {', '.join(TOP_KEYS)}"
            )
        for key in data:
            if key not in TOP_KEYS:
                raise unknown_key(key, "", TOP_KEYS)
        checked = check_sections(data)
        check_one_of(SCENES[checked["scene"]], checked["solve"], "[solve]")
        output = check_table(data.get("output", {}), "output", OUTPUT)
    except Invalid as err:
        raise SceneFileError(f"{source}: {err}") from None
    return SceneSpec(
        checked["scene"], checked["parameters"], checked["solve"], output.get("file"), output.get("plot"), source
    )


def parse_scene(data: Union[bytes, str], source: str = "<string>") -> SceneSpec:
    """Check the text of a scene file (see :func:`read_scene`)."""
    return scene_from_dict(load_toml(data, source), source)


def read_scene(path: PathLike) -> SceneSpec:
    """Read and check a scene file; builds and solves nothing."""
    return parse_scene(read_bytes(path), str(path))


def make_scene(spec: SceneSpec) -> Any:
    """The scene of a spec; the scene's own errors pass unchanged."""
    schema = spec.schema
    return schema.cls(**schema.arguments(spec.parameters, schema.parameters))


def build(spec: SceneSpec) -> Any:
    """The scene object of a spec. Values the scene rejects raise
    SceneFileError naming the file (the scene's message follows)."""
    try:
        return make_scene(spec)
    except SceneFileError:
        raise
    except ValueError as err:
        raise SceneFileError(f"{spec.source}: {spec.scene}: {err}") from err


def run(spec: SceneSpec) -> Any:
    """Build the scene and solve it: the Result. A ValueError of the scene
    or of its solve becomes SceneFileError naming the file; solver failures
    (granular.GranularError) pass unchanged."""
    scene = build(spec)
    try:
        return scene.solve(**spec.schema.arguments(spec.solve, spec.schema.solve))
    except SceneFileError:
        raise
    except ValueError as err:
        raise SceneFileError(f"{spec.source}: {spec.scene}.solve: {err}") from err


def check_output(path: PathLike, source: str, key: str, allow_outside: bool = False) -> Path:
    """Check an output path of the scene or sweep file ``source`` (``key``
    names where it was given, e.g. "[output] file"); SceneFileError (a
    ValueError) if it is a symbolic link (writing would replace the link,
    and a link can point anywhere), the file ``source`` itself, or, unless
    ``allow_outside``, outside the working directory once symbolic links
    and ``..`` are resolved. Returns the path."""
    out = Path(path)
    if out.is_symlink():
        try:
            target = os.readlink(out)
        except OSError:
            target = "?"
        raise SceneFileError(
            f"{source}: {key} = {str(path)!r} is a symbolic link (to {target!r}); granular "
            "does not write through links: give the file's own path"
        )
    resolved = out.resolve()
    src = Path(source)
    if src.is_file():
        same = resolved == src.resolve()
        if not same and out.exists():
            try:
                same = os.path.samefile(out, src)
            except OSError:
                pass
        if same:
            raise SceneFileError(
                f"{source}: {key} = {str(path)!r} is this file itself; writing there "
                "would destroy it: give another output path"
            )
    if not allow_outside:
        cwd = Path.cwd().resolve()
        if resolved != cwd and cwd not in resolved.parents:
            raise SceneFileError(
                f"{source}: {key} = {str(path)!r} is {resolved}, outside the working directory "
                f"{cwd}: a file may only write inside the folder it is run from; pass "
                "--allow-outside (allow_outside=True) to write there"
            )
    return out


def write_outputs(spec: SceneSpec, result: Any, comm: Any = None, allow_outside: bool = True) -> List[Path]:
    """Save the Result to ``spec.output`` and draw ``spec.plot`` (rank 0
    alone draws; saving is collective, as Result.save); the paths written.
    Both paths are checked first (:func:`check_output`, with
    ``allow_outside``)."""
    for key, path in (("[output] file", spec.output), ("[output] plot", spec.plot)):
        if path is not None:
            check_output(path, spec.source, key, allow_outside)
    written: List[Path] = []
    if spec.output is not None:
        written.append(result.save(spec.output, comm=comm))
    if spec.plot is not None:
        from granular.io.plot import plot_result

        written.append(plot_result(result, spec.plot, title=f"{spec.scene}: {Path(spec.source).name}", comm=comm))
    return written


__all__ = [
    "SceneSpec",
    "SceneFileError",
    "read_scene",
    "parse_scene",
    "scene_from_dict",
    "load_toml",
    "build",
    "run",
    "write_outputs",
    "make_scene",
    "check_output",
]
