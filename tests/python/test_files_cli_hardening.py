"""Files, command line and sweeps hardened:

- Result.save, the XDMF writer and the plots (of results, the laws report,
  the solver maps) write through a temporary file made exclusively (never
  through a link planted under a predictable name),
  clean the temporary files killed saves left, and a Ctrl-C during a save
  removes the temporary file and is raised even where h5py would swallow it.
- Scene and sweep files cannot write over themselves, through symbolic
  links, or outside the working directory (unless --allow-outside).
- PETSc takes only PETSc-style options (or what follows ``--``) from the
  command line; GRANULAR_PETSC_ARGV takes the usual truth words.
- ``granular`` parses its arguments strictly (a misspelt flag is an error)
  and prints its version.
- Sweeps: a case that kills its process is recorded as failed on the next
  run (serially and under mpirun -n 2); two runs on one file cannot
  overlap; a file computed with other fixed inputs is not resumed; a damaged
  file raises CorruptFileError and never hangs.
- The XDMF view's datasets carry Fletcher-32 checksums.
- Under mpirun, ``sys.exit`` with a non-zero status on one rank aborts the
  job instead of leaving the other ranks waiting.

Every test runs serially (most launch their own processes, under mpirun
for some); timeouts of the child processes are hang detectors only (see
test_reliability).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from mpi4py import MPI

import granular
from granular import _runtime, cli, io
from granular.errors import CorruptFileError
from granular.result import Result, atomic_output, load
from granular.study import Sweep, case_key
from test_reliability import (
    HANG_DETECTOR_S,
    _heap_object_size_offsets,
    clean_env,
    data_offset,
    make_result,
    run_script,
    same,
)

pytestmark = pytest.mark.skipif(
    MPI.COMM_WORLD.Get_size() > 1, reason="serial: launches its own processes and uses per-process folders"
)
needs_mpirun = pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")

SCENE = """scene = "VerticalChute"
[parameters]
wall_friction = 0.53
[solve]
flow_rate = 80.0
"""


def temporaries(folder: Path, name: str) -> list:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(name + ".tmp-"))


# -- 1. temporary files -------------------------------------------------------------------------
def test_save_never_writes_through_a_planted_link(tmp_path, monkeypatch):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    target = tmp_path / "r.h5"
    # The name earlier versions wrote to, planted as a link to another file.
    (tmp_path / f"r.h5.tmp-{os.getpid()}").symlink_to(victim)
    seen = []
    real = granular.result.write_dataset

    def spying(group, name, arr):
        seen.extend(temporaries(tmp_path, "r.h5"))
        return real(group, name, arr)

    monkeypatch.setattr(granular.result, "write_dataset", spying)
    make_result().save(target)
    monkeypatch.undo()
    assert victim.read_text() == "precious"
    assert same(load(target), make_result(), created=False)
    written_to = set(seen) - {f"r.h5.tmp-{os.getpid()}"}
    assert len(written_to) == 1 and len(next(iter(written_to))) == len("r.h5.tmp-") + 8  # mkstemp's name
    assert temporaries(tmp_path, "r.h5") == [f"r.h5.tmp-{os.getpid()}"]  # the planted link is not ours
    # A link at the target itself is replaced, its target left alone.
    target.unlink()
    target.symlink_to(victim)
    make_result().save(target)
    assert not target.is_symlink() and victim.read_text() == "precious"
    assert same(load(target), make_result(), created=False)


def test_saved_file_keeps_the_permissions_it_replaces(tmp_path):
    target = make_result().save(tmp_path / "r.h5")
    mask = os.umask(0o022)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask  # as open() makes it, not mkstemp's 0600
    target.chmod(0o640)
    make_result().save(target)
    assert target.stat().st_mode & 0o777 == 0o640


def test_stale_temporaries_of_killed_saves_are_removed(tmp_path):
    import fcntl

    target = tmp_path / "r.h5"
    old = time.time() - 3600
    dead_pid = subprocess.Popen([sys.executable, "-c", "pass"])  # a pid no longer running
    dead_pid.wait()
    names = {
        "stale": "r.h5.tmp-ab3d_f9z",
        "legacy": f"r.h5.tmp-{dead_pid.pid}",
        "live_legacy": f"r.h5.tmp-{os.getpid()}",
        "held": "r.h5.tmp-held0000",
        "other_target": "q.h5.tmp-ab3d_f9z",
        "not_ours": "r.h5.tmp-x",
        "link": "r.h5.tmp-link0000",
    }
    for key, name in names.items():
        if key == "link":
            (tmp_path / name).symlink_to(tmp_path / names["stale"])
        else:
            (tmp_path / name).write_bytes(b"partial")
            os.utime(tmp_path / name, (old, old))
    with open(tmp_path / names["held"], "rb") as held:  # a save in progress holds its lock
        fcntl.flock(held.fileno(), fcntl.LOCK_EX)
        make_result().save(target)
        left = {p.name for p in tmp_path.iterdir()}
    assert names["stale"] not in left and names["legacy"] not in left
    for key in ("live_legacy", "held", "other_target", "not_ours", "link"):
        assert names[key] in left, key
    # A temporary file newer than the save's own is left (another save may have just made it).
    fresh = tmp_path / "r.h5.tmp-new00000"
    future = time.time() + 3600
    fresh.write_bytes(b"")
    os.utime(fresh, (future, future))
    make_result().save(target)
    assert fresh.exists()


def test_ctrl_c_during_save_is_raised_after_cleanup(tmp_path, monkeypatch):
    target = make_result().save(tmp_path / "r.h5")
    before = target.read_bytes()
    real = granular.result.write_dataset
    calls = []

    def interrupted(group, name, arr):
        calls.append(name)
        try:  # as inside h5py: a KeyboardInterrupt raised here would be lost
            signal.raise_signal(signal.SIGINT)
            sum(range(1000))
        except KeyboardInterrupt:
            pass
        return real(group, name, arr)

    monkeypatch.setattr(granular.result, "write_dataset", interrupted)
    # Python's own SIGINT handler, as in an interactive run (a process
    # started in the background by a shell without job control inherits
    # SIGINT ignored, and then there is nothing to defer).
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            make_result().save(target)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored
    finally:
        signal.signal(signal.SIGINT, inherited)
    monkeypatch.undo()
    assert calls and target.read_bytes() == before
    assert temporaries(tmp_path, "r.h5") == []


def test_plot_is_written_atomically(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from granular.io.plot import plot_result

    profile = Result({"u": np.linspace(0.0, 1.0, 5)}, grid={"y": np.linspace(0.0, 0.01, 5)})
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    png = tmp_path / "p.png"
    png.symlink_to(victim)
    plot_result(profile, png, title="t")
    assert not png.is_symlink() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert victim.read_text() == "precious"
    before = png.read_bytes()

    def failing(self, fname, **kwargs):
        fname.write(b"\x89PNG half")
        raise RuntimeError("disk full")

    monkeypatch.setattr(Figure, "savefig", failing)
    with pytest.raises(RuntimeError, match="disk full"):
        plot_result(profile, png)
    assert png.read_bytes() == before and temporaries(tmp_path, "p.png") == []


def test_atomic_output_leaves_the_old_file_on_failure(tmp_path):
    target = tmp_path / "t.bin"
    target.write_bytes(b"old")
    with pytest.raises(ValueError, match="stop"):
        with atomic_output(target) as out:
            out.file.write(b"new, half")
            raise ValueError("stop")
    assert target.read_bytes() == b"old" and temporaries(tmp_path, "t.bin") == []
    with atomic_output(target) as out:
        out.file.write(b"new")
    assert target.read_bytes() == b"new"


# -- 2. output paths of scene and sweep files ---------------------------------------------------
def run_cli(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_scene_outputs_stay_inside_the_working_directory(tmp_path, monkeypatch, capsys):
    work = tmp_path / "work"
    (work / "sub").mkdir(parents=True)
    monkeypatch.chdir(work)
    outside = tmp_path / "outside"
    outside.mkdir()
    (work / "escape").symlink_to(outside)
    for given in ("../outside/r.h5", str(outside / "r.h5"), "escape/r.h5", "sub/../../outside/r.h5"):
        scene = work / "scene.toml"
        scene.write_text(SCENE + f"[output]\nfile = '{given}'\n")
        code, out, err = run_cli(capsys, "run", scene)
        assert code == 2 and out == "", (given, err)
        assert "outside the working directory" in err and "--allow-outside" in err, err
        assert str(outside.resolve() / "r.h5") in err
        assert not (outside / "r.h5").exists()
    code, _, err = run_cli(capsys, "run", "--check", scene)
    assert code == 2 and "outside the working directory" in err  # --check checks it too
    code, out, err = run_cli(capsys, "run", scene, "--allow-outside")
    assert code == 0, err
    assert f"wrote {given}" in out and load(outside / "r.h5").diagnostics["flow_rate"] == 80.0
    # Paths inside it, and paths given on the command line, are fine.
    scene.write_text(SCENE + "[output]\nfile = 'sub/r.h5'\n")
    code, _, err = run_cli(capsys, "run", scene, "--output", outside / "given.h5")
    assert code == 0 and (outside / "given.h5").is_file() and not (work / "sub" / "r.h5").exists()


def test_scene_outputs_are_not_the_scene_file_nor_links(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    scene = tmp_path / "scene.toml"
    for key in ("file", "plot"):
        text = SCENE + f"[output]\n{key} = 'scene.toml'\n"
        scene.write_text(text)
        code, _, err = run_cli(capsys, "run", scene)
        assert code == 2 and f"[output] {key} = 'scene.toml' is this file itself" in err
        assert scene.read_text() == text
    scene.write_text(SCENE)
    code, _, err = run_cli(capsys, "run", scene, "--output", "./scene.toml")
    assert code == 2 and "--output = './scene.toml' is this file itself" in err and scene.read_text() == SCENE
    victim = tmp_path / "victim.png"
    victim.write_bytes(b"precious")
    (tmp_path / "plot.png").symlink_to(victim)
    scene.write_text(SCENE + "[output]\nplot = 'plot.png'\n")
    code, _, err = run_cli(capsys, "run", scene)
    assert code == 2 and "[output] plot = 'plot.png' is a symbolic link" in err
    code, _, err = run_cli(capsys, "run", scene, "--output", "plot.png")  # on the command line too
    assert code == 2 and "--output = 'plot.png' is a symbolic link" in err
    assert victim.read_bytes() == b"precious"
    # The Python API refuses links and the file itself too (paths anywhere are its caller's).
    spec = io.read_scene(scene)
    with pytest.raises(io.SceneFileError, match="is a symbolic link"):
        io.write_outputs(spec, make_result())


def test_sweep_output_checks(tmp_path, monkeypatch, capsys):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    sweep = work / "sweep.toml"
    text = (
        '[sweep]\nscene = "VerticalChute"\noutput = "{out}"\n[sweep.parameters]\nwall_friction = 0.53\n'
        "[sweep.solve]\nflow_rate = 150.0\n[sweep.grid]\nhalf_width = [0.01]\n"
    )
    sweep.write_text(text.format(out="../s.h5"))
    code, _, err = run_cli(capsys, "sweep", "--check", sweep)
    assert code == 2 and "[sweep] output = '../s.h5'" in err and "outside the working directory" in err
    code, out, err = run_cli(capsys, "sweep", "--check", "--allow-outside", sweep)
    assert code == 0 and "a valid sweep of VerticalChute, 1 cases" in out
    sweep.write_text(text.format(out="sweep.toml"))
    code, _, err = run_cli(capsys, "sweep", "--no-progress", sweep)
    assert code == 2 and "is this file itself" in err and sweep.read_text() == text.format(out="sweep.toml")
    (work / "linked.h5").symlink_to(tmp_path / "elsewhere.h5")
    sweep.write_text(text.format(out="linked.h5"))
    code, _, err = run_cli(capsys, "sweep", "--no-progress", sweep)
    assert code == 2 and "is a symbolic link" in err and not (tmp_path / "elsewhere.h5").exists()


# -- 3. the command line and PETSc --------------------------------------------------------------
def test_petsc_argv_switch_spellings():
    for word in ("0", "false", "No", " OFF "):
        assert _runtime.argv_to_petsc({"GRANULAR_PETSC_ARGV": word}) is False
    for word in ("1", "TRUE", "yes", "on", ""):
        assert _runtime.argv_to_petsc({"GRANULAR_PETSC_ARGV": word}) is True
    assert _runtime.argv_to_petsc({}) is True
    with pytest.raises(ValueError, match=r"GRANULAR_PETSC_ARGV = 'maybe' is not a truth value.*0, false, no, off"):
        _runtime.argv_to_petsc({"GRANULAR_PETSC_ARGV": "maybe"})


def test_which_arguments_go_to_petsc():
    split = _runtime.split_arguments
    assert split(
        [
            "--out",
            "res",
            "case.toml",
            "-silo_snes_monitor",
            "-ksp_type",
            "gmres",
            "-snes_rtol",
            "-1e-8",
            "-5",
            "--quick",
            "-snes_view",
            "-pc_type",
            "--level",
            "2",
        ]
    ) == (
        ["-silo_snes_monitor", "-ksp_type", "gmres", "-snes_rtol", "-1e-8", "-snes_view", "-pc_type"],
        ["--out", "res", "case.toml", "-5", "--quick", "--level", "2"],
    )
    # after '--': all of it (and nothing before), names with one or two dashes
    assert split(["-x", "--out", "res", "--", "-snes_monitor", "-ksp_type", "gmres", "--pc_type", "none"]) == (
        ["-snes_monitor", "-ksp_type", "gmres", "--pc_type", "none"],
        ["-x", "--out", "res"],
    )
    assert split(["-h", "-v"], keep=("-h",)) == (["-v"], ["-h"])
    for bad, match in (
        (["--", "gmres"], "must begin with an option name"),
        (["--", "-snes_monitor", "-_x"], "is not a PETSc option name"),
        (["--", "-a b"], "contains white space"),
        (["-snes monitor"], "contains white space"),
        (["-snes\0monitor"], "NUL"),
    ):
        with pytest.raises(ValueError, match=match):
            split(bad)
    assert _runtime.option_pairs(["-snes_monitor", "-ksp_type", "gmres", "--pc_type", "none", "-r", "-1"]) == [
        ("-snes_monitor", ""),
        ("-ksp_type", "gmres"),
        ("-pc_type", "none"),
        ("-r", "-1"),
    ]


ARGV_SCRIPT = """
import granular
print({name: granular.get_option(name) for name in ("test_value", "out", "quick", "foo")})
"""


@pytest.mark.parametrize(
    "argv, env, expected",
    [
        (
            ["--out", "results", "-test_value", "42", "input.toml", "--quick"],
            None,
            {"test_value": "42", "out": None, "quick": None, "foo": None},
        ),
        (
            ["-foo", "1", "--out", "r", "--", "-test_value", "7", "-quick"],
            None,
            {"test_value": "7", "out": None, "quick": "", "foo": None},
        ),
        (["-test_value", "42"], "off", {"test_value": None, "out": None, "quick": None, "foo": None}),
    ],
)
def test_script_arguments_reach_petsc_only_as_petsc_options(tmp_path, argv, env, expected, monkeypatch):
    if env is not None:
        monkeypatch.setenv("GRANULAR_PETSC_ARGV", env)
    r = run_script(ARGV_SCRIPT, tmp_path, args=argv)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == repr(expected)


CLAIM_SCRIPT = """
import granular
from granular import _runtime
from granular.flow2d import Newtonian, NoSlip, StokesFlow2D, StructuredGrid2D
before = _runtime.pending_options()
StokesFlow2D(StructuredGrid2D.rectangle(1.0, 1.0, 4, 4, periodic_x=True), Newtonian(1.0),
             {"south": NoSlip(), "north": NoSlip()}, body_force=(1.0, 0.0), pressure_reference=0.0,
             options_prefix="claimtest_")
