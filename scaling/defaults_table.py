"""Every verification case as a user gets it who does not tune (issue 15 part 1): scaling/verify.py --quick with
CONTRACT.md's numerics defaults (each deck without its [numerics] table and its regions' ppc: the seed's force,
one particle per cell, no splitting, no sensor), beside the scenes' own settings and beside candidate defaults;
the finest quick size's measures into scaling/results/defaults/summary.md.

    python scaling/defaults_table.py              # runs verify.py once per column (about 12 minutes here)
    python scaling/defaults_table.py --only split # that column only
    python scaling/defaults_table.py --tabulate   # the table again from the CSVs in scaling/results/defaults/
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
OUT = ROOT / "results" / "defaults"
sys.path.insert(0, str(ROOT))
from verification.columns import rows_of, run_column, write_table  # noqa: E402

# (column, tag, verify.py arguments)
COLUMNS = [
    ("contract defaults", "contract", ["--contract-defaults"]),
    ("the scene's settings", "scene", []),
    ("defaults + split_area 2", "split", ["--contract-defaults", "--set", "numerics.split_area=2.0",
                                          "--set", "numerics.split_generations=8"]),
    ("defaults + compatible + split_area 2", "compatible",
     ["--contract-defaults", "--set", 'numerics.force="compatible"', "--set", "numerics.split_area=2.0",
      "--set", "numerics.split_generations=8"]),
]
# the measures per case (scaling/verify.py's docstring and verification/measures.py define them)
MEASURES = {"sod": ["L1_rho", "plateau_dp"], "lax": ["L1_rho"], "einfeldt123": ["L1_rho"], "leblanc": ["L1_rho"],
            "woodward_colella": ["L1_rho"], "sedov_cylindrical": ["L1_rho", "R_error"],
            "sedov_spherical": ["L1_rho", "R_error"], "noh_planar": ["L1_rho", "rho_post"],
            "noh_cylindrical": ["L1_rho", "rho_post"], "noh_spherical": ["L1_rho", "rho_post"],
            "vacuum_expansion": ["L1_rho", "front_error"], "moving_jump": ["L1_rho"]}


def run(only=None):
    for _, tag, args in COLUMNS:
        if only and tag not in only:
            continue
        run_column(OUT / tag, ["--stability-ranks", "--jobs", "2", *args], check=False)   # a breakdown is a result


def _cell(row, key):
    if row is None:
        return "not run"
    if row.get("exit") not in ("0", 0):
        return f"exit {row.get('exit')}"
    try:
        return f"{float(row[key]):.4g}"
    except (KeyError, ValueError):
        return "-"


def tabulate():
    lines = ["# Every verification case with the defaults (issue 15 part 1)", "",
             "`python scaling/defaults_table.py`: scaling/verify.py --quick on 1 rank, the finest quick size of each "
             "case. *contract defaults*: the deck without its [numerics] table and its regions' ppc (the seed's "
             "force, one particle per cell, no splitting, no sensor: what a user who does not tune gets). *the "
             "scene's settings*: the deck as shipped. The other columns are candidate defaults. Measures: L1_rho, "
             "the particle L1 of rho; R_error, Sedov's shock radius, relative; rho_post, Noh's post-shock density "
             "(exact 4, 16, 64); front_error, the vacuum front in fan lengths; plateau_dp, Sod's pressure blip at the "
             "contact (the largest |p/p* - 1| in the star plateau).", "",
             "| case | cells | measure | " + " | ".join(c[0] for c in COLUMNS) + " |",
             "|---|---|---|" + "---|" * len(COLUMNS)]
    for case, keys in MEASURES.items():
        rows = [(rows_of(OUT / tag / f"{case}.csv") or [None])[-1] for _, tag, _ in COLUMNS]   # the finest size
        if all(r is None for r in rows):
            continue
        cells = next(r["cells"] for r in rows if r is not None)
        for k in keys:
            lines.append(f"| {case} | {cells} | {k} | " + " | ".join(_cell(r, k) for r in rows) + " |")
    write_table(OUT / "summary.md", lines)


if __name__ == "__main__":
    if "--tabulate" not in sys.argv:
        run(sys.argv[sys.argv.index("--only") + 1:] if "--only" in sys.argv else None)
    tabulate()
