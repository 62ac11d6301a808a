"""The textbook first-order Godunov reference (scaling/peers/godunov.py) against our exact Riemann solver.

pyro2 (the other peer) is an optional extra and is not tested here.
"""
import importlib
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _load(name):
    """The peer as scaling/verify.py imports it (peers.<name>): numba's on-disk cache records the module's
    name and imports it again when it loads a kernel, so every user must import it under one name."""
    if str(ROOT / "scaling") not in sys.path:
        sys.path.insert(0, str(ROOT / "scaling"))
    return importlib.import_module(f"peers.{name}")


@pytest.fixture(scope="module")
def god():
    return _load("godunov")


SOD = dict(left=(1.0, 0.0, 1.0), right=(0.125, 0.0, 0.1), gamma=1.4)


def _sod(god, cells, flux="hllc", cfl=0.9):
    res = god.run_godunov(cells, 0.2, SOD["left"], SOD["right"], SOD["gamma"], x0=0.5, cfl=cfl, flux=flux)
    res.update(god.l1_errors(res, 0.2, SOD["left"], SOD["right"], SOD["gamma"], 0.5))
    return res


def test_sod_converges_first_order(god):
    # Measured (CFL 0.9, HLLC): L1(rho) = 9.28e-3, 5.92e-3, 3.76e-3 at 200, 400, 800 cells,
    # observed order 0.65-0.67 - the contact smears like dx^(1/2) in a first-order scheme,
    # the rarefaction and shock converge like dx, so Sod's L1 order sits between.
    errs = [_sod(god, n)["L1_rho"] for n in (200, 400, 800)]
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert errs[0] > errs[1] > errs[2]
    for q in orders:
        assert 0.55 < q < 0.8, orders
    # The scheme is deterministic: the 400-cell error reproduces the measured 5.92e-3 to a few
    # percent (5% allows for compiler/libm round-off differences, nothing more).
    assert errs[1] == pytest.approx(5.924e-3, rel=0.05)


def test_exact_flux_matches_issue_reference(god):
    # Issue 3 quotes about 5.7e-3 for exact-flux Godunov at 400 cells, CFL 0.9; measured 5.732e-3.
    res = _sod(god, 400, flux="exact")
    assert res["L1_rho"] == pytest.approx(5.732e-3, rel=0.05)
    assert np.all(np.isfinite(res["rho"])) and res["rho"].min() > 0 and res["p"].min() > 0


def test_hllc_and_exact_flux_agree(god):
    # Both are Godunov schemes with (near-)exact resolution of isolated waves; on a 400-cell Sod
    # they differ by max |drho| = 4.9e-3 and by 4.2e-4 in L1 (7% of either scheme's error);
    # their L1(rho) differ by 3.3% (5.92e-3 HLLC, 5.73e-3 exact).
    h = _sod(god, 400, flux="hllc")
    e = _sod(god, 400, flux="exact")
    assert h["steps"] == e["steps"]
    diff = np.sum(np.abs(h["rho"] - e["rho"])) * h["dx"]
    assert diff < 0.15 * e["L1_rho"]
    assert h["L1_rho"] == pytest.approx(e["L1_rho"], rel=0.08)


@pytest.mark.parametrize("flux", ["hllc", "exact"])
def test_mass_conserved_reflective(god, flux):
    # Sod bouncing off both walls (t = 1: the shock has reflected and re-crossed the tube).
    res = god.run_godunov(200, 1.0, SOD["left"], SOD["right"], SOD["gamma"], flux=flux, bc="reflective")
    assert res["t"] == pytest.approx(1.0, rel=0, abs=1e-14)
    assert abs(res["mass"] - res["mass0"]) <= 1e-13 * res["mass0"]
    assert res["rho"].min() > 0 and res["p"].min() > 0


def test_exact_flux_sonic_rarefaction_and_vacuum(god):
    # The exact sampler inside a transonic fan and in a generated vacuum, against ipmpi's solver.
    from ipmpi.exact import riemann_profile

    cases = [((1.0, 0.75, 1.0), (0.125, 0.0, 0.1)),     # Toro test 1 (sonic rarefaction)
             ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4)),       # Toro test 2 (123 problem)
             ((1.0, -5.0, 0.4), (1.0, 5.0, 0.4))]       # vacuum generation
    for left, right in cases:
        for s in (-1.5, -0.3, 0.0, 0.2, 1.1):
            r, u, p = god._exact_state(*left, *right, 1.4, s)
            re_, ue, pe = riemann_profile(np.array([s]), 1.0, 0.0, left, right, 1.4)
            assert r == pytest.approx(re_[0], abs=1e-10)
            assert p == pytest.approx(pe[0], abs=1e-10)
            if re_[0] > 0:
                assert u == pytest.approx(ue[0], abs=1e-10)


def test_bad_arguments(god):
    with pytest.raises(ValueError):
        god.run_godunov(100, 0.2, SOD["left"], SOD["right"], 1.4, flux="roe")
    with pytest.raises(ValueError):
        god.run_godunov(100, 0.2, SOD["left"], SOD["right"], 1.4, bc="periodic")


def test_pyro_module_imports_without_pyro(monkeypatch):
    # The pyro driver must import, and fail clearly only when used, where pyro2 is absent
    # (simulated by blocking "import pyro"; nothing is run).
    monkeypatch.setitem(sys.modules, "pyro", None)
    mod = _load("pyro")
    assert callable(mod.run_pyro_sod) and callable(mod.run_pyro_sedov)
    with pytest.raises(ImportError, match=r"pip install \.\[compare\]"):
        mod.run_pyro_sod(8)
