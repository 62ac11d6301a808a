"""Nothing hangs, nothing is lost (issue 14): I/O faults, failures on one rank, signals, two runs on one
output, restarts into another run's output, bad output paths, damaged restart files.

Every run here has a timeout: a hang fails the test instead of the suite.  A failure must end the job
within END_S seconds with one message and a documented exit status (README "Exit status")."""
import os
import signal
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path

import h5py
import pytest

from conftest import run_ipmpi, start_ipmpi, wait_for_steps
from ipmpi.launch import MPI_ENV, command

END_S = 30
SOD = ["sod", "--set", "grid.h=0.005", "--quiet"]


def _one_message(stderr):
    assert "Traceback" not in stderr, stderr
    assert "error" in stderr, stderr


def _readable_snapshots(path):
    """Names of the complete snapshots, each of which reads back whole."""
    with h5py.File(path, "r") as f:
        names = [k for k in sorted(f["snapshots"]) if f["snapshots"][k].attrs["complete"]]
        for k in names:
            for grp in ("particles", "grid"):
                for ds in f["snapshots"][k][grp].values():
                    ds[()]
    return names


@contextmanager
def tmpfs(where, size="2m"):
    where.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)], capture_output=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (needs root or CAP_SYS_ADMIN): {r.stderr.decode().strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


# ---------------------------------------------------------------- disk full, read-only
@pytest.mark.parametrize("ranks", [1, 2])
def test_disk_full_in_a_snapshot_exits_4_and_keeps_the_earlier_ones(tmp_path, warm_cache, ranks):
    with tmpfs(tmp_path / "small") as d:
        out = d / "sod.h5"
        t0 = time.time()
        proc = run_ipmpi(SOD + ["--set", "run.snapshots=50", "--out", out], ranks=ranks, timeout=120)
        assert time.time() - t0 < 60
        assert proc.returncode == 4, proc.stderr
        _one_message(proc.stderr)
        assert "no space left" in proc.stderr.lower() or "space" in proc.stderr, proc.stderr
        names = _readable_snapshots(out)
        assert 0 < len(names) < 52
        assert not list(d.glob("*.part")) and not list(d.glob("*.lock"))


def test_disk_full_in_a_checkpoint_exits_4_and_leaves_no_part_file(tmp_path, warm_cache):
    with tmpfs(tmp_path / "small", size="5m") as d:   # snapshot 0 fits, a checkpoint does not
        out = d / "sod.h5"
        proc = run_ipmpi(["sod", "--set", "grid.h=0.001", "--set", "run.snapshots=0", "--set",
                          "run.checkpoint_every_steps=10", "--set", "run.keep_checkpoints=100", "--quiet",
                          "--out", out], ranks=2, timeout=120)
        assert proc.returncode == 4, proc.stderr
        _one_message(proc.stderr)
        assert "checkpoint" in proc.stderr
        assert not list(d.glob("*.part"))
        assert _readable_snapshots(out) == ["000000"]
        for chk in d.glob("*.chk*.h5"):
            with h5py.File(chk, "r") as f:
                assert f.attrs["complete"]


def test_read_only_output_exits_4_with_one_message(tmp_path, warm_cache):
    with tmpfs(tmp_path / "ro") as d:
        subprocess.run(["mount", "-o", "remount,ro", str(d)], check=True)
        proc = run_ipmpi(SOD + ["--out", d / "x.h5"], ranks=2, timeout=60)
        assert proc.returncode == 4, proc.stderr
        _one_message(proc.stderr)
        assert "--out" in proc.stderr and "MPI_ABORT" not in proc.stderr


# ---------------------------------------------------------------- a failure on one rank
@pytest.mark.parametrize("where,code,ranks", [("snapshot:1:1", 4, 2), ("checkpoint:10:1", 4, 2),
                                              ("snapshot-meta:1:1", 4, 2), ("p2g:5:1", 1, 2), ("update:5:0", 1, 2),
                                              ("snapshot:2:2", 4, 3), ("p2g:5:2", 1, 3)])
def test_a_failure_on_one_rank_ends_every_rank(tmp_path, warm_cache, where, code, ranks):
    out = tmp_path / "f.h5"
    env = dict(os.environ, **MPI_ENV, IPMPI_FAULT_RAISE=where, IPMPI_AGREE_GRACE="5")
    args = SOD + ["--set", "run.snapshots=2", "--set", "run.checkpoint_every_steps=10", "--out", out]
    t0 = time.time()
    proc = subprocess.run(command(args, ranks), env=env, capture_output=True, text=True, timeout=120)
    assert time.time() - t0 < END_S + 15        # mpirun's start and the numba cache's load
    assert proc.returncode == code, proc.stderr
    assert "injected" in proc.stderr
    if code == 4 and not where.startswith("snapshot-meta"):
        _one_message(proc.stderr)              # agreed on: one message from rank 0, no abort
        assert proc.stderr.count("injected") == 1
        assert not list(tmp_path.glob("*.part"))
        assert _readable_snapshots(out)


def test_a_collapsing_step_stops_as_a_breakdown_not_a_crawl(tmp_path, warm_cache):
    """A step that falls to 1e-9 of its value on one rank from step 20 on (faults.py ``dt``; the crawl of a hot
    spot, shaped_charge without its spall): 1000 steps later every rank stops with exit 3, one message naming the
    collapse and what set the step, and a final snapshot; the run does not crawl on toward t_end."""
    out = tmp_path / "c.h5"
    env = dict(os.environ, **MPI_ENV, IPMPI_FAULT_RAISE="dt:20:1", IPMPI_AGREE_GRACE="5")
    proc = subprocess.run(command(SOD + ["--out", out], 2), env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3, proc.stderr
    assert "the time step collapsed" in proc.stderr and "cfl h / max(c + |v|)" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    with h5py.File(out, "r") as f:
        last = f["snapshots"][sorted(f["snapshots"])[-1]]
        assert last.attrs["complete"] and last.attrs["step"] == 20 + 1000 - 2   # 999 collapsed steps taken


def _ranks_of(proc, n):
    for _ in range(100):
        kids = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True).stdout.split()
        ranks = [k for k in kids if "ipmpi" in Path(f"/proc/{k}/cmdline").read_text()]
        if len(ranks) == n:
            return [int(k) for k in ranks]
        time.sleep(0.1)
    raise AssertionError(f"did not find {n} ranks")


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 0)])
def test_a_signal_to_one_rank_stops_every_rank_with_a_checkpoint(tmp_path, warm_cache, sig, code):
    out = tmp_path / "s.h5"
    proc = start_ipmpi(["sedov_cylindrical", "--set", "run.progress_every=0", "--out", out], 2)
    lines = wait_for_steps(proc)
    os.kill(_ranks_of(proc, 2)[1], sig)
    try:
        _, rest = proc.communicate(timeout=END_S)
    finally:
        proc.kill()
    stderr = "".join(lines) + rest
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr and signal.Signals(sig).name in stderr, stderr
    assert "checkpoint" in stderr and not list(tmp_path.glob("*.lock"))


