#!/usr/bin/env python3
"""Weak scaling: fixed particles per rank on 1..N ranks; CSV, markdown and PNG into --out-dir.

    python scaling/weak.py [--ranks 1 2] [--particles 100000] [--steps 100]
                           [--decomposition slab|block|auto] [--launcher mpirun|srun|"CMD"] [--out-dir DIR]

Each rank owns a square block of about sqrt(particles) x sqrt(particles)
cells (one particle per cell) of the cylindrical Sedov blast at a fixed cell
size; the grid grows with the rank count: slab N x 1 blocks, block (and
auto) the most nearly square pz x pr factorisation of N (N = 2, 3 and other
primes can only be slabs).  The decomposition is passed to ipmpi explicitly
as [pz, pr], so every rank's subdomain is the same size.  Written: weak.csv,
weak.md, weak.json, weak_scaling.png, weak_stages.png, logs/.  Efficiency is
T(1 rank) / T(N ranks) per step.  Timings are noisy on a shared machine.
"""
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scaling_common import BOX, block_dims, common_parser, run_series, sedov_args  # noqa: E402


def main(argv=None):
    ap = common_parser("weak", __doc__)
    a = ap.parse_args(argv)
    c = max(int(round(math.sqrt(a.particles))), 8)
    h = BOX / c      # one rank's block is the 1-rank problem, [0, 1.2]^2

    def plan(ranks):
        pz, pr = (ranks, 1) if a.decomposition == "slab" else block_dims(ranks)
        return lambda out: sedov_args(pz * c, pr * c, h, a.steps, out, f"[{pz},{pr}]", a.sets)

    scene = f"Sedov cylindrical; {c} x {c} cells and {c * c} particles per rank, {a.steps} steps"
    return run_series("weak", a, plan, scene)


if __name__ == "__main__":
    main()
