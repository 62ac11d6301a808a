"""The verification driver's quick mode (scaling/verify.py --quick, issue 3): every case at four small
resolutions on 1 and 2 ranks, against stated tolerances.

Each tolerance is what the method achieves at that size on 1 rank (measured; the value is in the comment)
with a small margin - not what the issue asks for; scaling/results/verification/summary.md reports the
targets and by how much they are missed.  Timings are measured by the driver but never asserted.
"""
import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scaling"))
import verify  # noqa: E402
from verification.runs import finite_everywhere  # noqa: E402


@pytest.fixture(scope="module")
def quick(tmp_path_factory, warm_cache):
    out = tmp_path_factory.mktemp("verify_quick")
    results, all_rows, _ = verify.verify(list(verify.CASES), quick=True, ranks=1, stability_ranks=[1, 2], jobs=2,
                                         outdir=out, peers=False, log=lambda *a: None)
    verify.write_summary(out, results, all_rows, True, 1, [1, 2], [], 0.0)
    return out, results, all_rows


def _at(results, case, cells):
    return next(r for r in results[case] if r["cells"] == cells)


def test_every_case_writes_its_table_and_picture(quick):
    out, results, _ = quick
    assert set(results) == set(verify.CASES)
    for name in verify.CASES:
        assert (out / f"{name}.csv").stat().st_size > 0
        assert (out / f"{name}.png").stat().st_size > 0
        assert len(results[name]) >= 4
    text = (out / "summary.md").read_text()
    assert "Targets of issue 3" in text and "## Stability" in text


def test_every_case_every_size_both_rank_counts_ends_cleanly(quick):
    """Issue 3 item 5: exit 0, no NaN, min rho > 0, min e >= 0 (at these sizes no case breaks down)."""
    _, _, all_rows = quick
    assert {r["ranks"] for r in all_rows} == {1, 2}
    bad = [(r["case"], r["cells"], r["ranks"], r.get("exit"), r.get("min_rho"), r.get("min_e"), r.get("message"))
           for r in all_rows if not verify.stability_ok(r)]
    assert not bad, bad
    assert not [r for r in all_rows if r.get("measure_error")]


def test_one_and_two_ranks_agree(quick):
    """The same run on 1 and 2 ranks: the same steps, and the same errors to 1e-13 (the runs are bitwise equal,
    step/order.py; the measure's own sum over the particles in the file's order, which is the ranks', differs in
    the last bit).  Leblanc, which amplifies round-off, once differed by 5% here."""
    _, _, all_rows = quick
    by = {(r["case"], r["cells"], r["ranks"]): r for r in all_rows}
    for (case, cells, ranks), r in by.items():
        if ranks == 2:
            one = by[(case, cells, 1)]
            assert r["steps"] == one["steps"], (case, cells)
            assert r["L1_rho"] == pytest.approx(one["L1_rho"], rel=1e-13), (case, cells, r["L1_rho"], one["L1_rho"])


