"""Scene and sweep files (TOML) behind ``granular run`` and ``granular sweep``.

``read_scene(path)`` checks a scene file against the schema of its scene
and returns a :class:`SceneSpec`; ``build(spec)`` makes the scene,
``run(spec)`` solves it, ``write_outputs(spec, result)`` saves it.
``read_sweep(path)`` and ``run_sweep(spec)`` do the same for sweeps. Every
problem with a file raises :class:`SceneFileError` (a ValueError) naming
the file, the section and the key. The schema of each scene is in
:mod:`granular.io.catalog`.

``save_xdmf(result, path)`` writes a 2D result as HDF5 plus an XDMF file
(a plain quadrilateral mesh) that ParaView, VisIt and meshio read
(:mod:`granular.io.xdmf`; ``write_xdmf`` describes a saved result file,
``save_xdmf_series`` a time series).
"""

from granular.io.schema import SceneFileError
from granular.io.scene_file import SceneSpec, build, parse_scene, read_scene, run, scene_from_dict, write_outputs
from granular.io.sweep_file import SweepSpec, make_sweep, parse_sweep, read_sweep, run_sweep, sweep_from_dict
from granular.io.xdmf import save_xdmf, save_xdmf_series, write_xdmf, write_xdmf_series

__all__ = [
    "SceneFileError",
    "SceneSpec",
    "read_scene",
    "parse_scene",
    "scene_from_dict",
    "build",
    "run",
    "write_outputs",
    "SweepSpec",
    "read_sweep",
    "parse_sweep",
    "sweep_from_dict",
    "make_sweep",
    "run_sweep",
    "save_xdmf",
    "write_xdmf",
    "save_xdmf_series",
    "write_xdmf_series",
]
