#!/usr/bin/env python3
"""Sod convergence table: L1 errors against the exact Riemann solution and wall time per resolution.

    python scaling/sod_convergence.py [--ranks 1] [--cells 200 400 800 1600]

Writes scaling/results/sod_convergence.csv and .md (the README quotes the .md).
"""
import argparse
import csv
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from ipmpi.diagnostics.compare import conservation, l1_errors  # noqa: E402
from ipmpi.diagnostics.timings import run_rate  # noqa: E402

from ipmpi.launch import command, mpi_env  # noqa: E402

ENV = mpi_env()


def run_sod(cells, ranks, out):
    h = 1.0 / cells
    width = 8 * h                                  # 8 cells across the strip at every resolution
    args = ["sod", "--set", f"grid.h={h!r}", "--set", f"grid.hi=[1.0, {width!r}]",
            "--set", f"regions[0].hi=[0.5, {width!r}]", "--set", f"regions[1].hi=[1.0, {width!r}]",
            "--set", "run.snapshots=0", "--out", out, "--quiet"]
    cmd = command(args, ranks)
    t0 = time.time()
    proc = subprocess.run(cmd, env=ENV, capture_output=True, text=True)
    wall = time.time() - t0
    if proc.returncode:
        sys.exit(proc.stderr)
    rate = run_rate(out)[0]                     # from the file's /timings, not the end-of-run message
    err = l1_errors(out)
    cons = conservation(out)
    return {"cells": cells, "particles": None, "steps": cons["steps"], "wall_s": wall,
            "particle_steps_per_s_per_rank": rate, "L1_rho": err["rho"], "L1_u": err["u"], "L1_p": err["p"],
            "energy_drift": cons["energy_drift"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--cells", type=int, nargs="+", default=[200, 400, 800, 1600])
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in a.cells:
            row = run_sod(n, a.ranks, f"{tmp}/sod{n}.h5")
            import h5py
            with h5py.File(f"{tmp}/sod{n}.h5") as f:
                row["particles"] = int(f["snapshots"]["000000"]["particles"]["id"].shape[0])
            rows.append(row)
    for prev, row in zip(rows, rows[1:]):
        row["order_rho"] = math.log(prev["L1_rho"] / row["L1_rho"]) / math.log(row["cells"] / prev["cells"])
    res = ROOT / "scaling" / "results"
    res.mkdir(parents=True, exist_ok=True)
    keys = ["cells", "particles", "steps", "wall_s", "particle_steps_per_s_per_rank", "L1_rho", "L1_u", "L1_p",
            "order_rho", "energy_drift"]
    with open(res / "sod_convergence.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for row in rows:
            w.writerow({k: row.get(k, "") for k in keys})
    lines = [f"Sod, t = 0.2, default numerics, {a.ranks} rank(s); `python scaling/sod_convergence.py`", "",
             "| cells | particles | steps | wall s | L1(rho) | L1(u) | L1(p) | order(rho) | energy drift |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for row in rows:
        order = f"{row['order_rho']:.2f}" if "order_rho" in row else ""
        lines.append(f"| {row['cells']} | {row['particles']} | {row['steps']} | {row['wall_s']:.2f} | "
                     f"{row['L1_rho']:.2e} | {row['L1_u']:.2e} | {row['L1_p']:.2e} | {order} | {row['energy_drift']:+.1e} |")
    (res / "sod_convergence.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
