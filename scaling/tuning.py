#!/usr/bin/env python3
"""Tuning study of the method's free parameters (issue 3, item 3): error and time for each choice.

    python scaling/tuning.py [--ranks 1] [--problems sod sedov noh]

One parameter is varied at a time around the defaults of the deck schema
(ipmpi/deck.py): smooth_every (1, 2, 5, 10, never), the linear viscosity B,
the quadratic viscosity B2, the CFL number, the |divV| dt limit, and particles per cell (1x1, 2x2,
3x3).  The problems and their measures:

* Sod, 400 cells (t = 0.2): L1(rho) against the exact Riemann solution;
* Sedov cylindrical, the scene's h = 0.01 (t = 1): shock-radius error and L1(rho);
* Noh cylindrical, the scene's h = 0.01 (t = 0.6): post-shock density error
  (between 0.25 and 0.75 of the shock radius) and L1(rho).

(At h = 0.02 the Sedov radius error of the defaults happens to be 0.4%, at
h = 0.01 it is 3%: single coarse runs mislead, so the study uses the scenes'
resolutions.)

Every run also reports its total-energy drift, its step count and its wall time.
Writes scaling/results/tuning.csv and scaling/results/tuning.md.
"""
import argparse
import csv
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from ipmpi.deck import Numerics  # noqa: E402
from ipmpi.diagnostics.compare import conservation, l1_errors, noh_measures, sedov_measures  # noqa: E402
from ipmpi.launch import run  # noqa: E402

DEFAULTS = Numerics()

PROBLEMS = {
    # name: (base arguments, the region(s) whose ppc the ppc study sets)
    "sod": (["sod", "--set", "grid.h=0.0025"], [0, 1]),
    "sedov": (["sedov_cylindrical"], [0, 1]),
    "noh": (["noh_cylindrical"], [0]),
}

STUDIES = [
    ("smooth_every", [("1", 1), ("2", 2), ("5", 5), ("10", 10), ("never", 0)]),
    ("viscosity", [(str(b), b) for b in (0.25, 0.5, 1.0, 2.0)]),
    ("viscosity2", [(str(b), b) for b in (0.0, 0.5, 1.0, 2.0)]),
    ("cfl", [(str(c), c) for c in (0.25, 0.5, 0.8)]),
    ("divv_limit", [(str(c), c) for c in (0.1, 0.2, 0.5)]),
    ("ppc", [("1x1", 1), ("2x2", 2), ("3x3", 3)]),
]


def measure(problem, path):
    if problem == "sod":
        e = l1_errors(path)
        return {"error": e["rho"], "error_name": "L1(rho)", "L1_rho": e["rho"]}
    if problem == "sedov":
        m = sedov_measures(path)
        return {"error": abs(m["R_error"]), "error_name": "|R/R_exact - 1|", "L1_rho": m["L1_rho"]}
    m = noh_measures(path)
    return {"error": abs(m["rho_error"]), "error_name": "|rho_post/16 - 1|", "L1_rho": m["L1_rho"]}


def one_run(problem, key, value, ranks, tmp):
    base, regions = PROBLEMS[problem]
    args = list(base) + ["--set", "run.snapshots=0", "--quiet"]
    if key == "ppc":
        # the Sod deck's left region has 2 x 1 by default; the study sets every region alike
        for k in regions:
            args += ["--set", f"regions[{k}].ppc=[{value}, {value}]"]
    elif key is not None:
        args += ["--set", f"numerics.{key}={value}"]
    out = Path(tmp) / f"{problem}_{key}_{value}.h5"
    proc, wall = run(args + ["--out", out], ranks=ranks)
    row = {"problem": problem, "parameter": key or "default", "value": value, "exit": proc.returncode,
           "wall_s": round(wall, 2)}
    if proc.returncode != 0 and not out.exists():
        row.update(error=float("nan"), L1_rho=float("nan"), energy_drift=float("nan"), steps=0)
        return row
    m = measure(problem, out)
    c = conservation(out)
    row.update(error=m["error"], error_name=m["error_name"], L1_rho=m["L1_rho"],
               energy_drift=c["energy_drift"], steps=c["steps"])
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--problems", nargs="+", default=list(PROBLEMS), choices=list(PROBLEMS))
    ap.add_argument("--out-dir", default=str(ROOT / "scaling" / "results"))
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for problem in a.problems:
            for key, values in STUDIES:
                for label, value in values:
                    r = one_run(problem, key, value, a.ranks, tmp)
                    r["label"] = label
                    rows.append(r)
                    print(f"{problem:6s} {key:13s} {label:6s} error {r['error']:.3e}  L1(rho) {r['L1_rho']:.3e}  "
                          f"energy {100 * r['energy_drift']:+6.1f}%  steps {r['steps']:5d}  {r['wall_s']:6.1f} s"
                          + ("" if r["exit"] == 0 else f"  exit {r['exit']}"), flush=True)
    out = Path(a.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cols = ["problem", "parameter", "label", "exit", "error", "L1_rho", "energy_drift", "steps", "wall_s"]
    with open(out / "tuning.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    lines = ["# Tuning study", "",
             f"`python scaling/tuning.py --ranks {a.ranks}`: one parameter varied at a time around the defaults "
             f"(cfl {DEFAULTS.cfl}, viscosity B {DEFAULTS.viscosity}, viscosity2 B2 {DEFAULTS.viscosity2}, "
             f"smooth_every {DEFAULTS.smooth_every}, divv_limit {DEFAULTS.divv_limit}; ppc as in each scene). Sod at 400 cells, Sedov and Noh "
             "cylindrical at h = 0.01 (120 x 120 and 100 x 100 cells). Wall times on a shared 2-core machine (noisy). "
             "The default of each parameter is in bold.", ""]
    defaults = {"smooth_every": str(DEFAULTS.smooth_every), "viscosity": str(DEFAULTS.viscosity),
                "viscosity2": str(DEFAULTS.viscosity2), "cfl": str(DEFAULTS.cfl),
                "divv_limit": str(DEFAULTS.divv_limit), "ppc": None}
    for problem in a.problems:
        sub = [r for r in rows if r["problem"] == problem]
        name = next((r.get("error_name") for r in sub if r.get("error_name")), "error")
        lines += [f"## {problem}: {name}", "",
                  "| parameter | value | error | L1(rho) | energy drift | steps | wall s |", "|---|---|---:|---:|---:|---:|---:|"]
        for r in sub:
            label = r["label"]
            if defaults.get(r["parameter"]) == label:
                label = f"**{label}**"
            flag = "" if r["exit"] == 0 else f" (exit {r['exit']})"
            lines.append(f"| {r['parameter']} | {label}{flag} | {r['error']:.3e} | {r['L1_rho']:.3e} | "
                         f"{100 * r['energy_drift']:+.1f}% | {r['steps']} | {r['wall_s']:.1f} |")
        lines.append("")
    (out / "tuning.md").write_text("\n".join(lines))
    print(f"wrote {out / 'tuning.csv'} and {out / 'tuning.md'}")


if __name__ == "__main__":
    main()
