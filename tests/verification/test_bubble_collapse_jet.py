"""bubble_collapse_jet (issue 11 item 7, seed Fig. 5.7): an air bubble in water collapsed by a 1.9 GPa shock,
axisymmetric, at the scene's h (12 cells on the radius) on 2 ranks. No published figure exists for this sphere
(the published runs are of the cylinder: scaling/bubble_collapse_study.py compares those), so the checks are
against the exact 1-D first push u*, against the order of events, and against the figures this grid gives
(measured 2026-12-17, written beside each bound with its margin). The scene needs numerics.cfl = 0.2; a test
keeps the default's breakdown on record, and one checks that 1 and 2 ranks give the same particles."""
import math
import re

import numpy as np
import pytest
from conftest import run_ipmpi

from ipmpi.diagnostics import compare
from ipmpi.diagnostics.jet import jet_measures
from ipmpi.exact.stiffened import TwoMaterialRiemann

CENTER, RADIUS = 0.012, 0.003                        # the bubble (regions[2])
RHO1, U1, P1 = 1323.65, 681.58, 1.9e9                # the shocked water (regions[1])
U_SHOCK = RHO1 * U1 / (RHO1 - 1000.0)                # 2787.5 m/s
T_S = (CENTER - RADIUS - 0.0066) / U_SHOCK           # 0.861 us: the shock reaches the bubble
U_STAR = TwoMaterialRiemann((RHO1, U1, P1, 4.4, 6.0e8), (1.0, 0.0, 1.0e5, 1.4, 0.0)).u_star   # 1398.7 m/s
T_R = 0.915 * RADIUS * math.sqrt(1000.0 / P1)        # Rayleigh's collapse time, 1.99 us


@pytest.fixture(scope="module")
def jet(tmp_path_factory, warm_cache):
    out = tmp_path_factory.mktemp("jet") / "jet.h5"
    # 25 snapshots (one every 0.2 us) instead of the scene's 50, to halve the time spent writing them; the figures
    # below are those of this setting (snapshot times shorten steps, and the step sequence moves the figures)
    run_ipmpi(["bubble_collapse_jet", "--out", out, "--quiet", "--set", "run.snapshots=25"], ranks=2, check=0)
    return jet_measures(out, CENTER, RADIUS, t_arrival=T_S)


def test_the_upstream_wall_first_moves_at_the_exact_interface_speed(jet):
    # measured 1140 m/s, -18% (the shock is smeared over 2 to 3 cells as it meets the wall; +4% at h/2);
    # bound 1.5 x 18% = 27% (cfl 0.1 to 0.4 on this grid: -5% to -26%)
    assert abs(jet["first_push"] / U_STAR - 1) < 0.27, jet["first_push"]


def test_the_jet_outruns_the_first_push(jet):
    # the seed: the jet's speed exceeds the speed of compression. Measured 3101 m/s = 2.22 u* at its peak
    # (3.27 us); cfl 0.1 to 0.4 on this grid gave 2914 to 3068 m/s (6% below): bound 1.5 x 6% = 9%
    assert jet["jet_speed_max"] > 1.8 * U_STAR
    assert abs(jet["jet_speed_max"] / 3101.0 - 1) < 0.09, jet["jet_speed_max"]
    assert T_S < jet["jet_speed_max_time"] < jet["impact_time"]


def test_the_jet_strikes_the_far_wall_before_the_bubble_is_smallest(jet):
    # measured: impact 3.49 us (2.63 us after t_s), smallest air volume at 3.84 us (2.98 us after t_s, 1.50 t_R)
    # holding 0.69% of the initial volume. cfl 0.1 to 0.4 on this grid (50 snapshots): impact 2.66 to 2.77 us after
    # t_s where it is reached (5% above), collapse 1.45 to 1.50 t_R (3% below), volume 0.72% to 1.04% (50% above).
    # Each bound is 1.5 times the largest of these deviations.
    assert jet["impact_time"] < jet["collapse_time"]
    assert abs((jet["impact_time"] - T_S) / 2.63e-6 - 1) < 0.08
    assert abs((jet["collapse_time"] - T_S) / T_R / 1.50 - 1) < 0.05
    assert jet["volume_min_ratio"] < 0.0069 * 1.75


def test_the_default_time_step_breaks_down(tmp_path, warm_cache):
    """The known limitation behind the scene's cfl 0.2 (README "What falls short"): at the default cfl 0.5 the
    air-water interface is unstable.  The breakdown is marginal and depends on the step sequence: at h/2 with one
    snapshot it broke down at step 226, t = 1.27 us, until the bitwise node sums (issue 15) changed the sums' last
    bits, and since then that run goes through (its smallest dt then 9.5e-10 s, a hot spot of 6.5e4 m/s in the
    air).  At the scene's h with its 50 snapshots it breaks down at step 196, t = 1.94 us, before and after
    (measured 2026-12-22), so that is the test.  When it fails, check the other sizes before dropping the
    scene's cfl: the core may have cured it, or only moved the marginal case."""
    out = tmp_path / "default.h5"
    proc = run_ipmpi(["bubble_collapse_jet", "--out", out, "--quiet", "--set", "numerics.cfl=0.5"])
    assert proc.returncode == 3, proc.stderr[-2000:]
    t = float(re.search(r"numerical breakdown at step \d+, t = ([0-9.e+-]+)", proc.stderr).group(1))
    assert T_S < t < 2.5e-6, t


def test_results_do_not_depend_on_the_rank_count(tmp_path, warm_cache):
    """1 and 2 ranks, id-matched, to 1e-10 of each field's largest value, after 100 steps (t = 1.01 us: the
    shock has been on the bubble for 0.15 us). Measured: 8e-13 at most (v). Later the interface's instability
    amplifies the round-off of the different sums: 1.5e-10 at step 200 (1.76 us), 6e-9 at step 400 (3.0 us),
    3e-8 at 4.45 us; the full runs' measures (jet speed, impact, collapse) still agree in every printed digit."""
    parts = []
    for ranks in (1, 2):
        out = tmp_path / f"r{ranks}.h5"
        run_ipmpi(["bubble_collapse_jet", "--out", out, "--quiet", "--set", "run.max_steps=100",
                   "--set", "run.snapshots=0"], ranks=ranks, check=0)
        parts.append(compare.read_snapshot(out, -1)[2])
    a, b = parts
    oa, ob = np.argsort(a["id"]), np.argsort(b["id"])
    assert np.array_equal(a["id"][oa], b["id"][ob])
    for k in ("z", "r", "u", "v", "rho", "e", "p"):
        np.testing.assert_array_equal(b[k][ob], a[k][oa], err_msg=k)     # bitwise (step/order.py)
