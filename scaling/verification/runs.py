"""Running the verification cases: one run of a case at one size and rank count, and its row of the table.

A row holds the run's exit status, its timings (wall time of the process, and from the output file's
/timings the time loop without snapshot writing and the particle-steps per second per rank), the
stability figures (min rho, min e, NaN), the energy drift and the case's measures.  Also the
Woodward-Colella reference run (make_reference).
"""
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from ipmpi.deck import locate
from ipmpi.diagnostics.compare import binned_profile, conservation, read_ledger, read_snapshot
from ipmpi.diagnostics.timings import run_figures
from ipmpi.launch import mpi_env, run

from . import WC_REFERENCE
from .cases import CASES, STRIP_CELLS
from .tables import add_orders


def finite_everywhere(path):
    """No NaN or inf in any complete snapshot (particles and grid) nor in the ledger of the output file."""
    import h5py
    with h5py.File(path, "r") as f:
        for name in f["snapshots"]:
            g = f["snapshots"][name]
            if not g.attrs.get("complete", False):
                continue
            for grp in ("particles", "grid"):
                for k in g[grp]:
                    a = g[grp][k][:]
                    if a.dtype.kind == "f" and not np.isfinite(a).all():
                        return False
        for k in f["ledger"]:
            a = f["ledger"][k][:]
            if a.dtype.kind == "f" and not np.isfinite(a).all():
                return False
    return True


def run_one(case, cells, ranks, workdir, launcher="mpirun", env=None):
    """Run `case` at `cells` on `ranks` ranks; returns one row (dict) of the table."""
    sets, h = case.overrides(cells)
    out = Path(workdir) / f"{case.name}_{cells}_{ranks}.h5"
    args = [locate(case.deck)] + [a for s in sets for a in ("--set", s)] + ["--out", out, "--quiet"]
    row = {"case": case.name, "cells": cells, "ranks": ranks, "h": h}
    try:
        proc, wall = run(args, ranks, launcher, timeout=case.timeout, env=env or mpi_env())
    except Exception as exc:            # a timeout: recorded, not hidden
        row.update({"exit": -1, "message": f"{exc.__class__.__name__}: {exc}"})
        return row
    row["exit"] = proc.returncode
    row["wall_s"] = wall
    row["message"] = ""
    if proc.returncode:
        lines = proc.stderr.strip().splitlines() or [""]
        err = [ln for ln in lines if "error" in ln.lower() or "breakdown" in ln.lower()]
        row["message"] = (err or lines)[-1].strip()
    if not out.exists():
        return row
    try:
        figures = run_figures(out)          # None if the run did not end (a breakdown)
        if figures:
            row["loop_s"] = figures["steps_seconds"]
            row["particle_steps_per_s"] = figures["rate_per_rank"]
        led = read_ledger(out)
        root, _, p0 = read_snapshot(out, 0)
        row["particles"] = int(p0["id"].size)
        row["total_cells"] = int(round((root["hi"][0] - root["lo"][0]) / h)) * int(round((root["hi"][1] - root["lo"][1]) / h))
        row["steps"] = int(led["step"][-1])
        row["t_end"] = float(led["time"][-1])
        row["min_rho"] = float(np.nanmin(led["min_rho"]))
        row["min_e"] = float(np.nanmin(led["min_e"]))
        row["nan"] = not finite_everywhere(out)
        row["energy_drift"] = conservation(out)["energy_drift"]
        row.update(case.measure(out, case, h))
    except Exception as exc:
        row["measure_error"] = f"{exc.__class__.__name__}: {exc}"
    finally:
        out.unlink(missing_ok=True)
        out.with_suffix(".xdmf").unlink(missing_ok=True)
    return row


def run_case(case, sizes, ranks, stability_ranks, workdir, launcher="mpirun", jobs=1, other_sizes=None):
    """All runs of one case; returns (rows of `ranks`, all rows).  The other rank counts of `stability_ranks`
    run at `other_sizes` (default: every size)."""
    other = list(sizes if other_sizes is None else other_sizes)
    todo = [(n, r) for r in sorted(set([ranks] + list(stability_ranks))) for n in (sizes if r == ranks else other)]
    if jobs > 1:
        with ThreadPoolExecutor(jobs) as pool:
            rows = list(pool.map(lambda nr: run_one(case, nr[0], nr[1], workdir, launcher), todo))
    else:
        rows = [run_one(case, n, r, workdir, launcher) for n, r in todo]
    for r in sorted(set(x["ranks"] for x in rows)):
        add_orders([x for x in rows if x["ranks"] == r], ["L1_rho", "L1_u", "L1_p"])
    return [x for x in rows if x["ranks"] == ranks], rows


def make_reference(cells, ranks, launcher="mpirun"):
    """Run WC at `cells` cells and store its binned profile (bins of h) as the reference CSV."""
    case = CASES["woodward_colella"]
    with tempfile.TemporaryDirectory() as tmp:
        sets, h = case.overrides(cells)
        out = Path(tmp) / "wc_ref.h5"
        args = [locate(case.deck)] + [a for s in sets for a in ("--set", s)] + ["--out", out, "--quiet"]
        proc, wall = run(args, ranks, launcher)
        if proc.returncode:
            sys.exit(f"the reference run failed (exit {proc.returncode}):\n{proc.stderr[-2000:]}")
        write_reference(out, cells, ranks, wall)


def write_reference(h5, cells, ranks, wall, path=WC_REFERENCE):
    """The final state of the run `h5` binned by its h: the reference profile (CSV z, rho, u, p, e)."""
    root, attrs, parts = read_snapshot(h5)
    h = float(root["h"])
    edges = np.arange(0.0, 1.0 + 0.5 * h, h)
    vol = parts["mass"] / parts["rho"]
    c, rho = binned_profile(parts["z"], parts["rho"], vol, edges)
    cols = [c, rho] + [binned_profile(parts["z"], parts[k], parts["mass"], edges)[1] for k in ("u", "p", "e")]
    good = np.isfinite(rho)
    data = np.column_stack([a[good] for a in cols])
    head = (f"# Woodward-Colella reference: ipmpi's own run at {cells} cells (h = {h:.6g}, a strip of "
            f"{STRIP_CELLS} cells, the numerics of scaling/cases/woodward_colella.toml), {ranks} rank(s), "
            f"t = {float(attrs['time']):.6g}, {int(read_ledger(h5)['step'][-1])} steps, {wall:.0f} s wall; "
            f"particle values averaged in bins of h (rho by volume, u p e by mass). Regenerate: "
            f"python scaling/verify.py --make-reference --reference-cells {cells} --ranks {ranks}\n")
    with open(path, "w") as fh:
        fh.write(head)
        fh.write("z,rho,u,p,e\n")
        for line in data:
            fh.write(",".join(f"{v:.7g}" for v in line) + "\n")
    print(f"wrote {path}")