print(before, _runtime.pending_options(), granular.get_option("snes_rtol", prefix="claimtest_"))
"""


def test_command_line_options_reach_petsc_only_when_recognised(tmp_path):
    # Without '--', an option waits for a solver of its prefix (or a request
    # by name); one nothing recognises, such as -log_view with a file, never
    # reaches PETSc, and its file is not written.
    log = tmp_path / "log.txt"
    argv = ["-claimtest_snes_rtol", "1e-9", "-log_view", f":{log}", "-o", "out"]
    r = run_script(CLAIM_SCRIPT, tmp_path, args=argv)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == ("['-claimtest_snes_rtol', '-log_view', '-o'] ['-log_view', '-o'] 1e-9")
    assert not log.exists()
    # After '--' PETSc takes all of it at start-up, -log_view included.
    r = run_script(CLAIM_SCRIPT, tmp_path, args=["--", "-claimtest_snes_rtol", "1e-9", "-log_view", f":{log}"])
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[] [] 1e-9"
    assert log.exists()


def test_bad_petsc_argv_switch_names_the_variable(tmp_path, monkeypatch):
    monkeypatch.setenv("GRANULAR_PETSC_ARGV", "maybe")
    r = run_script("import granular", tmp_path)
    assert r.returncode != 0 and "GRANULAR_PETSC_ARGV = 'maybe' is not a truth value" in r.stderr


def test_cli_refuses_unknown_flags_and_prints_its_version(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE + "[output]\nfile = 'default.h5'\n")
    with pytest.raises(SystemExit) as e:
        cli.main(["run", str(scene), "--ouput", "x.h5"])
    assert e.value.code == 2
    assert "unrecognized arguments: --ouput x.h5" in capsys.readouterr().err
    assert not (tmp_path / "default.h5").exists() and not (tmp_path / "x.h5").exists()
    with pytest.raises(SystemExit) as e:
        cli.main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"granular {granular.__version__}"
    # PETSc options: single-dash ones anywhere after the command, or all after '--'
    try:
        code, out, err = run_cli(capsys, "run", "--check", scene, "-snes_monitor", "-test_cli_ksp_type", "gmres")
        assert code == 0 and "a valid VerticalChute scene file" in out, err
        assert granular.get_option("test_cli_ksp_type") == "gmres" and granular.get_option("snes_monitor") == ""
        code, out, err = run_cli(capsys, "run", "--check", scene, "--", "-test_cli_rtol", "1e-9")
        assert code == 0 and granular.get_option("test_cli_rtol", type=float) == 1e-9
    finally:
        granular.clear_options(["test_cli_ksp_type", "snes_monitor", "test_cli_rtol"])
    for argv, message in (
        (["run", "--check", str(scene), "--", "gmres"], "must begin with an option name"),
        # with a '--', PETSc's options come after it only
        (["run", "--check", str(scene), "-snes_monitor", "--", "-x"], "unrecognized arguments: -snes_monitor"),
        # an option's value is the argument after it
        (["run", "--check", "-snes_monitor", str(scene)], "required: file"),
    ):
        with pytest.raises(SystemExit) as e:
            cli.main(argv)
        err = capsys.readouterr().err
        assert e.value.code == 2 and message in err, err
    # "--output" after "--" is PETSc's (its -output), not the command's
    try:
        code, out, err = run_cli(capsys, "run", "--check", scene, "--", "--output", "x.h5")
        assert code == 0 and granular.get_option("output") == "x.h5" and not (tmp_path / "x.h5").exists()
    finally:
        granular.clear_options("output")


# -- 5a. a case that kills its process ----------------------------------------------------------
CRASH_SWEEP = """
import json, os, signal, sys
from pathlib import Path
import numpy as np
import granular
from mpi4py import MPI
from granular.study import Sweep

