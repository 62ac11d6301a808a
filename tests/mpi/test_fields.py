"""The field registry (ipmpi/fields.py; issue 10): a field registered from outside, with no other file
touched, is painted, migrated across ranks, split, checkpointed, restarted on another rank count and
written into snapshots; a restart file that lacks a field takes its default or is refused (exit 2)."""
import subprocess
import sys

import h5py
import numpy as np

from conftest import MPI_ENV
from ipmpi.diagnostics.compare import read_snapshot
from ipmpi.step.split import BASE_MASK, GEN_SHIFT

# a driver that registers the fields and then runs the ordinary command line
DRIVER = '''
import sys
from ipmpi import fields
if "--no-tracer" not in sys.argv:
    fields.register(fields.Field("tracer_z0", default=None, doc="the particle's first z (its ancestor's)",
                                 init=lambda P, n, setup: P.f[fields.F_Z, :n].copy()))
fields.register(fields.Field("tag", kind=fields.INT, default=-1, dtype="int64",
                             init=lambda P, n, setup: P.ids[:n] % 1000003))
from ipmpi.cli import main
sys.exit(main([a for a in sys.argv[1:] if a != "--no-tracer"]))
'''
# Sod with splitting: the expanding left gas splits, and the contact carries particles across the 2-rank cut
SEDOV = ["sod", "--set", "grid.h=0.005", "--set", "numerics.split_area=1.0", "--set", "run.snapshots=1",
         "--set", "grid.decomposition=slab", "--quiet"]


def _run(tmp_path, args, ranks, driver=True):
    script = tmp_path / "driver.py"
    script.write_text(DRIVER)
    exe = [sys.executable, str(script)] if driver else [str(sys.executable).replace("python", "ipmpi")]
    cmd = (["mpirun", "--oversubscribe", "-n", str(ranks)] if ranks > 1 else []) + exe + [str(a) for a in args]
    return subprocess.run(cmd, env=dict(__import__("os").environ, **MPI_ENV), capture_output=True, text=True,
                          timeout=600)


def _root(ids):
    """The id of each particle's first ancestor (split.py: child c of base b has base 4 b + c + 1)."""
    ids = ids.copy()
    for _ in range(16):
        gen = (ids >> GEN_SHIFT) & 0xF
        child = gen > 0
        if not child.any():
            return ids
        base = ids & BASE_MASK
        ids = np.where(child, ((gen - 1) << GEN_SHIFT) | ((base - 1) // 4), ids)
    return ids


def _check_inherited(path, first):
    """Every particle carries its first ancestor's tracer (z at t = 0) and tag (id mod 1000003)."""
    _, attrs, parts = read_snapshot(path, -1)
    root = _root(parts["id"])
    z0 = dict(zip(first["id"], first["z"]))
    assert np.array_equal(parts["tracer_z0"], np.array([z0[int(i)] for i in root]))
    assert np.array_equal(parts["tag"], root % 1000003)
    return parts, root


def test_a_registered_field_survives_migration_splitting_and_restart(tmp_path):
    full, part = tmp_path / "full.h5", tmp_path / "part.h5"
    proc = _run(tmp_path, SEDOV + ["--set", "run.max_steps=80", "--out", full], ranks=2)
    assert proc.returncode == 0, proc.stderr[-3000:]
    _, _, first = read_snapshot(full, 0)
    assert np.array_equal(first["tracer_z0"], first["z"]) and np.array_equal(first["tag"], first["id"] % 1000003)
    parts, root = _check_inherited(full, first)
    assert (parts["id"] != root).sum() > 20                       # splitting happened
    with h5py.File(full, "r") as f:
        cut = float(f.attrs["lo"][0]) + f["snapshots/000000"].attrs["cuts_z"][1] * float(f.attrs["h"])
    z0 = dict(zip(first["id"], first["z"]))
    crossed = (np.array([z0[int(i)] for i in root]) < cut) != (parts["z"] < cut)
    assert crossed.sum() > 20                                     # and migration across the ranks' cut
    # checkpoint at step 40 on 2 ranks, restart on 3: the same fields, the same inheritance
    proc = _run(tmp_path, SEDOV + ["--set", "run.max_steps=40", "--set", "run.checkpoint_every_steps=40",
                                   "--out", part], ranks=2)
    assert proc.returncode == 0, proc.stderr[-3000:]
    chk = tmp_path / "part.chk000000040.h5"
    with h5py.File(chk, "r") as f:
        assert {"tracer_z0", "tag"} <= set(f["particles"])
    proc = _run(tmp_path, SEDOV + ["--set", "run.max_steps=80", "--out", part, "--restart", chk], ranks=3)
    assert proc.returncode == 0, proc.stderr[-3000:]
    parts3, _ = _check_inherited(part, first)
    a, b = (read_snapshot(p, -1)[2] for p in (full, part))
    oa, ob = np.argsort(a["id"]), np.argsort(b["id"])
    assert np.array_equal(a["id"][oa], b["id"][ob]) and np.array_equal(a["tracer_z0"][oa], b["tracer_z0"][ob])
    assert np.array_equal(b["z"][ob], a["z"][oa])       # bitwise on another rank count (step/order.py)


def test_a_restart_file_without_a_field_takes_its_default_or_is_refused(tmp_path):
    plain = tmp_path / "plain.h5"
    proc = _run(tmp_path, SEDOV + ["--set", "run.max_steps=10", "--set", "run.checkpoint_every_steps=10",
                                   "--out", plain], ranks=1, driver=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    chk = tmp_path / "plain.chk000000010.h5"
    # the tracer has no default: refused, naming it
    proc = _run(tmp_path, SEDOV + ["--set", "run.max_steps=12", "--out", tmp_path / "r1.h5", "--restart", chk],
                ranks=2)
    assert proc.returncode == 2 and "tracer_z0" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    # the tag alone has a default (-1): taken
    proc = _run(tmp_path, SEDOV + ["--set", "run.max_steps=12", "--out", tmp_path / "r2.h5", "--restart", chk,
                                   "--no-tracer"], ranks=2)
    assert proc.returncode == 0, proc.stderr[-3000:]
    _, _, parts = read_snapshot(tmp_path / "r2.h5", -1)
    assert (parts["tag"] == -1).all() and "tracer_z0" not in parts
