"""The shock on a helium cylinder (scene shock_bubble_helium: Haas and Sturtevant's Mach 1.22 experiment, the
half tube by symmetry) on a coarse grid: h = 2 x the scene's, 1.78 mm (D/h = 28), to 256 us after the impact,
with the upstream buffer cut to 178 mm (the z_lo wall's rarefaction stays behind the cylinder that long) and a
snapshot every 10 us: the run of scaling/shock_bubble_helium_study.py --quick.  Velocities on the symmetry
line by ipmpi/diagnostics/bubble.py against Haas and Sturtevant's measurements, each within about 1.5 times
the difference measured on this grid (written beside it); the scene's own h and h/2 are in
scaling/results/shock_bubble_helium.md.  Results independent of the rank count (1 vs 2, id-matched, 1e-10)."""
import math

import numpy as np
import pytest

from conftest import run_ipmpi
from ipmpi.diagnostics import bubble, compare

H0 = 0.00089
COARSE = ["--set", f"grid.h={2 * H0!r}", "--set", "grid.lo=[-0.178, 0.0]",
          "--set", "regions[0].lo=[-0.178, 0.0]", "--set", "regions[1].lo=[-0.178, 0.0]"]


@pytest.fixture(scope="module")
def coarse(tmp_path_factory, warm_cache):
    """The coarse run, made by the study's quick mode (so the script is run end to end too): 2 ranks, a
    snapshot every 10 us to 256 us after the impact; its output kept for the measures below."""
    import subprocess
    import sys
    from conftest import ROOT
    from ipmpi.launch import mpi_env
    work = tmp_path_factory.mktemp("bubble")
    proc = subprocess.run([sys.executable, str(ROOT / "scaling" / "shock_bubble_helium_study.py"), "--quick",
                           "--ranks", "2", "--workdir", str(work), "--keep"],
                          env=mpi_env(), capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    row = [line for line in proc.stdout.splitlines() if line.startswith("h_mm=")]
    assert len(row) == 1 and "Vj=" in row[0] and "hole_snapshots=0" in row[0], proc.stdout
    return work / "run0.h5"


def test_the_deck_paints_the_rankine_hugoniot_shock(coarse):
    s = bubble.setup_of(coarse)
    Vs, rho2, u2, p2 = bubble.normal_shock(1.22, 1.225, 101325.0, 1.4)
    assert Vs == pytest.approx(415.1587, rel=1e-6)
    assert (s["rho2"], s["u2"], s["p2"]) == pytest.approx((rho2, u2, p2), rel=1e-6)
    assert s["Vs"] == pytest.approx(Vs, rel=1e-5)
    assert s["t_impact"] * 1e6 == pytest.approx(34.300, abs=1e-3)   # 16 h0 / Vs
    assert s["rho_gas"] / s["rho0"] == pytest.approx(0.1819, rel=1e-6)


def test_velocities_on_the_coarse_grid(coarse):
    m = bubble.measure(coarse)
    assert math.isnan(m["Vuf"]) and math.isnan(m["Vdf"])             # the run ends 256 us after the impact
    # the plane-wave values of the scene's gases (one-dimensional Riemann problems on the axis)
    assert (m["VR_plane"], m["Vui_plane"], m["VT_plane"], m["Vdi_plane"]) == pytest.approx(
        (974.67, 155.444, 403.96, 97.750), rel=1e-4)
    # the incident shock against the deck's Rankine-Hugoniot speed 415.16: measured 420.0 (+1.2%)
    assert abs(m["Vs"] / m["Vs_exact"] - 1) < 0.018
    # against Haas and Sturtevant's measurements (their error estimate: 10%); measured at D/h = 28, 2 ranks
    # (scaling/shock_bubble_helium_study.py --quick), tolerance about 1.5 x the measured difference:
    HS = bubble.MEASURED
    assert abs(m["VR"] / HS["VR"] - 1) < 0.026      # 915.7 against 900 (+1.7%); plane wave 974.7
    assert abs(m["VT"] / HS["VT"] - 1) < 0.018      # 388.2 against 393 (-1.2%)
    assert abs(m["Vui"] / HS["Vui"] - 1) < 0.096    # 180.9 against 170 (+6.4%)
    assert abs(m["Vdi"] / HS["Vdi"] - 1) < 0.11     # 134.6 against 145 (-7.2%)
    # the air jet is too slow: 187.8 against 230 (-18%; Quirk and Karni 227); a guard against it falling
    # further, and the jet outruns the initial interface (the jet forms)
    assert abs(m["Vj"] / HS["Vj"] - 1) < 0.27
    assert m["Vj"] > m["Vui"]
    assert 40.0 < m["exit_us"] < 52.0               # the refracted shock leaves the helium: 45.7 us (D/h 56: 50.7)
    assert m["most_hole_nodes"] == 0                # no empty cell inside the gas yet (the first at 423 us)


def test_results_do_not_depend_on_the_rank_count(tmp_path, warm_cache):
    """1 and 2 ranks, 45 us into the interaction (about 100 steps), particle by particle (matched by id)."""
    runs = {}
    for ranks in (1, 2):
        out = tmp_path / f"r{ranks}.h5"
        run_ipmpi(["shock_bubble_helium", "--out", out, "--quiet", "--set", "run.t_end=8e-5",
                   "--set", "run.snapshots=0"] + COARSE, ranks=ranks, check=0)
        runs[ranks] = compare.read_snapshot(out, -1)
    (_, a1, p1), (_, a2, p2) = runs[1], runs[2]
    assert a1["step"] == a2["step"] and a1["step"] > 50
    o1, o2 = np.argsort(p1["id"]), np.argsort(p2["id"])
    assert np.array_equal(p1["id"][o1], p2["id"][o2])
    assert (p1["material"] == 1).sum() > 0
    for k in ("z", "r", "u", "v", "rho", "e", "p"):
        np.testing.assert_array_equal(p2[k][o2], p1[k][o1], err_msg=k)     # bitwise (step/order.py)
