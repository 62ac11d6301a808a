"""Shared helpers: run ipmpi as users do (the console script, under mpirun for N > 1)."""
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
from ipmpi.launch import MPI_ENV, command  # noqa: E402  (one place for the MPI settings)


def run_ipmpi(args, ranks=1, cwd=None, timeout=900, check=None):
    """Run `ipmpi args` on `ranks` ranks; returns the CompletedProcess (stdout, stderr as text)."""
    env = dict(os.environ, **MPI_ENV)
    cmd = command(args, ranks)
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    if check is not None and proc.returncode != check:
        raise AssertionError(f"{' '.join(cmd)} exited {proc.returncode}, expected {check}\n"
                             f"stdout:\n{proc.stdout[-3000:]}\nstderr:\n{proc.stderr[-3000:]}")
    return proc


@pytest.fixture(scope="session")
def warm_cache():
    """Compile the kernels once, before tests start several ranks at once."""
    run_ipmpi(["sod", "--set", "run.t_end=1e-4", "--set", "grid.h=0.01", "--out", "/tmp/ipmpi_warm.h5", "--quiet"],
              check=0)
    return True
