#!/usr/bin/env python3
"""The roofline reference of issue 15 part 3: a stripped numba prototype of the gas step, beside ipmpi's full step.

    python scaling/roofline.py [--particles 200000] [--steps 30] [--repeat 3]
    python scaling/roofline.py --quick          # the test suite's size (a check, no figures kept)
    python scaling/roofline.py --overhead       # the full step's time per step at 100 particles, 1 rank

The prototype does the seed step's transfers and derivatives and nothing else (METHOD.md 3; planar, one
ideal gas, one particle per cell, walls all round), in four kernels:
  1. particle to grid: p and c from the law, the seven bilinear sums of step/p2g.py (sum w, w pt, w M, w M U,
     w M V, w M K, w M / rho) on the four nodes of each particle's cell;
  2. node values (step/nodes.py node_values) and the node pressure gradient (central differences);
  3. the node velocity after the step, U + dt a, and its divergence (step/nodes.py velocity_divergence);
  4. grid to particle: -grad pt / rho, divV and the node velocity interpolated, the velocity, density,
     energy and q updated, the particle moved (step/update.py grid_to_particle_update).
It leaves out what the full step does besides: the bad-state checks, the deposit order (step/order.py), the
node classes and the boundaries' ghost nodes, the smoothing every 5 steps, the |divV| dt limit, the ledger's
totals, the migration's marks, the timings and the Python around the kernels.  So its rate is a roof: the
full step's rate over the prototype's, measured side by side in one process, is what the rest costs.

Bytes per particle-step: what each kernel must move between memory and the core at least, each array
touched once per kernel that reads or writes it (float64 = 8 B; a node array of S slots on the (nz+1)(nr+1)
nodes counts S * 8 B per node):
  1. reads z r u v rho e M q (8), writes p c (2); the sums: 7 slots written (and read: +=)
  2. reads the 7 sums, writes the node values (4: pt U V rho) and the gradient (2)
  3. reads U V rho and the gradient (5), writes U1 V1 divV (3)
  4. reads z r u v rho e q M p c (10) and the node gradient, divV, U1, V1 (5), writes z r u v rho e q (7)
Writes are counted once (no write-allocate).  Written to scaling/results/roofline.md.
"""
import argparse
import json
import math
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
from numba import njit

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
RESULTS = ROOT / "scaling" / "results"
GAMMA, B1, B2 = 1.4, 0.5, 1.0


@njit(cache=True)
def proto_p2g(z, r, u, v, rho, e, M, q, p, c, acc, inv_h):
    """Stage I: the law and the seven bilinear sums (step/p2g.py's slots A_W .. A_WVOL)."""
    acc[:] = 0.0
    smax = 0.0
    for k in range(z.size):
        pk = (GAMMA - 1.0) * rho[k] * e[k]
        ck = math.sqrt(GAMMA * pk / rho[k])
        p[k] = pk
        c[k] = ck
        s = ck + math.sqrt(u[k] * u[k] + v[k] * v[k])
        if s > smax:
            smax = s
        x, y = z[k] * inv_h, r[k] * inv_h
        i, j = int(x), int(y)
        fz, fr = x - i, y - j
        pt, m, U, V = pk + q[k], M[k], u[k], v[k]
        K = 0.5 * (U * U + V * V)
        vol = m / rho[k]
        for a in range(2):
            wz = fz if a == 1 else 1.0 - fz
            for b in range(2):
                w = wz * (fr if b == 1 else 1.0 - fr)
                wm = w * m
                acc[i + a, j + b, 0] += w
                acc[i + a, j + b, 1] += w * pt
                acc[i + a, j + b, 2] += wm
                acc[i + a, j + b, 3] += wm * U
                acc[i + a, j + b, 4] += wm * V
                acc[i + a, j + b, 5] += wm * K
                acc[i + a, j + b, 6] += w * vol
    return smax


@njit(cache=True)
def proto_nodes(acc, nodes, grad, inv_h):
    """Node values pt, U, V, rho (step/nodes.py node_values) and the central pressure gradient."""
    nz, nr = acc.shape[0], acc.shape[1]
    for i in range(nz):
        for j in range(nr):
            w, wm = acc[i, j, 0], acc[i, j, 2]
            nodes[i, j, 0] = acc[i, j, 1] / w if w > 0.0 else 0.0
            if wm > 0.0:
                nodes[i, j, 1] = acc[i, j, 3] / wm
                nodes[i, j, 2] = acc[i, j, 4] / wm
                nodes[i, j, 3] = wm / acc[i, j, 6]
            else:
                nodes[i, j, 1] = nodes[i, j, 2] = nodes[i, j, 3] = 0.0
    for i in range(nz):
        for j in range(nr):
            im, ip = max(i - 1, 0), min(i + 1, nz - 1)
            jm, jp = max(j - 1, 0), min(j + 1, nr - 1)
            grad[i, j, 0] = (nodes[ip, j, 0] - nodes[im, j, 0]) * inv_h / (ip - im)
            grad[i, j, 1] = (nodes[i, jp, 0] - nodes[i, jm, 0]) * inv_h / (jp - jm)


