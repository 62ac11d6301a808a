#!/usr/bin/env python3
"""Communication model: bytes per rank per step for halos and migration, measured, fitted and projected.

    python scaling/comm_model.py [--sizes 64x64 128x128 128x256] [--steps 30] [--launcher mpirun]
                                 [--global-cells 4096x4096] [--flux 0.1] [--out-dir DIR]

Measured: a uniform gas drifting at (U, V) = (0.6, 0.3) (rho = p = 1, sound
speed 1.18, outflow boundaries) on several grid sizes and splits (2x1, 3x1,
4x1 slabs and a 2x2 block; the 3- and 4-rank runs are oversubscribed here,
which does not change a byte count).  From each output: the halo and
migration bytes per rank per step (/timings, mean and max over the ranks),
and the particle crossings of the cuts (from the first and last snapshot).

Model (G = the engine's ghost width in nodes, even cuts):
- halo bytes per rank per step = c_h * E_h, E_h = sum over the faces that
  have a neighbour of the face length in nodes (the local node width across
  the face, ghosts included).  Each face sends about G + 1/2 node lines of
  the forward exchange (6 node fields, 8 bytes each) and, at one particle
  per cell, half a copy of a particle per edge node (domain/ghosts.py: the
  particles of the last cell before the plus neighbour touch its first
  node; NB float64 each):
  c_h(theory) = (G + 1/2) * 6 * 8 + NB * 8 / 2 B per edge node (312 B for G = 5).
- migration bytes per rank per step = c_m * E_c * phi, E_c = sum over the
  faces of the edge length in cells, phi = particles leaving through a face
  per edge cell per step (the particle flux: particles per cell times
  u_n dt / h), c_m = bytes per migrated particle (theory: NB = 12 float64 = 96 B: 8 float fields, the 2 int fields in two halves each).
c_h and c_m are fitted (least squares through the origin) on the runs.

Projected (a projection, not a measurement): the interior (busiest) rank of
a stated global problem on 64, 256 and 1024 ranks in slab and block splits,
with phi given by --flux on every face; plus the time those bytes would take
on an assumed network and the compute time at the measured 1-rank rate.
Written: comm_measured.csv, comm_projection.csv, comm_model.md, comm_model.json, comm_model.png.
"""
import argparse
import csv
import json
import sys
import tempfile
import shutil
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scaling_common import NOISE_NOTE, ROOT, block_dims, cores, launch  # noqa: E402

from ipmpi.domain.decomposition import MIN_CELLS  # noqa: E402
from ipmpi.fields import Layout  # noqa: E402
from ipmpi.step import G, N_NODE  # noqa: E402

HALO_FIELDS = N_NODE                    # the forward exchange's node fields (no reverse exchange: domain/ghosts.py)
NB = Layout().nf + 2 * Layout().ni       # the gas layout (fields.py)
C_H_THEORY = (G + 0.5) * HALO_FIELDS * 8 + NB * 8 / 2     # + half a particle copy per edge node
C_M_THEORY = NB * 8                     # migration buffer rows: the float fields, the id as two halves, the material
U, V = 0.6, 0.3

DECK = """title = "uniform drift (communication model)"
[run]
t_end = 100.0
output = "drift.h5"
snapshots = 0
[grid]
geometry = "planar"
lo = [0.0, 0.0]
hi = [1.0, 1.0]
h = 0.01
balance_every = 0
[boundary]
z_lo = "outflow"
z_hi = "outflow"
r_lo = "outflow"
r_hi = "outflow"
[numerics]
cfl = 0.5
viscosity = 0.5
viscosity2 = 1.0
smooth_every = 5
[materials.gas]
eos = "ideal_gas"
gamma = 1.4
[[regions]]
material = "gas"
shape = "box"
lo = [0.0, 0.0]
hi = [1.0, 1.0]
rho = 1.0
p = 1.0
velocity = [%r, %r]
""" % (U, V)