# ---------------------------------------------------------------- an output belongs to one run
def test_a_second_run_on_the_same_output_is_refused(tmp_path, warm_cache):
    out = tmp_path / "one.h5"
    first = start_ipmpi(["sod", "--set", "grid.h=0.0005", "--set", "run.t_end=0.1", "--set", "run.progress_every=0",
                         "--out", out], 1)
    wait_for_steps(first)
    second = run_ipmpi(["sedov_cylindrical", "--quiet", "--out", out], timeout=60)
    assert second.returncode == 2, second.stderr
    _one_message(second.stderr)
    assert "another run" in second.stderr and str(os.uname().nodename) in second.stderr
    first.send_signal(signal.SIGTERM)      # the first run, undisturbed, stops cleanly and frees its lock
    first.communicate(timeout=300)
    assert first.returncode == 0
    with h5py.File(out, "r") as f:
        assert f.attrs["status"] == "stopped" and "Sod" in f.attrs["title"]
    assert not Path(str(out) + ".lock").exists()


def test_a_lock_left_by_a_killed_run_is_taken_over(tmp_path, warm_cache):
    out = tmp_path / "k.h5"
    Path(str(out) + ".lock").write_text(f"{os.uname().nodename} 999999 2026-01-01T00:00:00\n")
    run_ipmpi(SOD + ["--set", "run.t_end=0.01", "--out", out], check=0)