@njit(cache=True)
def proto_divergence(nodes, grad, div, dt, inv_h):
    """The node velocity after the step U1 = U - dt grad pt / rho (walls: U1 = 0 on z ends, V1 on r ends) and its
    divergence (step/nodes.py velocity_divergence)."""
    nz, nr = nodes.shape[0], nodes.shape[1]
    for i in range(nz):
        for j in range(nr):
            rn = nodes[i, j, 3]
            a = dt / rn if rn > 0.0 else 0.0
            div[i, j, 1] = 0.0 if i == 0 or i == nz - 1 else nodes[i, j, 1] - a * grad[i, j, 0]
            div[i, j, 2] = 0.0 if j == 0 or j == nr - 1 else nodes[i, j, 2] - a * grad[i, j, 1]
    for i in range(nz):
        for j in range(nr):
            im, ip = max(i - 1, 0), min(i + 1, nz - 1)
            jm, jp = max(j - 1, 0), min(j + 1, nr - 1)
            div[i, j, 0] = ((div[ip, j, 1] - div[im, j, 1]) / (ip - im) + (div[i, jp, 2] - div[i, jm, 2]) / (jp - jm)) * inv_h


@njit(cache=True)
def proto_update(z, r, u, v, rho, e, M, q, p, c, grad, div, dt, h, zmax, rmax):
    """Grid to particle: -grad pt / rho, divV and U1 interpolated; u, v, rho, e, q updated; the particle moved
    with U1 and kept inside the walls (step/update.py)."""
    inv_h = 1.0 / h
    for k in range(z.size):
        x, y = z[k] * inv_h, r[k] * inv_h
        i, j = int(x), int(y)
        fz, fr = x - i, y - j
        gz = gr = dv = U1 = V1 = 0.0
        for a in range(2):
            wz = fz if a == 1 else 1.0 - fz
            for b in range(2):
                w = wz * (fr if b == 1 else 1.0 - fr)
                gz += w * grad[i + a, j + b, 0]
                gr += w * grad[i + a, j + b, 1]
                dv += w * div[i + a, j + b, 0]
                U1 += w * div[i + a, j + b, 1]
                V1 += w * div[i + a, j + b, 2]
        rk = rho[k]
        u[k] -= dt * gz / rk
        v[k] -= dt * gr / rk
        rn = rk / (1.0 + dt * dv)
        e[k] -= dt * (p[k] + q[k]) / rk * dv
        rho[k] = rn
        q[k] = (B1 * rn * c[k] * h * -dv + B2 * rn * h * h * dv * dv) if dv < 0.0 else 0.0
        z[k] = min(max(z[k] + dt * U1, 1e-9 * h), zmax)
        r[k] = min(max(r[k] + dt * V1, 1e-9 * h), rmax)


class Prototype:
    """One particle per cell on an n x n grid of h = 1.2 / n (the benchmark's deck's size), a gas at rest with a
    hot square of 2 x 2 cells at the corner (the Sedov blast's), walls all round."""

    def __init__(self, n):
        self.n, self.h = n, 1.2 / n
        h = self.h
        ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        self.z, self.r = ((ii.ravel() + 0.5) * h), ((jj.ravel() + 0.5) * h)
        N = self.z.size
        self.u, self.v, self.q = np.zeros(N), np.zeros(N), np.zeros(N)
        self.rho = np.ones(N)
        self.e = np.full(N, 1e-5 / ((GAMMA - 1.0)))
        self.e[(ii.ravel() < 2) & (jj.ravel() < 2)] = 1.0 / (4 * h * h)
        self.M = self.rho * h * h
        self.p, self.c = np.zeros(N), np.zeros(N)
        self.acc = np.zeros((n + 1, n + 1, 7))
        self.nodes = np.zeros((n + 1, n + 1, 4))
        self.grad = np.zeros((n + 1, n + 1, 2))
        self.div = np.zeros((n + 1, n + 1, 3))
        self.zmax = self.rmax = n * h * (1 - 1e-12)

    def step(self, cfl=0.5):
        inv_h = 1.0 / self.h
        smax = proto_p2g(self.z, self.r, self.u, self.v, self.rho, self.e, self.M, self.q, self.p, self.c, self.acc,
                         inv_h)
        proto_nodes(self.acc, self.nodes, self.grad, inv_h)
        dt = cfl * self.h / smax
        proto_divergence(self.nodes, self.grad, self.div, dt, inv_h)
        proto_update(self.z, self.r, self.u, self.v, self.rho, self.e, self.M, self.q, self.p, self.c, self.grad,
                     self.div, dt, self.h, self.zmax, self.rmax)
        return dt

    def bytes_per_particle_step(self):
        """The traffic model of the module docstring, per particle (one particle per node, nearly)."""
        N, nodes = self.z.size, (self.n + 1) ** 2
        particle = (8 + 2) + (10 + 7)                 # kernels 1 and 4
        grid = 2 * 7 + (7 + 4 + 2) + (5 + 3) + 5      # the sums (+=), node values and gradient, U1 V1 divV, read back
        return 8 * (particle * N + grid * nodes) / N