def split(n, parts):
    return [(n * k) // parts for k in range(parts + 1)]


def rank_geometry(nz, nr, dims):
    """Per rank: (E_h edge nodes over faces with a neighbour, E_c edge cells, ncz, ncr), even cuts."""
    pz, pr = dims
    bz, br = split(nz, pz), split(nr, pr)
    out = []
    for cz in range(pz):
        for cr in range(pr):
            ncz, ncr = bz[cz + 1] - bz[cz], br[cr + 1] - br[cr]
            fz = (cz > 0) + (cz < pz - 1)          # faces across z (normal along z)
            fr = (cr > 0) + (cr < pr - 1)
            e_h = fz * (ncr + 1 + 2 * G) + fr * (ncz + 1 + 2 * G)
            e_c = fz * ncr + fr * ncz
            out.append((e_h, e_c, ncz, ncr))
    return out


def crossings(path, nz, nr, dims, h):
    """Cut crossings between the first and the last snapshot (for a monotone drift: every migration hop)."""
    import h5py
    with h5py.File(path, "r") as f:
        names = sorted(f["snapshots"])
        a, b = f["snapshots"][names[0]]["particles"], f["snapshots"][names[-1]]["particles"]
        ia, ib = a["id"][()], b["id"][()]
        za, ra = a["z"][()], a["r"][()]
        zb, rb = b["z"][()], b["r"][()]
    common, ka, kb = np.intersect1d(ia, ib, return_indices=True)
    total = 0
    for x0, x1, n, p in ((za[ka], zb[kb], nz, dims[0]), (ra[ka], rb[kb], nr, dims[1])):
        cuts = np.array(split(n, p)[1:-1]) * h
        c0 = np.searchsorted(cuts, x0)
        c1 = np.searchsorted(cuts, x1)
        total += int(np.abs(c1 - c0).sum())
    return total


def measure(a, work):
    deck = work / "drift.toml"
    deck.write_text(DECK)
    rows = []
    configs = [(2, (2, 1)), (3, (3, 1)), (4, (4, 1)), (4, (2, 2))]
    for size in a.sizes:
        nz, nr = (int(x) for x in size.split("x"))
        h = 1.0 / nr
        for ranks, dims in configs:
            if nz // dims[0] < MIN_CELLS or nr // dims[1] < MIN_CELLS:
                continue
            tag = f"drift_{nz}x{nr}_{dims[0]}x{dims[1]}"
            out = work / f"{tag}.h5"
            args = [str(deck), "--set", f"grid.h={h!r}", "--set", f"grid.hi=[{nz * h!r}, {nr * h!r}]",
                    "--set", f"regions[0].hi=[{nz * h!r}, {nr * h!r}]", "--set", f"run.max_steps={a.steps}",
                    "--set", f"grid.decomposition=[{dims[0]},{dims[1]}]", "--out", str(out), "--quiet"]
            launch(args, ranks, a.launcher, work / f"{tag}.log", a.timeout)
            import h5py
            with h5py.File(out, "r") as f:
                t = f["timings"]
                hm, hx = float(t["halo_bytes_mean"][()].mean()), float(t["halo_bytes_max"][()].mean())
                mm, mx = float(t["migration_bytes_mean"][()].mean()), float(t["migration_bytes_max"][()].mean())
                steps = int(t["step"].shape[0])
                dt = float(np.mean(f["ledger"]["dt"][()][1:]))
            geo = rank_geometry(nz, nr, dims)
            e_h = np.array([g[0] for g in geo], dtype=float)
            cross = crossings(out, nz, nr, dims, h)
            # kinematic flux: one particle per cell moving u_n dt / h cells per step
            internal_z, internal_r = (dims[0] - 1) * nr, (dims[1] - 1) * nz
            kin = (U * internal_z + V * internal_r) * dt / h
            rows.append({"grid": f"{nz}x{nr}", "nz": nz, "nr": nr, "ranks": ranks, "dims": f"{dims[0]}x{dims[1]}",
                         "split": "slab" if 1 in dims else "block", "steps": steps,
                         "oversubscribed": ranks > cores(),
                         "edge_nodes_mean": e_h.mean(), "edge_nodes_max": e_h.max(),
                         "halo_B_mean": hm, "halo_B_max": hx,
                         "migration_B_mean": mm, "migration_B_max": mx,
                         "crossings_per_step": cross / steps,
                         "kinematic_crossings_per_step": kin,
                         "edge_cells_total": internal_z + internal_r,
                         "flux_measured": cross / steps / max(internal_z + internal_r, 1),
                         "flux_kinematic": kin / max(internal_z + internal_r, 1)})
            print(f"  {tag}: halo {hm:.0f} B/rank/step (max {hx:.0f}), migration {mm:.0f} B/rank/step, "
                  f"{cross / steps:.1f} crossings/step (kinematic {kin:.1f})", file=sys.stderr)
            out.unlink()
    return rows


def fit(rows):
    x = np.array([r["edge_nodes_mean"] for r in rows] + [r["edge_nodes_max"] for r in rows])
    y = np.array([r["halo_B_mean"] for r in rows] + [r["halo_B_max"] for r in rows])
    c_h = float((x * y).sum() / (x * x).sum())
    err_h = float(np.max(np.abs(c_h * x - y) / y))
    # migration: total bytes over the ranks per step against the cut crossings per step
    xm = np.array([r["crossings_per_step"] for r in rows])
    ym = np.array([r["migration_B_mean"] * r["ranks"] for r in rows])
    c_m = float((xm * ym).sum() / (xm * xm).sum()) if (xm > 0).any() else float("nan")
    ok = xm > 0
    err_m = float(np.max(np.abs(c_m * xm[ok] - ym[ok]) / ym[ok])) if ok.any() else float("nan")
    return {"c_h": c_h, "c_h_theory": C_H_THEORY, "c_h_max_rel_error": err_h,
            "c_m": c_m, "c_m_theory": C_M_THEORY, "c_m_max_rel_error": err_m}


def reference_rate():
    """Particle-steps/s on one rank: the committed strong-scaling or benchmark figure."""
    for path, key in ((ROOT / "scaling/results/scaling/strong.json", None),
                      (ROOT / "scaling/results/benchmark.json", "rate_1rank_per_core")):
        try:
            d = json.loads(path.read_text())
            if key:
                return float(d[key]), path.name
            r1 = [r for r in d["rows"] if r["ranks"] == 1][0]
            return float(r1["rate_per_rank"]), path.name
        except (OSError, KeyError, IndexError, ValueError):
            continue
    return 5e6, "assumed"


def project(fitted, a):
    gz, gr = (int(x) for x in a.global_cells.split("x"))
    rate, rate_src = reference_rate()
    rows = []
    for ranks in a.project_ranks:
        for split_name in ("slab", "block"):
            dims = (ranks, 1) if split_name == "slab" else block_dims(ranks)
            ncz, ncr = gz / dims[0], gr / dims[1]
            # the interior rank: neighbours on both sides along every split axis
            fz, fr = (2 if dims[0] > 2 else dims[0] - 1), (2 if dims[1] > 2 else dims[1] - 1)
            e_h = fz * (ncr + 1 + 2 * G) + fr * (ncz + 1 + 2 * G)
            e_c = fz * ncr + fr * ncz
            halo = fitted["c_h"] * e_h
            mig = fitted["c_m"] * e_c * a.flux
            parts = ncz * ncr * a.ppc
            msgs = 8 * ((dims[0] > 1) + (dims[1] > 1))   # per split axis: 2 + 2 halo Sendrecvs, 2 counts + 2 payloads
            t_comm = msgs * a.latency + (halo + mig) / a.bandwidth
            t_comp = parts / rate
            ghost = (ncz + 1 + 2 * G) * (ncr + 1 + 2 * G) / ((ncz + 1) * (ncr + 1)) - 1
            rows.append({"ranks": ranks, "split": split_name, "dims": f"{dims[0]}x{dims[1]}",
                         "subdomain_cells": f"{ncz:g}x{ncr:g}", "particles_per_rank": int(parts),
                         "halo_bytes_per_step": halo, "migration_bytes_per_step": mig,
                         "total_bytes_per_step": halo + mig, "bytes_per_particle_step": (halo + mig) / parts,
                         "ghost_node_overhead": ghost, "messages_per_step": msgs,
                         "comm_time_s": t_comm, "compute_time_s": t_comp, "comm_over_compute": t_comm / t_comp,
                         "valid": ncz >= MIN_CELLS and ncr >= MIN_CELLS})
    return rows, {"global_cells": f"{gz}x{gr}", "particles": gz * gr * a.ppc, "ppc": a.ppc, "flux": a.flux,
                  "latency_s": a.latency, "bandwidth_Bps": a.bandwidth, "rate": rate, "rate_source": rate_src}


def write(rows, fitted, proj, pmeta, a):
    out = Path(a.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for name, data in (("comm_measured.csv", rows), ("comm_projection.csv", proj)):
        with open(out / name, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(data[0]))
            w.writeheader()
            for r in data:
                w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    L = ["# Communication model: halo and migration bytes per rank per step", "",
         "## Measured (this machine; byte counts are exact, timings are not used)", "",
         f"Uniform drift (U, V) = ({U}, {V}), rho = p = 1, {a.steps} steps, even cuts, load balancing off. "
         f"Runs with more than {cores()} ranks are oversubscribed here ({cores()} cores), which does not change a byte count.", "",
         "| grid | split | ranks | edge nodes/rank (mean, max) | halo B/rank/step (mean, max) | model (mean, max) "
         "| crossings/step (measured, kinematic) | migration B/step, all ranks | model |",
         "|---|---|---:|---|---|---|---|---:|---:|"]
    for r in rows:
        L.append(f"| {r['grid']} | {r['split']} {r['dims']} | {r['ranks']} | {r['edge_nodes_mean']:.1f}, "
                 f"{r['edge_nodes_max']:.0f} | {r['halo_B_mean']:.0f}, {r['halo_B_max']:.0f} | "
                 f"{fitted['c_h'] * r['edge_nodes_mean']:.0f}, {fitted['c_h'] * r['edge_nodes_max']:.0f} | "
                 f"{r['crossings_per_step']:.1f}, {r['kinematic_crossings_per_step']:.1f} | "
                 f"{r['migration_B_mean'] * r['ranks']:.0f} | {fitted['c_m'] * r['crossings_per_step']:.0f} |")
    L += ["", "Fit (least squares through the origin):", "",
          f"- halo: c_h = {fitted['c_h']:.1f} B per edge node per step (theory (G + 1/2) x {HALO_FIELDS} fields x 8 B + {NB} x 8 B / 2 = "
          f"{C_H_THEORY:.0f}; G = {G}); largest relative deviation {100 * fitted['c_h_max_rel_error']:.1f} %",
          f"- migration: c_m = {fitted['c_m']:.1f} B per migrated particle (theory {NB} x 8 B = {C_M_THEORY}); "
          f"largest relative deviation {100 * fitted['c_m_max_rel_error']:.1f} %",
          "- particle flux phi (crossings per edge cell per step) measured "
          + ", ".join(f"{r['flux_measured']:.3f}" for r in rows)
          + "; the kinematic value (u_n dt / h, one particle per cell) is "
          + ", ".join(f"{r['flux_kinematic']:.3f}" for r in rows) + ".",
          "", "## PROJECTION (not measured)", "",
          f"Global problem: {pmeta['global_cells']} cells, {pmeta['ppc']} particle per cell "
          f"({pmeta['particles']:,} particles); the interior (busiest) rank; particle flux phi = {pmeta['flux']} "
          "particles per edge cell per step out of every face (a stated assumption: a bulk flow across every cut; "
          "a blast only crosses the cuts it reaches). Network assumed: latency "
          f"{1e6 * pmeta['latency_s']:.1f} us per message, {pmeta['bandwidth_Bps'] / 1e9:.1f} GB/s per rank. "
          f"Compute at {pmeta['rate']:.3g} particle-steps/s per rank ({pmeta['rate_source']}, measured on this machine).",
          "", "| ranks | split | subdomain cells | particles/rank | halo B/step | migration B/step | B/particle/step "
          "| ghost-node overhead | comm time (s) | compute time (s) | comm/compute |",
          "|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for p in proj:
        L.append(f"| {p['ranks']} | {p['split']} {p['dims']} | {p['subdomain_cells']} | {p['particles_per_rank']:,} | "
                 f"{p['halo_bytes_per_step']:.3g} | {p['migration_bytes_per_step']:.3g} | "
                 f"{p['bytes_per_particle_step']:.2f} | {100 * p['ghost_node_overhead']:.0f} % | "
                 f"{p['comm_time_s']:.2e} | {p['compute_time_s']:.2e} | {p['comm_over_compute']:.3f} |"
                 + ("" if p["valid"] else f" (below the engine's minimum of {MIN_CELLS} cells per rank)"))
    L += ["", "Halo bytes per rank stay constant for a slab as ranks grow (the face is the whole grid width) while "
          "the work per rank shrinks; a block's faces shrink as 1/sqrt(ranks).", "", f"_{NOISE_NOTE}_"]
    (out / "comm_model.md").write_text("\n".join(L) + "\n")
    (out / "comm_model.json").write_text(json.dumps({"fit": fitted, "measured": rows, "projection": proj,
                                                     "projection_setup": pmeta}, indent=1))
    _plot(rows, fitted, proj, out)
    return "\n".join(L)


def _plot(rows, fitted, proj, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.3))
    x = np.array([r["edge_nodes_max"] for r in rows] + [r["edge_nodes_mean"] for r in rows])
    y = np.array([r["halo_B_max"] for r in rows] + [r["halo_B_mean"] for r in rows])
    for split_name, m in (("slab", "o"), ("block", "s")):
        k = [i for i, r in enumerate(rows + rows) if r["split"] == split_name]
        ax[0].plot(x[k], y[k], m, label=f"measured, {split_name} (mean and max rank)")
    xs = np.linspace(0, x.max() * 1.05, 10)
    ax[0].plot(xs, fitted["c_h"] * xs, "k--", lw=1, label=f"fit: {fitted['c_h']:.0f} B per edge node")
    ax[0].set_xlabel("subdomain edge length with neighbours (nodes)")
    ax[0].set_ylabel("halo bytes sent per rank per step")
    ax[0].legend(fontsize=8)
    ax[0].grid(alpha=0.3)
    for split_name, m in (("slab", "o-"), ("block", "s-")):
        pr = [p for p in proj if p["split"] == split_name]
        ax[1].loglog([p["ranks"] for p in pr], [p["total_bytes_per_step"] for p in pr], m, label=f"{split_name}: bytes")
        ax[1].loglog([p["ranks"] for p in pr], [p["particles_per_rank"] * C_M_THEORY for p in pr], ":", color="0.5")
    ax[1].set_xlabel("ranks")
    ax[1].set_ylabel("bytes per rank per step (interior rank)")
    ax[1].set_title(f"PROJECTION (dotted: {C_M_THEORY} B x particles per rank, for scale)", fontsize=9)
    ax[1].legend(fontsize=8)
    ax[1].grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(out / "comm_model.png", dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", nargs="+", default=["64x64", "128x128", "128x256"], help="grids nz x nr to measure")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--launcher", default="mpirun")
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--global-cells", default="8192x8192", help="projected problem, cells nz x nr")
    ap.add_argument("--ppc", type=int, default=1, help="particles per cell of the projected problem")
    ap.add_argument("--flux", type=float, default=0.1, help="projected particles per edge cell per step per face")
    ap.add_argument("--project-ranks", type=int, nargs="+", default=[64, 256, 1024])
    ap.add_argument("--latency", type=float, default=2e-6, help="assumed seconds per message")
    ap.add_argument("--bandwidth", type=float, default=10e9, help="assumed bytes/s per rank")
    ap.add_argument("--out-dir", default=str(ROOT / "scaling" / "results" / "scaling"))
    a = ap.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="ipmpi-comm-"))
    try:
        rows = measure(a, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    fitted = fit(rows)
    proj, pmeta = project(fitted, a)
    print(write(rows, fitted, proj, pmeta, a))


if __name__ == "__main__":
    main()
