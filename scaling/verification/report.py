"""summary.md of the verification: the targets of issue 3 with what was measured and a verdict, the notes
on what limits the missed ones, the stability summary and table, and one table and picture per case.
"""
import math
import time
from pathlib import Path

import numpy as np

from .cases import CASES
from .tables import case_table, show, stability_ok, stability_table


GODUNOV_SOD_400 = 5.7e-3      # issue 3: first-order exact-flux Godunov at 400 cells, CFL 0.9


def targets(results, peers_sod=None):
    """Lines of the targets table: (target, measured, verdict)."""
    out = []

    def row_at(case, cells):
        rows = results.get(case, [])
        return next((r for r in rows if r["cells"] == cells), None)

    def finest(case):
        rows = [r for r in results.get(case, []) if r.get("exit") == 0]
        return rows[-1] if rows else None

    r = row_at("sod", 400)
    if r and r.get("L1_rho") is not None:
        v = r["L1_rho"]
        out.append(("Sod 400 cells: L1(rho) <= first-order Godunov (5.7e-3)", f"{v:.2e}",
                    "met" if v <= GODUNOV_SOD_400 else f"missed by {v / GODUNOV_SOD_400:.2f}x"))
    sod = [r for r in results.get("sod", []) if r.get("L1_rho")]
    if len(sod) >= 2:
        orders = [r["order_L1_rho"] for r in sod if "order_L1_rho" in r]
        o = math.log(sod[0]["L1_rho"] / sod[-1]["L1_rho"]) / math.log(sod[-1]["cells"] / sod[0]["cells"])
        out.append((f"Sod order of L1(rho) >= 0.6 ({sod[0]['cells']} to {sod[-1]['cells']} cells)",
                    f"{o:.2f} overall; successive {', '.join(f'{x:.2f}' for x in orders)}",
                    "met" if o >= 0.6 else f"missed by {0.6 - o:.2f}"))
    for case in ("sedov_cylindrical", "sedov_spherical"):
        r = finest(case)
        if r and r.get("R_error") is not None:
            v = abs(r["R_error"])
            out.append((f"{case}: shock radius within 2% (finest, {r['cells']} cells)", f"{100 * r['R_error']:+.1f}%",
                        "met" if v <= 0.02 else f"missed: {100 * v:.1f}% vs 2%"))
    for case, ex in (("noh_planar", 4), ("noh_cylindrical", 16), ("noh_spherical", 64)):
        r = finest(case)
        if r and r.get("rho_error") is not None:
            v = abs(r["rho_error"])
            out.append((f"{case}: post-shock density within 5% of {ex} (finest, {r['cells']} cells)",
                        f"{r['rho_post']:.2f} ({100 * r['rho_error']:+.1f}%)",
                        "met" if v <= 0.05 else f"missed: {100 * v:.1f}% vs 5%"))
    r = finest("vacuum_expansion")
    if r and r.get("front_error") is not None:
        v = abs(r["front_error"])
        fe = (r["outermost"] - r["front_exact"]) / (r["front_exact"] - 0.5)
        out.append((f"vacuum front within 5% (finest, {r['cells']} cells)",
                    f"0.1%-mass front {100 * r['front_error']:+.1f}% of the fan; outermost particle "
                    f"{100 * fe:+.1f}% of the fan",
                    "met" if v <= 0.05 else f"missed: {100 * v:.1f}% vs 5% (0.1%-mass front)"))
    rows = [r for r in results.get("moving_jump", []) if r.get("p_dev_particles") is not None]
    if rows:
        meas = "; ".join(f"{r['cells']} cells: {r['p_dev_particles']:.1e} (grid {r['p_dev_grid']:.1e})" for r in rows)
        miss = [r for r in rows if not max(r["p_dev_particles"], r["p_dev_grid"]) < 1e-6]
        verdict = "met at every resolution" if not miss else (
            "missed at " + ", ".join(f"{r['cells']} cells by {max(r['p_dev_particles'], r['p_dev_grid']) / 1e-6:.2g}x"
                                     for r in miss) + "; met at the others")
        out.append(("moving 1000:1 jump: pressure deviation < 1e-6 relative (particles and grid nodes within 0.1 of "
                    "the jump)", meas, verdict))
    if peers_sod:
        out.extend(peers_sod)
    return out


