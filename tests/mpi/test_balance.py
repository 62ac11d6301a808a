"""Dynamic load balance (issue 4): an implosion crowds the particles towards the centre."""
import h5py
import numpy as np

from conftest import run_ipmpi
from ipmpi.diagnostics.compare import read_snapshot
from ipmpi.domain.balance import weighted_cuts

NOH = ["noh_cylindrical", "--set", "grid.h=0.02", "--set", "grid.decomposition=slab", "--set", "run.snapshots=1",
       "--quiet"]


def _parts(path):
    _, attrs, p = read_snapshot(path)
    o = np.argsort(p["id"])
    return attrs, {k: p[k][o] for k in ("id", "z", "r", "u", "v", "rho", "e")}


def _imbalance(path):
    with h5py.File(path, "r") as f:
        t = f["timings"]
        return t["particles_max"][:] / t["particles_mean"][:], t["rebalance"][:]


def test_weighted_cuts_share_the_weight_and_keep_the_minimum_width():
    w = np.zeros(50)
    w[:10] = 10.0                              # everything in the first fifth
    cuts = weighted_cuts(w, 3, min_cells=5)
    assert cuts[0] == 0 and cuts[-1] == 50 and np.all(np.diff(cuts) >= 5)
    assert list(cuts) == [0, 5, 10, 50]        # as even as the minimum width allows
    cuts = weighted_cuts(np.ones(60), 3)
    assert list(cuts) == [0, 20, 40, 60]


def test_rebalancing_keeps_the_load_even_and_the_results_unchanged(tmp_path, warm_cache):
    static, balanced = tmp_path / "static.h5", tmp_path / "balanced.h5"
    run_ipmpi(NOH + ["--set", "grid.balance_every=0", "--out", static], ranks=3, check=0)
    run_ipmpi(NOH + ["--set", "grid.balance_every=5", "--out", balanced], ranks=3, check=0)
    ratio_static, none = _imbalance(static)
    ratio, events = _imbalance(balanced)
    assert none.shape[0] == 0 and ratio_static[-1] > 2.0       # the static slabs end 2.4 : 1
    assert events.shape[0] >= 2
    assert np.all(events[:, 3] <= 1.2), events                # right after every rebalance
    assert ratio[-1] <= 1.2 and ratio.max() <= 1.3, ratio.max()   # checked every 5 steps, factor 1.2
    (sa, a), (sb, b) = _parts(static), _parts(balanced)
    assert sa["step"] == sb["step"] and np.array_equal(a["id"], b["id"])
    for k in ("z", "r", "u", "v", "rho", "e"):      # bitwise: moved cuts change no sum (step/order.py)
        assert np.array_equal(a[k], b[k]), k
    with h5py.File(balanced, "r") as f:
        last = f["snapshots"][sorted(f["snapshots"])[-1]]
        assert list(last.attrs["cuts_z"]) != [0, 16, 33, 50]   # the cuts moved towards the centre


def test_restart_after_rebalancing_is_bitwise(tmp_path, warm_cache):
    """The checkpoint keeps the moved cuts, so a restart on the same ranks continues bit for bit."""
    full, part = tmp_path / "full.h5", tmp_path / "part.h5"
    args = NOH + ["--set", "grid.balance_every=5"]
    run_ipmpi(args + ["--set", "run.max_steps=60", "--out", full], ranks=3, check=0)
    run_ipmpi(args + ["--set", "run.max_steps=40", "--set", "run.checkpoint_every_steps=40", "--out", part],
              ranks=3, check=0)
    run_ipmpi(args + ["--set", "run.max_steps=60", "--out", part, "--restart", tmp_path / "part.chk000000040.h5"],
              ranks=3, check=0)
    (sa, a), (sb, b) = _parts(full), _parts(part)
    assert sa["step"] == sb["step"] == 60
    for k in ("z", "r", "u", "v", "rho", "e"):
        assert np.array_equal(a[k], b[k]), k
