"""Errors of a snapshot against the exact solution named in its deck's [reference].

Used by the tests and by the verification scripts; every measure is defined
the same way for the numerical and for the exact profile.
"""
import json

import h5py
import numpy as np


def read_snapshot(path, index=-1):
    """(root attrs, snapshot attrs, particle fields) of a complete snapshot (index counts like a list)."""
    with h5py.File(path, "r") as f:
        root = {k: f.attrs[k] for k in f.attrs}
        names = [n for n in sorted(f["snapshots"]) if f["snapshots"][n].attrs.get("complete", False)]
        g = f["snapshots"][names[index]]
        attrs = {k: g.attrs[k] for k in g.attrs}
        parts = {k: g["particles"][k][:] for k in g["particles"]}
    return root, attrs, parts


def read_ledger(path):
    with h5py.File(path, "r") as f:
        return {k: f["ledger"][k][:] for k in f["ledger"]}


def reference_of(root):
    ref = root.get("reference", "")
    if isinstance(ref, bytes):
        ref = ref.decode()
    return json.loads(ref) if ref else None


def exact_profile(ref, x, t):
    """(rho, u, p) of the exact solution at coordinate x (z for 1-D kinds, radius otherwise)."""
    from ..exact import noh_profile, riemann_profile, sedov_profile, vacuum_expansion_profile
    kind = ref["kind"]
    if kind == "riemann":
        return riemann_profile(x, t, ref["x0"], ref["left"], ref["right"], ref["gamma"])
    if kind == "vacuum":
        return vacuum_expansion_profile(x, t, ref["x0"], ref["rho"], ref["p"], ref["gamma"],
                                        u=ref.get("u", 0.0), side=ref.get("side", "left"))
    if kind == "sedov":
        return sedov_profile(x, ref["E"], ref["rho0"], t, ref["j"], ref["gamma"])
    if kind == "noh":
        return noh_profile(x, t, ref["j"], ref["gamma"], rho0=ref.get("rho0", 1.0), u0=ref.get("u0", 1.0))
    if kind == "two_material_riemann":
        from ..exact.stiffened import TwoMaterialRiemann
        sol = TwoMaterialRiemann(tuple(ref["left"]) + (ref["gamma"][0], ref["p_inf"][0]),
                                 tuple(ref["right"]) + (ref["gamma"][1], ref["p_inf"][1]))
        return sol.sample(x, t, ref["x0"])[:3]
    if kind == "plate_impact":
        return plate_impact_profile(ref, x, t)
    raise ValueError(f"unknown reference kind {kind}")


def plate_impact_hugoniot(ref):
    """The shocked state of a symmetric impact on the linear Us-up Hugoniot: (up, Us, p, rho)."""
    up = 0.5 * ref["velocity"]
    Us = ref["c0"] + ref["s"] * up
    return up, Us, ref["rho0"] * Us * up, ref["rho0"] * Us / (Us - up)


def plate_impact_profile(ref, x, t):
    """(rho, u, p): the flyer (x < x0) at its speed, the shocked slab between the two shocks, the target
    at rest (valid until the flyer's shock reaches its back)."""
    up, Us, p, rho = plate_impact_hugoniot(ref)
    v, x0 = ref["velocity"], ref["x0"]
    x = np.asarray(x, dtype=float)
    inside = (x > x0 + (v - Us) * t) & (x < x0 + Us * t)
    flyer = x <= x0 + (v - Us) * t
    return (np.where(inside, rho, ref["rho0"]), np.where(inside, up, np.where(flyer, v, 0.0)),
            np.where(inside, p, 0.0))


def coordinate(ref, parts, geometry):
    """The exact solution's coordinate for every particle, and the particle velocity along it."""
    z, r, u, v = parts["z"], parts["r"], parts["u"], parts["v"]
    if ref["kind"] in ("riemann", "vacuum", "two_material_riemann", "plate_impact") or (ref["kind"] == "noh" and ref["j"] == 1):
        x0 = ref["center"][0] if ref["kind"] == "noh" else 0.0
        return z - x0, u
    c = ref.get("center", [0.0, 0.0])
    dz, dr = z - c[0], r - c[1]
    R = np.hypot(dz, dr)
    inv = np.where(R > 0, 1.0 / np.where(R > 0, R, 1.0), 0.0)
    return R, (u * dz + v * dr) * inv


