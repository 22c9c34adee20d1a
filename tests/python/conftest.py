"""Fixtures shared by the Python tests. Under mpirun every rank runs every
test, so files that ranks must share live in a directory made by rank 0."""

import shutil
import tempfile
from pathlib import Path

import pytest
from mpi4py import MPI


@pytest.fixture(scope="module")
def shared_root(request):
    comm = MPI.COMM_WORLD
    prefix = f"granular-{request.module.__name__}-"
    root = tempfile.mkdtemp(prefix=prefix) if comm.rank == 0 else None
    root = Path(comm.bcast(root, root=0))
    yield root
    comm.Barrier()  # no rank is still reading when rank 0 removes the files
    if comm.rank == 0:
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture
def shared_dir(shared_root, request):
    """One directory per test, the same path on every rank."""
    return shared_root / request.node.name.replace("[", "_").replace("]", "")


@pytest.fixture
def foreign_files(shared_dir):
    """An HDF5 file that is not the project's and a text file, on every rank."""
    import h5py
    import numpy as np

    comm = MPI.COMM_WORLD
    plain, text = shared_dir / "plain.h5", shared_dir / "notes.txt"
    if comm.rank == 0:
        shared_dir.mkdir(parents=True)
        with h5py.File(plain, "w") as f:
            f["u"] = np.zeros(3)
        text.write_text("not hdf5")
    comm.Barrier()
    return plain, text


@pytest.fixture(scope="session")
def solved_silo():
    """The default granular.Silo on 8 x 40 cells, solved once for the
    session and shared by the modules that only read it (test_silo,
    test_silo_diagnostics): the scene, its Result and the warnings the
    solve gave."""
    import warnings

    from granular.scenes.silo import Silo

    silo = Silo(cells=(8, 40))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = silo.solve()
    return silo, r, caught


@pytest.fixture(scope="session")
def solved_flat_bottom_silo():
    """The default granular.FlatBottomSilo on (3, 6, 40) cells, solved once
    for the session and shared by the modules that only read it
    (test_flat_bottom_silo, test_silo_diagnostics): the scene, its Result
    and the warnings the solve gave."""
    import warnings

    from granular.scenes.flat_bottom_silo import FlatBottomSilo

    silo = FlatBottomSilo(cells=(3, 6, 40))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = silo.solve()
    return silo, r, caught