folder, crash, how, retry = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3], sys.argv[4] == "retry"

def case(i):
    with open(folder / "ran.log", "a") as log:
        log.write(f"{i}\\n")
    if i == crash:
        if how == "exit":
            os._exit(1)
        os.kill(os.getpid(), signal.SIGSEGV)
    return granular.Result({"x": np.full(2, float(i))}, diagnostics={"twice": 2 * i})

table = Sweep(case, {"i": list(range(5))}, folder / "sweep.h5", progress=False, retry_failed=retry).run()
if MPI.COMM_WORLD.rank == 0:
    errors = [e if isinstance(e, str) else "" for e in table["error"]]
    print(json.dumps({"status": list(table["status"]), "error": errors}))
"""


def ran(folder: Path) -> list:
    log = folder / "ran.log"
    out = sorted(int(line) for line in log.read_text().split()) if log.exists() else []
    log.unlink(missing_ok=True)
    return out


def sweep_run(folder: Path, crash: int, how: str, ranks: int = 1, retry: bool = False):
    r = run_script(CRASH_SWEEP, folder, ranks=ranks, args=[folder, crash, how, "retry" if retry else "no"])
    table = json.loads(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 else None
    return r, table


@pytest.mark.parametrize("how", ["exit", "segfault"])
def test_case_that_kills_the_process_is_recorded_as_failed(tmp_path, how):
    r, _ = sweep_run(tmp_path, 2, how)
    assert r.returncode != 0
    assert ran(tmp_path) == [0, 1, 2]
    with h5py.File(tmp_path / "sweep.h5", "r") as f:
        assert sorted(f["cases"]) == sorted(case_key({"i": i}) for i in (0, 1))
    assert json.loads((tmp_path / "sweep.h5.lock").read_text())["running"][0]["parameters"] == {"i": 2}
    r, table = sweep_run(tmp_path, 2, how)
    assert r.returncode == 0, r.stderr
    assert ran(tmp_path) == [3, 4]  # the crashing case is not run again
    assert table["status"] == ["ok", "ok", "failed", "ok", "ok"]
    assert table["error"][2].startswith("ProcessDied: the process died while running this case")
    assert "retry_failed=True" in table["error"][2]
    assert not (tmp_path / "sweep.h5.lock").exists()
    r, table = sweep_run(tmp_path, 2, how)  # and again: nothing to do
    assert r.returncode == 0 and ran(tmp_path) == [] and table["status"][2] == "failed"


@needs_mpirun
def test_case_that_kills_a_rank_is_recorded_as_failed_under_mpi(tmp_path):
    # Rounds of two: (0, 1), (2, 3), (4). Case 3 kills rank 1 while rank 0
    # runs case 2: both are recorded, for which one crashed cannot be told.
    r, _ = sweep_run(tmp_path, 3, "exit", ranks=2)
    assert r.returncode != 0
    assert ran(tmp_path)[:2] == [0, 1]
    r, table = sweep_run(tmp_path, 3, "exit", ranks=2)
    assert r.returncode == 0, r.stderr
    assert ran(tmp_path) == [4]
    assert table["status"] == ["ok", "ok", "failed", "failed", "ok"]
    assert "or while one of the 1 cases running at the same time on other ranks did" in table["error"][2]
    assert '{"i": 3}' in table["error"][2] and '{"i": 2}' in table["error"][3]
    # Retried, each runs alone: case 2 finishes, case 3 crashes again...
    r, _ = sweep_run(tmp_path, 3, "exit", ranks=2, retry=True)
    assert r.returncode != 0 and ran(tmp_path) == [2, 3]
    # ... and is then known to be the one.
    r, table = sweep_run(tmp_path, 3, "exit", ranks=2)
    assert r.returncode == 0 and ran(tmp_path) == []
    assert table["status"] == ["ok", "ok", "ok", "failed", "ok"]
    assert table["error"][3].startswith("ProcessDied: the process died while running this case (")
    assert "at the same time" not in table["error"][3]


# -- 5b. one run at a time ----------------------------------------------------------------------
HOLD_SWEEP = """
import sys, time
from pathlib import Path
import numpy as np
import granular
from granular.study import Sweep

