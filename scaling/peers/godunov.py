#!/usr/bin/env python3
"""Textbook first-order Godunov scheme for the 1D Euler equations (ideal gas), in numba.

    python scaling/peers/godunov.py --cells 200 400 800 1600 3200 [--flux hllc exact]

A reference line for the work-precision study of issue 3: the simplest
conservative shock-capturing scheme, written from E. F. Toro, *Riemann Solvers
and Numerical Methods for Fluid Dynamics*, 3rd ed., Springer 2009.

Scheme (Toro ch. 6, the Godunov method, eqs. (6.8) and (6.17) in spirit):

    U_i^{n+1} = U_i^n + dt/dx (F_{i-1/2} - F_{i+1/2}),
    dt = C dx / S_max,   S_max = max_i (|u_i| + c_i),

with U = (rho, rho u, E), E = p/(gamma-1) + rho u^2/2, F(U) = (rho u,
rho u^2 + p, u (E + p)) and the interface flux F_{i+1/2} taken from a Riemann
problem between cells i and i+1, either

* ``flux="exact"``: the exact Riemann solution sampled at x/t = 0 (Toro ch. 4:
  the pressure function f(p) = f_L(p) + f_R(p) + u_R - u_L with the shock /
  rarefaction branches of sec. 4.2, the adaptive initial guess PVRS /
  two-rarefaction / two-shock of sec. 4.3 and sec. 9.4-9.5, Newton iteration,
  u* = (u_L + u_R)/2 + (f_R(p*) - f_L(p*))/2, and the sampling of sec. 4.5,
  including rarefaction fans that straddle x/t = 0 (sonic points);
  vacuum generation, sec. 4.6, is sampled too); or
* ``flux="hllc"``: the HLLC approximate flux (Toro ch. 10, sec. 10.4) with
  the pressure-based wave-speed estimates of sec. 10.5.2:
  p* = max(0, p_PVRS), S_K = u_K -/+ c_K q_K with
  q_K = 1 if p* <= p_K else sqrt(1 + (gamma+1)/(2 gamma) (p*/p_K - 1)),
  the contact speed
  S* = (p_R - p_L + rho_L u_L (S_L - u_L) - rho_R u_R (S_R - u_R))
       / (rho_L (S_L - u_L) - rho_R (S_R - u_R)),
  the star states
  U*_K = rho_K (S_K - u_K)/(S_K - S*) (1, S*, E_K/rho_K + (S* - u_K)(S* + p_K/(rho_K (S_K - u_K)))),
  and F*_K = F_K + S_K (U*_K - U_K).

Boundaries (Toro sec. 6.3.3): transmissive (ghost = copy of the end cell) or
reflective (copy with the velocity reversed), chosen per end.

All loops live in ``@njit(cache=True)`` kernels; Python only sets up the
arrays, times the time loop (after a warm-up call that compiles it) and scores
the result with ipmpi's own exact solver (:func:`ipmpi.exact.riemann_profile`).
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np
from numba import njit

__all__ = ["run_godunov", "l1_errors", "SOD"]

#: Sod's shock tube as (rho, u, p) triples, gamma = 1.4, t = 0.2, interface at 0.5.
SOD = {"left": (1.0, 0.0, 1.0), "right": (0.125, 0.0, 0.1), "gamma": 1.4, "t_end": 0.2, "x0": 0.5}

_FLUX = {"hllc": 0, "exact": 1}
_BC = {"transmissive": 0, "reflective": 1}


# --------------------------------------------------------------------------- exact Riemann solver
@njit(cache=True)
def _f_side(p, rho_k, p_k, c_k, gamma):
    """Toro's f_K(p) and f_K'(p) (sec. 4.2): shock branch for p > p_K, rarefaction otherwise."""
    if p > p_k:
        a_k = 2.0 / ((gamma + 1.0) * rho_k)
        b_k = (gamma - 1.0) / (gamma + 1.0) * p_k
        root = math.sqrt(a_k / (p + b_k))
        return (p - p_k) * root, root * (1.0 - 0.5 * (p - p_k) / (p + b_k))
    z = (gamma - 1.0) / (2.0 * gamma)
    ratio = p / p_k
    f = 2.0 * c_k / (gamma - 1.0) * (ratio ** z - 1.0)
    df = ratio ** (-(gamma + 1.0) / (2.0 * gamma)) / (rho_k * c_k)
    return f, df


@njit(cache=True)
def _star_pressure(rl, ul, pl, cl, rr, ur, pr, cr, gamma):
    """Root p* of f(p) = f_L + f_R + (u_R - u_L) by Newton from Toro's adaptive guess (sec. 4.3, 9.5)."""
    du = ur - ul
    # primitive-variable (PVRS) estimate
    ppv = 0.5 * (pl + pr) - 0.125 * du * (rl + rr) * (cl + cr)
    ppv = max(ppv, 0.0)
    pmin = min(pl, pr)
    pmax = max(pl, pr)
    if pmax / pmin <= 2.0 and pmin <= ppv <= pmax:
        p0 = ppv
    elif ppv < pmin:  # two-rarefaction approximation
        z = (gamma - 1.0) / (2.0 * gamma)
        p0 = ((cl + cr - 0.5 * (gamma - 1.0) * du) / (cl / pl ** z + cr / pr ** z)) ** (1.0 / z)
    else:  # two-shock approximation
        gl = math.sqrt(2.0 / ((gamma + 1.0) * rl) / (ppv + (gamma - 1.0) / (gamma + 1.0) * pl))
        gr = math.sqrt(2.0 / ((gamma + 1.0) * rr) / (ppv + (gamma - 1.0) / (gamma + 1.0) * pr))
        p0 = (gl * pl + gr * pr - du) / (gl + gr)
    p = max(p0, 1.0e-14 * pmin)
    for _ in range(100):
        fl, dfl = _f_side(p, rl, pl, cl, gamma)
        fr, dfr = _f_side(p, rr, pr, cr, gamma)
        p_new = p - (fl + fr + du) / (dfl + dfr)
        if p_new <= 0.0:
            p_new = 0.5 * p  # keep positive (Toro uses a small tolerance value here)
        change = 2.0 * abs(p_new - p) / (p_new + p)
        p = p_new
        if change < 1.0e-13:
            break
    fl, _ = _f_side(p, rl, pl, cl, gamma)
    fr, _ = _f_side(p, rr, pr, cr, gamma)
    return p, 0.5 * (ul + ur) + 0.5 * (fr - fl)


