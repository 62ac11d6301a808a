"""The verification cases: each case's deck, how its resolution is set, its sizes and its measure.

The table CASES is the one list of cases; scaling/verify.py's docstring says what each one is and what
its measures mean.  Quasi-1D cases run in a strip STRIP_CELLS cells across (Case.overrides).
"""
import re
import tomllib
from pathlib import Path

from ipmpi.deck import locate

from . import CASES_DIR
from .measures import measure_moving_jump, measure_noh, measure_riemann, measure_sedov, measure_vacuum, measure_wc

STRIP_CELLS = 8                     # cells across a quasi-1D strip


class Case:
    """One verification case: its deck, how resolution is set, its sizes and its measures."""

    def __init__(self, name, deck, kind, default, quick, measure, title, unit=1.0, cell_regions=(),
                 window=None, primary="L1_rho", secondary=None, timeout=900):
        self.name, self.deck, self.kind, self.title = name, deck, kind, title
        self.default, self.quick = list(default), list(quick)
        self.measure = measure              # function(path, case, h) -> dict
        self.unit = unit                    # length that `cells` cells span (strip cases: cells per unit)
        self.cell_regions = cell_regions    # regions whose size is a fixed number of cells
        self.window = window                # (z_lo, z_hi) of the measuring window, or None
        self.primary = primary              # error for the orders and the work-precision picture
        self.secondary = secondary          # (key, label) of a second panel
        self.timeout = timeout
        self.extra = []                     # --set arguments every run gets (verify.py --set)

    def raw(self):
        with open(locate(self.deck), "rb") as fh:
            return tomllib.load(fh)

    def overrides(self, cells):
        """--set arguments for `cells` cells, and h."""
        d = self.raw()
        lo, hi = d["grid"]["lo"], d["grid"]["hi"]
        h = self.unit / cells
        sets = [f"grid.h={h!r}"]
        if self.kind == "strip":
            w = lo[1] + STRIP_CELLS * h
            sets.append(f"grid.hi=[{hi[0]!r}, {w!r}]")
            for i, reg in enumerate(d["regions"]):
                if reg["shape"] == "box" and reg["hi"][1] == hi[1]:
                    sets.append(f"regions[{i}].hi=[{reg['hi'][0]!r}, {w!r}]")
        h0 = d["grid"]["h"]
        for i in self.cell_regions:
            reg = d["regions"][i]
            k = [round((reg["hi"][a] - reg["lo"][a]) / h0) for a in (0, 1)]
            sets.append(f"regions[{i}].hi=[{reg['lo'][0] + k[0] * h!r}, {reg['lo'][1] + k[1] * h!r}]")
        sets.append("run.snapshots=0")
        return sets + list(self.extra), h


def _scene(name):
    return name


def contract_defaults(deck, outdir):
    """A copy of `deck` in `outdir` without its [numerics] table and its regions' ppc: the run a user gets who
    writes the physics and takes CONTRACT.md's numerics defaults (verify.py --contract-defaults)."""
    src = Path(locate(deck))
    keep, skip = [], False
    for line in src.read_text().splitlines():
        s = line.split("#")[0].strip()
        if s.startswith("["):
            skip = s == "[numerics]"
        if skip or re.match(r"ppc\s*=", s):
            continue
        keep.append(line)
    out = Path(outdir) / src.name
    out.write_text("\n".join(keep) + "\n")
    return str(out)


CASES = {c.name: c for c in [
    Case("sod", _scene("sod"), "strip", [100, 200, 400, 800, 1600], [50, 100, 200, 400], measure_riemann,
         "Sod shock tube, t = 0.2 (exact Riemann solution)", secondary=("dx_shock", "|shock position error| / h")),
    Case("lax", str(CASES_DIR / "lax.toml"), "strip", [100, 200, 400, 800, 1600], [50, 100, 200, 400],
         measure_riemann, "Lax shock tube, t = 0.14, errors on [0, 1] (exact Riemann solution)", window=(0.0, 1.0),
         secondary=("dx_shock", "|shock position error| / h")),
    Case("einfeldt123", str(CASES_DIR / "einfeldt123.toml"), "strip", [100, 200, 400, 800, 1600],
         [50, 100, 200, 400], measure_riemann, "Einfeldt 1-2-3, t = 0.15 (exact Riemann solution)",
         secondary=("rho_centre", "centre density (exact 0.0219)")),
    Case("leblanc", str(CASES_DIR / "leblanc.toml"), "strip", [180, 360, 720, 1440], [90, 180, 270, 360],
         measure_riemann, "Leblanc shock tube, t = 6 on [0, 9] (exact Riemann solution); cells over the 9 units",
         unit=9.0, secondary=("dx_shock", "|shock position error| / h")),
    Case("woodward_colella", str(CASES_DIR / "woodward_colella.toml"), "strip", [200, 400, 800, 1600],
         [50, 100, 200, 300], measure_wc, "Woodward-Colella blast waves, t = 0.038 (reference: our own run at "
         "6400 cells)", secondary=("dx_shock_rightmost", "|right shock position error| / h")),
    Case("sedov_cylindrical", _scene("sedov_cylindrical"), "plane", [30, 60, 90, 120], [15, 20, 30, 40],
         measure_sedov, "Sedov cylindrical, t = 1 (exact self-similar solution); cells along 1.2",
         unit=1.2, cell_regions=(1,), secondary=("R_error", "|shock radius error| (relative)")),
    Case("sedov_spherical", _scene("sedov_spherical"), "plane", [30, 60, 90, 120], [15, 20, 30, 40],
         measure_sedov, "Sedov spherical (axisymmetric), t = 1 (exact self-similar solution); cells along 1.2",
         unit=1.2, cell_regions=(1,), secondary=("R_error", "|shock radius error| (relative)")),
    Case("noh_planar", _scene("noh_planar"), "strip", [100, 200, 400, 800, 1600], [50, 100, 200, 400],
         measure_noh, "Noh planar, t = 0.6 (exact); L1 over 0.25 R_s < z < 1.5 R_s",
         secondary=("rho_error", "|post-shock density error| (relative)")),
    Case("noh_cylindrical", _scene("noh_cylindrical"), "plane", [50, 100, 200, 400], [25, 50, 75, 100],
         measure_noh, "Noh cylindrical, t = 0.6 (exact); L1 over 0.25 R_s < R < 1.5 R_s",
         secondary=("rho_error", "|post-shock density error| (relative)")),
    Case("noh_spherical", _scene("noh_spherical"), "plane", [50, 100, 200, 400], [25, 50, 75, 100],
         measure_noh, "Noh spherical (axisymmetric), t = 0.6 (exact); L1 over 0.25 R_s < R < 1.5 R_s",
         secondary=("rho_error", "|post-shock density error| (relative)")),
    Case("vacuum_expansion", _scene("vacuum_expansion"), "strip", [100, 200, 400, 800, 1600], [50, 100, 200, 400],
         measure_vacuum, "Gas expanding into vacuum, t = 0.1 (exact rarefaction into vacuum)",
         secondary=("front_error", "|front (0.1% mass) error| / fan length")),
    Case("moving_jump", str(CASES_DIR / "moving_jump.toml"), "strip", [100, 200, 400, 800, 1600],
         [50, 100, 200, 400], measure_moving_jump,
         "1000:1 density jump moving at u = 1 in uniform p = 1, t = 0.25; errors in the undisturbed window",
         secondary=("p_dev_particles", "max |p/p0 - 1| over the particles")),
]}