def l1_errors(path, index=-1):
    """Mass-weighted L1 errors of rho, u, p over the particles (a volume-weighted
    L1 in 1-D where particle masses are equal)."""
    root, attrs, parts = read_snapshot(path, index)
    ref = reference_of(root)
    t = float(attrs["time"])
    x, un = coordinate(ref, parts, root["geometry"])
    rho_e, u_e, p_e = exact_profile(ref, x, t)
    vol = parts["mass"] / parts["rho"]
    if root["geometry"] == "axisymmetric":
        vol = vol * parts["r"]
    w = vol / vol.sum()
    return {"rho": float(np.sum(w * np.abs(parts["rho"] - rho_e))),
            "u": float(np.sum(w * np.abs(un - u_e))),
            "p": float(np.sum(w * np.abs(parts["p"] - p_e)))}


def binned_profile(x, values, weights, edges):
    """Weighted mean of values in bins of x."""
    idx = np.digitize(x, edges) - 1
    ok = (idx >= 0) & (idx < len(edges) - 1)
    num = np.bincount(idx[ok], weights=(values * weights)[ok], minlength=len(edges) - 1)
    den = np.bincount(idx[ok], weights=weights[ok], minlength=len(edges) - 1)
    mean = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)
    return 0.5 * (edges[1:] + edges[:-1]), mean


def shock_position(centres, rho, rho_ahead):
    """Outermost bin centre where the profile crosses half-way from the ambient density to its peak,
    interpolated linearly: the same definition for the exact and the numerical profile."""
    good = np.isfinite(rho)
    c, d = centres[good], rho[good]
    peak = np.max(d)
    level = rho_ahead + 0.5 * (peak - rho_ahead)
    above = np.nonzero(d >= level)[0]
    k = above[-1]
    if k + 1 >= len(d):
        return float(c[k])
    d0, d1 = d[k], d[k + 1]
    return float(c[k] + (c[k + 1] - c[k]) * (d0 - level) / (d0 - d1))


SECTOR = 10.0     # degrees: the width of sedov_measures' direction sectors


def sedov_measures(path, index=-1, h=None):
    """Shock radius (half-height of the density jump), peak density and L1(rho) against the exact solution."""
    from ..exact import sedov_radius
    root, attrs, parts = read_snapshot(path, index)
    ref = reference_of(root)
    t = float(attrs["time"])
    h = h or float(root["h"])
    R, _ = coordinate(ref, parts, root["geometry"])
    Rs = sedov_radius(ref["E"], ref["rho0"], t, ref["j"], ref["gamma"])
    edges = np.arange(0.0, 1.5 * Rs, h)
    vol = parts["mass"] / parts["rho"]
    c, prof = binned_profile(R, parts["rho"], vol, edges)
    R_num = shock_position(c, prof, ref["rho0"])
    fine = np.linspace(0.0, 1.5 * Rs, 6001)
    rho_fine = exact_profile(ref, fine, t)[0]
    # the exact profile binned the same way, so both measures see the same smearing of the bins
    cex, prof_ex = binned_profile(fine, rho_fine, np.ones_like(fine), edges)
    R_ex = shock_position(cex, prof_ex, ref["rho0"])
    # the radius by direction (issue 15: the shock runs ahead along the symmetry walls): in sectors of
    # SECTOR degrees along z (the wall r = 0, or the axis), along r (the wall z = 0) and on the diagonal
    theta = np.degrees(np.arctan2(parts["r"], parts["z"]))
    by_dir = {}
    for key, (a, b) in (("R_along_z", (0.0, SECTOR)), ("R_along_r", (90.0 - SECTOR, 90.0)),
                        ("R_diagonal", (45.0 - SECTOR / 2, 45.0 + SECTOR / 2))):
        m = (theta >= a) & (theta <= b)
        cs, ps = binned_profile(R[m], parts["rho"][m], vol[m], edges)
        by_dir[key] = shock_position(cs, ps, ref["rho0"])
    by_dir["R_wall_excess"] = max(by_dir["R_along_z"], by_dir["R_along_r"]) / by_dir["R_diagonal"] - 1.0
    return {"time": t, "R_exact": float(Rs), "R_exact_binned": R_ex, "R": R_num, **by_dir,
            "R_error": R_num / Rs - 1.0, "peak_rho": float(np.nanmax(prof)),
            "peak_rho_exact": float(ref["rho0"] * (ref["gamma"] + 1) / (ref["gamma"] - 1)),
            "L1_rho": l1_errors(path, index)["rho"]}


