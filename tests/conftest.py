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


def start_ipmpi(args, ranks=1):
    """Start `ipmpi args` on `ranks` ranks in the background (Popen; stderr and stdout piped, text)."""
    env = dict(os.environ, **MPI_ENV)
    return subprocess.Popen(command(args, ranks), env=env, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)


def wait_for_steps(proc, timeout=120):
    """Read a started run's progress lines until it is stepping; returns the lines read."""
    import time
    t0 = time.time()
    lines = []
    while time.time() - t0 < timeout:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if line.startswith("step"):
            return lines
    raise AssertionError("the run never started stepping:\n" + "".join(lines))


@pytest.fixture(scope="session")
def warm_cache(tmp_path_factory):
    """Compile the kernels once, before tests start several ranks at once (an output of this session's
    own: an output belongs to one run, and test sessions may run side by side)."""
    import fcntl
    out = tmp_path_factory.mktemp("warm") / "warm.h5"
    # make test runs two test files at a time (pytest-xdist): one worker compiles, the other waits for it and
    # then finds the cache warm (the lock file is in the directory the workers' temporary roots share)
    with open(tmp_path_factory.getbasetemp().parent / "ipmpi-warm-cache.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        run_ipmpi(["sod", "--set", "run.t_end=1e-4", "--set", "grid.h=0.01", "--out", out, "--quiet"], check=0)
    return True


def gas_box_deck(path, boxes, t_end=0.3, h=0.025, hi=(1.0, 1.0), geometry="planar", extra=""):
    """Write a deck of ideal gas (gamma 1.4) in `boxes`, [(lo, hi, rho, p), ...] painted in order, on the
    grid [0, hi] with walls (an axis on r = 0 when axisymmetric); `extra` is more TOML (tables) to add.
    Returns the path."""
    lines = ["[run]", f"t_end = {t_end!r}", "snapshots = 1", "[grid]", f'geometry = "{geometry}"',
             "lo = [0.0, 0.0]", f"hi = [{hi[0]!r}, {hi[1]!r}]", f"h = {h!r}", extra,
             "[materials.gas]", 'eos = "ideal_gas"', "gamma = 1.4"]
    for lo, top, rho, p in boxes:
        lines += ["[[regions]]", 'material = "gas"', 'shape = "box"', f"lo = [{lo[0]!r}, {lo[1]!r}]",
                  f"hi = [{top[0]!r}, {top[1]!r}]", f"rho = {rho!r}", f"p = {p!r}"]
    Path(path).write_text("\n".join(lines) + "\n")
    return path


def last_snapshots_by_rank(tmp_path, args, ranks=(1, 2, 3), tag="run"):
    """Run `ipmpi args --out ...` on each rank count; returns {ranks: particle fields of the last snapshot}."""
    from ipmpi.diagnostics.compare import read_snapshot
    got = {}
    for n in ranks:
        out = tmp_path / f"{tag}{n}.h5"
        run_ipmpi([*args, "--out", out, "--quiet"], ranks=n, check=0)
        got[n] = read_snapshot(out, -1)[2]
    return got


def assert_id_matched(pa, pb, keys, rel, label="", select=None):
    """Two runs' particles, matched by id, agree to rel of each field's largest value (over pa); select(pa sorted
    by id) -> a mask limits the comparison to those particles."""
    import numpy as np
    oa, ob = np.argsort(pa["id"]), np.argsort(pb["id"])
    assert np.array_equal(pa["id"][oa], pb["id"][ob]), label
    keep = select({k: v[oa] for k, v in pa.items()}) if select is not None else slice(None)
    for k in keys:
        scale = np.abs(pa[k]).max()
        np.testing.assert_allclose(pb[k][ob][keep], pa[k][oa][keep], rtol=0, atol=rel * scale,
                                   err_msg=f"{k} {label}")

