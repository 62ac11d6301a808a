#!/usr/bin/env python3
"""Verification driver (issue 3, items 1, 2 and 5): every case at 4+ resolutions, errors, speed, stability.

    python scaling/verify.py [--cases sod lax ...] [--quick] [--ranks 1] [--stability-ranks 1 2]
                             [--launcher mpirun] [--jobs 1] [--outdir scaling/results/verification]
    python scaling/verify.py --make-reference [--reference-cells 6400]   # Woodward-Colella reference

For each case it writes ``<outdir>/<case>.csv`` (one row per resolution and rank count), ``<case>.png``
(work-precision: error against wall time, log-log) and ``<outdir>/summary.md`` (one table per case, the
stability table and the targets of issue 3, measured against what was asked).

Cases (decks: the embedded scenes, or ``scaling/cases/*.toml``; each deck's comment names its reference):

=================  ===========================================================================
sod                Sod tube, exact Riemann solution, t = 0.2
lax                Lax tube, exact Riemann solution, t = 0.14 (measured on [0, 1])
einfeldt123        Einfeldt 1-2-3, exact Riemann solution (near-vacuum centre), t = 0.15
leblanc            Leblanc tube (1000:1 density, 1e9 pressure), exact Riemann solution, t = 6
woodward_colella   interacting blast waves, t = 0.038; reference: a fine run of our own
sedov_cylindrical  exact self-similar Sedov solution (planar quadrant), t = 1
sedov_spherical    exact Sedov solution (axisymmetric), t = 1
noh_planar/_cylindrical/_spherical  exact Noh solution, t = 0.6
vacuum_expansion   exact rarefaction into vacuum, t = 0.1
moving_jump        a 1000:1 density jump carried at u = 1 in uniform p = 1, t = 0.25
=================  ===========================================================================

Resolution: quasi-1D cases run in a strip 8 cells across with wall sides; ``cells`` is the number of
cells per unit length along z (1/h).  The 2-D cases (Sedov, Noh cylindrical/spherical) have ``cells``
cells along each side of the quadrant; the Sedov blast keeps its size in cells (2 x 2).

Measures (the same definition for the numerical and the exact profile):

* ``L1_rho, L1_u, L1_p``: volume-weighted L1 norm over the particles, sum_k V_k |q_k - q_exact(x_k)| /
  sum_k V_k (V_k = m_k / rho_k, times r_k in axisymmetric geometry), over the measuring window of the
  case (the whole tube unless said); as :func:`ipmpi.diagnostics.compare.l1_errors`, but windowed.
  For Woodward-Colella q_exact is the fine reference run, interpolated linearly in z.
* shock and contact positions (``x_shock``, ``x_contact`` and their errors ``dx_*`` in units of h):
  the density of the particles is averaged (volume-weighted) in bins of width h along z; the exact
  density is sampled on a 20x finer grid and averaged in the same bins.  For a jump between the
  densities a (left) and b (right) of the exact solution, the position is where the binned profile
  crosses (a + b) / 2, interpolated linearly between bin centres; of all crossings between the
  neighbouring waves of the exact solution (fan edges, contact, shock, window ends), the one nearest
  the exact wave is taken (NaN if there is none).  The same routine
  is applied to the binned exact profile, so a perfect solution scores 0 whatever the binning.
  Woodward-Colella: the jumps (left-facing shock at 0.62, contact at 0.82, right-running shock at 0.87)
  are read off the reference run (:func:`wc_waves`), searched within +-0.025 of it (NaN: none there);
  ``x_shock_rightmost`` is the rightmost falling crossing of the shock's level in [0.84, 0.98], where
  the coarse runs have their right-running shock.
* Sedov: shock radius at half height of the density jump, binned by h
  (:func:`ipmpi.diagnostics.compare.sedov_measures`), peak binned density, L1(rho) over all particles.
* Noh: post-shock density = volume-weighted mean density between 0.25 and 0.75 of the exact shock
  radius (:func:`~ipmpi.diagnostics.compare.noh_measures`), shock radius at half height; width of
  the wall-heating region = the largest radius below 0.8 R_shock at which the binned specific internal
  energy exceeds the exact post-shock value u0^2 / 2 by more than 10% (0 if nowhere); L1 over
  0.25 R_shock < R < 1.5 R_shock (away from the centre and from the gas leaving the outer walls).
* vacuum expansion: front = the point beyond which 0.1% of the mass lies, against the same quantile of
  the exact profile (error in units of the fan length), the outermost particle against the exact
  front, L1 of the fan.
* moving jump: largest relative pressure deviation max |p / p0 - 1| over the particles and over the
  occupied grid nodes within 0.1 of the jump (``p_dev_particles``, ``p_dev_grid``), and over the
  particles of the whole window that no boundary wave can have reached in the exact solution
  (``p_dev_window``, see its deck): there the numerical precursor of the wall rarefaction shows.
* ``min_rho, min_e``: smallest particle density and specific internal energy over the whole run
  (the ledger's per-step minima); ``nan``: a NaN or inf anywhere in the final snapshot or the ledger.
* ``energy_drift``: relative change of the total energy (plus what left through outflow boundaries).
* ``order_*``: log(e_coarse / e_fine) / log(cells_fine / cells_coarse) between successive resolutions.
* ``wall_s``: the whole process (start-up of Python, numba cache and MPI included, about 1 s);
  ``loop_s``: the time loop without snapshot writing (what the peers' timings measure).

Stability (issue 3 item 5): every case at every resolution also runs on each rank count of
``--stability-ranks``; exit status, min rho, min e and NaN are tabulated; a breakdown (exit 3) is
recorded with its message and reported, never hidden.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import re
import sys
import tempfile
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from ipmpi.deck import locate  # noqa: E402
from ipmpi.diagnostics.compare import (binned_profile, conservation, exact_profile, noh_measures,  # noqa: E402
                                       read_ledger, read_snapshot, reference_of, sedov_measures,
                                       vacuum_measures)
from ipmpi.launch import mpi_env, run  # noqa: E402

CASES_DIR = ROOT / "scaling" / "cases"
RESULTS = ROOT / "scaling" / "results" / "verification"
WC_REFERENCE = CASES_DIR / "woodward_colella_reference.csv"
STRIP_CELLS = 8                     # cells across a quasi-1D strip


# ---------------------------------------------------------------- cases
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
        return sets, h


# ---------------------------------------------------------------- measures
def windowed_l1(parts, geometry, x, q_exact, window=None):
    """Volume-weighted L1 of rho, u, p over the particles with x inside `window` (see the module doc)."""
    vol = parts["mass"] / parts["rho"]
    if geometry == "axisymmetric":
        vol = vol * parts["r"]
    sel = np.ones(x.shape, bool) if window is None else (x >= window[0]) & (x <= window[1])
    w = vol[sel] / vol[sel].sum()
    rho_e, u_e, p_e = (np.asarray(a)[sel] for a in q_exact)
    un = parts["_un"][sel]
    return {"L1_rho": float(np.sum(w * np.abs(parts["rho"][sel] - rho_e))),
            "L1_u": float(np.sum(w * np.abs(un - u_e))),
            "L1_p": float(np.sum(w * np.abs(parts["p"][sel] - p_e)))}


def crossing(centres, prof, level, lo, hi, near):
    """Where the binned profile crosses `level` between lo and hi, the crossing nearest `near`
    (linear interpolation between bin centres); NaN if it does not cross there."""
    ok = np.isfinite(prof)
    c, d = centres[ok], prof[ok]
    best = math.nan
    for k in range(len(c) - 1):
        if c[k + 1] < lo or c[k] > hi:
            continue
        d0, d1 = d[k] - level, d[k + 1] - level
        if d0 == 0.0 or d0 * d1 < 0.0:
            x = c[k] + (c[k + 1] - c[k]) * (d0 / (d0 - d1) if d0 != d1 else 0.0)
            if lo <= x <= hi and (math.isnan(best) or abs(x - near) < abs(best - near)):
                best = float(x)
    return best


def density_profile(parts, edges):
    vol = parts["mass"] / parts["rho"]
    return binned_profile(parts["z"], parts["rho"], vol, edges)


def exact_binned(func, edges, sub=20):
    """Exact profile averaged in the bins (sampled `sub` times per bin)."""
    n = len(edges) - 1
    xs = edges[0] + (np.arange(n * sub) + 0.5) * (edges[-1] - edges[0]) / (n * sub)
    return binned_profile(xs, func(xs), np.ones_like(xs), edges)


def wave_positions(parts, h, lo, hi, waves, func):
    """Positions of the jumps `waves` = [(name, x_exact, a, b, search_lo, search_hi)], numerical and
    exact, by the half-height rule of the module doc; returns {x_name, x_name_exact, dx_name (in h)}."""
    edges = np.arange(lo, hi + 0.5 * h, h)
    c, prof = density_profile(parts, edges)
    ce, prof_e = exact_binned(func, edges)
    out = {}
    for name, xw, a, b, s_lo, s_hi in waves:
        level = 0.5 * (a + b)
        xn = crossing(c, prof, level, s_lo, s_hi, xw)
        xe = crossing(ce, prof_e, level, s_lo, s_hi, xw)
        out[f"x_{name}"], out[f"x_{name}_exact"], out[f"dx_{name}"] = xn, xe, (xn - xe) / h
    return out


def riemann_waves(ref, t, window):
    """The shock and contact of an exact Riemann solution, each with its side densities and search
    interval (from the neighbouring wave position on the left to the one on the right)."""
    from ipmpi.exact import solve_riemann
    sol = solve_riemann(ref["left"], ref["right"], ref["gamma"])
    w = sol.waves()
    pos = sorted([ref["x0"] + s * t for s in w.values()] + list(window))
    found = []
    if abs(sol.rho_star_l - sol.rho_star_r) > 1e-3 * max(sol.rho_star_l, sol.rho_star_r):
        found.append(("contact", ref["x0"] + w["contact"] * t, sol.rho_star_l, sol.rho_star_r))
    if "right_shock" in w:
        found.append(("shock", ref["x0"] + w["right_shock"] * t, sol.rho_star_r, sol.right[0]))
    if "left_shock" in w:
        found.append(("shock_left", ref["x0"] + w["left_shock"] * t, sol.left[0], sol.rho_star_l))
    waves = []
    for name, xw, a, b in found:
        k = int(np.argmin([abs(p - xw) for p in pos]))
        s_lo = pos[k - 1] if k > 0 else window[0]
        s_hi = pos[k + 1] if k + 1 < len(pos) else window[1]
        waves.append((name, xw, a, b, s_lo, s_hi))
    return waves, sol


def _particles_with_normal_velocity(path):
    """(root attrs, snapshot attrs, particles, coordinate of the exact solution) of the final snapshot;
    parts["_un"] is the velocity along that coordinate."""
    from ipmpi.diagnostics.compare import coordinate
    root, attrs, parts = read_snapshot(path)
    ref = reference_of(root)
    x, un = coordinate(ref, parts, root["geometry"]) if ref else (parts["z"], parts["u"])
    parts["_un"] = un
    return root, attrs, parts, x


def measure_riemann(path, case, h):
    root, attrs, parts, x = _particles_with_normal_velocity(path)
    ref = reference_of(root)
    t = float(attrs["time"])
    lo, hi = case.window or (float(root["lo"][0]), float(root["hi"][0]))
    q = exact_profile(ref, x, t)
    out = windowed_l1(parts, root["geometry"], x, q, (lo, hi))
    waves, sol = riemann_waves(ref, t, (lo, hi))
    func = lambda xs: exact_profile(ref, xs, t)[0]  # noqa: E731
    out.update(wave_positions(parts, h, lo, hi, waves, func))
    if not waves:                      # Einfeldt 1-2-3: the near-vacuum centre instead
        out.update(centre_measures(parts, h, lo, hi, ref, sol))
    return out


def centre_measures(parts, h, lo, hi, ref, sol):
    """Einfeldt 1-2-3: density in the bin at x0 (0 if no particle lies in it: vacuum), the width of the
    empty gap around x0 (exact: 0), and the specific internal energy of the particle nearest x0."""
    edges = np.arange(lo, hi + 0.5 * h, h)
    c, prof = density_profile(parts, edges)
    k = int(np.clip(np.searchsorted(edges, ref["x0"]) - 1, 0, len(c) - 1))
    empty = ~np.isfinite(prof)
    gap = 0
    if empty[k]:
        a = b = k
        while a > 0 and empty[a - 1]:
            a -= 1
        while b + 1 < len(c) and empty[b + 1]:
            b += 1
        gap = b - a + 1
    near = int(np.argmin(np.abs(parts["z"] - ref["x0"])))
    return {"rho_centre": 0.0 if empty[k] else float(prof[k]), "rho_centre_exact": float(sol.rho_star_l),
            "gap_width": gap * h, "e_centre": float(parts["e"][near]), "z_nearest_centre": float(parts["z"][near]),
            "e_centre_exact": float(sol.p_star / ((ref["gamma"] - 1) * sol.rho_star_l))}


def read_wc_reference(path=WC_REFERENCE):
    data = np.loadtxt(path, delimiter=",", skiprows=2)
    return {"z": data[:, 0], "rho": data[:, 1], "u": data[:, 2], "p": data[:, 3], "e": data[:, 4]}


# the jumps of the Woodward-Colella state at t = 0.038, as our reference run shows them: the left-facing
# shock at z = 0.62 (pressure 80 -> 310, a contact right behind it), the contact at 0.82 and the shock at
# 0.87 running right; each is looked for in the interval given (the steepest density change of the
# reference there is the jump)
WC_WAVES = [("left_shock", 0.60, 0.64), ("contact", 0.78, 0.84), ("shock", 0.84, 0.90)]


def wc_waves(refp, side=0.015, search=0.025):
    """(name, x, a, b, lo, hi) of the WC jumps from the reference profile: the steepest density change
    in each interval of WC_WAVES, with the reference densities `side` to either side as a and b, and
    a search interval of +- `search` about it."""
    out = []
    z, rho = refp["z"], refp["rho"]
    for name, lo, hi in WC_WAVES:
        sel = np.nonzero((z >= lo) & (z <= hi))[0]
        k = sel[np.argmax(np.abs(np.diff(rho[sel])))]
        xw = float(0.5 * (z[k] + z[k + 1]))
        a = float(np.interp(xw - side, z, rho))
        b = float(np.interp(xw + side, z, rho))
        out.append((name, xw, a, b, xw - search, xw + search))
    return out


def measure_wc(path, case, h):
    root, attrs, parts, x = _particles_with_normal_velocity(path)
    refp = read_wc_reference()
    q = [np.interp(x, refp["z"], refp[k]) for k in ("rho", "u", "p")]
    out = windowed_l1(parts, root["geometry"], x, q, None)
    func = lambda xs: np.interp(xs, refp["z"], refp["rho"])  # noqa: E731
    waves = wc_waves(refp)
    out.update(wave_positions(parts, h, 0.0, 1.0, waves, func))
    # the right-running shock where the coarse runs put it (far from the reference): the rightmost
    # falling crossing of its half-height level in [0.84, 0.98], for the run and for the reference
    name, xw, a, b, _, _ = waves[-1]
    edges = np.arange(0.0, 1.0 + 0.5 * h, h)
    for tag, (c, prof) in (("", density_profile(parts, edges)), ("_exact", exact_binned(func, edges))):
        ok = np.isfinite(prof)
        c, d = c[ok] , prof[ok] - 0.5 * (a + b)
        k = np.nonzero((d[:-1] > 0) & (d[1:] <= 0) & (c[:-1] >= 0.84) & (c[1:] <= 0.98))[0]
        out[f"x_shock_rightmost{tag}"] = float(c[k[-1]] + (c[k[-1] + 1] - c[k[-1]]) * d[k[-1]] / (d[k[-1]] - d[k[-1] + 1])) \
            if k.size else math.nan
    out["dx_shock_rightmost"] = (out["x_shock_rightmost"] - out["x_shock_rightmost_exact"]) / h
    return out


def measure_sedov(path, case, h):
    from ipmpi.diagnostics.compare import l1_errors
    m = sedov_measures(path)
    e = l1_errors(path)
    return {"R": m["R"], "R_exact": m["R_exact"], "R_error": m["R_error"], "peak_rho": m["peak_rho"],
            "peak_rho_exact": m["peak_rho_exact"], "L1_rho": e["rho"], "L1_u": e["u"], "L1_p": e["p"]}


def measure_noh(path, case, h):
    from ipmpi.exact import noh_shock_radius
    m = noh_measures(path)
    root, attrs, parts, x = _particles_with_normal_velocity(path)
    ref = reference_of(root)
    t = float(attrs["time"])
    Rs = noh_shock_radius(t, ref["gamma"], ref.get("u0", 1.0))
    q = exact_profile(ref, x, t)
    out = windowed_l1(parts, root["geometry"], x, q, (0.25 * Rs, 1.5 * Rs))
    vol = parts["mass"] / parts["rho"]
    edges = np.arange(0.0, 0.8 * Rs + 0.5 * h, h)
    c, e_prof = binned_profile(x, parts["e"], vol * parts["rho"], edges)   # mass-weighted e per bin
    e_post = 0.5 * ref.get("u0", 1.0) ** 2
    hot = np.nonzero(np.isfinite(e_prof) & (e_prof > 1.1 * e_post))[0]
    width = float(c[hot[-1]] + 0.5 * h) if hot.size else 0.0
    out.update({"rho_post": m["rho_post"], "rho_post_exact": m["rho_post_exact"], "rho_error": m["rho_error"],
                "R": m["R"], "R_exact": m["R_exact"], "R_rel_error": m["R"] / m["R_exact"] - 1.0, "heating_width": width, "heating_cells": width / h,
                "e_centre": float(e_prof[0]) if np.isfinite(e_prof[0]) else math.nan})
    return out


def measure_vacuum(path, case, h):
    m = vacuum_measures(path)
    return {"front_q": m["front_quantile"], "front_q_exact": m["front_quantile_exact"],
            "front_error": m["front_error"], "outermost": m["outermost"], "front_exact": m["front_exact"],
            "L1_rho": m["L1"]["rho"], "L1_u": m["L1"]["u"], "L1_p": m["L1"]["p"]}


def measure_moving_jump(path, case, h):
    import h5py
    root, attrs, parts, x = _particles_with_normal_velocity(path)
    ref = reference_of(root)
    t = float(attrs["time"])
    rho_l, u0, p0 = ref["left"]
    c_r = math.sqrt(ref["gamma"] * ref["right"][2] / ref["right"][0])
    c_l = math.sqrt(ref["gamma"] * p0 / rho_l)
    lo, hi = (u0 + c_l) * t + 0.05, float(root["hi"][0]) - (c_r - u0) * t - 0.05
    xj = ref["x0"] + u0 * t
    sel = (x > lo) & (x < hi)
    near = sel & (np.abs(x - xj) <= 0.1)
    dev = np.abs(parts["p"] / p0 - 1.0)
    dev_window = float(np.max(dev[sel]))
    dev_particles = float(np.max(dev[near]))
    with h5py.File(path, "r") as f:
        names = [n for n in sorted(f["snapshots"]) if f["snapshots"][n].attrs.get("complete", False)]
        g = f["snapshots"][names[-1]]["grid"]
        pg, cls = g["p"][:], g["node_class"][:]
    zn = float(root["lo"][0]) + np.arange(pg.shape[0]) * float(root["h"])
    nsel = ((zn > lo) & (zn < hi) & (np.abs(zn - xj) <= 0.1))[:, None] & (cls != 0)
    dev_grid = float(np.max(np.abs(pg[nsel] / p0 - 1.0))) if nsel.any() else math.nan
    q = exact_profile(ref, x, t)
    out = windowed_l1(parts, root["geometry"], x, q, (lo, hi))
    waves = [("jump", xj, rho_l, ref["right"][0], lo, hi)]
    out.update(wave_positions(parts, h, lo, hi, waves, lambda xs: exact_profile(ref, xs, t)[0]))
    out.update({"p_dev_particles": dev_particles, "p_dev_grid": dev_grid, "p_dev_window": dev_window,
                "window_lo": lo, "window_hi": hi})
    return out


def _scene(name):
    return name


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


# ---------------------------------------------------------------- running
_RATE = re.compile(r"in ([0-9.]+) s \(([0-9.e+-]+) particle-steps/s per rank in the steps, ([0-9.]+) s writing")


def _finite_everywhere(path):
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
    m = _RATE.search(proc.stderr)
    if m:
        row["loop_s"] = float(m.group(1)) - float(m.group(3))
        row["particle_steps_per_s"] = float(m.group(2))
    if not out.exists():
        return row
    try:
        led = read_ledger(out)
        root, _, p0 = read_snapshot(out, 0)
        row["particles"] = int(p0["id"].size)
        row["total_cells"] = int(round((root["hi"][0] - root["lo"][0]) / h)) * int(round((root["hi"][1] - root["lo"][1]) / h))
        row["steps"] = int(led["step"][-1])
        row["t_end"] = float(led["time"][-1])
        row["min_rho"] = float(np.nanmin(led["min_rho"]))
        row["min_e"] = float(np.nanmin(led["min_e"]))
        row["nan"] = not _finite_everywhere(out)
        row["energy_drift"] = conservation(out)["energy_drift"]
        row.update(case.measure(out, case, h))
    except Exception as exc:
        row["measure_error"] = f"{exc.__class__.__name__}: {exc}"
    finally:
        out.unlink(missing_ok=True)
        out.with_suffix(".xdmf").unlink(missing_ok=True)
    return row


def add_orders(rows, keys):
    """order_<key> between successive resolutions (rows of one rank count, sorted by cells)."""
    for prev, row in zip(rows, rows[1:]):
        for k in keys:
            a, b = prev.get(k), row.get(k)
            if a is not None and b is not None and a != 0 and b != 0 and np.isfinite(a) and np.isfinite(b):
                row[f"order_{k}"] = math.log(abs(a) / abs(b)) / math.log(row["cells"] / prev["cells"])


def run_case(case, sizes, ranks, stability_ranks, workdir, launcher="mpirun", jobs=1):
    """All runs of one case; returns (rows of `ranks`, all rows)."""
    todo = [(n, r) for r in sorted(set([ranks] + list(stability_ranks))) for n in sizes]
    if jobs > 1:
        with ThreadPoolExecutor(jobs) as pool:
            rows = list(pool.map(lambda nr: run_one(case, nr[0], nr[1], workdir, launcher), todo))
    else:
        rows = [run_one(case, n, r, workdir, launcher) for n, r in todo]
    for r in sorted(set(x["ranks"] for x in rows)):
        add_orders([x for x in rows if x["ranks"] == r], ["L1_rho", "L1_u", "L1_p"])
    return [x for x in rows if x["ranks"] == ranks], rows


# ---------------------------------------------------------------- Woodward-Colella reference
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


# ---------------------------------------------------------------- output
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


def peer_lines(case):
    """Optional peer curves for the work-precision picture: [(label, [(seconds, error)], style)]."""
    out = []
    if case.name != "sod" and not case.name.startswith("sedov_cyl"):
        return out
    try:
        sys.path.insert(0, str(ROOT / "scaling"))
        from peers import godunov  # noqa: F401
    except Exception:
        godunov = None
    if godunov is not None and case.name == "sod":
        try:
            pts = []
            for n in (100, 200, 400, 800, 1600, 3200):
                res = godunov.run_godunov(n, 0.2, (1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4, x0=0.5, cfl=0.9,
                                          flux="exact", bc="reflective", repeat=3)
                pts.append((res["wall_s"], godunov.l1_errors(res, 0.2, (1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4,
                                                             0.5)["L1_rho"], n))
            out.append(("1st-order Godunov (exact flux, CFL 0.9, 1D, time loop)", pts, "s--"))
        except Exception as exc:
            print(f"  (Godunov peer skipped: {exc})")
    if os.environ.get("IPMPI_VERIFY_PYRO", "1") == "1":
        try:
            from peers import pyro
            if case.name == "sod":
                pts = [(r["wall_s"], r["L1_rho"], n) for n in (64, 128, 256, 512)
                       for r in [pyro.run_pyro_sod(n)]]
                out.append(("pyro2 compressible (nx x 4, time loop)", pts, "^--"))
        except Exception as exc:
            print(f"  (pyro2 peer skipped: {exc.__class__.__name__}: {exc})")
    return out


def plot_case(case, rows, path, peers=()):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ok = [r for r in rows if r.get("exit") == 0 and r.get(case.primary) is not None and r.get("wall_s")]
    bad = [r for r in rows if r.get("exit") not in (0, None) and r.get(case.primary) is not None]
    ncols = 2 if case.secondary else 1
    fig, axes = plt.subplots(1, ncols, figsize=(5.2 * ncols, 4.2), squeeze=False)
    ax = axes[0][0]
    for key, style, label in ((("wall_s"), "o-", "ipmpi, whole run"), ("loop_s", "o:", "ipmpi, time loop")):
        pts = [(r[key], r[case.primary], r["cells"]) for r in ok if r.get(key)]
        if pts:
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], style, label=label,
                      color="C0" if key == "wall_s" else "C1")
            for s, e, n in pts:
                ax.annotate(str(n), (s, e), textcoords="offset points", xytext=(3, 3), fontsize=7)
    for r in bad:
        ax.loglog([r["wall_s"]], [r[case.primary]], "rx", ms=9)
        ax.annotate(f"exit {r['exit']}", (r["wall_s"], r[case.primary]), fontsize=7, color="r")
    for k, (label, pts, style) in enumerate(peers):
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], style, label=label, color=f"C{k + 2}")
    ax.set_xlabel("seconds")
    ax.set_ylabel(case.primary.replace("_", "(") + ")")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    if case.secondary:
        key, label = case.secondary
        ax2 = axes[0][1]
        pts = [(r["wall_s"], abs(r[key]), r["cells"]) for r in ok if r.get(key) is not None and np.isfinite(r[key])]
        pts = [p for p in pts if p[1] > 0]
        if pts:
            ax2.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", color="C0")
            for s, e, n in pts:
                ax2.annotate(str(n), (s, e), textcoords="offset points", xytext=(3, 3), fontsize=7)
        ax2.set_xlabel("wall seconds (whole run)")
        ax2.set_ylabel(label)
        ax2.grid(True, which="both", alpha=0.3)
    fig.suptitle(case.title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _f(v, fmt=".2e"):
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
                ("x_shock", "shock", ".4f"), ("dx_shock", "d shock / h", "+.2f")],
    "einfeldt123": [("rho_centre", "centre rho (exact 0.0219)", ".4f"), ("gap_width", "empty gap at centre", ".3f"),
                    ("e_centre", "e nearest centre (exact 0.217)", ".3f")],
    "woodward_colella": [("dx_left_shock", "d left shock / h", "+.2f"), ("dx_contact", "d contact / h", "+.2f"),
                         ("x_shock", "shock", ".4f"), ("dx_shock", "d shock / h", "+.2f"),
                         ("x_shock_rightmost", "rightmost shock", ".4f"), ("dx_shock_rightmost", "d / h", "+.1f")],
    "sedov": [("R", "R shock", ".4f"), ("R_error", "R error", "+.3f"), ("peak_rho", "peak rho (exact 6)", ".2f")],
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
        cells = [str(r["cells"]), _f(r.get("particles")), _f(r.get("steps")), _f(r.get("wall_s"), ".2f"),
                 _f(r.get("loop_s"), ".2f"), _f(r.get("particle_steps_per_s"), ".2e"), _f(r.get("exit")),
                 _f(r.get("L1_rho")), _f(r.get("L1_u")), _f(r.get("L1_p")), _f(r.get("order_L1_rho"), ".2f")]
        cells += [_f(r.get(k), fmt) for k, _, fmt in extra]
        cells += [_f(r.get("min_rho"), ".3g"), _f(r.get("min_e"), ".3g"), _f(r.get("energy_drift"), "+.1e")]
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
        lines.append(f"| {r['case']} | {r['cells']} | {r['ranks']} | {_f(r.get('exit'))} | {_f(r.get('nan'))} | "
                     f"{_f(r.get('min_rho'), '.3g')} | {_f(r.get('min_e'), '.3g')} | {_f(r.get('L1_rho'))} | {note} |")
    return "\n".join(lines) + "\n"


def stability_ok(row):
    """The issue's stability criterion for one run: exit 0, no NaN, min rho > 0, min e >= 0."""
    return (row.get("exit") == 0 and row.get("nan") is False and row.get("min_rho", -1) > 0
            and row.get("min_e", -1) >= 0)


