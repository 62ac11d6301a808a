#!/usr/bin/env python3
"""Strong scaling: a fixed global problem on 1..N ranks; CSV, markdown and PNG into --out-dir.

    python scaling/strong.py [--ranks 1 2] [--particles 200000] [--steps 100]
                             [--decomposition slab|block|auto] [--launcher mpirun|srun|"CMD"] [--out-dir DIR]

The problem is the cylindrical Sedov blast over [0, 1.2]^2 at one particle
per cell (square grid of about sqrt(particles) cells a side); every rank count
runs the same number of steps.  Written: strong.csv, strong.md (tables),
strong.json, strong_scaling.png (time per step, speedup, efficiency against
ranks), strong_stages.png (stacked stage breakdown per rank count), logs/.
Runs with more ranks than cores are marked oversubscribed.  Timings are
noisy on a shared machine; no test depends on them.
"""
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scaling_common import BOX, common_parser, run_series, sedov_args  # noqa: E402


def main(argv=None):
    ap = common_parser("strong", __doc__)
    a = ap.parse_args(argv)
    n = max(int(round(math.sqrt(a.particles))), 8)
    h = BOX / n

    def plan(ranks):
        return lambda out: sedov_args(n, n, h, a.steps, out, a.decomposition, a.sets)

    scene = f"Sedov cylindrical; {n} x {n} cells, {n * n} particles (global), {a.steps} steps"
    return run_series("strong", a, plan, scene)


if __name__ == "__main__":
    main()