def speed_targets(sod_rows, peers):
    """Issue 3's speed targets on Sod, against the peer lines (if they ran)."""
    out = []
    ok = [r for r in sod_rows if r.get("exit") == 0 and r.get("L1_rho")]
    if not ok:
        return out
    for label, pts, _ in peers:
        pts = sorted(pts, key=lambda p: p[1])
        if len(pts) < 2:
            continue
        # peer time at our error level, interpolated in log-log along the peer's curve (errors ascending)
        errs = np.log([p[1] for p in pts])
        secs = np.log([p[0] for p in pts])
        cmp = []
        for r in ok:
            e = math.log(r["L1_rho"])
            if errs[0] <= e <= errs[-1]:
                t_peer = math.exp(np.interp(e, errs, secs))
                cmp.append((r["cells"], r["wall_s"], r["loop_s"], t_peer))
        if not cmp:
            out.append((f"Sod vs {label}", "no common error level", ""))
            continue
        factor = 4.0 if "Godunov" in label else 0.1
        worst = max(c[2] / c[3] for c in cmp)
        what = ", ".join(f"{c[0]} cells: {c[2]:.3f} s loop / {c[1]:.2f} s wall vs {c[3]:.3f} s" for c in cmp)
        target = "within 4x of" if factor == 4.0 else "at most 1/10 of"
        out.append((f"Sod time at equal L1(rho): {target} {label}", what + f"; worst ratio (loop) {worst:.2g}",
                    "met" if worst <= factor else f"missed by {worst / factor:.3g}x (time ratio {worst:.3g}, target "
                    f"{factor:g})"))
    return out


# what limits the targets that are missed (observations from these runs; the numbers are in the tables)
NOTES = """\
What limits the missed targets (observed in the default run of this driver; the numbers are in the case
tables below and may move when the engine changes - regenerate):

- **Sedov shock radius.** The Sedov scenes run the energy-compatible force with particle splitting
  (README Method note 9). The total energy is conserved to round-off (column energy drift, 1e-12 or
  less). Cylindrical: -0.04%, +0.5%, +0.6%, +0.6% at 30, 60, 90, 120 cells; spherical: +3.4%, +2.2%,
  +2.0%, +1.7%, still converging. The spherical shock is wider (peak density 2.4 - 3.1 against the
  cylindrical 3.5 - 4.5, exact 6): its hottest particles, light ones beside the axis, hold the time step
  about 2.6 times shorter, so smoothing (every 5 steps) acts that much more often per unit time.
  L1(rho) now falls with resolution (cylindrical 0.23 to 0.094, spherical 0.21 to 0.14).
- **Noh post-shock density.** Spherical converges and meets 5% at 400 cells (-44%, -22%, -6%, +2%).
  Cylindrical passes through the exact value and overshoots (-19%, -3%, +7%, +12% from 50 to 400 cells).
  Planar settles at 4.53 (+13%) from 400 cells on and does not converge. The energy falls by 5-20% in all
  three (the wall-heating region is 1, 4 and 8 cells wide). Not explained here: an engine finding.
- **Vacuum front.** The particle method has no mass beyond its outermost particle, and the exact
  profile puts 0.1% of the mass over the last third of the fan, where rho ~ 1e-3 - 1e-4; the front (0.1%
  mass quantile) lags by 26%, 20%, 17%, 12%, 11% of the fan from 100 to 1600 cells, and the outermost
  particle sits at 0.75 against the exact front 1.09 (L1 of the fan stalls at 1.2e-2).
- **Pressure across the moving jump.** Within 0.1 of the jump the pressure is uniform to round-off
  (<= 1e-14) from 200 cells on, 8e-9 at 100 cells (the quick size of 50 cells: 7e-6, grid 4e-5), so the
  mixed-cell claim holds. Further from the jump (column "whole window") the numerical precursor of the
  rarefaction from the z_lo wall reaches in, 1e-6 - 1e-2: a boundary wave, not the jump.
- **Hard cases (all end with exit 0, positive density and energy, 1 and 2 ranks alike).**
  Einfeldt 1-2-3 opens a vacuum gap at the centre (0.32 wide at 100 cells, 0.14 at 1600) where the exact
  solution has rho* = 0.022, and its L1(rho) stalls at 2.2e-2 from 400 cells on; the particle L1 does
  not even see the gap (no particles in it). The centre is too hot (e 0.51 against 0.22) and the energy
  drift is -8%. Leblanc runs to the end without splitting, but its contact lags by 0.6 - 0.65 of the 9
  units at every resolution (an internal-energy spike there, the classic Lagrangian failure), and its
  shock position wanders (-60 to +8 cells); with splitting (split_area = 2) it breaks down with exit 3 -
  the time step vanishes at t ~ 2 (tested in tests/verification/test_verify_quick.py). Woodward-Colella
  gains 13-35% energy (the smoothing step: with smooth_every = 0 the gain is 3% at 400 cells), and the
  coarse runs put the right-running shock far right of the fine run (0.976, 0.925, 0.907, 0.889 from 200
  to 1600 cells against 0.866 at 6400), with a spurious dense, hot layer at the z_hi wall; the WC
  reference, our own fine run, is therefore not converged either.
- **Speed.** The whole-run wall time includes about 1 s of start-up (Python, numba cache, MPI); the
  peers' times are their time loops only, so compare them with the "time loop" line and column.
"""


