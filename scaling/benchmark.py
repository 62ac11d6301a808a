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
- numba compile time (cold cache) and start-up time with a warm cache,
- snapshot writing (parallel HDF5, one file written collectively by all
  ranks) on 1 and 2 ranks: the same deck with t_end set to the time the
  benchmark run reached, so it writes 4 snapshots in the run besides those at
  t = 0 and the end.  Reported: seconds per snapshot (median of the in-run
  snapshots, each the slowest rank's time from the output's /timings; the
  first snapshot, which also creates the file, separately) and the bandwidth
  = bytes of particle and grid data in one snapshot / seconds per snapshot.
  A snapshot's time includes the grid stage that computes its node fields and
  the XDMF rewrite, so the bandwidth is an effective, end-to-end figure.
Each run's rate, snapshot seconds and time reached are its end-of-run figures, read from its output file
(ipmpi.diagnostics.timings.run_figures).  Timings inform; no test depends on them.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
from ipmpi.diagnostics.timings import run_figures, stage_ms  # noqa: E402
from ipmpi.launch import command, mpi_env  # noqa: E402

ENV = mpi_env()


def deck_args(n_particles, steps, out, force="seed"):
    """The Sedov scene at one particle per cell, with the seed's force (the default engine, no splitting)
    or with the scene's own compatible force and splitting (README Method note 9)."""
    cells = int(round(n_particles ** 0.5))
    h = 1.2 / cells
    numerics = ["--set", "numerics.force=seed", "--set", "numerics.split_area=0"] if force == "seed" else []
    return ["sedov_cylindrical", "--set", f"grid.h={h!r}", "--set", f"regions[1].hi=[{2 * h!r}, {2 * h!r}]",
            "--set", f"run.max_steps={steps}", "--set", "run.snapshots=0", "--out", out, "--quiet"] + numerics, \
        cells * cells


def contact_args(n_particles, steps, out, contacts=True):
    """The two-material scene steel_in_water (a steel plate in water, 1 particle per cell) at about
    n_particles, with its contact stages (normals, separation, sliding: step/contacts.py) or without them
    (numerics.contacts = false: the same deck as the gas step sees it)."""
    cells_r = max(int(round((n_particles / 2) ** 0.5)), 1)    # the grid is 0.12 x 0.06: 2 cells along z per cell along r
    h = 0.06 / cells_r
    return ["steel_in_water", "--set", f"grid.h={h!r}", "--set", f"run.max_steps={steps}", "--set", "run.snapshots=0",
            "--set", "run.t_end=1.0", "--set", f"numerics.contacts={'true' if contacts else 'false'}",
            "--out", out, "--quiet"]


def solid_args(n_particles, steps, out):
    """The elastic-plastic piston (ep_piston: aluminium on a rigid wall at 0.01 cm/us, the solid step of
    step/solid.py) widened along r to about n_particles at the scene's h (800 cells along z)."""
    h = 0.005
    rows = max(int(round(n_particles / 800)), 1)
    return ["ep_piston", "--set", f"grid.hi=[4.0, {rows * h!r}]", "--set", f"regions[0].hi=[4.0, {rows * h!r}]",
            "--set", f"run.max_steps={steps}", "--set", "run.snapshots=0", "--out", out, "--quiet"], 800 * rows


