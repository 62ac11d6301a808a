"""Checkpoint and restart, clean stops by wall clock and signals, and a run killed mid-write (issue 4)."""
import os
import signal
import subprocess

import h5py
import numpy as np
import pytest

from conftest import MPI_ENV, run_ipmpi, start_ipmpi, wait_for_steps
from ipmpi.diagnostics.compare import read_ledger, read_snapshot
from ipmpi.launch import command

FIELDS = ("z", "r", "u", "v", "rho", "e", "q", "mass")
SEDOV = ["sedov_cylindrical", "--set", "grid.h=0.02", "--set", "run.snapshots=1", "--quiet"]


def _by_id(path, index=-1):
    _, attrs, parts = read_snapshot(path, index)
    order = np.argsort(parts["id"])
    return attrs, {k: parts[k][order] for k in FIELDS + ("id",)}


def _diff(a, b):
    (sa, pa), (sb, pb) = _by_id(a), _by_id(b)
    assert sa["step"] == sb["step"] and np.array_equal(pa["id"], pb["id"])
    return max(float(np.abs(pa[k] - pb[k]).max()) for k in FIELDS), float(sa["time"]) - float(sb["time"])


@pytest.mark.parametrize("ranks", [1, 2])
def test_restart_on_the_same_ranks_is_bitwise(tmp_path, warm_cache, ranks):
    """100 steps straight = 50 steps, checkpoint, restart, 50 steps: bit for bit."""
    full, part = tmp_path / "full.h5", tmp_path / "part.h5"
    run_ipmpi(SEDOV + ["--set", "run.max_steps=100", "--out", full], ranks=ranks, check=0)
    run_ipmpi(SEDOV + ["--set", "run.max_steps=50", "--set", "run.checkpoint_every_steps=50", "--out", part],
              ranks=ranks, check=0)
    chk = tmp_path / "part.chk000000050.h5"
    with h5py.File(chk, "r") as f:
        assert f.attrs["complete"] and f.attrs["step"] == 50 and len(f.attrs["rank_counts"]) == ranks
    proc = run_ipmpi(SEDOV + ["--set", "run.max_steps=100", "--out", part, "--restart", chk], ranks=ranks, check=0)
    assert "restarted from checkpoint" in proc.stderr
    d, dt = _diff(full, part)
    assert d == 0.0 and dt == 0.0
    la, lb = read_ledger(full), read_ledger(part)
    assert np.array_equal(la["step"], lb["step"])
    for k in ("time", "mass", "total_energy", "min_rho"):
        assert np.array_equal(la[k], lb[k]), k


@pytest.mark.parametrize("before,after", [(1, 2), (2, 3)])
def test_restart_on_another_rank_count(tmp_path, warm_cache, before, after):
    """Particles are redistributed by position; the result equals the straight run bitwise (step/order.py)."""
    full, part = tmp_path / "full.h5", tmp_path / "part.h5"
    run_ipmpi(SEDOV + ["--set", "run.max_steps=100", "--out", full], ranks=before, check=0)
    run_ipmpi(SEDOV + ["--set", "run.max_steps=50", "--set", "run.checkpoint_every_steps=50", "--out", part],
              ranks=before, check=0)
    run_ipmpi(SEDOV + ["--set", "run.max_steps=100", "--set", "grid.decomposition=slab", "--out", part,
                       "--restart", tmp_path / "part.chk000000050.h5"], ranks=after, check=0)
    d, dt = _diff(full, part)
    assert d == 0.0 and dt == 0.0


def test_checkpoints_by_time_keep_the_newest(tmp_path, warm_cache):
    out = tmp_path / "c.h5"
    run_ipmpi(SEDOV + ["--set", "run.checkpoint_every=0.1", "--set", "run.keep_checkpoints=2", "--out", out],
              check=0)
    left = sorted(p.name for p in tmp_path.glob("c.chk*"))
    assert len(left) == 2 and not any(n.endswith(".part") for n in left), left
    with h5py.File(tmp_path / left[-1], "r") as f:
        assert 0.9 <= f.attrs["time"] < 1.0     # the last one before t_end = 1