def noh_measures(path, index=-1, inner=0.25, outer=0.75):
    """Post-shock density (mean between inner and outer times the exact shock radius), shock radius."""
    from ..exact import noh_post_shock_density, noh_shock_radius
    root, attrs, parts = read_snapshot(path, index)
    ref = reference_of(root)
    t = float(attrs["time"])
    R, _ = coordinate(ref, parts, root["geometry"])
    Rs = noh_shock_radius(t, ref["gamma"], ref.get("u0", 1.0))
    rho_post = noh_post_shock_density(ref["j"], ref["gamma"], ref.get("rho0", 1.0))
    band = (R > inner * Rs) & (R < outer * Rs)
    vol = parts["mass"] / parts["rho"]
    mean = float(np.sum(parts["rho"][band] * vol[band]) / np.sum(vol[band]))
    h = float(root["h"])
    edges = np.arange(0.0, 2.0 * Rs + h, h)
    c, prof = binned_profile(R, parts["rho"], vol, edges)
    # the density ahead of the shock is not uniform for j > 1: the level is taken at 1.5 Rs
    ahead = float(exact_profile(ref, np.array([1.5 * Rs]), t)[0][0])
    R_num = shock_position(c[c < 1.5 * Rs], prof[c < 1.5 * Rs], ahead)
    return {"time": t, "rho_post": mean, "rho_post_exact": float(rho_post),
            "rho_error": mean / rho_post - 1.0, "R": R_num, "R_exact": float(Rs),
            "excluded_cells": inner * Rs / h, "L1_rho": l1_errors(path, index)["rho"]}


def vacuum_measures(path, index=-1, quantile=1e-3):
    """Front position (the point beyond which a fraction `quantile` of the gas lies), the outermost
    particle, and L1 errors against the exact rarefaction into vacuum."""
    from ..exact import vacuum_front
    root, attrs, parts = read_snapshot(path, index)
    ref = reference_of(root)
    t = float(attrs["time"])
    z, m = parts["z"], parts["mass"]
    o = np.argsort(z)
    cum = np.cumsum(m[o][::-1])[::-1] / m.sum()         # mass fraction at or beyond each particle
    k = np.nonzero(cum >= quantile)[0][-1]
    z_q = float(z[o][k])
    # the same quantile of the exact profile
    x_f = vacuum_front(ref["x0"], t, ref["rho"], ref["p"], ref["gamma"], u=ref.get("u", 0.0), side=ref.get("side", "left"))
    xs = np.linspace(ref["x0"] - 0.5 * (x_f - ref["x0"]), x_f, 20001)
    rho_e = exact_profile(ref, xs, t)[0]
    mass_e = np.cumsum(rho_e[::-1])[::-1] * (xs[1] - xs[0])     # exact mass beyond xs, per unit width
    total = m.sum() / (float(root["hi"][1] - root["lo"][1]))     # the gas fills the strip's width
    frac = mass_e / total
    kq = np.nonzero(frac >= quantile)[0][-1]
    return {"time": t, "front_exact": float(x_f), "front_quantile": z_q, "front_quantile_exact": float(xs[kq]),
            "front_error": (z_q - float(xs[kq])) / (float(x_f) - ref["x0"]),
            "outermost": float(z.max()), "L1": l1_errors(path, index)}


def conservation(path):
    """Relative drifts of mass and total energy over the run, and the largest momentum."""
    led = read_ledger(path)
    m0, e0 = led["mass"][0], led["total_energy"][0]
    out_m = led["out_mass"][-1] if "out_mass" in led else 0.0
    out_e = led["out_energy"][-1] if "out_energy" in led else 0.0
    return {"mass_drift": float((led["mass"][-1] + out_m) / m0 - 1.0),
            "energy_drift": float((led["total_energy"][-1] + out_e) / e0 - 1.0),
            "energy_drift_max": float(np.max(np.abs((led["total_energy"] + led.get("out_energy", 0.0)) / e0 - 1.0))),
            "momentum_z_max": float(np.max(np.abs(led["momentum_z"]))),
            "momentum_r_max": float(np.max(np.abs(led["momentum_r"]))),
            "steps": int(led["step"][-1])}


