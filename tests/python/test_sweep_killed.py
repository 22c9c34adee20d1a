"""A sweep under mpirun -n 2 killed half-way (SIGKILL of the whole job) and
run again: the finished rounds are kept, only the rest is computed."""

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest
from mpi4py import MPI

from test_examples import clean_env

WORKER = Path(__file__).with_name("sweep_worker.py")
pytestmark = [
    pytest.mark.skipif(MPI.COMM_WORLD.Get_size() > 1, reason="launches its own mpirun"),
    pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found"),
    pytest.mark.slow,
    pytest.mark.mpi,
]


def kill_all(marker: str) -> int:
    """SIGKILL every process whose command line contains `marker`; how many
    were still there."""
    found = 0
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit() or int(proc.name) == os.getpid():
            continue
        try:
            cmdline = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if marker in cmdline:
            found += 1
            try:
                os.kill(int(proc.name), signal.SIGKILL)
            except ProcessLookupError:
                pass
    return found


def launch(folder: Path) -> subprocess.Popen:
    return subprocess.Popen(
        ["mpirun", "-n", "2", sys.executable, str(WORKER), str(folder)],
        env=clean_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def test_killed_and_resumed(tmp_path):
    first = launch(tmp_path)
    # Rounds of 2 cases: (0, 1) and (2, 3) finish and are recorded before
    # cases 4 and 5 start and block. Wait for both to block (or the job to die).
    while not all((tmp_path / f"blocked_{i}").exists() for i in (4, 5)):
        assert first.poll() is None, first.communicate()
        time.sleep(0.05)
    # Kill the whole job: mpirun and its ranks (Open MPI puts the ranks in
    # their own process groups, so kill every process of this sweep; zombies
    # keep their command line until reaped, hence "until none is left").
    os.killpg(first.pid, signal.SIGKILL)
    first.wait()
    while kill_all(str(tmp_path)):
        time.sleep(0.05)
    with h5py.File(tmp_path / "sweep.h5", "r") as f:
        assert len(f["cases"]) == 4  # the two finished rounds survived the kill
    for i in range(8):
        (tmp_path / f"computed_{i}").unlink(missing_ok=True)
    (tmp_path / "release").write_text("")
    second = launch(tmp_path)
    out, err = second.communicate()
    assert second.returncode == 0, err
    assert "cases 8 ok 8" in out
    # Only the cases the kill lost were computed again.
    assert sorted(int(p.name.split("_")[1]) for p in tmp_path.glob("computed_*")) == [4, 5, 6, 7]
    with h5py.File(tmp_path / "sweep.h5", "r") as f:
        assert len(f["cases"]) == 8