def test_killed_mid_snapshot_restarts_from_the_last_complete_state(tmp_path, warm_cache):
    """SIGKILL while snapshot 2 is half written: the earlier snapshots read back unchanged,
    and a restart from the output file itself ends like an uninterrupted run."""
    args = ["sod", "--set", "grid.h=0.005", "--quiet"]
    full, cut = tmp_path / "full.h5", tmp_path / "cut.h5"
    run_ipmpi(args + ["--out", full], check=0)
    env = dict(os.environ, **MPI_ENV, IPMPI_FAULT_KILL_SNAPSHOT="2")
    proc = subprocess.run(command(args + ["--out", cut]), env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == -signal.SIGKILL
    with h5py.File(cut, "r") as f:
        snaps = f["snapshots"]
        assert not snaps["000002"].attrs["complete"]
        for name in ("000000", "000001"):
            with h5py.File(full, "r") as g:
                for k in FIELDS:
                    assert np.array_equal(snaps[name]["particles"][k][:], g["snapshots"][name]["particles"][k][:])
    proc = run_ipmpi(args + ["--out", cut, "--restart", cut], check=0)
    assert "restarted from snapshot 000001" in proc.stderr
    d, dt = _diff(full, cut)
    assert d == 0.0 and dt == 0.0
    with h5py.File(cut, "r") as f:
        assert sorted(f["snapshots"]) == [f"{k:06d}" for k in range(6)] and f.attrs["status"] == "done"
        assert all(f["snapshots"][k].attrs["complete"] for k in f["snapshots"])


def _checkpoint_of(stderr):
    import re
    m = re.search(r"checkpoint (\S+\.chk\d+\.h5); resume with: (.*)", stderr)
    assert m, stderr
    return m.group(1), m.group(2).split()


STOP_BASE = ["sod", "--set", "grid.h=0.001", "--set", "run.snapshots=1", "--set", "run.progress_every=0"]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory, warm_cache):
    """The run the stopped and resumed ones must end equal to (one for the three ways to stop)."""
    full = tmp_path_factory.mktemp("uninterrupted") / "full.h5"
    run_ipmpi(STOP_BASE + ["--quiet", "--out", full], ranks=2, check=0)
    return full


@pytest.mark.parametrize("how", ["SIGTERM to one rank", "SIGUSR1 to mpirun", "--walltime"])
def test_clean_stop_writes_a_checkpoint_and_resume_finishes_the_run(tmp_path, uninterrupted, how):
    """Every rank stops at the same step, the checkpoint is complete, and resuming
    with the printed command ends with the result of an uninterrupted run."""
    base = STOP_BASE
    full, out = uninterrupted, tmp_path / "stop.h5"
    lines = []
    if how == "--walltime":
        proc = start_ipmpi(base + ["--out", out, "--walltime", "00:00:01"], 2)
    else:
        proc = start_ipmpi(base + ["--out", out], 2)
        lines = wait_for_steps(proc)
        if how.startswith("SIGTERM"):
            kids = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True).stdout.split()
            ranks = [k for k in kids if "ipmpi" in open(f"/proc/{k}/cmdline").read()]
            assert len(ranks) == 2, kids
            os.kill(int(ranks[1]), signal.SIGTERM)
        else:
            proc.send_signal(signal.SIGUSR1)
    _, rest = proc.communicate(timeout=300)
    stderr = "".join(lines) + rest
    assert proc.returncode == 0, stderr
    chk, resume = _checkpoint_of(stderr)
    with h5py.File(chk, "r") as f:
        assert f.attrs["complete"]
        step = int(f.attrs["step"])
        assert 0.0 < f.attrs["time"] < 0.2
    with h5py.File(out, "r") as f:
        assert f.attrs["status"] == "stopped"
        assert read_ledger(out)["step"][-1] <= step
    assert resume[0] == "ipmpi" and "--restart" in resume and "--walltime" not in resume
    run_ipmpi(resume[1:] + ["--quiet"], ranks=2, check=0)
    d, dt = _diff(full, out)
    assert d == 0.0 and dt == 0.0


@pytest.mark.parametrize("ranks", [1, 2])
def test_bad_restart_files_exit_2(tmp_path, warm_cache, ranks):
    out = tmp_path / "a.h5"
    run_ipmpi(SEDOV + ["--set", "run.max_steps=5", "--set", "run.checkpoint_every_steps=5", "--out", out], check=0)
    chk = tmp_path / "a.chk000000005.h5"
    cases = [(tmp_path / "none.h5", "no such file"), (tmp_path / "a.xdmf", "not a readable HDF5"),
             (chk, "same grid")]
    for path, words in cases:
        extra = ["--set", "grid.h=0.01"] if words == "same grid" else []
        proc = run_ipmpi(SEDOV + extra + ["--out", tmp_path / "b.h5", "--restart", path], ranks=ranks)
        assert proc.returncode == 2, proc.stderr
        assert words in proc.stderr and "Traceback" not in proc.stderr
        assert proc.stderr.count("error:") == 1