# (case, cells, key, bound, measured on 1 rank): key must be <= bound; "abs:key" bounds |key|;
# ">=" in front of a bound makes it a lower bound.  Measured with the default numerics of the decks.
TOLERANCES = [
    ("sod", 50, "L1_rho", 0.023, 2.08e-2),
    ("sod", 400, "L1_rho", 4.1e-3, 3.69e-3),
    ("sod", 400, "L1_u", 9.7e-3, 8.77e-3),
    ("sod", 400, "L1_p", 4.7e-3, 4.25e-3),
    ("sod", 400, "abs:dx_shock", 0.5, 0.18),          # in cells
    ("sod", 400, "abs:dx_contact", 1.0, -0.21),       # -0.70 at 100 cells
    ("lax", 50, "L1_rho", 0.055, 4.96e-2),
    ("lax", 400, "L1_rho", 0.0127, 1.15e-2),          # on [0, 1]
    ("lax", 400, "abs:dx_shock", 2.6, 2.12),          # the shock runs ahead by 2 cells
    ("lax", 400, "abs:dx_contact", 1.9, 1.47),
    ("einfeldt123", 400, "L1_rho", 0.025, 2.24e-2),
    ("einfeldt123", 400, "L1_p", 8.3e-3, 7.48e-3),
    ("einfeldt123", 400, "gap_width", 0.22, 0.20),   # exact: no gap (rho* = 0.0219); the particles open a vacuum
    ("leblanc", 90, "L1_rho", 0.024, 2.16e-2),
    ("leblanc", 360, "L1_rho", 0.0175, 1.56e-2),
    ("leblanc", 360, "L1_p", 6.7e-4, 6.0e-4),
    ("leblanc", 360, "abs:dx_contact", 27.0, -24.2),  # the contact lags by 24 cells (0.6 of 9)
    ("woodward_colella", 100, "L1_rho", 0.51, 0.464),  # against our own 6400-cell run
    ("woodward_colella", 200, "L1_rho", 0.44, 0.396),
    ("woodward_colella", 200, "abs:dx_left_shock", 6.0, 4.38),
    # Sedov (compatible force): energy conserved to round-off, the radius within about 1% (cylindrical)
    # and converging from 4% (spherical, 15 to 40 cells: +4.1, +4.0, +3.4, +2.6%)
    ("sedov_cylindrical", 40, "abs:R_error", 0.015, 0.0046),
    ("sedov_cylindrical", 40, "L1_rho", 0.21, 0.184),
    ("sedov_cylindrical", 40, "peak_rho", ">=3.3", 3.51),   # exact 6
    ("sedov_cylindrical", 40, "abs:energy_drift", 1e-11, 1.5e-13),
    ("sedov_spherical", 40, "abs:R_error", 0.035, 0.0258),
    ("sedov_spherical", 40, "L1_rho", 0.22, 0.196),
    ("sedov_spherical", 40, "peak_rho", ">=2.6", 2.78),
    ("sedov_spherical", 40, "abs:energy_drift", 1e-11, 1.8e-15),
    ("noh_planar", 200, "abs:rho_error", 0.12, 0.099),
    ("noh_planar", 400, "abs:rho_error", 0.17, 0.144),  # grows with resolution: 4.40 at 200, 4.58 at 400
    ("noh_planar", 400, "abs:R_rel_error", 0.07, -0.046),
    ("noh_planar", 400, "heating_cells", 2.0, 1.0),
    ("noh_cylindrical", 100, "abs:rho_error", 0.05, -0.0286),
    ("noh_cylindrical", 100, "L1_rho", 1.25, 1.118),
    ("noh_cylindrical", 100, "abs:R_rel_error", 0.04, 0.0276),
    ("noh_cylindrical", 100, "heating_cells", 5.0, 4.0),
    ("noh_spherical", 100, "abs:rho_error", 0.23, -0.200),
    ("noh_spherical", 100, "L1_rho", 7.0, 6.31),
    ("noh_spherical", 100, "abs:R_rel_error", 0.11, 0.0885),
    ("noh_spherical", 100, "heating_cells", 8.0, 7.0),
    ("vacuum_expansion", 400, "L1_rho", 0.0143, 1.29e-2),
    ("vacuum_expansion", 400, "abs:front_error", 0.19, -0.168),   # of the fan length
    ("vacuum_expansion", 400, "outermost", ">=0.69", 0.707),      # exact front 1.092
    # Sod's start-up errors in the star plateau (issue 15; measures.plateau_measures): the blip at the contact,
    # the overshoot behind the shock and the contact particles' e spike; measured, not yet reduced
    ("sod", 400, "plateau_dp", 0.25, 0.220),
    ("sod", 400, "plateau_du", 0.045, 0.035),
    ("sod", 400, "plateau_de", 0.23, 0.203),
    ("moving_jump", 100, "p_dev_particles", 1.5e-8, 7.8e-9),
    ("moving_jump", 100, "p_dev_grid", 4e-8, 2.7e-8),
    ("moving_jump", 200, "p_dev_particles", 1e-12, 2.2e-15),     # round-off
    ("moving_jump", 200, "p_dev_grid", 1e-12, 1.3e-14),
    ("moving_jump", 400, "p_dev_particles", 1e-12, 0.0),
    ("moving_jump", 400, "p_dev_window", 3e-6, 2.3e-6),          # the wall rarefaction's numerical precursor
    ("moving_jump", 400, "abs:dx_jump", 0.3, -0.17),
]


@pytest.mark.parametrize("case, cells, key, bound, measured", TOLERANCES,
                         ids=[f"{t[0]}-{t[1]}-{t[2]}" for t in TOLERANCES])
