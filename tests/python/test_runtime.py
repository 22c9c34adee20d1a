"""Package set-up: import with and without mpirun, PETSc initialised once on
mpi4py's MPI, options from Python and the command line, errors, info."""

import os
import subprocess
import sys

import pytest
from mpi4py import MPI

import granular
from granular import _cpp


def run_python(code, *args):
    env = dict(os.environ)
    # A child of an mpirun rank must not try to join that job.
    for k in list(env):
        if k.startswith(("OMPI_COMM_WORLD", "PMIX_", "OMPI_MCA_orte", "OMPI_MCA_ess")):
            env.pop(k)
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=env, timeout=None)


def test_info_keys():
    i = granular.info()
    for key in ("version", "petsc", "sundials", "eigen", "mpi", "petsc_config"):
        assert key in i and i[key]
    assert i["version"] == granular.__version__
    cfg = i["petsc_config"]
    assert cfg["index_bits"] in (32, 64)
    assert "double" in cfg["scalar_type"]
    assert isinstance(cfg["external_packages"], list)


def test_petsc_on_mpi4py_world():
    assert _cpp.core.is_initialized()
    assert _cpp.core.world_size() == MPI.COMM_WORLD.Get_size()
    assert _cpp.core.world_rank() == MPI.COMM_WORLD.Get_rank()
    granular._runtime.initialize()  # a second call does nothing
    assert _cpp.core.world_size() == MPI.COMM_WORLD.Get_size()


def test_options_dict_with_prefix():
    granular.set_options({"snes_rtol": 1e-9, "ksp_type": "gmres", "snes_monitor": True}, prefix="test_silo_")
    assert granular.get_option("ksp_type", prefix="test_silo_") == "gmres"
    assert granular.get_option("snes_rtol", prefix="test_silo_", type=float) == pytest.approx(1e-9)
    assert granular.get_option("-test_silo_snes_monitor") == ""
    assert granular.get_option("ksp_type") is None  # scoped by the prefix
    granular.clear_options(["snes_rtol", "ksp_type", "snes_monitor"], prefix="test_silo_")
    assert granular.get_option("ksp_type", prefix="test_silo_") is None
    with pytest.raises(ValueError, match="prefix"):
        granular.set_options({"a": 1}, prefix="-bad")


def test_petsc_error_carries_petsc_message():
    granular.set_options({"test_count": "twelve"})
    with pytest.raises(granular.PETScError, match="twelve") as e:
        granular.get_option("test_count", type=int)
    assert isinstance(e.value, granular.GranularError)
    assert "PetscOptionsGetInt" in str(e.value)
    granular.clear_options("test_count")


@pytest.mark.skipif(MPI.COMM_WORLD.Get_size() > 1, reason="spawns a serial interpreter")
def test_import_without_mpirun_and_command_line_options():
    r = run_python("import granular; print(granular.get_option('test_cli_value', type=int))", "-test_cli_value", "42")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "42"


def test_sundials_error_carries_sundials_message():
    with pytest.raises(granular.SUNDIALSError, match="KIN_ILL_INPUT") as e:
        _cpp.core.provoke_sundials_error()
    assert "uscale = NULL illegal" in str(e.value)  # KINSOL's own message
    assert isinstance(e.value, granular.GranularError)
