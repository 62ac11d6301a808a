"""Verification of the gas step against exact solutions (ipmpi.exact), at stated tolerances.

Each tolerance is what the method achieves at that resolution with the default
numerics (measured; see README "Verification"), with a small margin, not a
target.  Where that falls short of what the issue asked for, the README says so.
"""
import numpy as np
import pytest

from conftest import gas_box_deck, run_ipmpi
from ipmpi.diagnostics.compare import (conservation, l1_errors, noh_measures, read_ledger, read_snapshot,
                                       sedov_measures, vacuum_measures)


def _sod(tmp_path, cells):
    h = 1.0 / cells
    w = 8 * h
    out = tmp_path / f"sod{cells}.h5"
    run_ipmpi(["sod", "--set", f"grid.h={h!r}", "--set", f"grid.hi=[1.0, {w!r}]", "--set", f"regions[0].hi=[0.5, {w!r}]",
               "--set", f"regions[1].hi=[1.0, {w!r}]", "--set", "run.snapshots=0", "--out", out, "--quiet"], check=0)
    return out


def test_sod_converges_against_the_exact_riemann_solution(tmp_path, warm_cache):
    errs = {n: l1_errors(_sod(tmp_path, n)) for n in (200, 400, 800)}
    rho = [errs[n]["rho"] for n in (200, 400, 800)]
    assert rho[0] > rho[1] > rho[2], errs
    # measured 3.6e-3 at 400 cells (first-order exact-flux Godunov: about 5.7e-3)
    assert rho[1] < 4.5e-3
    order = np.log(rho[0] / rho[2]) / np.log(4.0)
    assert order > 0.5, (order, errs)
    for n in (200, 400, 800):
        assert errs[n]["u"] < 0.05 and errs[n]["p"] < 0.02


def test_sedov_cylindrical_shock_radius(tmp_path, warm_cache):
    out = tmp_path / "sedov.h5"
    run_ipmpi(["sedov_cylindrical", "--out", out, "--quiet"], check=0)
    m = sedov_measures(out)
    # measured: the shock (half height of the density jump) 0.55% outside the exact radius at h = 0.01
    # (the compatible force with splitting; the issue asks for 3%)
    assert abs(m["R_error"]) < 0.015, m
    assert 4.0 < m["peak_rho"] < 6.0, m       # measured 4.47
    # issue 15: the shock runs ahead along the symmetry walls, by about one cell (h = 0.01 of R = 1.0):
    # measured 1.0159 along both walls, 1.0060 on the diagonal (sectors of 10 degrees)
    assert m["R_wall_excess"] < 0.015, m
    c = conservation(out)
    assert abs(c["mass_drift"]) < 1e-12       # splitting halves masses exactly; the sums' round-off is 3e-13
    assert abs(c["energy_drift_max"]) < 1e-11, c     # the compatible form conserves energy (seen 1.6e-12)


def test_sedov_spherical_shock_radius(tmp_path, warm_cache):
    out = tmp_path / "sedov_sph.h5"
    run_ipmpi(["sedov_spherical", "--out", out, "--quiet"], check=0)
    m = sedov_measures(out)
    # measured: 1.9% outside the exact radius at h = 0.01 (1.7% without the snapshots, whose times change the
    # step sequence; +4.5% with the blast in 2 x 2 cells, whose hot light particles on the axis cut dt fivefold)
    assert abs(m["R_error"]) < 0.025, m
    assert 2.6 < m["peak_rho"] < 6.0, m       # measured 2.92
    # by direction (issue 15): along the wall z = 0 1.0558, on the diagonal 1.0527, along the axis 1.0302 (exact
    # 1.0328): the wall runs 0.3% ahead of the diagonal, the axis 2.1% behind it
    assert m["R_wall_excess"] < 0.01, m
    assert m["R_along_z"] / m["R_diagonal"] - 1.0 > -0.03, m
    c = conservation(out)
    assert abs(c["energy_drift_max"]) < 1e-11, c


@pytest.mark.parametrize("scene, exact, tol", [("noh_planar", 4.0, 0.10), ("noh_cylindrical", 16.0, 0.05),
                                               ("noh_spherical", 64.0, 0.07)])  # measured +9.5%, -3.0%, -6.1%
# (issue 2 asks for 10%; the planar case meets it with 0.5% to spare, and settles at +13% when refined)
def test_noh_post_shock_density(tmp_path, scene, exact, tol, warm_cache):
    out = tmp_path / f"{scene}.h5"
    run_ipmpi([scene, "--out", out, "--quiet"], check=0)
    m = noh_measures(out)      # mean density between 0.25 and 0.75 of the shock radius
    assert m["rho_post_exact"] == pytest.approx(exact)
    assert abs(m["rho_error"]) < tol, m
    assert abs(m["R"] / m["R_exact"] - 1.0) < 0.25, m


def test_vacuum_expansion_front_and_fan(tmp_path, warm_cache):
    out = tmp_path / "vac.h5"
    run_ipmpi(["vacuum_expansion", "--out", out, "--quiet"], check=0)
    m = vacuum_measures(out)
    # the fan inside: L1 errors against the exact centred rarefaction
    assert m["L1"]["rho"] < 0.015 and m["L1"]["p"] < 0.015, m
    # the front (where the last 0.1% of the mass lies) lags: a particle method starves there
    assert -0.20 < m["front_error"] < 0.05, m      # measured -16% of the fan length
    root, attrs, parts = read_snapshot(out)
    assert (parts["rho"] > 0).all() and (parts["e"] >= 0).all()


def test_conservation_mass_exact_momentum_round_off_energy_bounded(tmp_path, warm_cache):
    """A square of hot gas expands inside a closed box: symmetric, so the total momentum must stay zero
    to round-off; mass is carried by the particles and is exact; the energy drift is reported."""
    deck = gas_box_deck(tmp_path / "box.toml", [((0.0, 0.0), (1.0, 1.0), 0.125, 0.1),
                                                ((0.3, 0.3), (0.7, 0.7), 1.0, 1.0)], t_end=0.5, h=0.02)
    out = tmp_path / "box.h5"
    run_ipmpi([deck, "--out", out, "--quiet"], check=0)
    led = read_ledger(out)
    scale = np.sqrt(2 * led["mass"][0] * led["kinetic_energy"].max())
    assert np.abs(led["mass"] / led["mass"][0] - 1).max() < 1e-14
    assert np.abs(led["momentum_z"]).max() < 1e-12 * scale
    assert np.abs(led["momentum_r"]).max() < 1e-12 * scale
    drift = np.abs(led["total_energy"] / led["total_energy"][0] - 1).max()
    assert drift < 0.02, drift        # measured: see README
