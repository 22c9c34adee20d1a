"""Open MPI's start-up for a process that no launcher started (a serial
``python study.py``: an MPI "singleton").

Open MPI probes its UCX point-to-point layer at MPI_Init, which takes about
0.2 s of the 0.37 s that ``import granular`` spends initialising MPI on one
process, and is of no use to a job of one process. There, and only there
(no launcher's variables, no user choice of ``OMPI_MCA_pml``), the ob1 layer
is chosen instead: MPI starts in half the time. Jobs started by mpirun,
mpiexec or srun keep Open MPI's own choice. MPI implementations other than
Open MPI ignore the variable. Must run before mpi4py's MPI module is
imported.
"""

from __future__ import annotations

import os
from typing import MutableMapping, Optional

#: Variables a launcher sets in every process of a job it starts.
LAUNCHER_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "SLURM_PROCID")


def choose_singleton_layer(environ: Optional[MutableMapping[str, str]] = None) -> bool:
    """Sets OMPI_MCA_pml=ob1 in ``environ`` (default os.environ) for a
    process no launcher started and whose environment chooses no pml;
    returns whether it did."""
    env = os.environ if environ is None else environ
    if any(name in env for name in LAUNCHER_VARIABLES):
        return False
    if any(name.upper() == "OMPI_MCA_PML" for name in env):
        return False
    env["OMPI_MCA_pml"] = "ob1"
    return True


def forget_singleton_layer(environ: Optional[MutableMapping[str, str]] = None) -> None:
    """Removes the choice again once MPI has started, so that the programs
    this process launches (an mpirun of its own) make theirs."""
    env = os.environ if environ is None else environ
    if env.get("OMPI_MCA_pml") == "ob1":
        del env["OMPI_MCA_pml"]