@njit(cache=True)
def _sample_fan_left(rl, ul, pl, cl, gamma, s):
    """State inside a left rarefaction fan at x/t = s (Toro sec. 4.5)."""
    w = 2.0 / (gamma + 1.0) + (gamma - 1.0) / ((gamma + 1.0) * cl) * (ul - s)
    return (rl * w ** (2.0 / (gamma - 1.0)),
            2.0 / (gamma + 1.0) * (cl + 0.5 * (gamma - 1.0) * ul + s),
            pl * w ** (2.0 * gamma / (gamma - 1.0)))


@njit(cache=True)
def _sample_fan_right(rr, ur, pr, cr, gamma, s):
    """State inside a right rarefaction fan at x/t = s (Toro sec. 4.5)."""
    w = 2.0 / (gamma + 1.0) - (gamma - 1.0) / ((gamma + 1.0) * cr) * (ur - s)
    return (rr * w ** (2.0 / (gamma - 1.0)),
            2.0 / (gamma + 1.0) * (-cr + 0.5 * (gamma - 1.0) * ur + s),
            pr * w ** (2.0 * gamma / (gamma - 1.0)))


@njit(cache=True)
def _exact_state(rl, ul, pl, rr, ur, pr, gamma, s):
    """Exact Riemann solution (rho, u, p) at x/t = s for two non-vacuum states (Toro ch. 4)."""
    cl = math.sqrt(gamma * pl / rl)
    cr = math.sqrt(gamma * pr / rr)
    if 2.0 * (cl + cr) / (gamma - 1.0) <= ur - ul:
        # vacuum generated between two rarefactions (Toro sec. 4.6)
        s_tail_l = ul + 2.0 * cl / (gamma - 1.0)
        s_tail_r = ur - 2.0 * cr / (gamma - 1.0)
        if s <= s_tail_l:
            if s <= ul - cl:
                return rl, ul, pl
            return _sample_fan_left(rl, ul, pl, cl, gamma, s)
        if s >= s_tail_r:
            if s >= ur + cr:
                return rr, ur, pr
            return _sample_fan_right(rr, ur, pr, cr, gamma, s)
        return 0.0, 0.5 * (s_tail_l + s_tail_r), 0.0
    ps, us = _star_pressure(rl, ul, pl, cl, rr, ur, pr, cr, gamma)
    g1 = (gamma - 1.0) / (gamma + 1.0)
    if s <= us:  # left of the contact
        if ps > pl:  # left shock
            sl = ul - cl * math.sqrt((gamma + 1.0) / (2.0 * gamma) * ps / pl + (gamma - 1.0) / (2.0 * gamma))
            if s <= sl:
                return rl, ul, pl
            return rl * (ps / pl + g1) / (g1 * ps / pl + 1.0), us, ps
        if s <= ul - cl:  # left of the rarefaction head
            return rl, ul, pl
        cs = cl * (ps / pl) ** ((gamma - 1.0) / (2.0 * gamma))
        if s >= us - cs:  # right of the tail: star state
            return rl * (ps / pl) ** (1.0 / gamma), us, ps
        return _sample_fan_left(rl, ul, pl, cl, gamma, s)
    if ps > pr:  # right shock
        sr = ur + cr * math.sqrt((gamma + 1.0) / (2.0 * gamma) * ps / pr + (gamma - 1.0) / (2.0 * gamma))
        if s >= sr:
            return rr, ur, pr
        return rr * (ps / pr + g1) / (g1 * ps / pr + 1.0), us, ps
    if s >= ur + cr:
        return rr, ur, pr
    cs = cr * (ps / pr) ** ((gamma - 1.0) / (2.0 * gamma))
    if s <= us + cs:
        return rr * (ps / pr) ** (1.0 / gamma), us, ps
    return _sample_fan_right(rr, ur, pr, cr, gamma, s)


