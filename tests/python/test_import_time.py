"""`import granular` stays light: the heavy optional packages (scipy,
matplotlib, pandas, and h5py, xarray, meshio) load only when a function that
needs them runs, and the subpackages io and study load on first use.

Each check runs in a fresh interpreter (modules the test process already
loaded would hide an import). No test asserts on time: what is measured is
which modules a plain import loads.
"""

import os
import subprocess
import sys

HEAVY = ("scipy", "matplotlib", "pandas")
OPTIONAL = ("h5py", "xarray", "meshio", "tqdm")


def run_python(code):
    env = dict(os.environ)
    # A child of an mpirun rank must not try to join that job.
    for k in list(env):
        if k.startswith(("OMPI_COMM_WORLD", "PMIX_", "OMPI_MCA_orte", "OMPI_MCA_ess")):
            env.pop(k)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip().splitlines()[-1]


def test_import_loads_no_heavy_module():
    out = run_python(f"import granular; import sys; print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    assert out == "[]", f"import granular loaded {out}: import them inside the functions that use them"


def test_import_loads_no_optional_io_module():
    out = run_python(f"import granular; import sys; print(sorted(m for m in {OPTIONAL!r} if m in sys.modules))")
    assert out == "[]", f"import granular loaded {out}: import them inside the functions that use them"


def test_io_and_study_are_attributes_loaded_on_first_use():
    out = run_python(
        "import sys, granular; "
        "before = [m for m in ('granular.io', 'granular.study') if m in sys.modules]; "
        "granular.io.save_xdmf; granular.io.read_scene; granular.study.Sweep; "
        "print(before, 'io' in dir(granular))"
    )
    assert out == "[] True"


def test_version_without_h5py():
    # __version__ comes from the native module, not from info() (which imports h5py).
    out = run_python("import sys, granular; print(granular.__version__ == granular.info()['version'])")
    assert out == "True"


def test_singleton_processes_start_mpi_without_probing_ucx():
    from granular._mpi_start import SINGLETON, choose_singleton_layer, forget_singleton_layer

    env = {"HOME": "/root"}
    assert choose_singleton_layer(env) and env["OMPI_MCA_pml"] == "ob1"
    assert env["OMPI_MCA_ess_singleton_isolated"] == "1" and env["OMPI_MCA_btl"] == "self"
    forget_singleton_layer(env)
    assert env == {"HOME": "/root"}
    for launched in ({"OMPI_COMM_WORLD_SIZE": "2"}, {"PMIX_RANK": "0"}, {"SLURM_PROCID": "1"}):
        assert not choose_singleton_layer(launched) and not set(SINGLETON) & set(launched)
    # The user's own choices stay, whatever their case, and are not removed after.
    chosen = {"OMPI_MCA_pml": "ucx", "ompi_mca_btl": "self,vader"}
    assert choose_singleton_layer(chosen) and chosen["OMPI_MCA_pml"] == "ucx" and "OMPI_MCA_btl" not in chosen
    assert chosen["OMPI_MCA_ess_singleton_isolated"] == "1"
    forget_singleton_layer(chosen)
    assert chosen == {"OMPI_MCA_pml": "ucx", "ompi_mca_btl": "self,vader"}
    # A plain `import granular` in a fresh serial process takes them, and
    # leaves no trace for the processes it launches.
    out = run_python(
        "import os, granular, mpi4py; "
        "print([os.environ.get(k) for k in ('OMPI_MCA_pml', 'OMPI_MCA_btl', 'OMPI_MCA_ess_singleton_isolated')])"
    )
    assert out == "[None, None, None]"
