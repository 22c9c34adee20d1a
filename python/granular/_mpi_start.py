"""Open MPI's start-up for a process that no launcher started (a serial
``python study.py``: an MPI "singleton").

A singleton's MPI_Init in Open MPI probes its UCX point-to-point layer
(about 0.2 s, of no use to a job of one process) and starts a supporting
daemon so that the process could spawn others later (0.1-0.2 s more on a
busy machine). There, and only there (no launcher's variables), each of
SINGLETON that the environment does not choose itself is set: the ob1
layer, the shared-nothing "self" transport, and no daemon (an isolated
singleton cannot MPI_Comm_spawn; set OMPI_MCA_ess_singleton_isolated=0 to
have one that can). Jobs started by mpirun, mpiexec or srun keep Open MPI's
own choices. MPI implementations other than Open MPI ignore the variables.
Must run before mpi4py's MPI module is imported.
"""

from __future__ import annotations

import os
from typing import MutableMapping, Optional

#: Variables a launcher sets in every process of a job it starts.
LAUNCHER_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "SLURM_PROCID")


#: What a singleton is started with: Open MPI's variable -> value.
SINGLETON = {"OMPI_MCA_pml": "ob1", "OMPI_MCA_btl": "self", "OMPI_MCA_ess_singleton_isolated": "1"}


def choose_singleton_layer(environ: Optional[MutableMapping[str, str]] = None) -> bool:
    """Sets, in ``environ`` (default os.environ) of a process no launcher
    started, each variable of SINGLETON the environment does not set
    (whatever its case); returns whether it set any."""
    env = os.environ if environ is None else environ
    if any(name in env for name in LAUNCHER_VARIABLES):
        return False
    chosen = {name.upper() for name in env}
    missing = {name: value for name, value in SINGLETON.items() if name.upper() not in chosen}
    env.update(missing)
    return bool(missing)


def forget_singleton_layer(environ: Optional[MutableMapping[str, str]] = None) -> None:
    """Removes the choices again once MPI has started, so that the programs
    this process launches (an mpirun of its own) make theirs."""
    env = os.environ if environ is None else environ
    for name, value in SINGLETON.items():
        if env.get(name) == value:
            del env[name]
