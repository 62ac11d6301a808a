"""Starting ipmpi runs from scripts: the project's tests, verification and scaling drivers.

One place for the MPI environment the project's own scripts need on a
workstation or in a container (CONTRACT.md "Set-up": running as root, more
ranks than cores, Open MPI 4.1 and 5 spellings), and for the launch command.
A user on an HPC system passes the site's launcher instead (``--launcher srun``).
"""
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

MPI_ENV = {
    "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
    "OMPI_MCA_btl_vader_single_copy_mechanism": "none", "OMPI_MCA_rmaps_base_oversubscribe": "1",
    "PRTE_MCA_rmaps_default_mapping_policy": ":oversubscribe", "OMPI_MCA_btl": "self,vader",
    "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
}

IPMPI = str(Path(sys.executable).parent / "ipmpi")


def mpi_env(extra=None):
    """os.environ plus the MPI settings (the caller's own values win)."""
    env = dict(MPI_ENV)
    env.update(os.environ)
    env.update(extra or {})
    return env


def command(args, ranks=1, launcher="mpirun"):
    """The command line that runs `ipmpi args` on `ranks` ranks.

    launcher: "mpirun" (adds --oversubscribe), "srun", or any command taking
    ``-n N`` (a string is split on spaces); ranks == 1 with mpirun runs the
    console script directly (a singleton MPI job)."""
    cmd = [IPMPI] + [str(a) for a in args]
    if launcher == "mpirun":
        if ranks == 1:
            return cmd
        return [shutil.which("mpirun") or "mpirun", "--oversubscribe", "-n", str(ranks)] + cmd
    if launcher == "srun":
        return ["srun", "-n", str(ranks)] + cmd
    return launcher.split() + ["-n", str(ranks)] + cmd


def run(args, ranks=1, launcher="mpirun", timeout=None, env=None, cwd=None):
    """Run ipmpi; returns (CompletedProcess, wall seconds)."""
    t0 = time.time()
    proc = subprocess.run(command(args, ranks, launcher), env=env or mpi_env(), cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)
    return proc, time.time() - t0
