"""The command line as users meet it: exit codes, one message, no traceback, no output file,
the same under mpirun -n 2; --check; scenes; numerical breakdown (exit 3 with a final snapshot)."""
import os
import subprocess
from concurrent.futures import ThreadPoolExecutor

import h5py
import pytest

from conftest import run_ipmpi
from ipmpi.launch import MPI_ENV, command

BAD_SETS = [
    ("grid.hh=1", "grid.hh"),
    ("grid.h=-0.1", "grid.h"),
    ("grid.h=0", "grid.h"),
    ("grid.hi=[0.0, 0.02]", "grid.hi[0]"),
    ("regions[0].rho=\"dense\"", "regions[0].rho"),
    ("regions[0].material=steel", "regions[0].material"),
    ("materials.gas.eos=vdw", "materials.gas"),
    ("regions[1].lo=[5.0, 5.0]", "regions[1]"),
    ("boundary.r_lo=axis", "boundary.r_lo"),
    ("numerics.cfl=0", "numerics.cfl"),
    ("run.t_end=true", "run.t_end"),
    ("grid.decomposition=[3, 1]", "grid.decomposition"),
]


def _bad_files(tmp_path):
    unreadable = tmp_path / "broken.toml"
    unreadable.write_text("[run\nt_end = ")
    missing_key = tmp_path / "nokey.toml"
    missing_key.write_text('[run]\nt_end = 1.0\n[grid]\nlo = [0.0, 0.0]\nhi = [1.0, 1.0]\n'
                           '[materials.a]\neos = "ideal_gas"\ngamma = 1.4\n'
                           '[[regions]]\nmaterial = "a"\nshape = "box"\nlo = [0.0, 0.0]\nhi = [1.0, 1.0]\nrho = 1.0\np = 1.0\n')
    axi_neg = tmp_path / "axi.toml"
    axi_neg.write_text(missing_key.read_text().replace("hi = [1.0, 1.0]\n[materials", "hi = [1.0, 1.0]\nh = 0.1\n"
                                                       "geometry = \"axisymmetric\"\n[materials")
                       .replace("lo = [0.0, 0.0]\nhi = [1.0, 1.0]\nh", "lo = [0.0, -0.5]\nhi = [1.0, 1.0]\nh"))
    return [([str(unreadable)], "not valid TOML"), ([str(missing_key)], "grid.h: required key is missing"),
            ([str(axi_neg)], "grid.lo[1]"), ([str(tmp_path / "absent.toml")], "no such deck file"),
            (["sod", "--bogus"], "unrecognized arguments"), (["sod", "--set", "gridh"], "SECTION.KEY=VALUE")]


def _cases(tmp_path):
    return [(["sod", "--set", s], key) for s, key in BAD_SETS] + _bad_files(tmp_path)


@pytest.mark.parametrize("ranks", [1, 2])
def test_bad_input_exits_2_with_one_message(tmp_path, ranks, warm_cache):
    cases = _cases(tmp_path)
    assert len(cases) >= 15
    outs = [tmp_path / f"out{k}.h5" for k in range(len(cases))]
    # two at a time (each run is mostly Python's start-up, on one core)
    with ThreadPoolExecutor(max_workers=2) as pool:
        procs = list(pool.map(lambda c: run_ipmpi(c[0][0] + ["--out", c[1]], ranks=ranks, cwd=tmp_path),
                              zip(cases, outs)))
    for (args, words), out, proc in zip(cases, outs, procs):
        if "decomposition" in " ".join(args) and ranks == 1:
            assert proc.returncode == 2 or proc.returncode == 0
            continue
        assert proc.returncode == 2, (args, proc.stderr)
        assert words in proc.stderr, (args, proc.stderr)
        assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
        assert proc.stderr.count("error:") + proc.stderr.count("ipmpi: ") >= 1
        assert proc.stderr.count(words) == 1, "the message is shown once, also under mpirun"
        assert not out.exists(), "no output file for a bad deck"


