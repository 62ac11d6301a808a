"""The tables of the verification: one CSV and one markdown table per case, and the stability table.

The rows are run_one's; a CSV keeps every row (all sizes, all rank counts) with the columns COLUMNS and
then the case's own measures; load_rows reads it back typed.  Also the convergence order between
successive resolutions (add_orders) and the stability criterion of issue 3 item 5 (stability_ok).
"""
import csv
import math
from pathlib import Path

import numpy as np


COLUMNS = ["cells", "ranks", "total_cells", "particles", "steps", "wall_s", "loop_s", "particle_steps_per_s",
           "exit", "nan", "min_rho", "min_e", "energy_drift", "L1_rho", "L1_u", "L1_p",
           "order_L1_rho", "order_L1_u", "order_L1_p"]


def case_columns(rows):
    extra = []
    for r in rows:
        for k in r:
            if k not in COLUMNS and k not in extra and k not in ("case", "h", "t_end", "message", "measure_error"):
                extra.append(k)
    return COLUMNS + extra + ["message", "measure_error"]


def write_csv(path, rows):
    cols = case_columns(rows)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: _fmt_csv(r.get(k, "")) for k in cols})


def _fmt_csv(v):
    if isinstance(v, float):
        return f"{v:.6g}"
    return v


def add_orders(rows, keys):
    """order_<key> between successive resolutions (rows of one rank count, sorted by cells)."""
    for prev, row in zip(rows, rows[1:]):
        for k in keys:
            a, b = prev.get(k), row.get(k)
            if a is not None and b is not None and a != 0 and b != 0 and np.isfinite(a) and np.isfinite(b):
                row[f"order_{k}"] = math.log(abs(a) / abs(b)) / math.log(row["cells"] / prev["cells"])


def _from_csv(value, key):
    if value == "":
        return None
    if key in ("cells", "ranks", "particles", "steps", "exit", "total_cells"):
        return int(value)
    if key == "nan":
        return value == "True"
    try:
        return float(value)
    except ValueError:
        return value


def load_rows(outdir, name):
    """The rows of <outdir>/<name>.csv, typed as run_one returns them."""
    with open(Path(outdir) / f"{name}.csv", newline="") as fh:
        rows = [{k: _from_csv(v, k) for k, v in r.items()} for r in csv.DictReader(fh)]
    for r in rows:
        r["case"] = name
        for k in [k for k, v in r.items() if v is None]:
            del r[k]
    return rows


def show(v, fmt=".2e"):
    """A value as a table shows it: blank if missing, yes/no, integers as they are, nan."""
    if v is None or v == "":
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(v)
    if isinstance(v, float) and not np.isfinite(v):
        return "nan"
    return format(v, fmt)


# per case: extra columns of its summary table (key, header, format)
EXTRA = {
    "riemann": [("x_contact", "contact", ".4f"), ("dx_contact", "d contact / h", "+.2f"),
                ("x_shock", "shock", ".4f"), ("dx_shock", "d shock / h", "+.2f"),
                ("plateau_dp", "max dp/p* plateau", ".3f"), ("plateau_du", "max du/u* plateau", ".3f"),
                ("plateau_de", "max de/e*R right plateau", "+.3f")],
    "einfeldt123": [("rho_centre", "centre rho (exact 0.0219)", ".4f"), ("gap_width", "empty gap at centre", ".3f"),
                    ("e_centre", "e nearest centre (exact 0.217)", ".3f")],
    "woodward_colella": [("dx_left_shock", "d left shock / h", "+.2f"), ("dx_contact", "d contact / h", "+.2f"),
                         ("x_shock", "shock", ".4f"), ("dx_shock", "d shock / h", "+.2f"),
                         ("x_shock_rightmost", "rightmost shock", ".4f"), ("dx_shock_rightmost", "d / h", "+.1f")],
    "sedov": [("R", "R shock", ".4f"), ("R_error", "R error", "+.3f"), ("peak_rho", "peak rho (exact 6)", ".2f"),
              ("R_wall_excess", "R along the walls / diagonal - 1", "+.3f")],
    "noh": [("rho_post", "post-shock rho", ".2f"), ("rho_error", "rho error", "+.3f"), ("R", "R shock", ".3f"),
            ("heating_cells", "wall heating (cells)", ".1f")],
    "vacuum_expansion": [("front_error", "front (0.1%) error / fan", "+.3f"), ("outermost", "outermost", ".3f"),
                         ("front_exact", "exact front", ".3f")],
    "moving_jump": [("p_dev_particles", "max dp/p particles", ".2e"), ("p_dev_grid", "max dp/p grid", ".2e"),
                    ("p_dev_window", "max dp/p whole window", ".2e"),
                    ("dx_jump", "d jump / h", "+.2f")],
}


def extra_columns(name):
    if name in EXTRA:
        return EXTRA[name]
    if name.startswith("sedov"):
        return EXTRA["sedov"]
    if name.startswith("noh"):
        return EXTRA["noh"]
    return EXTRA["riemann"]


def case_table(case, rows):
    extra = extra_columns(case.name)
    head = ["cells", "particles", "steps", "wall s", "loop s", "p-steps/s/rank", "exit", "L1(rho)", "L1(u)",
            "L1(p)", "order rho"] + [e[1] for e in extra] + ["min rho", "min e", "energy drift"]
    lines = [f"### {case.name}: {case.title}", "", "| " + " | ".join(head) + " |",
             "|" + "---:|" * len(head)]
    for r in rows:
        cells = [str(r["cells"]), show(r.get("particles")), show(r.get("steps")), show(r.get("wall_s"), ".2f"),
                 show(r.get("loop_s"), ".2f"), show(r.get("particle_steps_per_s"), ".2e"), show(r.get("exit")),
                 show(r.get("L1_rho")), show(r.get("L1_u")), show(r.get("L1_p")), show(r.get("order_L1_rho"), ".2f")]
        cells += [show(r.get(k), fmt) for k, _, fmt in extra]
        cells += [show(r.get("min_rho"), ".3g"), show(r.get("min_e"), ".3g"), show(r.get("energy_drift"), "+.1e")]
        lines.append("| " + " | ".join(cells) + " |")
    for r in rows:
        if r.get("exit") not in (0, None) or r.get("measure_error"):
            lines.append(f"\n*{case.name} at {r['cells']} cells, {r['ranks']} rank(s): exit {r.get('exit')}: "
                         f"{r.get('message', '')} {r.get('measure_error', '')}*")
    return "\n".join(lines) + "\n"


def stability_table(all_rows):
    lines = ["| case | cells | ranks | exit | NaN | min rho | min e | L1(rho) | note |", "|---|---:|---:|---:|---|---:|---:|---:|---|"]
    for r in all_rows:
        note = r.get("message", "") if r.get("exit") != 0 else ""
        if r.get("exit") == 0 and (r.get("nan") or not (r.get("min_rho", 1) > 0) or not (r.get("min_e", 0) >= 0)):
            note = "**garbage: NaN or a negative density / energy with exit 0**"
        lines.append(f"| {r['case']} | {r['cells']} | {r['ranks']} | {show(r.get('exit'))} | {show(r.get('nan'))} | "
                     f"{show(r.get('min_rho'), '.3g')} | {show(r.get('min_e'), '.3g')} | {show(r.get('L1_rho'))} | "
                     f"{note} |")
    return "\n".join(lines) + "\n"


def stability_ok(row):
    """The issue's stability criterion for one run: exit 0, no NaN, min rho > 0, min e >= 0."""
    return (row.get("exit") == 0 and row.get("nan") is False and row.get("min_rho", -1) > 0
            and row.get("min_e", -1) >= 0)