folder = Path(sys.argv[1])

def case(i):
    (folder / "holding").write_text("")
    while not (folder / "release").exists():
        time.sleep(0.05)
    return granular.Result({"x": np.zeros(2)}, diagnostics={"i": i})

print(Sweep(case, {"i": [0, 1]}, folder / "sweep.h5", progress=False).run()["status"].tolist())
"""


def test_second_run_on_a_sweep_file_is_refused_naming_the_first(tmp_path):
    script = tmp_path / "hold.py"
    script.write_text(textwrap.dedent(HOLD_SWEEP))
    first = subprocess.Popen(
        [sys.executable, str(script), str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=clean_env(),
    )
    try:
        while not (tmp_path / "holding").exists():
            assert first.poll() is None, first.communicate()
            time.sleep(0.05)
        calls = []

        def case(i):
            calls.append(i)
            return granular.Result({"x": np.zeros(2)}, diagnostics={"i": i})

        with pytest.raises(BlockingIOError) as e:
            Sweep(case, {"i": [0, 1]}, tmp_path / "sweep.h5", progress=False).run()
        message = str(e.value)
        assert f"{tmp_path / 'sweep.h5'} is in use" in message
        assert f"process {first.pid} on host {socket.gethostname()}" in message and "another file" in message
        assert calls == []
    finally:
        (tmp_path / "release").write_text("")
        out, err = first.communicate(timeout=HANG_DETECTOR_S)
    assert first.returncode == 0, err
    assert out.strip() == "['ok', 'ok']"
    assert not (tmp_path / "sweep.h5.lock").exists()
    table = Sweep(case, {"i": [0, 1]}, tmp_path / "sweep.h5", progress=False).run()
    assert calls == [] and table["status"].tolist() == ["ok", "ok"]


# -- 5c. stale results --------------------------------------------------------------------------
def scaled(i: int, scale: float = 1.0) -> Result:
    return Result({"x": np.full(2, scale * i)}, diagnostics={"value": scale * i})


def test_resuming_with_other_inputs_is_refused(tmp_path, monkeypatch):
    path = tmp_path / "s.h5"
    material = granular.materials.get("glass_beads")
    inputs = {"scale": 2.0, "material": material}
    Sweep(lambda i: scaled(i, 2.0), {"i": [0, 1]}, path, progress=False, inputs=inputs).run()
    calls = []

    def thrice(i):
        calls.append(i)
        return scaled(i, 3.0)

    with pytest.raises(ValueError) as e:
        Sweep(thrice, {"i": [0, 1]}, path, progress=False, inputs=dict(inputs, scale=3.0)).run()
    message = str(e.value)
    assert f"{path} was computed with other inputs than this sweep's" in message
    assert "scale: 2.0 in the file, now 3.0" in message and "material" not in message
    assert "fresh=True" in message and "another file" in message and calls == []
    with pytest.raises(ValueError, match=r"material: .* in the file, now \"other\""):
        Sweep(thrice, {"i": [0, 1]}, path, progress=False, inputs=dict(inputs, material="other")).run()
    with pytest.raises(ValueError, match=r"scale: 2.0 in the file, not given now"):
        Sweep(thrice, {"i": [0, 1]}, path, progress=False).run()
    monkeypatch.setattr(granular, "__version__", "0.0.0+other")
    with pytest.raises(ValueError, match=r"granular version: \".*\" in the file, now \"0.0.0\+other\""):
        Sweep(thrice, {"i": [0, 1]}, path, progress=False, inputs=inputs).run()
    monkeypatch.undo()
    table = Sweep(thrice, {"i": [0, 1]}, path, progress=False, inputs=dict(inputs, scale=3.0), fresh=True).run()
    assert calls == [0, 1] and table["value"].tolist() == [0.0, 3.0]
    # the same inputs again: resumed, nothing computed
    table = Sweep(thrice, {"i": [0, 1]}, path, progress=False, inputs=dict(inputs, scale=3.0)).run()
    assert calls == [0, 1]
    with h5py.File(path, "r+") as f:  # as an earlier granular wrote it
        del f.attrs["inputs"]
    with pytest.raises(ValueError, match="does not record the inputs its cases were computed with"):
        Sweep(thrice, {"i": [0, 1]}, path, progress=False, inputs=dict(inputs, scale=3.0)).run()
    with pytest.raises(ValueError, match=r"inputs\['solver'\] = .* cannot be recorded"):
        Sweep(thrice, {"i": [0]}, path, inputs={"solver": object()})


def test_sweep_file_with_a_changed_fixed_input_is_not_resumed(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    text = (
        '[sweep]\nscene = "VerticalChute"\noutput = "s.h5"\n[sweep.parameters]\nwall_friction = 0.53\n'
        "[sweep.solve]\nflow_rate = {rate}\n[sweep.grid]\nhalf_width = [0.01]\n"
    )
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(text.format(rate="150.0"))
    code, _, err = run_cli(capsys, "sweep", "--no-progress", sweep)
    assert code == 0, err
    first = io.make_sweep(io.read_sweep(sweep)).result(half_width=0.01)
    sweep.write_text(text.format(rate="300.0"))
    code, out, err = run_cli(capsys, "sweep", "--no-progress", sweep)
    assert code == 2 and out == ""
    assert "[sweep.solve] flow_rate: 150.0 in the file, now 300.0" in err and "--fresh" in err, err
    code, _, err = run_cli(capsys, "sweep", "--no-progress", "--fresh", sweep)
    assert code == 0, err
    again = io.make_sweep(io.read_sweep(sweep)).result(half_width=0.01)
    assert first.diagnostics["flow_rate"] == pytest.approx(150.0, rel=1e-12)
    assert again.diagnostics["flow_rate"] == pytest.approx(300.0, rel=1e-12)


# -- 5d. damaged sweep files --------------------------------------------------------------------
READ_FLIPPED = r"""
import json, shutil, sys
from pathlib import Path
import granular
from granular.study import Sweep
sys.path.insert(0, sys.argv[2])
from test_reliability import same

