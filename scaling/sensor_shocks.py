"""The shock sensor on the shock cases: scaling/verify.py's quick sizes with numerics.sensor off (the defaults),
"viscosity" and true, side by side; the finest size's measures into scaling/results/sensor/summary.md.

    python scaling/sensor_shocks.py              # runs verify.py three times (about 15 minutes here)
    python scaling/sensor_shocks.py --only viscosity on    # those settings only
    python scaling/sensor_shocks.py --tabulate   # the table again from the CSVs in scaling/results/sensor/
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
OUT = ROOT / "results" / "sensor"
sys.path.insert(0, str(ROOT))
from verification.columns import rows_of, run_column, write_table  # noqa: E402

CASES = ["sod", "lax", "sedov_cylindrical", "sedov_spherical", "noh_planar", "noh_cylindrical", "vacuum_expansion"]
SETTINGS = [("defaults (sensor off)", "off", "false"), ('sensor = "viscosity"', "viscosity", '"viscosity"'),
            ("sensor = true", "on", "true")]
# the measures per case (scaling/verify.py's docstring defines them)
MEASURES = {"sod": ["L1_rho"], "lax": ["L1_rho"], "sedov_cylindrical": ["L1_rho", "R_error"],
            "sedov_spherical": ["L1_rho", "R_error"], "noh_planar": ["L1_rho", "rho_post"],
            "noh_cylindrical": ["L1_rho", "rho_post"], "vacuum_expansion": ["L1_rho", "front_error"]}


def run(only=None):
    """verify.py for each setting (only: the tags to run); the sensor's runs also on 2 ranks (the same errors)."""
    for _, tag, value in SETTINGS:
        if only and tag not in only:
            continue
        ranks = ["2"] if tag == "on" else []
        run_column(OUT / tag, ["--cases", *CASES, "--stability-ranks", *ranks, "--set", f"numerics.sensor={value}"])


def tabulate():
    lines = ["# The shock sensor on the shock cases", "",
             "`python scaling/sensor_shocks.py`: scaling/verify.py --quick on 1 rank, the finest quick size of each "
             "case (its docstring defines the measures; rho_post: Noh's post-shock density, exact 4 planar and 16 "
             "cylindrical; R_error: Sedov's shock radius, relative; front_error: the vacuum front, in fan lengths).",
             "", "| case | cells | measure | " + " | ".join(s[0] for s in SETTINGS) + " |",
             "|---|---|---|" + "---|" * len(SETTINGS)]
    for case in CASES:
        rows = [rows_of(OUT / tag / f"{case}.csv")[-1] for _, tag, _ in SETTINGS]
        for m in MEASURES[case]:
            lines.append(f"| {case} | {rows[0]['cells']} | {m} | " + " | ".join(f"{float(r[m]):.4g}" for r in rows)
                         + " |")
    lines += ["", "## Sod's start-up errors (issue 15), per resolution", "",
              "The largest deviation in the star plateau, PLATEAU_MARGIN = 3 cells clear of the fan's tail and of the "
              "shock (scaling/verification/measures.py, plateau_measures): dp = max |p / p* - 1| (the blip at the "
              "contact), du = max |u / u* - 1| (the overshoot behind the shock), de = max e / e*_R - 1 between the "
              "contact and the shock (the spike of the contact's particles); exact p* 0.3031, u* 0.9274, "
              "e*_R 2.854.", "",
              "| cells | " + " | ".join(f"{s[0]}: dp, du, de" for s in SETTINGS) + " |",
              "|---|" + "---|" * len(SETTINGS)]
    sod = [rows_of(OUT / tag / "sod.csv") for _, tag, _ in SETTINGS]
    for k, r0 in enumerate(sod[0]):
        lines.append(f"| {r0['cells']} | " + " | ".join(
            f"{float(rows[k]['plateau_dp']):.3f}, {float(rows[k]['plateau_du']):.3f}, {float(rows[k]['plateau_de']):+.3f}"
            for rows in sod) + " |")
    lines += ["", "variant_threshold_variance.diff (beside this file): the variant with a threshold on chi and the node "
              "velocity variance as the smoothing's second gate, measured and not kept (README, \"Smooth flow\")."]
    write_table(OUT / "summary.md", lines)


if __name__ == "__main__":
    if "--tabulate" not in sys.argv:
        run(sys.argv[sys.argv.index("--only") + 1:] if "--only" in sys.argv else None)
    tabulate()
