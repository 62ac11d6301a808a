#!/usr/bin/env python3
"""Benchmark of the gas step: prints the figures the README quotes.

    python scaling/benchmark.py [--particles 200000] [--steps 150]

A cylindrical Sedov blast at one particle per cell (a gas-only scene with a
strong shock, so classification, free nodes and migration all do real work)
runs a fixed number of steps on 1 and 2 ranks.  Reported:
- particle-steps per second per core over the whole step (halo exchanges,
  migration, dt and ledger reductions included; snapshot writing excluded and
  reported separately),
- parallel efficiency 1 -> 2 ranks (rate per core on 2 ranks / rate on 1),
- resident memory per particle (peak RSS of the whole process / particles, and
  the marginal figure from two problem sizes, which leaves out the fixed
  Python + numba + MPI footprint),
- numba compile time (cold cache) and start-up time with a warm cache.
Timings inform; no test depends on them.
"""
import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
from ipmpi.launch import command, mpi_env  # noqa: E402

ENV = mpi_env()
RATE = re.compile(r"\(([0-9.e+]+) particle-steps/s per rank in the steps, ([0-9.]+) s writing")


def deck_args(n_particles, steps, out):
    cells = int(round(n_particles ** 0.5))
    h = 1.2 / cells
    return ["sedov_cylindrical", "--set", f"grid.h={h!r}", "--set", f"regions[1].hi=[{2 * h!r}, {2 * h!r}]",
            "--set", f"run.max_steps={steps}", "--set", "run.snapshots=0", "--out", out, "--quiet"], cells * cells


# a fresh Python process per run reports the peak resident memory of its largest child (a rank)
WRAP = ("import resource, subprocess, sys; p = subprocess.run(sys.argv[1:]); "
        "print('RSS_KIB', resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, file=sys.stderr); sys.exit(p.returncode)")


def run(args, ranks, env=ENV):
    cmd = command(args, ranks)
    t0 = time.time()
    proc = subprocess.run([sys.executable, "-c", WRAP] + cmd, env=env, capture_output=True, text=True)
    wall = time.time() - t0
    if proc.returncode != 0:
        sys.exit(f"benchmark run failed: {' '.join(cmd)}\n{proc.stderr[-2000:]}")
    m = RATE.search(proc.stderr)
    rss = int(re.search(r"RSS_KIB (\d+)", proc.stderr).group(1))
    return {"rate_per_rank": float(m.group(1)), "io_seconds": float(m.group(2)), "wall": wall, "rss_kib": rss}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=200_000)
    ap.add_argument("--steps", type=int, default=150)
    ap.add_argument("--json", help="also write the figures to this JSON file")
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="ipmpi-bench-"))
    out = {}
    # numba compile time: a cold cache in a fresh directory, the smallest run
    cold_env = dict(ENV, NUMBA_CACHE_DIR=str(tmp / "numba-cold"))
    small, _ = deck_args(400, 2, str(tmp / "small.h5"))
    t0 = time.time()
    run(small, 1, cold_env)
    cold = time.time() - t0
    t0 = time.time()
    run(small, 1, cold_env)
    warm = time.time() - t0
    out["compile_seconds"] = cold - warm
    out["startup_warm_seconds"] = warm
    args, n = deck_args(a.particles, a.steps, str(tmp / "bench.h5"))
    run(args, 1)   # make sure the default cache is warm
    r1 = run(args, 1)
    r2 = run(args, 2)
    out["particles"] = n
    out["steps"] = a.steps
    out["rate_1rank_per_core"] = r1["rate_per_rank"]
    out["rate_2ranks_per_core"] = r2["rate_per_rank"]
    out["efficiency_1_to_2"] = r2["rate_per_rank"] / r1["rate_per_rank"]
    out["snapshot_seconds_1rank"] = r1["io_seconds"]
    half_args, n_half = deck_args(a.particles // 4, a.steps // 10 or 1, str(tmp / "quarter.h5"))
    rq = run(half_args, 1)
    out["rss_bytes_per_particle_total"] = r1["rss_kib"] * 1024 / n
    out["rss_bytes_per_particle_marginal"] = (r1["rss_kib"] - rq["rss_kib"]) * 1024 / (n - n_half)
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"particles                          {n}  (Sedov, cylindrical, 1 particle per cell, {a.steps} steps)")
    print(f"particle-steps/s per core, 1 rank  {out['rate_1rank_per_core']:.3e}")
    print(f"particle-steps/s per core, 2 ranks {out['rate_2ranks_per_core']:.3e}")
    print(f"parallel efficiency 1 -> 2 ranks   {100 * out['efficiency_1_to_2']:.1f} %")
    print(f"resident memory per particle       {out['rss_bytes_per_particle_marginal']:.0f} B marginal, "
          f"{out['rss_bytes_per_particle_total']:.0f} B with the fixed Python/numba/MPI footprint")
    print(f"numba compile time (cold cache)    {out['compile_seconds']:.1f} s")
    print(f"start-up with a warm cache         {out['startup_warm_seconds']:.1f} s (whole run of a 400-particle deck)")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