folder = Path(sys.argv[1])
original = Sweep(lambda i: None, {"i": [0, 1, 2]}, folder / "sweep.h5")
table, results = original.table(), {i: original.result(i=i) for i in (0, 2)}
data = (folder / "sweep.h5").read_bytes()
for offset, value in json.loads((folder / "flips.json").read_text()):
    changed = bytearray(data)
    changed[offset] = value
    target = folder / "flipped.h5"
    target.write_bytes(changed)
    print(json.dumps({"offset": offset, "start": True}), flush=True)
    sweep = Sweep(lambda i: None, {"i": [0, 1, 2]}, target)
    try:
        got = sweep.table()
        back = {i: sweep.result(i=i) for i in (0, 2)}
        kind = "same" if got.equals(table) and all(same(back[i], results[i]) for i in back) else "different"
        outcome = {"kind": kind}
    except Exception as err:
        outcome = {"kind": "error", "type": type(err).__name__, "value_error": isinstance(err, ValueError),
                   "named": str(target) in str(err), "message": str(err)[:300]}
    print(json.dumps(dict(outcome, offset=offset)), flush=True)
"""


def failing_case(i: int) -> Result:
    if i == 1:
        raise ValueError("no flow at i = 1")
    return make_result()


def test_damaged_sweep_file_raises_corrupt_file_error_and_never_hangs(tmp_path):
    path = tmp_path / "sweep.h5"
    table = Sweep(failing_case, {"i": [0, 1, 2]}, path, progress=False).run()
    assert table["status"].tolist() == ["ok", "failed", "ok"]
    data = path.read_bytes()
    heap = _heap_object_size_offsets(data)
    assert len(heap) >= 10
    flips = {off: 204 for off in heap if data[off] != 204}  # HDF5 loops forever on some of these
    with h5py.File(path, "r") as f:
        for key in (case_key({"i": 0}), case_key({"i": 2})):
            for group in ("fields", "grid", "history"):
                for ds in f[f"cases/{key}/{group}"].values():
                    flips[data_offset(ds) + 1] = data[data_offset(ds) + 1] ^ 0x5A
    (tmp_path / "flips.json").write_text(json.dumps(sorted(flips.items())))
    try:
        run = subprocess.run(
            [sys.executable, "-c", READ_FLIPPED, str(tmp_path), str(Path(__file__).parent)],
            capture_output=True,
            text=True,
            env=clean_env(),
            timeout=HANG_DETECTOR_S,
        )
    except subprocess.TimeoutExpired as err:
        out = err.stdout or b""
        lines = (out.decode() if isinstance(out, bytes) else out).splitlines()
        pytest.fail(f"a read hung: the last one started was {lines[-1] if lines else 'the first'}")
    assert run.returncode == 0, run.stderr[-2000:]
    outcomes = [json.loads(line) for line in run.stdout.splitlines() if '"start"' not in line]
    assert len(outcomes) == len(flips)
    assert not [o for o in outcomes if o["kind"] != "error"], "a damaged file was read without an error"
    unclear = [o for o in outcomes if not (o["type"] == "CorruptFileError" and o["named"])]
    assert not unclear, unclear


def test_sweep_readers_refuse_links_and_altered_results(tmp_path):
    path = tmp_path / "sweep.h5"
    sweep = Sweep(failing_case, {"i": [0, 1, 2]}, path, progress=False)
    sweep.run()
    key = case_key({"i": 0})
    with h5py.File(path, "r") as f:
        assert f[f"cases/{key}/fields/u"].fletcher32 and f[f"cases/{key}"].attrs["checksum"].startswith("sha256:")
    assert same(sweep.result(i=0), make_result(), created=False)
    linked = tmp_path / "linked.h5"
    shutil.copy(path, linked)
    with h5py.File(linked, "r+") as f:
        f["cases/elsewhere"] = h5py.ExternalLink("sweep.h5", f"/cases/{key}")
    with pytest.raises(CorruptFileError, match=r"linked\.h5 is corrupted: /cases/elsewhere is a ExternalLink"):
        Sweep(failing_case, {"i": [0, 1, 2]}, linked).table()
    altered = tmp_path / "altered.h5"
    shutil.copy(path, altered)
    with h5py.File(altered, "r+") as f:
        f[f"cases/{key}/diagnostics"].attrs["flow_rate"] = 0.3
    with pytest.raises(CorruptFileError, match=r"altered\.h5 is corrupted: its contents do not match the checksum"):
        Sweep(failing_case, {"i": [0, 1, 2]}, altered).result(i=0)
    before = linked.read_bytes()
    with pytest.raises(CorruptFileError, match=r"linked\.h5 is corrupted"):  # resuming reads it as carefully
        Sweep(failing_case, {"i": [0, 1, 2, 3]}, linked, progress=False).run()
    assert linked.read_bytes() == before


# -- 6. XDMF checksums --------------------------------------------------------------------------
def test_xdmf_view_datasets_carry_checksums(tmp_path):
    s, t = np.meshgrid(np.linspace(0.0, 1.0, 4), np.linspace(0.0, 2.0, 3))
    vertices = np.stack([s, t], axis=-1)
    result = Result(
        {"u": np.ones((2, 3)), "v": np.zeros((2, 3)), "p": np.arange(12.0).reshape(3, 4)}, grid={"vertices": vertices}
    )
    h5, _ = io.save_xdmf(result, tmp_path / "flow")
    with h5py.File(h5, "r") as f:
        datasets = []
        f["xdmf"].visititems(lambda name, obj: datasets.append(obj) if isinstance(obj, h5py.Dataset) else None)
        assert {d.name for d in datasets} >= {
            "/xdmf/points",
            "/xdmf/connectivity",
            "/xdmf/cell/u",
            "/xdmf/node/p",
            "/xdmf/cell/velocity",
        }
        assert all(d.fletcher32 for d in datasets)
        offset = data_offset(f["xdmf/cell/u"]) + 2
    with open(h5, "r+b") as fh:
        fh.seek(offset)
        byte = fh.read(1)
        fh.seek(offset)
        fh.write(bytes([byte[0] ^ 0xFF]))
    with h5py.File(h5, "r") as f, pytest.raises(OSError):
        f["xdmf/cell/u"][()]


# -- 7. sys.exit on one rank of several -----------------------------------------------------------
EXIT_ON_ONE_RANK = """
import sys
import contextlib
import granular
from mpi4py import MPI