def write_summary(outdir, results, all_rows, quick, ranks, stability_ranks, peers_sod, elapsed):
    lines = ["# Verification: speed against error (issue 3)", "",
             f"Generated by `python scaling/verify.py{' --quick' if quick else ''}` "
             f"({ranks} rank(s) for the tables, stability also on {sorted(set(stability_ranks))}; "
             f"{time.strftime('%Y-%m-%d %H:%M')}; " + (f"{elapsed:.0f} s in all" if elapsed else "redrawn from the CSVs")
             + "). Definitions of every measure: "
             "the docstring of `scaling/verify.py`. `wall s` is the whole process (about 1 s of start-up); "
             "`loop s` the time loop without snapshot writing. Pictures: `<case>.png` (error against time, "
             "log-log); tables: `<case>.csv`.", ""]
    tg = targets(results, peers_sod)
    if tg:
        lines += ["## Targets of issue 3 (measured, not asserted)", "", "| target | measured | verdict |", "|---|---|---|"]
        lines += [f"| {a} | {b} | {c} |" for a, b, c in tg]
        lines += ["", NOTES, ""]
    bad = [r for r in all_rows if not stability_ok(r)]
    lines += ["## Stability (issue 3 item 5)", ""]
    if bad:
        lines.append(f"{len(bad)} of {len(all_rows)} runs did not end cleanly (exit 0, no NaN, min rho > 0, min e >= 0):")
        lines += [f"- {r['case']} at {r['cells']} cells on {r['ranks']} rank(s): exit {r.get('exit')}, "
                  f"min rho {show(r.get('min_rho'), '.3g')}, min e {show(r.get('min_e'), '.3g')}: "
                  f"{r.get('message', '')}"
                  for r in bad]
    else:
        lines.append(f"All {len(all_rows)} runs ended with exit 0, no NaN, min rho > 0 and min e >= 0.")
    lines += ["", "<details><summary>every run</summary>", "", stability_table(all_rows), "</details>", "",
              "## Cases", ""]
    for name, rows in results.items():
        lines.append(case_table(CASES[name], rows))
        lines.append(f"![{name}]({name}.png)\n")
    (Path(outdir) / "summary.md").write_text("\n".join(lines))
