#!/usr/bin/env python3
"""Convergence tables of the multi-material scenes, with the defaults a user gets (issue 10):

- water_air (stiffened-gas water against air, pressure ratio 1e4): relative L1 of rho and p, the interface
  against x0 + u* t (in cells), the largest pressure deviation |p - p*| / p* within 3 cells of it;
- copper_impact (Mie-Gruneisen copper on copper): Us, up, p of the shocked state against the Hugoniot,
  the front against x0 + Us t (in cells), relative L1 of rho and p;
- material_jump (water and air, 1000:1, at uniform velocity): the largest |p / p0 - 1|.

    python scaling/materials_convergence.py [--ranks 2] [--refine 3] [--quick]

Each row: the cells per unit length, the measures, the wall time and the rate from the file's /timings.
Writes scaling/results/materials_convergence.csv and .md (the README quotes the .md); --quick runs the
coarsest resolution only into a temporary directory (the test suite does this).
"""
import argparse
import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from ipmpi.diagnostics import compare  # noqa: E402
from ipmpi.diagnostics.timings import run_rate  # noqa: E402
from ipmpi.launch import command, mpi_env  # noqa: E402

SCENES = {"water_air": 0.0025, "copper_impact": 0.005, "material_jump": 0.0025}   # the scenes' own h


def strip(scene, h):
    """--set arguments for a strip 4 cells wide at cell size h (the scenes' regions span the width)."""
    from ipmpi.deck import load_deck
    deck = load_deck(scene).deck
    w = 4 * h
    sets = [f"grid.h={h!r}", f"grid.hi=[{deck.grid.hi[0]!r}, {w!r}]"]
    for k, reg in enumerate(deck.regions):
        sets.append(f"regions[{k}].hi=[{reg.hi[0]!r}, {w!r}]")
    return sets


def run(scene, h, ranks, out):
    args = [scene, "--out", out, "--quiet"] + [a for s in strip(scene, h) for a in ("--set", s)]
    t0 = time.time()
    proc = subprocess.run(command(args, ranks), env=mpi_env(), capture_output=True, text=True)
    wall = time.time() - t0
    if proc.returncode:
        sys.exit(f"{scene} at h = {h}: exit {proc.returncode}\n{proc.stderr[-2000:]}")
    return wall, run_rate(out)[0]


def measure(scene, out):
    if scene == "water_air":
        m = compare.interface_measures(out)
        l1 = compare.relative_l1(out)
        return {"L1_rho": l1["rho"], "L1_p": l1["p"], "interface_cells": m["interface_error_cells"],
                "p_oscillation": m["p_oscillation"]}
    if scene == "copper_impact":
        m = compare.plate_impact_measures(out)
        l1 = compare.relative_l1(out)
        return {"Us_err": m["Us"] / m["Us_exact"] - 1, "up_err": m["up"] / m["up_exact"] - 1,
                "p_err": m["p"] / m["p_exact"] - 1, "front_cells": m["front_error_cells"],
                "L1_rho": l1["rho"], "L1_p": l1["p"]}
    return {"p_deviation": compare.equilibrium_deviation(out)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--refine", type=int, default=3, help="resolutions: h, h/2, ... (this many)")
    ap.add_argument("--quick", action="store_true", help="the scenes' own h only, into a temporary directory")
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for scene, h0 in SCENES.items():
            for k in range(1 if a.quick else a.refine):
                h = h0 / 2 ** k
                out = str(Path(tmp) / f"{scene}_{k}.h5")
                wall, rate = run(scene, h, a.ranks, out)
                row = {"scene": scene, "h": h, "cells_per_unit": round(1 / h), "ranks": a.ranks,
                       **measure(scene, out), "wall_s": wall, "rate_per_rank": rate}
                rows.append(row)
                print(", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()),
                      flush=True)
    if a.quick:
        return rows
    res = ROOT / "scaling" / "results"
    keys = sorted({k for r in rows for k in r}, key=lambda k: list(rows[0]).index(k) if k in rows[0] else 99)
    with open(res / "materials_convergence.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    lines = ["# Multi-material scenes: convergence with the defaults", "",
             f"`python scaling/materials_convergence.py --ranks {a.ranks} --refine {a.refine}`, "
             f"{time.strftime('%Y-%m-%d')}. Each scene as embedded, in a strip 4 cells wide, at h, h/2, ...", ""]
    for scene in SCENES:
        sub = [r for r in rows if r["scene"] == scene]
        cols = [k for k in sub[0] if k not in ("scene", "ranks")]
        lines += [f"## {scene}", "", "| " + " | ".join(cols) + " |", "|" + "---:|" * len(cols)]
        for r in sub:
            lines.append("| " + " | ".join(f"{r[c]:.4g}" if isinstance(r[c], float) else str(r[c]) for c in cols)
                         + " |")
        lines.append("")
    (res / "materials_convergence.md").write_text("\n".join(lines))
    print(f"wrote {res / 'materials_convergence.md'}")


if __name__ == "__main__":
    main()