@njit(cache=True)
def _flux_exact(rl, ul, pl, rr, ur, pr, gamma):
    """Godunov flux F(W(0)) of the exact solution sampled at x/t = 0."""
    r, u, p = _exact_state(rl, ul, pl, rr, ur, pr, gamma, 0.0)
    e = p / (gamma - 1.0) + 0.5 * r * u * u
    return r * u, r * u * u + p, u * (e + p)


# --------------------------------------------------------------------------- HLLC
@njit(cache=True)
def _flux_hllc(rl, ul, pl, rr, ur, pr, gamma):
    """HLLC flux (Toro sec. 10.4) with pressure-based wave speeds (sec. 10.5.2)."""
    cl = math.sqrt(gamma * pl / rl)
    cr = math.sqrt(gamma * pr / rr)
    el = pl / (gamma - 1.0) + 0.5 * rl * ul * ul
    er = pr / (gamma - 1.0) + 0.5 * rr * ur * ur
    p_star = max(0.0, 0.5 * (pl + pr) - 0.5 * (ur - ul) * 0.25 * (rl + rr) * (cl + cr))
    k = (gamma + 1.0) / (2.0 * gamma)
    ql = 1.0 if p_star <= pl else math.sqrt(1.0 + k * (p_star / pl - 1.0))
    qr = 1.0 if p_star <= pr else math.sqrt(1.0 + k * (p_star / pr - 1.0))
    sl = ul - cl * ql
    sr = ur + cr * qr
    if sl >= 0.0:
        return rl * ul, rl * ul * ul + pl, ul * (el + pl)
    if sr <= 0.0:
        return rr * ur, rr * ur * ur + pr, ur * (er + pr)
    ml = rl * (sl - ul)
    mr = rr * (sr - ur)
    s_star = (pr - pl + ml * ul - mr * ur) / (ml - mr)
    if s_star >= 0.0:
        f = ml / (sl - s_star)  # rho*_L
        u0, u1, u2 = f, f * s_star, f * (el / rl + (s_star - ul) * (s_star + pl / ml))
        return (rl * ul + sl * (u0 - rl),
                rl * ul * ul + pl + sl * (u1 - rl * ul),
                ul * (el + pl) + sl * (u2 - el))
    f = mr / (sr - s_star)  # rho*_R
    u0, u1, u2 = f, f * s_star, f * (er / rr + (s_star - ur) * (s_star + pr / mr))
    return (rr * ur + sr * (u0 - rr),
            rr * ur * ur + pr + sr * (u1 - rr * ur),
            ur * (er + pr) + sr * (u2 - er))