def interface_measures(path, index=-1, band=3):
    """Two-material tube: the interface (midway between the last particle of the left material and the
    first of the right one, by z) against the exact contact x0 + u* t, and the largest relative pressure
    deviation |p - p*| / p* of the particles within band cells of it (exact: p = p* on both sides)."""
    from ..exact.stiffened import TwoMaterialRiemann
    root, attrs, parts = read_snapshot(path, index)
    ref = reference_of(root)
    t, h = float(attrs["time"]), float(root["h"])
    sol = TwoMaterialRiemann(tuple(ref["left"]) + (ref["gamma"][0], ref["p_inf"][0]),
                             tuple(ref["right"]) + (ref["gamma"][1], ref["p_inf"][1]))
    z, m = parts["z"], parts["material"]
    x_num = 0.5 * (z[m == 0].max() + z[m == 1].min())
    x_ex = ref["x0"] + sol.u_star * t
    near = np.abs(z - x_num) < band * h
    return {"interface": x_num, "interface_exact": x_ex, "interface_error_cells": (x_num - x_ex) / h,
            "p_star": sol.p_star, "u_star": sol.u_star,
            "p_oscillation": float(np.max(np.abs(parts["p"][near] - sol.p_star)) / sol.p_star)}


def relative_l1(path, index=-1):
    """L1 of rho and p over the particles (volume-weighted), each relative to the L1 norm of the exact
    profile: sum w |x - x_exact| / sum w |x_exact|."""
    root, attrs, parts = read_snapshot(path, index)
    ref = reference_of(root)
    x, un = coordinate(ref, parts, root["geometry"])
    rho_e, u_e, p_e = exact_profile(ref, x, float(attrs["time"]))
    w = parts["mass"] / parts["rho"]
    return {"rho": float(np.sum(w * np.abs(parts["rho"] - rho_e)) / np.sum(w * np.abs(rho_e))),
            "p": float(np.sum(w * np.abs(parts["p"] - p_e)) / np.sum(w * np.abs(p_e)))}


def front_position(z, p, level):
    """The largest z at which a particle pressure profile (sorted by z) still exceeds level, interpolated
    to the crossing with the next particle."""
    o = np.argsort(z)
    z, p = z[o], p[o]
    above = np.nonzero(p >= level)[0]
    k = above[-1]
    if k + 1 >= z.size:
        return float(z[k])
    return float(z[k] + (z[k + 1] - z[k]) * (p[k] - level) / (p[k] - p[k + 1]))


def plate_impact_measures(path):
    """Copper impact: the target's shock front (where p crosses p_H / 2) in every snapshot after t = 0,
    its speed by a least-squares line, and the mean state of the shocked target between 30% and 80% of
    the way from the interface to the front in the last snapshot; each against the Hugoniot."""
    with h5py.File(path, "r") as f:
        root = {k: f.attrs[k] for k in f.attrs}
        names = [n for n in sorted(f["snapshots"]) if f["snapshots"][n].attrs.get("complete", False)]
    ref = reference_of(root)
    up, Us, pH, rhoH = plate_impact_hugoniot(ref)
    h = float(root["h"])
    times, fronts = [], []
    for k in range(1, len(names)):
        _, attrs, parts = read_snapshot(path, k)
        t = float(attrs["time"])
        times.append(t)
        fronts.append(front_position(parts["z"], parts["p"], 0.5 * pH))
    times, fronts = np.array(times), np.array(fronts)
    Us_num = float(np.polyfit(times, fronts, 1)[0]) if len(times) > 1 else np.nan
    t = times[-1]
    lo, hi = ref["x0"] + up * t, fronts[-1]
    z = parts["z"]
    sel = (z > lo + 0.3 * (hi - lo)) & (z < lo + 0.8 * (hi - lo))
    return {"Us": Us_num, "Us_exact": Us, "up": float(parts["u"][sel].mean()), "up_exact": up,
            "p": float(parts["p"][sel].mean()), "p_exact": pH, "rho": float(parts["rho"][sel].mean()),
            "rho_exact": rhoH, "front": float(fronts[-1]), "front_exact": ref["x0"] + Us * t,
            "front_error_cells": float((fronts[-1] - ref["x0"] - Us * t) / h), "time": float(t)}


def equilibrium_deviation(path, index=-1, p0=1.0e5, wave=474.0, margin=0.1, z_hi=1.0):
    """material_jump: the largest |p / p0 - 1| over the particles that no boundary wave has reached,
    wave t + margin < z < z_hi - 0.05 (wave: the speed of the z_lo wall's rarefaction)."""
    _, attrs, parts = read_snapshot(path, index)
    t = float(attrs["time"])
    z = parts["z"]
    sel = (z > wave * t + margin) & (z < z_hi - 0.05)
    return float(np.max(np.abs(parts["p"][sel] / p0 - 1.0)))
