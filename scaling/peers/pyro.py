#!/usr/bin/env python3
"""pyro2's ``compressible`` solver on Sod and 2D Sedov, timed here and scored with ipmpi's exact solutions.

    python scaling/peers/pyro.py --sod 64 128 256 512 --sedov 32 64 128

pyro2 (M. Zingale et al., PyPI ``pyro-hydro``) is an optional extra of ipmpi:
``pip install .[compare]``.  This module imports without it; the run
functions raise ImportError with that hint when it is missing.

pyro's ``compressible`` solver is the unsplit CTU PPM-like method of Colella
(1990): piecewise-linear reconstruction with a limiter, characteristic
tracing, flattening, artificial viscosity and, by default, an HLLC Riemann
solver; second order in smooth flow.  We run its own problem set-ups
(``sod``, ``sedov``) with the parameters of its inputs files
(``inputs.sod.x``, ``inputs.sedov``), changing only the mesh size, the step
limit and what is said below.

Sod: t = 0.2, left (1, 0, 1), right (0.125, 0, 0.1), gamma = 1.4, interface
at x = 0.5 (pyro puts the left state in cells with centre x <= 0.5, i.e. the
same cells as ours); nx x 4 square zones (ymax = 4/nx, reflecting in y, so
the flow stays 1D), outflow in x, ``limiter = 1`` as in ``inputs.sod.x``.
L1 norms: sum |q - q_exact(x_i)| dx over the cells of one row (all rows are
equal to round-off) against :func:`ipmpi.exact.riemann_profile`.

Sedov: pyro's cartesian ``sedov`` problem on [0, 1]^2 (nx x nx, outflow),
t = 0.1, gamma = 1.4, rho0 = 1, ambient p = 1e-5 (the exact solution assumes
p = 0; the difference is negligible at this strength), ``limiter = 2``,
``cvisc = 0.1``.  Energy normalisation: pyro deposits E_sedov = 1 as
internal energy, p = (gamma-1) E / (pi r_init^2), in the disc r <= r_init
about the centre (0.5, 0.5), sampled with 4 x 4 sub-zones per cell.  The
whole disc lies in the domain, so E is the energy per unit length of the
full cylindrical blast - exactly the normalisation of
:func:`ipmpi.exact.sedov_radius` with j = 2 (alpha = 0.9841 for gamma = 1.4).
Because of the sub-zone sampling the deposited energy differs from 1 by up to
17 % on coarse grids, so we measure the deposited energy E_dep (sum of the
initial internal-energy excess times dx dy) and compare with the exact
solution for E_dep (both are reported; R_exact for E = 1 is 0.3175).
``r_init = 0.01`` (pyro's inputs.sedov) deposits nothing at nx < 64 (no
cell centre lies within 2 r_init of the centre, which sits on a cell
corner); there we use r_init = 0.64 dx, the same r_init/dx as at nx = 64.

Sedov measures: L1(rho) = sum |rho - rho_exact(r_ij)| dx dy over the whole
domain; the shock radius R is found like ipmpi's own Sedov measure
(:func:`ipmpi.diagnostics.compare.shock_position`): the outermost radius
where the azimuthally averaged density (bins of width dx, cell-area weights)
crosses half-way from the ambient density to its peak, interpolated
linearly.  The half-height point locates a captured shock without the bias
of the peak, which sits one or two cells behind the front on a smeared
spike; R_peak (the bin of peak density) is reported too, and R_exact_grid,
the same half-height estimator applied to the exact solution sampled at the
same cell centres (its own bias on that grid, about +dx/2).

Timing: the wall time (and this process's CPU time, less sensitive to the
other jobs on a shared machine) of ``Pyro.run_sim()`` only (set-up excluded), after a
warm-up run at a tiny size so that numba's compilation (pyro uses numba for
its Riemann solvers and interface states) is not counted.  The runs are in
this process, in a scratch directory (pyro writes an ``inputs.auto`` file in
the working directory), with output, plotting and verbosity off.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import math
import os
import sys
import tempfile
import time

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
if __name__ == "__main__":
    # run as a script, this file's directory heads sys.path and "import pyro" would find this file
    sys.path[:] = [d for d in sys.path if os.path.abspath(d or ".") != _HERE]

__all__ = ["run_pyro_sod", "run_pyro_sedov", "SOD_T", "SEDOV_T"]

SOD_T = 0.2
SEDOV_T = 0.1
GAMMA = 1.4
SOD_LEFT = (1.0, 0.0, 1.0)
SOD_RIGHT = (0.125, 0.0, 0.1)
_P_AMBIENT = 1.0e-5  # pyro's sedov background pressure
_MAX_STEPS = 10_000_000
_WARM = set()


def _pyro_class():
    os.environ.setdefault("MPLBACKEND", "Agg")  # pyro imports pyplot and calls plt.ion()
    mod = sys.modules.get("pyro")
    mod_file = getattr(mod, "__file__", None) if mod is not None else None
    if mod_file and os.path.dirname(os.path.abspath(mod_file)) == _HERE:
        del sys.modules["pyro"]  # this file, imported under pyro2's name: not pyro2
    try:
        from pyro import Pyro
    except ImportError as exc:
        raise ImportError("pyro2 is not installed; it is an optional extra of ipmpi: "
                          "pip install .[compare]   (PyPI package pyro-hydro)") from exc
    return Pyro


@contextlib.contextmanager
def _scratch_dir():
    old = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="ipmpi_pyro_") as tmp:
        os.chdir(tmp)
        try:
            yield tmp
        finally:
            os.chdir(old)


def _solve(problem, params):
    """Set up pyro's `problem` with `params`, time run_sim(); returns (sim, wall_s, cpu_s, initial energy)."""
    Pyro = _pyro_class()
    with _scratch_dir(), contextlib.redirect_stdout(io.StringIO()):
        pr = Pyro("compressible")
        pr.initialize_problem(problem, inputs_dict=dict(params, **{"driver.max_steps": _MAX_STEPS}))
        ener0 = np.array(pr.get_var("energy").v(), copy=True)
        c0 = time.process_time()
        t0 = time.perf_counter()
        pr.run_sim()
        wall = time.perf_counter() - t0
        cpu = time.process_time() - c0
    return pr.get_sim(), wall, cpu, ener0