def explosive_args(n_particles, steps, out):
    """The Gurney sandwich (gurney_sandwich: Comp B on JWL products with a programmed burn driving a steel plate,
    the compatible force) widened along r to about n_particles at the scene's h (125 cells of material along
    z) on a grid cut to [-0.5, 1.5] along z (room for what the products lose through the outflow boundary in
    the steps counted), `steps` steps: about 0.65 us, the detonation halfway through the explosive."""
    h = 0.01
    rows = max(int(round(n_particles / 125)), 1)
    w = rows * h
    return ["gurney_sandwich", "--set", "grid.lo=[-0.5, 0.0]", "--set", f"grid.hi=[1.5, {w!r}]", "--set", f"regions[0].hi=[1.0, {w!r}]",
            "--set", f"regions[1].hi=[1.2494, {w!r}]", "--set", f"detonators[0].segment=[[0.0, 0.0], [0.0, {w!r}]]",
            "--set", f"run.max_steps={steps}", "--set", "run.snapshots=0", "--out", out, "--quiet"], 125 * rows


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
    rss = int(re.search(r"RSS_KIB (\d+)", proc.stderr).group(1))
    figures = run_figures(args[args.index("--out") + 1])
    if figures is None:
        sys.exit(f"benchmark run did not record its end-of-run figures: {' '.join(cmd)}\n{proc.stderr[-2000:]}")
    return {"rate_per_rank": figures["rate_per_rank"], "io_seconds": figures["io_seconds"], "wall": wall,
            "rss_kib": rss, "t_reached": figures["t_reached"]}


def snapshot_io(path):
    """(bytes of particle and grid data in one snapshot, [seconds of each snapshot written before the last])
    from an output file: the write time of snapshot k is charged to the step after it in /timings (max over ranks)."""
    import h5py
    import numpy as np
    with h5py.File(path, "r") as f:
        last = f["snapshots"][sorted(f["snapshots"])[-1]]
        nbytes = sum(d.nbytes for g in ("particles", "grid") for d in last[g].values())
        t = f["timings"]
        stages = [x.decode() if isinstance(x, bytes) else str(x) for x in t.attrs["stages"]]
        io = t["seconds_max"][()][:, stages.index("io")]
    return int(nbytes), [float(x) for x in io[np.nonzero(io)]]


