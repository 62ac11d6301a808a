"""The measures of a verification run: one measure_<kind>(path, case, h) -> {name: value} per kind of case.

Each reads the final snapshot of the output file `path` (the moving jump: its grid nodes too) and compares
it with the case's exact solution, or for Woodward-Colella with the reference profile (WC_REFERENCE, a
fine run of our own).  The definitions of every measure, the same for the numerical and the exact
profile, are in scaling/verify.py's docstring.
"""
import math

import numpy as np

from ipmpi.diagnostics.compare import (binned_profile, exact_profile, noh_measures, read_snapshot, reference_of,
                                       sedov_measures, vacuum_measures)

from . import WC_REFERENCE


def windowed_l1(parts, geometry, x, q_exact, window=None):
    """Volume-weighted L1 of rho, u, p over the particles with x inside `window` (scaling/verify.py's doc)."""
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
    exact, by the half-height rule of scaling/verify.py's doc; returns {x_name, x_name_exact, dx_name (in h)}."""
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
    out.update(plateau_measures(parts, x, t, h, ref, sol))
    return out


PLATEAU_MARGIN = 3      # cells kept clear of the fan's tail and of the shock (their smeared width)


def plateau_measures(parts, x, t, h, ref, sol):
    """The start-up errors of issue 15 in the star plateau of a left fan and a right shock (Sod, Lax): between
    the fan's tail + PLATEAU_MARGIN h and the shock - PLATEAU_MARGIN h, the largest |p / p* - 1| (the pressure
    blip at the contact), |u / u* - 1| (the overshoot behind the shock) and, between the contact and the shock's
    margin, the largest e / e*_R - 1 (the internal-energy spike of the contact's particles).  {} for other
    wave patterns."""
    w = sol.waves()
    if "left_tail" not in w or "right_shock" not in w:
        return {}
    x_tail, x_c, x_s = (ref["x0"] + w[k] * t for k in ("left_tail", "contact", "right_shock"))
    m = (x > x_tail + PLATEAU_MARGIN * h) & (x < x_s - PLATEAU_MARGIN * h)
    if not m.any():
        return {}
    g1 = ref["gamma"] - 1.0
    e_r = sol.p_star / (g1 * sol.rho_star_r)
    right = m & (x > x_c)
    return {"plateau_dp": float(np.abs(parts["p"][m] / sol.p_star - 1.0).max()),
            "plateau_du": float(np.abs(parts["_un"][m] / sol.u_star - 1.0).max()),
            "plateau_de": float((parts["e"][right] / e_r - 1.0).max()) if right.any() else float("nan")}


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
            "R_along_z": m["R_along_z"], "R_along_r": m["R_along_r"], "R_diagonal": m["R_diagonal"],
            "R_wall_excess": m["R_wall_excess"],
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