# --------------------------------------------------------------------------- time loop
@njit(cache=True)
def _evolve(q, dx, t_end, cfl, gamma, flux_kind, bc_left, bc_right, max_steps):
    """Advance the conserved variables q[3, n] in place to t_end; returns (steps, t)."""
    n = q.shape[1]
    w = np.empty((3, n + 2))  # primitives with one ghost cell per end
    f = np.empty((3, n + 1))
    t = 0.0
    steps = 0
    while t < t_end and steps < max_steps:
        smax = 0.0
        for i in range(n):
            rho = q[0, i]
            u = q[1, i] / rho
            p = (gamma - 1.0) * (q[2, i] - 0.5 * rho * u * u)
            w[0, i + 1] = rho
            w[1, i + 1] = u
            w[2, i + 1] = p
            s = abs(u) + math.sqrt(gamma * p / rho)
            if s > smax:
                smax = s
        for k in range(3):
            w[k, 0] = w[k, 1]
            w[k, n + 1] = w[k, n]
        if bc_left == 1:
            w[1, 0] = -w[1, 1]
        if bc_right == 1:
            w[1, n + 1] = -w[1, n]
        dt = cfl * dx / smax  # Toro eq. (6.17)
        if t + dt > t_end:
            dt = t_end - t
        for i in range(n + 1):
            if flux_kind == 0:
                f0, f1, f2 = _flux_hllc(w[0, i], w[1, i], w[2, i], w[0, i + 1], w[1, i + 1], w[2, i + 1], gamma)
            else:
                f0, f1, f2 = _flux_exact(w[0, i], w[1, i], w[2, i], w[0, i + 1], w[1, i + 1], w[2, i + 1], gamma)
            f[0, i] = f0
            f[1, i] = f1
            f[2, i] = f2
        lam = dt / dx
        for k in range(3):
            for i in range(n):
                q[k, i] += lam * (f[k, i] - f[k, i + 1])
        t += dt
        steps += 1
    return steps, t


@njit(cache=True)
def _init(x, x0, rl, ul, pl, rr, ur, pr, gamma):
    n = x.shape[0]
    q = np.empty((3, n))
    for i in range(n):
        if x[i] < x0:
            r, u, p = rl, ul, pl
        else:
            r, u, p = rr, ur, pr
        q[0, i] = r
        q[1, i] = r * u
        q[2, i] = p / (gamma - 1.0) + 0.5 * r * u * u
    return q


def _bc_codes(bc):
    if isinstance(bc, str):
        bc = (bc, bc)
    try:
        return _BC[bc[0]], _BC[bc[1]]
    except (KeyError, IndexError, TypeError):
        raise ValueError(f"bc must be 'transmissive', 'reflective' or a pair of them, got {bc!r}") from None


_WARM = set()