def test_a_restart_into_another_runs_output_is_refused(tmp_path, warm_cache):
    sedov, sod = tmp_path / "sedov.h5", tmp_path / "sod.h5"
    run_ipmpi(["sedov_cylindrical", "--quiet", "--set", "run.max_steps=5", "--set", "run.checkpoint_every_steps=5",
               "--out", sedov], check=0)
    run_ipmpi(SOD + ["--set", "run.snapshots=5", "--out", sod], check=0)
    before = sod.read_bytes()
    proc = run_ipmpi(["sedov_cylindrical", "--quiet", "--out", sod, "--restart", tmp_path / "sedov.chk000000005.h5"])
    assert proc.returncode == 2, proc.stderr
    _one_message(proc.stderr)
    assert sod.read_bytes() == before
    # the same deck continues into its own output
    run_ipmpi(["sedov_cylindrical", "--quiet", "--set", "run.max_steps=8", "--out", sedov, "--restart",
               tmp_path / "sedov.chk000000005.h5"], check=0)


# ---------------------------------------------------------------- output paths
def test_bad_output_paths_get_one_message(tmp_path, warm_cache):
    deck = tmp_path / "deck.h5"
    deck.write_text((Path(__file__).resolve().parents[2] / "ipmpi" / "scenes" / "sod.toml").read_text())
    notes = tmp_path / "notes.h5"
    notes.write_text("my notes\n")
    (tmp_path / "adir.h5").mkdir()
    cases = [([str(deck), "--out", deck], 2, "deck itself"),
             (["sod", "--out", notes], 2, "not an ipmpi output"),
             (["sod", "--out", ""], 2, "--out"),
             (["sod", "--out", tmp_path / "adir.h5"], 4, "--out"),
             (["sod", "--out", "/proc/ipmpi.h5"], 4, "--out")]
    runs = [(args, code, words, ranks) for args, code, words in cases for ranks in (1, 2)]
    with ThreadPoolExecutor(max_workers=2) as pool:     # two at a time: each run is mostly start-up
        procs = list(pool.map(lambda c: run_ipmpi(c[0] + ["--quiet"], ranks=c[3], timeout=60), runs))
    for (args, code, words, ranks), proc in zip(runs, procs):
        assert proc.returncode == code, (args, ranks, proc.stderr)
        _one_message(proc.stderr)
        assert words in proc.stderr and "run.output" not in proc.stderr, (args, proc.stderr)
        assert "MPI_ABORT" not in proc.stderr
    assert notes.read_text() == "my notes\n"
    assert "[run]" in deck.read_text()


# ---------------------------------------------------------------- damaged restart files, usage
def test_damaged_restart_files_exit_2(tmp_path, warm_cache):
    out = tmp_path / "a.h5"
    run_ipmpi(SOD + ["--set", "run.snapshots=2", "--out", out], check=0)
    raw = out.read_bytes()
    assert raw.count(b"TREE") > 2
    bad = tmp_path / "bad.h5"          # the groups' B-tree nodes overwritten: "wrong B-tree signature"
    bad.write_bytes(raw.replace(b"TREE", b"ZZZZ"))
    gone = tmp_path / "gone.h5"
    gone.write_bytes(out.read_bytes())
    with h5py.File(gone, "a") as f:
        last = sorted(f["snapshots"])[-1]
        del f["snapshots"][last]["particles"]["rho"]
    for path in (bad, gone):
        for ranks in (1, 2):
            proc = run_ipmpi(SOD + ["--out", tmp_path / f"b{ranks}.h5", "--restart", path], ranks=ranks, timeout=60)
            assert proc.returncode == 2, proc.stderr
            _one_message(proc.stderr)


def test_bad_walltimes_are_refused():
    from ipmpi.cli import UsageError, _walltime
    for value in ["nan", "inf", "1e9", "99:99:99", "", "-5", "0", "1:2:3:4", "00:60"]:
        with pytest.raises(UsageError):
            _walltime(value)
    assert _walltime("1-00:00:30") == 86430 and _walltime("01:02:03") == 3723 and _walltime("90") == 90
    proc = run_ipmpi(["sod", "--walltime", "99:99:99", "--check"], timeout=60)
    assert proc.returncode == 2 and "--walltime" in proc.stderr, proc.stderr
    _one_message(proc.stderr)


def test_flag_prefixes_are_not_taken_and_plot_formats_are_checked(tmp_path, warm_cache):
    proc = run_ipmpi(["sod", "--che"], timeout=60)
    assert proc.returncode == 2 and "--che" in proc.stderr, proc.stderr
    out = tmp_path / "p.h5"
    run_ipmpi(SOD + ["--set", "run.t_end=0.01", "--out", out], check=0)
    proc = run_ipmpi(["plot", out, "-o", tmp_path / "out.xyz"], timeout=60)
    assert proc.returncode == 2, proc.stderr
    _one_message(proc.stderr)
    assert not (tmp_path / "out.xyz").exists()