def test_check_prints_the_setup_and_writes_nothing(tmp_path):
    proc = run_ipmpi(["sedov_spherical", "--check", "--out", tmp_path / "x.h5"], check=0)
    assert "axisymmetric" in proc.stdout and "120 x 120 cells" in proc.stdout and "particles" in proc.stdout
    assert not (tmp_path / "x.h5").exists()
    proc = run_ipmpi(["sod", "--check", "--set", "grid.decomposition=[2, 1]"], ranks=2, check=0)
    assert proc.stdout.count("2 x 1 = 2") == 1


def test_help_exits_0_without_a_traceback():
    proc = run_ipmpi(["--help"], check=0)
    assert "DECK_OR_SCENE" in proc.stdout and "--walltime" in proc.stdout
    assert "Traceback" not in proc.stderr and "failed" not in proc.stderr


def test_scenes_lists_every_scene():
    proc = run_ipmpi(["scenes"], check=0)
    for name in ("sod", "sedov_cylindrical", "sedov_spherical", "noh_planar", "noh_cylindrical",
                 "noh_spherical", "vacuum_expansion"):
        assert name in proc.stdout


@pytest.mark.parametrize("ranks", [1, 2])
def test_breakdown_exits_3_with_a_final_snapshot(tmp_path, ranks, warm_cache):
    out = tmp_path / "broken.h5"
    # the node values of step 7 become NaN on the last rank (ipmpi/faults.py): the update finds the breakdown
    env = dict(os.environ, **MPI_ENV, IPMPI_FAULT_RAISE=f"nan:7:{ranks - 1}")
    proc = subprocess.run(command(["sod", "--out", out], ranks), env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 3, proc.stderr
    assert "numerical breakdown at step" in proc.stderr and "particle id" in proc.stderr
    assert proc.stderr.count("numerical breakdown") == 1
    with h5py.File(out, "r") as f:
        assert f.attrs["status"] == "breakdown"
        snaps = sorted(f["snapshots"])
        assert len(snaps) >= 2 and all(f["snapshots"][s].attrs["complete"] for s in snaps)
        last = f["snapshots"][snaps[-1]]["particles"]
        assert (last["rho"][:] > 0).all() and (last["e"][:] >= 0).all()   # the last good state
        # composed on the rank that found it, the same text in the file as on standard error
        msg = f.attrs["message"]
        msg = msg.decode() if isinstance(msg, bytes) else str(msg)
        assert "particle id" in msg and f"rank {ranks - 1}" in msg and msg in proc.stderr


def test_plot_writes_a_picture(tmp_path, warm_cache):
    out = tmp_path / "sod.h5"
    run_ipmpi(["sod", "--set", "run.t_end=0.05", "--out", out, "--quiet"], check=0)
    run_ipmpi(["plot", out, "-o", tmp_path / "sod.png"], check=0)
    assert (tmp_path / "sod.png").stat().st_size > 10000
    assert (tmp_path / "sod.xdmf").exists()


def test_walltime_stops_cleanly_with_a_checkpoint(tmp_path, warm_cache):
    """--walltime 00:00:01 is within the 5 s safety margin: every rank stops at the first step."""
    out = tmp_path / "wall.h5"
    proc = run_ipmpi(["sod", "--walltime", "00:00:01", "--out", out], ranks=2)
    assert proc.returncode == 0, proc.stderr
    assert "--walltime reached" in proc.stderr and "resume with: ipmpi sod" in proc.stderr
    with h5py.File(out, "r") as f:
        assert f.attrs["status"] == "stopped"
    chk = sorted(tmp_path.glob("wall.chk*.h5"))
    assert len(chk) == 1
    with h5py.File(chk[0], "r") as f:
        assert f.attrs["complete"] and 0 < f.attrs["time"] < 0.2
    bad = run_ipmpi(["sod", "--walltime", "soon", "--out", tmp_path / "x.h5"])
    assert bad.returncode == 2 and "HH:MM:SS" in bad.stderr and not (tmp_path / "x.h5").exists()
