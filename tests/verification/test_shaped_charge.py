"""The shaped charge (issue 13; scene shaped_charge): a 42-degree copper cone on Comp B, axisymmetric, run as
users run it, on 2 ranks with the load balance, against the steady PER jet theory of the liner collapse
measured in the same run (ipmpi/diagnostics/shaped_charge.py)."""
import h5py
import numpy as np
import pytest
from conftest import run_ipmpi

from ipmpi.diagnostics.compare import read_ledger
from ipmpi.diagnostics.shaped_charge import liner_measures, painted_id, per_jet

ALPHA, Z_APEX = 21.0, 2.0103        # the scene's cone: half-angle, outer apex on the axis


@pytest.fixture(scope="module")
def charge(tmp_path_factory, warm_cache):
    # at h = 0.1, scaling/shaped_charge.py's quick size (12 s against the scene's 50 s; its table has both)
    out = tmp_path_factory.mktemp("shaped_charge") / "sc.h5"
    run_ipmpi(["shaped_charge", "--out", out, "--quiet", "--set", "grid.h=0.1"], ranks=2, check=0)
    return out


def test_painted_id_undoes_the_splits():
    """A child's id is (its parent's base id * 4 + 1 + c) with the generation in bits 56..59 (step/split.py)."""
    parent = np.int64(12345)
    child = (np.int64(1) << 56) | (parent * 4 + 1 + 1)
    grandchild = (np.int64(2) << 56) | ((child & ((np.int64(1) << 56) - 1)) * 4 + 1)
    assert list(painted_id([parent, child, grandchild])) == [parent, parent, parent]


def test_per_is_birkhoff_steady_state_for_a_constant_collapse_velocity():
    """With beta = alpha + 2 delta (constant V0), PER's jet velocity is V0 cos(alpha/2) / sin(beta/2) and the
    jet and slug velocities satisfy V_j - V_s = 2 V2 (the flow speed along the liner in the collapse frame)."""
    V0, a, d = 0.25, np.radians(21.0), np.radians(8.0)
    b = a + 2 * d
    vj, vs, frac = per_jet(V0, a, d, b)
    assert vj == pytest.approx(V0 * np.cos(a / 2) / np.sin(b / 2), rel=1e-14)
    assert frac == pytest.approx(np.sin(b / 2) ** 2, rel=1e-14)
    v2 = V0 * np.cos(a + d) / np.sin(b)          # Birkhoff et al. (1948): the collapse-frame speeds
    v1 = V0 * np.cos(b - a - d) / np.sin(b)
    assert vj == pytest.approx(v1 + v2, rel=1e-12) and vs == pytest.approx(v1 - v2, rel=1e-12)


def test_the_jet_runs_to_the_end_and_its_tip_meets_per_within_what_the_method_achieves(charge):
    """Run at h = 0.1 (the figures at the scene's h = 0.05 are scaling/shaped_charge.py's).  Measured 2026-12-18 at
    h = 0.05 on 2 ranks: exit 0 at 30 us; the tip (the foremost 2% of the
    jet's mass) at 0.665 cm/us, PER's largest V_j 0.530 from the elements' V0 (up to 0.15), delta and beta
    (31-35 deg): the tip 25% above it (20% at h = 0.1). The energy ledger within 0.05%; the smallest e of the
    run -4e-4 (1% of the detonation energy; the products' and the copper's e at the end >= 0). Bounds: the tip
    within 30% above PER and not below it (a tip slower than PER would mean the elements' jets do not form), V0
    of the middle elements 0.1-0.3 cm/us (Gurney's open-faced 0.216 for their local C/M), energy within 0.5%, e
    never below -1e-3, density positive, no NaN."""
    m = liner_measures(charge, ALPHA, Z_APEX)
    ratio = m["tip_velocity"] / m["per_max"]
    assert 1.0 < ratio < 1.3, (m["tip_velocity"], m["per_max"])
    mid = m["V0"][8:14]
    assert np.all((mid > 0.1) & (mid < 0.3)), mid
    led = read_ledger(charge)
    total = led["total_energy"] + led["out_energy"]
    assert abs(total[-1] / total[0] - 1.0) < 0.005
    assert np.all(led["min_rho"][1:] > 0) and np.all(np.isfinite(total))
    assert led["min_e"].min() > -1e-3
    with h5py.File(charge, "r") as f:
        assert f.attrs["status"] in ("done", b"done")


def test_the_load_balance_moves_the_cuts_as_the_jet_stretches(charge):
    """2 ranks, balance_every 20, factor 1.2: the cuts move at the start (the charge sits at one end: 1.9 of the
    mean) and again as the jet and products spread (measured: 3 moves, each to within 1% of even); over the run
    the largest rank holds on average 1.08 of the mean. Bounds: at least two moves, each ending within 5% of
    even, and the run's mean imbalance under 1.2."""
    with h5py.File(charge, "r") as f:
        reb = f["timings/rebalance"][:]
        ratio = f["timings/particles_max"][:] / f["timings/particles_mean"][:]
    assert len(reb) >= 2 and np.all(reb[:, 3] < 1.05), reb
    assert ratio.mean() < 1.2