comm = MPI.COMM_WORLD
how = sys.argv[1]
if how == "fails":
    if comm.rank == 1:
        with contextlib.suppress(KeyError):  # left by the SystemExit, not caught by it
            sys.exit(3)
    comm.barrier()
    sys.stdout.write(f"rank {comm.rank} went on\\n")  # one write: lines of two ranks do not interleave
    sys.stdout.flush()
else:  # a SystemExit caught and handled, then exit status 0 (as pytest ends: raise SystemExit(0))
    def attempt():
        try:
            sys.exit(2)
        except SystemExit:
            return "handled"
    assert attempt() == "handled"
    comm.barrier()
    sys.stdout.write(f"rank {comm.rank} went on\\n")  # one write: lines of two ranks do not interleave
    sys.stdout.flush()
    if comm.rank == 1:
        sys.exit(0)
    raise SystemExit(0)
"""


@needs_mpirun
def test_exit_with_an_error_status_on_one_rank_aborts_the_job(tmp_path):
    r = run_script(EXIT_ON_ONE_RANK, tmp_path, ranks=2, args=["fails"])
    assert r.returncode != 0
    assert "granular: exit status 3 (sys.exit) on rank 1 of 2: aborting the MPI job" in r.stderr
    assert "rank 0 went on" not in r.stdout


@needs_mpirun
def test_exit_with_status_zero_and_handled_exits_stay_normal(tmp_path):
    r = run_script(EXIT_ON_ONE_RANK, tmp_path, ranks=2, args=["normal"])
    assert r.returncode == 0, r.stderr
    assert "rank 0 went on" in r.stdout and "rank 1 went on" in r.stdout
    assert "aborting" not in r.stderr and "MPI_ABORT" not in r.stderr


# -- 8. XDMF and report figures through temporary files made exclusively ------------------------
def flow_result() -> Result:
    s, t = np.meshgrid(np.linspace(0.0, 1.0, 4), np.linspace(0.0, 2.0, 3))
    return Result(
        {"u": np.ones((2, 3)), "v": np.zeros((2, 3)), "p": np.arange(12.0).reshape(3, 4)},
        grid={"vertices": np.stack([s, t], axis=-1)},
    )


def test_xdmf_writer_never_follows_links_planted_at_temporary_names(tmp_path, monkeypatch):
    h5 = flow_result().save(tmp_path / "flow.h5")
    h5.chmod(0o640)
    victims = {}
    for name in ("flow.h5", "flow.xdmf"):  # the names earlier versions wrote to, planted as links
        victims[name] = tmp_path / f"victim-{name}"
        victims[name].write_text("precious")
        (tmp_path / f"{name}.tmp-{os.getpid()}").symlink_to(victims[name])
    xdmf = io.write_xdmf(h5)
    assert all(v.read_text() == "precious" for v in victims.values())
    for name in ("flow.h5", "flow.xdmf"):  # the planted links are left, nothing else
        assert temporaries(tmp_path, name) == [f"{name}.tmp-{os.getpid()}"]
        assert (tmp_path / f"{name}.tmp-{os.getpid()}").is_symlink()
    assert not h5.is_symlink() and h5.stat().st_mode & 0o777 == 0o640  # renewed in place, mode kept
    with h5py.File(h5, "r") as f:
        assert "xdmf/cell/velocity" in f and f["xdmf/node/p"][()].tolist() == list(np.arange(12.0))
    assert same(load(h5), flow_result(), created=False)
    assert xdmf.read_text().startswith('<?xml version="1.0" encoding="utf-8"?>') and "flow.h5:/xdmf" in xdmf.read_text()
    # A failing renewal leaves the result file as it was and no temporary file.
    before = h5.read_bytes()
    monkeypatch.setattr(granular.io.xdmf, "_add_view", lambda f, path: (_ for _ in ()).throw(RuntimeError("full")))
    with pytest.raises(RuntimeError, match="full"):
        io.write_xdmf(h5)
    assert h5.read_bytes() == before
    assert temporaries(tmp_path, "flow.h5") == [f"flow.h5.tmp-{os.getpid()}"]


def test_report_figures_are_written_atomically(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from granular.laws_report import evaluate_laws, plot_laws
    from granular.study import solver_maps

    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    png = tmp_path / "laws.png"
    png.symlink_to(victim)
    (tmp_path / f"laws.png.tmp-{os.getpid()}").symlink_to(victim)
    laws = evaluate_laws("glass_beads", n=20)
    assert plot_laws(laws, png) == png
    assert not png.is_symlink() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert victim.read_text() == "precious"
    before = png.read_bytes()
    real = Figure.savefig

    def failing(self, fname, **kwargs):
        fname.write(b"\x89PNG half")
        raise RuntimeError("disk full")

    monkeypatch.setattr(Figure, "savefig", failing)
    with pytest.raises(RuntimeError, match="disk full"):
        plot_laws(laws, png)
    assert png.read_bytes() == before and temporaries(tmp_path, "laws.png") == [f"laws.png.tmp-{os.getpid()}"]
    # The solver maps' figures: the same route, and closed in pyplot either way.
    import matplotlib.pyplot as plt

    fig = plt.figure()
    with pytest.raises(RuntimeError, match="disk full"):
        solver_maps._save_figure(plt, fig, tmp_path / "map.png")
    assert not plt.fignum_exists(fig.number) and not (tmp_path / "map.png").exists()
    monkeypatch.setattr(Figure, "savefig", real)
    fig = plt.figure()
    (tmp_path / "map.png").symlink_to(victim)
    solver_maps._save_figure(plt, fig, tmp_path / "map.png")
    assert not plt.fignum_exists(fig.number) and victim.read_text() == "precious"
    assert (tmp_path / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