def _warm(problem, params):
    if problem not in _WARM:
        _solve(problem, params)
        _WARM.add(problem)


def _primitives(sim):
    d = sim.cc_data
    rho = np.array(d.get_var("density").v())
    mx = np.array(d.get_var("x-momentum").v())
    my = np.array(d.get_var("y-momentum").v())
    e = np.array(d.get_var("energy").v())
    gamma = sim.rp.get_param("eos.gamma")
    p = (gamma - 1.0) * (e - 0.5 * (mx * mx + my * my) / rho)
    return rho, mx / rho, my / rho, p


def _sod_params(nx):
    return {"mesh.nx": int(nx), "mesh.ny": 4, "mesh.xmin": 0.0, "mesh.xmax": 1.0,
            "mesh.ymin": 0.0, "mesh.ymax": 4.0 / nx, "driver.tmax": SOD_T, "eos.gamma": GAMMA,
            "sod.dens_left": SOD_LEFT[0], "sod.u_left": SOD_LEFT[1], "sod.p_left": SOD_LEFT[2],
            "sod.dens_right": SOD_RIGHT[0], "sod.u_right": SOD_RIGHT[1], "sod.p_right": SOD_RIGHT[2]}


def run_pyro_sod(nx):
    """pyro2 compressible on Sod at nx x 4 zones, t = 0.2.

    Returns dict(cells=nx, zones=4 nx, steps, wall_s, cpu_s, zone_updates_per_s,
    L1_rho, L1_u, L1_p, rows_spread) - rows_spread is the largest density
    difference between the 4 rows (should be round-off).
    """
    from ipmpi.exact import riemann_profile

    _warm("sod", _sod_params(16))
    sim, wall, cpu, _ = _solve("sod", _sod_params(nx))
    g = sim.cc_data.grid
    rho, u, _, p = _primitives(sim)
    x = np.array(g.x[g.ilo:g.ihi + 1])
    rho_e, u_e, p_e = riemann_profile(x, float(sim.cc_data.t), 0.5, SOD_LEFT, SOD_RIGHT, GAMMA)
    dx = g.dx
    r1, u1, p1 = rho.mean(axis=1), u.mean(axis=1), p.mean(axis=1)
    return {"cells": int(nx), "zones": int(nx) * 4, "steps": int(sim.n), "t": float(sim.cc_data.t),
            "wall_s": wall, "cpu_s": cpu, "zone_updates_per_s": 4 * nx * sim.n / wall,
            "L1_rho": float(np.sum(np.abs(r1 - rho_e)) * dx),
            "L1_u": float(np.sum(np.abs(u1 - u_e)) * dx),
            "L1_p": float(np.sum(np.abs(p1 - p_e)) * dx),
            "rows_spread": float(np.max(rho.max(axis=1) - rho.min(axis=1)))}


def _sedov_params(nx, r_init=None):
    dx = 1.0 / nx
    if r_init is None:
        r_init = 0.01 if 0.01 >= 0.64 * dx else 0.64 * dx
    return {"mesh.nx": int(nx), "mesh.ny": int(nx), "mesh.xmin": 0.0, "mesh.xmax": 1.0,
            "mesh.ymin": 0.0, "mesh.ymax": 1.0, "driver.tmax": SEDOV_T, "eos.gamma": GAMMA,
            "sedov.r_init": float(r_init)}


