"""Smooth-flow accuracy: a standing acoustic wave between walls, and a 2-D one on a square.

The planar strip z in [0, 1] (4 cells wide, walls all round) holds an ideal gas (gamma 1.4) at rest with
p = 1 + A cos(pi z), isentropic: rho = p^(1/gamma), e = p / ((gamma - 1) rho).  Linear acoustics
(Landau & Lifshitz, Fluid Mechanics, section 64) gives p = 1 + A cos(pi z) cos(pi c t), c = sqrt(gamma); at
half a period, t = 1 / c, p = 1 - A cos(pi z).  The 2-D case is the same on the unit square with
p = 1 + A cos(pi z) cos(pi r), whose frequency is pi c sqrt(2): at t = 1 / (c sqrt 2), p = 1 - A cos cos.
The nonlinear terms, of relative size A, floor the error: near 2e-6 at A = 1e-3 in 1-D (measured with no
viscosity and no smoothing), about ten times lower at A = 1e-4 (scaling/smooth_flow.py runs both).

The error is the particles' mean |p - p_exact| over A.  Runs in this process, on `comm` (every rank calls)."""
import time

import numpy as np

GAMMA = 1.4


def _deck(cells, dims, numerics):
    h = 1.0 / cells
    width = 1.0 if dims == 2 else 4 * h
    d = {"run": {"t_end": 1.0, "snapshots": 0},
         "grid": {"geometry": "planar", "lo": [0.0, 0.0], "hi": [1.0, width], "h": h},
         "boundary": {"z_lo": "wall", "z_hi": "wall", "r_lo": "wall", "r_hi": "wall"},
         "numerics": dict(numerics or {}),
         "materials": {"gas": {"eos": "ideal_gas", "gamma": GAMMA}},
         "regions": [{"material": "gas", "shape": "box", "lo": [0.0, 0.0], "hi": [1.0, width], "rho": 1.0,
                      "p": 1.0}]}
    return d


def standing_wave(cells, numerics=None, amplitude=1e-3, dims=1, comm=None, workdir="."):
    """(error / amplitude, wall seconds, steps) of the standing wave at `cells` cells along z after half a
    period; numerics: [numerics] keys to set."""
    from pathlib import Path

    import tomli_w
    from mpi4py import MPI

    from ..deck import load_deck
    from ..fields import F_E, F_M, F_R, F_RHO, F_Z
    from ..simulation import Simulation

    comm = MPI.COMM_WORLD if comm is None else comm
    path = Path(workdir) / f"acoustic_{dims}d_{cells}_{comm.rank}.toml"
    path.write_bytes(tomli_w.dumps(_deck(cells, dims, numerics)).encode())
    sim = Simulation(load_deck(str(path)), comm)
    P = sim.P
    c0 = np.sqrt(GAMMA)

    def shape(z, r):
        return np.cos(np.pi * z) * (np.cos(np.pi * r) if dims == 2 else 1.0)

    n = P.n
    z, r = P.f[F_Z, :n], P.f[F_R, :n]
    p = 1.0 + amplitude * shape(z, r)
    rho = p ** (1.0 / GAMMA)
    P.f[F_M, :n] *= rho / P.f[F_RHO, :n]
    P.f[F_RHO, :n] = rho
    P.f[F_E, :n] = p / ((GAMMA - 1.0) * rho)
    t_end = 1.0 / (c0 * (np.sqrt(2.0) if dims == 2 else 1.0))
    sim.setup.t_end = t_end
    t0 = time.time()
    while sim.t < t_end * (1 - 1e-12):
        sim.advance(t_end)
    wall = time.time() - t0
    n = P.n
    p = (GAMMA - 1.0) * P.f[F_RHO, :n] * P.f[F_E, :n]
    err = np.abs(p - (1.0 - amplitude * shape(P.f[F_Z, :n], P.f[F_R, :n]))).sum()
    tot = comm.allreduce(np.array([err, n]))
    return float(tot[0] / tot[1] / amplitude), comm.allreduce(wall, op=MPI.MAX), sim.step_count