def full_step(n):
    """ipmpi's Simulation on the benchmark's deck (scaling/benchmark.py deck_args: the Sedov scene at one particle
    per cell, the seed's force, no splitting) at n x n cells, on 1 rank, in this process."""
    from mpi4py import MPI

    from ipmpi.deck import Deck, resolve
    from ipmpi.simulation import Simulation
    import ipmpi
    path = Path(ipmpi.__file__).parent / "scenes" / "sedov_cylindrical.toml"
    d = tomllib.loads(path.read_text())
    h = 1.2 / n
    d["grid"]["h"] = h
    d["regions"][1]["hi"] = [2 * h, 2 * h]
    d["numerics"]["force"] = "seed"
    d["numerics"]["split_area"] = 0.0
    setup = resolve(Deck.model_validate(d), str(path), "roofline.h5")
    sim = Simulation(setup, MPI.COMM_SELF)
    return sim, setup


def _seconds(advance, steps):
    t = time.perf_counter()
    for _ in range(steps):
        advance()
    return (time.perf_counter() - t) / steps


def rate(advance, particles, steps):
    return particles / _seconds(advance, steps)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, default=200_000)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="10,000 particles, 10 steps, 1 repeat; nothing written")
    ap.add_argument("--overhead", action="store_true",
                    help="the full step at 10 x 10 cells (100 particles), 2000 steps: what a step costs besides its "
                         "particles, on 1 rank (no messages)")
    a = ap.parse_args(argv)
    if a.overhead:
        sim, setup = full_step(10)
        for _ in range(20):
            sim.advance(setup.t_end)
        best = min(_seconds(lambda: sim.advance(setup.t_end), 2000) for _ in range(a.repeat))
        print(f"full step at {sim.P.n} particles, 1 rank: {1e6 * best:.0f} us per step (best of {a.repeat})")
        return {"overhead_us": 1e6 * best}
    if a.quick:
        a.particles, a.steps, a.repeat = 10_000, 10, 1
    n = int(round(a.particles ** 0.5))
    proto = Prototype(n)
    sim, setup = full_step(n)
    for _ in range(3):                 # compile (or load) and leave the start behind, both
        proto.step()
        sim.advance(setup.t_end)
    best_p = best_f = 0.0
    for _ in range(a.repeat):          # alternately, side by side: the machine is shared and noisy
        best_p = max(best_p, rate(proto.step, proto.z.size, a.steps))
        best_f = max(best_f, rate(lambda: sim.advance(setup.t_end), sim.P.n, a.steps))
    bps = proto.bytes_per_particle_step()
    out = {"particles": int(proto.z.size), "steps": a.steps, "repeat": a.repeat,
           "prototype_rate": best_p, "full_rate": best_f, "ratio": best_f / best_p,
           "prototype_bytes_per_particle_step": bps, "prototype_GBps": bps * best_p / 1e9,
           "finite": bool(np.isfinite(proto.e).all() and np.isfinite(proto.rho).all() and (proto.rho > 0).all())}
    print(f"prototype  {best_p:.3e} particle-steps/s ({bps:.0f} B per particle-step at least: {out['prototype_GBps']:.1f} GB/s)")
    print(f"full step  {best_f:.3e} particle-steps/s   ratio {out['ratio']:.3f} (target >= 0.6)")
    if not a.quick:
        md = ["# The roofline reference (issue 15 part 3)", "",
              f"`python scaling/roofline.py --particles {a.particles} --steps {a.steps} --repeat {a.repeat}` "
              f"({time.strftime('%Y-%m-%d')}, 1 rank, best of {a.repeat}, the two alternately in one process): the "
              "stripped prototype of the gas step's transfers and derivatives (the module docstring says what it "
              "leaves out) beside ipmpi's full step (the seed's force, the benchmark's deck).", "",
              "| | particle-steps/s | |", "|---|---:|---|",
              f"| prototype | {best_p:.3e} | at least {bps:.0f} B per particle-step, {out['prototype_GBps']:.1f} GB/s |",
              f"| full step | {best_f:.3e} | {out['ratio']:.3f} of the prototype (target 0.6) |", ""]
        (RESULTS / "roofline.md").write_text("\n".join(md))
        (RESULTS / "roofline.json").write_text(json.dumps(out, indent=1) + "\n")
    return out


if __name__ == "__main__":
    main()