def run_godunov(cells, t_end, left, right, gamma, x0=0.5, cfl=0.9, flux="hllc", length=1.0,
                bc="transmissive", repeat=1, max_steps=10_000_000):
    """First-order Godunov solution of a Riemann problem on [0, length] with `cells` cells.

    `left`, `right` are (rho, u, p) triples, the discontinuity is at `x0`;
    `flux` is "hllc" or "exact"; `bc` is "transmissive", "reflective" or a
    (left, right) pair.  The time loop runs `repeat` times on fresh initial
    data and `wall_s` is the fastest (the machine is shared and noisy); the
    kernels are compiled by a warm-up call before any timing.

    Returns a dict with keys x, rho, u, p (cell centres and cell values at
    t_end), steps, t, wall_s, zone_updates_per_s (= cells * steps / wall_s),
    cells, dx, length, flux, cfl, mass0 and mass (total mass before and after).
    """
    if flux not in _FLUX:
        raise ValueError(f"flux must be one of {sorted(_FLUX)}, got {flux!r}")
    cells = int(cells)
    if cells < 2 or not t_end > 0.0 or not 0.0 < cfl <= 1.0:
        raise ValueError("need cells >= 2, t_end > 0 and 0 < cfl <= 1")
    bcl, bcr = _bc_codes(bc)
    rl, ul, pl = (float(v) for v in left)
    rr, ur, pr = (float(v) for v in right)
    if min(rl, pl, rr, pr) <= 0.0:
        raise ValueError("this scheme needs rho > 0 and p > 0 on both sides")
    dx = length / cells
    x = (np.arange(cells) + 0.5) * dx
    kind = _FLUX[flux]
    if kind not in _WARM:  # compile (or load from cache) before timing
        qw = _init(x[:8].copy(), x0, rl, ul, pl, rr, ur, pr, gamma)
        _evolve(qw, dx, 1.0e-3 * t_end, cfl, gamma, kind, bcl, bcr, 2)
        _WARM.add(kind)
    best = math.inf
    for _ in range(max(1, int(repeat))):
        q = _init(x, x0, rl, ul, pl, rr, ur, pr, gamma)
        mass0 = q[0].sum() * dx
        t0 = time.perf_counter()
        steps, t = _evolve(q, dx, float(t_end), float(cfl), float(gamma), kind, bcl, bcr, int(max_steps))
        best = min(best, time.perf_counter() - t0)
    rho = q[0].copy()
    u = q[1] / rho
    p = (gamma - 1.0) * (q[2] - 0.5 * rho * u * u)
    return {"x": x, "rho": rho, "u": u, "p": p, "steps": int(steps), "t": float(t), "wall_s": best,
            "zone_updates_per_s": cells * steps / best if best > 0 else math.inf,
            "cells": cells, "dx": dx, "length": length, "flux": flux, "cfl": cfl,
            "mass0": float(mass0), "mass": float(rho.sum() * dx)}


def l1_errors(result, t_end, left, right, gamma, x0):
    """L1 norms sum_i |q_i - q_exact(x_i, t_end)| dx of rho, u and p against ipmpi's exact solver.

    The exact solution (:func:`ipmpi.exact.riemann_profile`) is evaluated at
    the cell centres.  Returns {"L1_rho", "L1_u", "L1_p"}.
    """
    from ipmpi.exact import riemann_profile

    x = np.asarray(result["x"])
    dx = result.get("dx", x[1] - x[0])
    rho_e, u_e, p_e = riemann_profile(x, t_end, x0, left, right, gamma)
    return {"L1_rho": float(np.sum(np.abs(result["rho"] - rho_e)) * dx),
            "L1_u": float(np.sum(np.abs(result["u"] - u_e)) * dx),
            "L1_p": float(np.sum(np.abs(result["p"] - p_e)) * dx)}


def _table(rows):
    head = "| flux | cells | steps | wall s | zone-updates/s | L1(rho) | L1(u) | L1(p) | order(rho) |"
    lines = [head, "|" + "---|" * 9]
    prev = None
    for r in rows:
        order = ""
        if prev is not None and prev["flux"] == r["flux"]:
            order = f"{math.log(prev['L1_rho'] / r['L1_rho']) / math.log(r['cells'] / prev['cells']):.2f}"
        lines.append(f"| {r['flux']} | {r['cells']} | {r['steps']} | {r['wall_s']:.4f} | "
                     f"{r['zone_updates_per_s']:.3g} | {r['L1_rho']:.3e} | {r['L1_u']:.3e} | "
                     f"{r['L1_p']:.3e} | {order} |")
        prev = r
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description="First-order Godunov (numba) on Sod: error and speed.")
    ap.add_argument("--cells", type=int, nargs="+", default=[200, 400, 800, 1600, 3200])
    ap.add_argument("--flux", nargs="+", choices=sorted(_FLUX), default=["hllc", "exact"])
    ap.add_argument("--cfl", type=float, default=0.9)
    ap.add_argument("--repeat", type=int, default=3, help="time loop runs per size; the fastest is kept")
    args = ap.parse_args(argv)
    s = SOD
    rows = []
    for flux in args.flux:
        for n in args.cells:
            res = run_godunov(n, s["t_end"], s["left"], s["right"], s["gamma"], x0=s["x0"], cfl=args.cfl,
                              flux=flux, repeat=args.repeat)
            res.update(l1_errors(res, s["t_end"], s["left"], s["right"], s["gamma"], s["x0"]))
            rows.append(res)
    print(f"Sod (t = 0.2, gamma = 1.4), first-order Godunov, CFL {args.cfl}, transmissive ends, "
          f"fastest of {args.repeat} runs")
    print(_table(rows))


if __name__ == "__main__":
    main()