def run_pyro_sedov(nx, r_init=None):
    """pyro2 compressible on its 2D cylindrical Sedov blast, nx x nx zones on [0,1]^2, t = 0.1.

    Returns dict(cells=nx, zones=nx^2, steps, wall_s, cpu_s, zone_updates_per_s,
    r_init, E_dep, L1_rho, R, R_exact, R_error = R/R_exact - 1,
    R_exact_grid (the estimator applied to the exact solution sampled on the
    same cells: the estimator's own bias), R_peak, peak_rho, peak_rho_exact = 6)
    with the exact solution for the deposited energy E_dep (see the module
    docstring).
    """
    from ipmpi.diagnostics.compare import binned_profile, shock_position
    from ipmpi.exact import sedov_profile, sedov_radius

    _warm("sedov", _sedov_params(16, r_init=0.05))
    params = _sedov_params(nx, r_init)
    sim, wall, cpu, ener0 = _solve("sedov", params)
    g = sim.cc_data.grid
    gamma = sim.rp.get_param("eos.gamma")
    area = g.dx * g.dy
    e_dep = float(np.sum(ener0 - _P_AMBIENT / (gamma - 1.0)) * area)
    t = float(sim.cc_data.t)
    rho = np.array(sim.cc_data.get_var("density").v())
    xc = 0.5 * (params["mesh.xmin"] + params["mesh.xmax"])
    yc = 0.5 * (params["mesh.ymin"] + params["mesh.ymax"])
    r = np.hypot(np.array(g.x2d.v()) - xc, np.array(g.y2d.v()) - yc)
    rho_e = sedov_profile(r, e_dep, 1.0, t, 2, gamma)[0]
    R_ex = sedov_radius(e_dep, 1.0, t, 2, gamma)
    edges = np.arange(0.0, min(1.5 * R_ex, 0.5), g.dx)
    c, prof = binned_profile(r.ravel(), rho.ravel(), np.full(r.size, area), edges)
    R_num = shock_position(c, prof, 1.0)
    # the same estimator on the exact solution sampled at the same cell centres: its own bias on this grid
    R_grid = shock_position(*binned_profile(r.ravel(), rho_e.ravel(), np.full(r.size, area), edges), 1.0)
    return {"cells": int(nx), "zones": int(nx) ** 2, "steps": int(sim.n), "t": t, "wall_s": wall, "cpu_s": cpu,
            "zone_updates_per_s": nx * nx * sim.n / wall, "r_init": params["sedov.r_init"],
            "E_dep": e_dep, "L1_rho": float(np.sum(np.abs(rho - rho_e)) * area),
            "R": R_num, "R_exact": float(R_ex), "R_error": R_num / R_ex - 1.0, "R_exact_grid": R_grid,
            "R_peak": float(c[np.nanargmax(prof)]), "peak_rho": float(np.nanmax(prof)),
            "peak_rho_exact": (gamma + 1.0) / (gamma - 1.0)}


def _order(prev, cur, key):
    if prev is None:
        return ""
    return f"{math.log(prev[key] / cur[key]) / math.log(cur['cells'] / prev['cells']):.2f}"


def main(argv=None):
    ap = argparse.ArgumentParser(description="pyro2 compressible on Sod and Sedov: error and speed.")
    ap.add_argument("--sod", type=int, nargs="*", default=[64, 128, 256, 512], help="nx (grid nx x 4)")
    ap.add_argument("--sedov", type=int, nargs="*", default=[32, 64, 128], help="nx (grid nx x nx)")
    args = ap.parse_args(argv)
    if args.sod:
        print(f"pyro2 compressible, Sod (t = {SOD_T}, nx x 4 zones, gamma = {GAMMA})")
        print("| nx | zones | steps | wall s | cpu s | zone-updates/s | L1(rho) | L1(u) | L1(p) | order(rho) |")
        print("|" + "---|" * 10)
        prev = None
        for nx in args.sod:
            r = run_pyro_sod(nx)
            print(f"| {nx} | {r['zones']} | {r['steps']} | {r['wall_s']:.3f} | {r['cpu_s']:.3f} | "
                  f"{r['zone_updates_per_s']:.3g} | "
                  f"{r['L1_rho']:.3e} | {r['L1_u']:.3e} | {r['L1_p']:.3e} | {_order(prev, r, 'L1_rho')} |",
                  flush=True)
            prev = r
    if args.sedov:
        if args.sod:
            print()
        print(f"pyro2 compressible, cylindrical Sedov in the plane (t = {SEDOV_T}, nx x nx zones on [0,1]^2, "
              f"gamma = {GAMMA}), exact solution for the deposited energy E_dep")
        print("| nx | zones | steps | wall s | cpu s | zone-updates/s | r_init | E_dep | L1(rho) | order(rho) | "
              "R | R_exact | R error | R_exact_grid | R_peak | peak rho |")
        print("|" + "---|" * 16)
        prev = None
        for nx in args.sedov:
            r = run_pyro_sedov(nx)
            print(f"| {nx} | {r['zones']} | {r['steps']} | {r['wall_s']:.2f} | {r['cpu_s']:.2f} | "
                  f"{r['zone_updates_per_s']:.3g} | "
                  f"{r['r_init']:.4g} | {r['E_dep']:.4f} | {r['L1_rho']:.3e} | {_order(prev, r, 'L1_rho')} | "
                  f"{r['R']:.4f} | {r['R_exact']:.4f} | {100 * r['R_error']:+.2f}% | {r['R_exact_grid']:.4f} | "
                  f"{r['R_peak']:.4f} | "
                  f"{r['peak_rho']:.2f} |", flush=True)
            prev = r


if __name__ == "__main__":
    main()