def io_figures(args, t_end, ranks, out_path):
    """Snapshot write time and bandwidth: the benchmark deck run to t_end with 4 snapshots in the run
    (a later --set overrides an earlier one)."""
    io_args = args + ["--set", f"run.t_end={t_end!r}", "--set", "run.snapshots=4",
                      "--set", f"run.max_steps={10 ** 9}"]
    r = run(io_args, ranks)
    nbytes, times = snapshot_io(out_path)
    first, rest = times[0], sorted(times[1:])
    per = rest[len(rest) // 2] if rest else first
    return {"bytes": nbytes, "seconds": per, "seconds_first": first, "samples": len(rest),
            "bandwidth": nbytes / per, "bandwidth_first": nbytes / first, "io_total": r["io_seconds"]}


def two_material(a, tmp, out):
    """The two-material scene with and without its contact stages, alternating (side by side in one run)."""
    w_on, w_off = [], []
    for _ in range(a.repeat):
        w_on.append(run(contact_args(a.particles, a.steps, str(tmp / "two_on.h5")), 1))
        w_off.append(run(contact_args(a.particles, a.steps, str(tmp / "two_off.h5"), contacts=False), 1))
    out["two_material_rate_1rank"] = max(r["rate_per_rank"] for r in w_on)
    out["two_material_no_contacts_rate_1rank"] = max(r["rate_per_rank"] for r in w_off)
    out["contact_cost_ratio"] = out["two_material_no_contacts_rate_1rank"] / out["two_material_rate_1rank"]


def solid(a, tmp, out):
    """The elastic-plastic impact against the gas step at the same size, alternating, on 1 and 2 ranks."""
    sargs, n = solid_args(a.particles, a.steps, str(tmp / "solid.h5"))
    gargs, _ = deck_args(a.particles, a.steps, str(tmp / "gas.h5"))
    nargs = sargs + ["--set", "numerics.shapes=false"]
    cargs = sargs + ["--set", 'numerics.force="compatible"']
    run(sargs, 1)          # a warm cache
    run(cargs, 1)
    s1, g1, s2, n1, c1 = [], [], [], [], []
    for _ in range(a.repeat):
        s1.append(run(sargs, 1))
        out.setdefault("solid_stage_ms", stage_ms(str(tmp / "solid.h5")))
        g1.append(run(gargs, 1))
        s2.append(run(sargs, 2))
        n1.append(run(nargs, 1))
        c1.append(run(cargs, 1))
    out["solid_compatible_rate_1rank"] = max(r["rate_per_rank"] for r in c1)
    out["solid_no_shapes_rate_1rank"] = max(r["rate_per_rank"] for r in n1)
    out["solid_particles"] = n
    out["solid_rate_1rank"] = max(r["rate_per_rank"] for r in s1)
    out["solid_gas_rate_1rank"] = max(r["rate_per_rank"] for r in g1)
    out["solid_rate_2ranks"] = max(r["rate_per_rank"] for r in s2)
    out["solid_over_gas"] = out["solid_rate_1rank"] / out["solid_gas_rate_1rank"]
    out["solid_efficiency_1_to_2"] = out["solid_rate_2ranks"] / out["solid_rate_1rank"]
    out["solid_rss_bytes_per_particle"] = 1024 * max(r["rss_kib"] for r in s1) / n
    qargs, n_q = solid_args(a.particles // 4, a.steps // 10 or 1, str(tmp / "solid_quarter.h5"))
    rq = run(qargs, 1)       # the marginal figure from two sizes leaves out the fixed footprint
    out["solid_rss_bytes_per_particle_marginal"] = (max(r["rss_kib"] for r in s1) - rq["rss_kib"]) * 1024 / (n - n_q)


def print_solid(out, a):
    print(f"elastic-plastic (ep_piston, {out['solid_particles']} particles) {out['solid_rate_1rank']:.3e} particle-steps/s "
          f"on 1 rank, {out['solid_over_gas']:.2f} of the gas step's {out['solid_gas_rate_1rank']:.3e} in the same run; "
          f"2 ranks {out['solid_rate_2ranks']:.3e} per rank ({100 * out['solid_efficiency_1_to_2']:.0f}% efficiency); "
          f"{out['solid_rss_bytes_per_particle_marginal']:.0f} B per particle marginal, "
          f"{out['solid_rss_bytes_per_particle']:.0f} B with the fixed footprint "
          f"({a.steps} steps, fastest of {a.repeat}); without shapes {out['solid_no_shapes_rate_1rank']:.3e}; "
          f"compatible force {out['solid_compatible_rate_1rank']:.3e} "
          f"({out['solid_compatible_rate_1rank'] / out['solid_rate_1rank']:.2f} of the seed's)")
    print("  stage split, 1 rank (ms per step): " + ", ".join(f"{k} {v:.2f}" for k, v in out["solid_stage_ms"].items()))


def explosive(a, tmp, out):
    """The explosive-driven scene against the gas step at the same size, alternating, on 1 rank."""
    xargs, n = explosive_args(a.particles, a.steps, str(tmp / "explosive.h5"))
    gargs, _ = deck_args(a.particles, a.steps, str(tmp / "gas.h5"))
    run(xargs, 1)          # a warm cache
    x1, g1 = [], []
    for _ in range(a.repeat):
        x1.append(run(xargs, 1))
        out.setdefault("explosive_stage_ms", stage_ms(str(tmp / "explosive.h5")))
        g1.append(run(gargs, 1))
    out["explosive_particles"] = n
    out["explosive_rate_1rank"] = max(r["rate_per_rank"] for r in x1)
    out["explosive_gas_rate_1rank"] = max(r["rate_per_rank"] for r in g1)


def print_explosive(out, a):
    print(f"explosive-driven (gurney_sandwich, {out['explosive_particles']} particles) {out['explosive_rate_1rank']:.3e} "
          f"particle-steps/s on 1 rank, {out['explosive_rate_1rank'] / out['explosive_gas_rate_1rank']:.2f} of the gas "
          f"step's {out['explosive_gas_rate_1rank']:.3e} in the same run ({a.steps} steps, fastest of {a.repeat})")
    print("  stage split, 1 rank (ms per step): " + ", ".join(f"{k} {v:.2f}" for k, v in out["explosive_stage_ms"].items()))


def print_two_material(out, a):
    print(f"two materials (steel_in_water)     {out['two_material_rate_1rank']:.3e} particle-steps/s on 1 rank with "
          f"its contacts, {out['two_material_no_contacts_rate_1rank']:.3e} without (numerics.contacts = false): "
          f"the contact stages cost {100 * (out['contact_cost_ratio'] - 1):.0f}% per particle-step "
          f"(about {a.particles} particles, {a.steps} steps, fastest of {a.repeat})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=200_000)
    ap.add_argument("--steps", type=int, default=150)
    ap.add_argument("--json", help="also write the figures to this JSON file")
    ap.add_argument("--contacts-only", action="store_true",
                    help="only the two-material scene with and without its contact stages (steel_in_water)")
    ap.add_argument("--solid-only", action="store_true",
                    help="only the elastic-plastic impact (ep_piston) beside the gas step at the same size")
    ap.add_argument("--explosive-only", action="store_true",
                    help="only the explosive-driven scene (gurney_sandwich) beside the gas step at the same size")
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs per rank count; the fastest is kept (the machine is shared and noisy)")
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="ipmpi-bench-"))
    out = {}
    if a.contacts_only:
        run(contact_args(a.particles, 2, str(tmp / "warm.h5")), 1)     # a warm cache
        two_material(a, tmp, out)
        print_two_material(out, a)
        shutil.rmtree(tmp, ignore_errors=True)
        return
    if a.solid_only:
        solid(a, tmp, out)
        print_solid(out, a)
        shutil.rmtree(tmp, ignore_errors=True)
        return
    if a.explosive_only:
        explosive(a, tmp, out)
        print_explosive(out, a)
        shutil.rmtree(tmp, ignore_errors=True)
        return
    load_start = os.getloadavg()[0]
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
    r1 = max((run(args, 1) for _ in range(a.repeat)), key=lambda r: r["rate_per_rank"])
    r2 = max((run(args, 2) for _ in range(a.repeat)), key=lambda r: r["rate_per_rank"])
    out["repeat"] = a.repeat
    out["particles"] = n
    out["steps"] = a.steps
    out["rate_1rank_per_core"] = r1["rate_per_rank"]
    out["rate_2ranks_per_core"] = r2["rate_per_rank"]
    out["efficiency_1_to_2"] = r2["rate_per_rank"] / r1["rate_per_rank"]
    out["snapshot_seconds_1rank"] = r1["io_seconds"]
    # the compatible force, as the Sedov scenes run it (splitting on; the particle count grows a little)
    cargs, _ = deck_args(a.particles, a.steps, str(tmp / "compat.h5"), force="compatible")
    run(cargs, 1)
    c1 = max((run(cargs, 1) for _ in range(a.repeat)), key=lambda r: r["rate_per_rank"])
    c2 = max((run(cargs, 2) for _ in range(a.repeat)), key=lambda r: r["rate_per_rank"])
    out["compatible_rate_1rank_per_core"] = c1["rate_per_rank"]
    out["compatible_rate_2ranks_per_core"] = c2["rate_per_rank"]
    # a small scene (issue 15 part 3): the same deck at 5,000 particles, 300 steps, on 2 ranks; its time per step
    # beyond what its particles cost at the large run's per-particle rate is the per-step fixed cost
    sargs, ns = deck_args(5000, 300, str(tmp / "small5k.h5"))
    run(sargs, 2)
    s2 = max((run(sargs, 2) for _ in range(a.repeat)), key=lambda r: r["rate_per_rank"])
    out["small_particles"] = ns
    out["small_rate_2ranks_per_core"] = s2["rate_per_rank"]
    out["small_step_seconds_2ranks"] = (ns / 2) / s2["rate_per_rank"]
    out["fixed_step_seconds_2ranks"] = (ns / 2) / s2["rate_per_rank"] - (ns / 2) / out["rate_2ranks_per_core"]
    two_material(a, tmp, out)
    solid(a, tmp, out)
    explosive(a, tmp, out)
    # snapshot writing (parallel I/O): separate runs, so the figures above are measured as before
    for ranks in (1, 2):
        f = io_figures(args, r1["t_reached"], ranks, tmp / "bench.h5")
        out["snapshot_bytes"] = f["bytes"]
        out[f"snapshot_write_seconds_{ranks}rank"] = f["seconds"]
        out[f"snapshot_first_write_seconds_{ranks}rank"] = f["seconds_first"]
        out[f"snapshot_bandwidth_MBps_{ranks}rank"] = f["bandwidth"] / 1e6
        out[f"snapshot_first_bandwidth_MBps_{ranks}rank"] = f["bandwidth_first"] / 1e6
        out["snapshot_samples"] = f["samples"]
    half_args, n_half = deck_args(a.particles // 4, a.steps // 10 or 1, str(tmp / "quarter.h5"))
    rq = run(half_args, 1)
    out["rss_bytes_per_particle_total"] = r1["rss_kib"] * 1024 / n
    out["rss_bytes_per_particle_marginal"] = (r1["rss_kib"] - rq["rss_kib"]) * 1024 / (n - n_half)
    shutil.rmtree(tmp, ignore_errors=True)
    out["load_average_start"], out["load_average_end"] = load_start, os.getloadavg()[0]
    out["cores"] = os.cpu_count()
    print(f"particles                          {n}  (Sedov, cylindrical, 1 particle per cell, {a.steps} steps, "
          f"the seed's force)")
    print(f"particle-steps/s per core, 1 rank  {out['rate_1rank_per_core']:.3e}  (fastest of {a.repeat} runs, also below)")
    print(f"particle-steps/s per core, 2 ranks {out['rate_2ranks_per_core']:.3e}")
    print(f"parallel efficiency 1 -> 2 ranks   {100 * out['efficiency_1_to_2']:.1f} %")
    print(f"compatible force (Sedov scenes)    {out['compatible_rate_1rank_per_core']:.3e} on 1 rank, "
          f"{out['compatible_rate_2ranks_per_core']:.3e} per core on 2 ranks")
    print(f"small scene, 2 ranks               {out['small_rate_2ranks_per_core']:.3e} per core at "
          f"{out['small_particles']} particles ({1e6 * out['small_step_seconds_2ranks']:.0f} us per step, of which "
          f"{1e6 * out['fixed_step_seconds_2ranks']:.0f} us beyond its particles' cost at the large run's rate: the "
          f"per-step fixed cost)")
    print_two_material(out, a)
    print_solid(out, a)
    print_explosive(out, a)
    print(f"resident memory per particle       {out['rss_bytes_per_particle_marginal']:.0f} B marginal, "
          f"{out['rss_bytes_per_particle_total']:.0f} B with the fixed Python/numba/MPI footprint")
    print(f"numba compile time (cold cache)    {out['compile_seconds']:.1f} s")
    print(f"start-up with a warm cache         {out['startup_warm_seconds']:.1f} s (whole run of a 400-particle deck)")
    print(f"snapshot size                      {out['snapshot_bytes'] / 1e6:.1f} MB of particle and grid data "
          f"(one HDF5 file, written collectively)")
    for ranks in (1, 2):
        print(f"snapshot write, {ranks} rank{'s' if ranks > 1 else ' '}             "
              f"{out[f'snapshot_write_seconds_{ranks}rank']:.3f} s = {out[f'snapshot_bandwidth_MBps_{ranks}rank']:.0f} MB/s "
              f"(median of {out['snapshot_samples']}; first snapshot, creating the file: "
              f"{out[f'snapshot_first_write_seconds_{ranks}rank']:.3f} s = "
              f"{out[f'snapshot_first_bandwidth_MBps_{ranks}rank']:.0f} MB/s)")
    print(f"machine load (1-minute average)    {out['load_average_start']:.1f} at the start, "
          f"{out['load_average_end']:.1f} at the end, on {out['cores']} cores (above the core count other work "
          f"shared the cores and the figures, the 2-rank ones most, are pessimistic)")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