def test_case_measures_at_stated_tolerances(quick, case, cells, key, bound, measured):
    _, results, _ = quick
    row = _at(results, case, cells)
    v = abs(row[key[4:]]) if key.startswith("abs:") else row[key]
    assert math.isfinite(v), (case, cells, key, v)
    if isinstance(bound, str):
        assert v >= float(bound[2:]), (case, cells, key, v, "measured", measured)
    else:
        assert v <= bound, (case, cells, key, v, "measured", measured)


def test_convergence_where_the_method_converges(quick):
    """L1(rho) falls from the coarsest to the finest quick size (Sod, Lax, Noh cylindrical/spherical, vacuum)."""
    _, results, _ = quick
    for case in ("sod", "lax", "einfeldt123", "noh_cylindrical", "noh_spherical", "vacuum_expansion", "moving_jump"):
        rows = results[case]
        assert rows[-1]["L1_rho"] < rows[0]["L1_rho"], case


def test_leblanc_with_splitting_breaks_down_cleanly(tmp_path, warm_cache):
    """A hard case the method cannot do: Leblanc with particle splitting (split_area = 2) loses its time
    step near the contact (measured: exit 3 at t = 2.1 at 360 cells).  It must stop with exit 3, the
    CONTRACT's message and a final snapshot of finite values - or, should the engine learn to do it,
    end cleanly; never garbage."""
    case = verify.CASES["leblanc"]
    sets, h = case.overrides(360)
    from ipmpi.deck import locate
    from ipmpi.launch import run
    out = tmp_path / "leblanc_split.h5"
    args = [locate(case.deck)] + [a for s in sets + ["numerics.split_area=2.0"] for a in ("--set", s)]
    proc, _ = run(args + ["--out", out, "--quiet"], 1)
    assert proc.returncode in (0, 3), proc.stderr[-2000:]
    assert finite_everywhere(out)
    if proc.returncode == 3:
        assert "numerical breakdown" in proc.stderr and "final snapshot" in proc.stderr, proc.stderr[-2000:]
    else:
        from ipmpi.diagnostics.compare import read_ledger
        led = read_ledger(out)
        assert led["min_rho"].min() > 0 and led["min_e"].min() >= 0


def test_the_plateau_measures_score_the_exact_solution_0_and_see_a_blip():
    import numpy as np
    from ipmpi.exact import solve_riemann
    from verification.measures import plateau_measures
    ref = {"x0": 0.5, "gamma": 1.4, "left": (1.0, 0.0, 1.0), "right": (0.125, 0.0, 0.1)}
    sol = solve_riemann(ref["left"], ref["right"], ref["gamma"])
    x = np.linspace(0.0, 1.0, 2001)
    rho, u, p = sol.sample((x - 0.5) / 0.2)
    parts = {"p": p, "_un": u, "e": p / (0.4 * rho)}
    m = plateau_measures(parts, x, 0.2, 0.0025, ref, sol)
    assert max(m.values()) < 1e-12
    parts["p"] = np.where(np.abs(x - 0.685) < 0.005, 1.1 * p, p)        # a 10% blip at the contact (0.6854)
    assert plateau_measures(parts, x, 0.2, 0.0025, ref, sol)["plateau_dp"] == pytest.approx(0.1)


def test_contract_defaults_strip_the_numerics_and_the_ppc_and_nothing_else(tmp_path):
    """verify.py --contract-defaults (scaling/defaults_table.py): the deck as a user writes it who takes CONTRACT.md's
    numerics - no [numerics] table, no region's ppc - and every other key as shipped."""
    import tomllib
    from verification.cases import CASES, contract_defaults
    for name in ("sod", "sedov_cylindrical", "lax"):
        case = CASES[name]
        full = case.raw()
        with open(contract_defaults(case.deck, tmp_path), "rb") as fh:
            bare = tomllib.load(fh)
        assert "numerics" not in bare and all("ppc" not in r for r in bare["regions"])
        assert {k: v for k, v in full.items() if k != "numerics"} == {
            **bare, "regions": [{**b, **({"ppc": f["ppc"]} if "ppc" in f else {})}
                                for b, f in zip(bare["regions"], full["regions"])]}