# ---------------------------------------------------------------- targets of issue 3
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
                  f"min rho {_f(r.get('min_rho'), '.3g')}, min e {_f(r.get('min_e'), '.3g')}: {r.get('message', '')}"
                  for r in bad]
    else:
        lines.append(f"All {len(all_rows)} runs ended with exit 0, no NaN, min rho > 0 and min e >= 0.")
    lines += ["", "<details><summary>every run</summary>", "", stability_table(all_rows), "</details>", "",
              "## Cases", ""]
    for name, rows in results.items():
        lines.append(case_table(CASES[name], rows))
        lines.append(f"![{name}]({name}.png)\n")
    (Path(outdir) / "summary.md").write_text("\n".join(lines))


# ---------------------------------------------------------------- main
def verify(cases, quick=False, ranks=1, stability_ranks=(1, 2), launcher="mpirun", jobs=1, outdir=RESULTS,
           peers=True, log=print, sizes=None):
    """Run the cases; write CSVs and pictures into `outdir`; returns ({case: rows}, all rows)."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    results, all_rows = {}, []
    with tempfile.TemporaryDirectory(prefix="ipmpi_verify_") as tmp:
        for name in cases:
            case = CASES[name]
            if name == "woodward_colella" and not WC_REFERENCE.exists():
                log(f"{name}: skipped, no reference ({WC_REFERENCE}); run --make-reference first")
                continue
            t0 = time.time()
            n = (sizes or {}).get(name) or (case.quick if quick else case.default)
            rows, every = run_case(case, n, ranks, stability_ranks, tmp, launcher, jobs)
            results[name], all_rows = rows, all_rows + every
            write_csv(outdir / f"{name}.csv", every)
            pl = peer_lines(case) if peers else []
            if name == "sod":
                results["_sod_peers"] = pl
            plot_case(case, rows, outdir / f"{name}.png", pl)
            flags = [f"{r['cells']}/{r['ranks']}: exit {r.get('exit')}" for r in every if not stability_ok(r)]
            log(f"{name}: {len(every)} runs in {time.time() - t0:.0f} s; " + (
                "; ".join(f"{r['cells']}: L1(rho) {_f(r.get('L1_rho'))}" for r in rows)) +
                (f"  NOT CLEAN: {', '.join(flags)}" if flags else ""))
    peers_sod = results.pop("_sod_peers", [])
    return results, all_rows, peers_sod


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


def resummarize(cases, outdir, ranks, stability_ranks, quick=False, peers=True):
    """Pictures and summary.md again from the CSVs already in `outdir` (no ipmpi runs; peers rerun)."""
    results, all_rows, pl = {}, [], []
    for name in cases:
        if not (Path(outdir) / f"{name}.csv").exists():
            continue
        every = load_rows(outdir, name)
        rows = [r for r in every if r["ranks"] == ranks]
        results[name], all_rows = rows, all_rows + every
        lines = peer_lines(CASES[name]) if peers else []
        if name == "sod":
            pl = lines
        plot_case(CASES[name], rows, Path(outdir) / f"{name}.png", lines)
    sp = speed_targets(results.get("sod", []), pl) if pl else []
    write_summary(outdir, results, all_rows, quick, ranks, stability_ranks, sp, None)
    return results, all_rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES), metavar="CASE",
                    help="cases to run (default: all): " + ", ".join(CASES))
    ap.add_argument("--quick", action="store_true", help="small sizes (what the test suite runs)")
    ap.add_argument("--ranks", type=int, default=1, help="rank count of the tables and pictures")
    ap.add_argument("--stability-ranks", type=int, nargs="*", default=[1, 2],
                    help="rank counts every run is repeated on for the stability table (default 1 2)")
    ap.add_argument("--launcher", default="mpirun", help="mpirun | srun | any command taking -n N")
    ap.add_argument("--jobs", type=int, default=1, help="runs at once (timings are only honest with 1)")
    ap.add_argument("--outdir", default=str(RESULTS))
    ap.add_argument("--no-peers", action="store_true", help="leave the Godunov and pyro2 lines out")
    ap.add_argument("--make-reference", action="store_true", help="(re)make the Woodward-Colella reference run")
    ap.add_argument("--reference-cells", type=int, default=6400)
    ap.add_argument("--resummarize", action="store_true",
                    help="redraw the pictures and summary.md from the CSVs in --outdir, without running ipmpi")
    a = ap.parse_args(argv)
    if a.resummarize:
        resummarize(a.cases, a.outdir, a.ranks, a.stability_ranks, a.quick, peers=not a.no_peers)
        return 0
    if a.make_reference:
        make_reference(a.reference_cells, a.ranks, a.launcher)
        return 0
    t0 = time.time()
    results, all_rows, peers_sod = verify(a.cases, a.quick, a.ranks, a.stability_ranks, a.launcher, a.jobs,
                                          a.outdir, peers=not a.no_peers)
    sp = speed_targets(results.get("sod", []), peers_sod) if peers_sod else []
    write_summary(a.outdir, results, all_rows, a.quick, a.ranks, a.stability_ranks, sp, time.time() - t0)
    print(f"wrote {a.outdir}/summary.md ({time.time() - t0:.0f} s)")
    return 0 if all(stability_ok(r) for r in all_rows) else 1


if __name__ == "__main__":
    sys.exit(main())
