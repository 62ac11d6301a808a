#!/usr/bin/env python3
"""Verification driver (issue 3, items 1, 2 and 5): every case at 4+ resolutions, errors, speed, stability.

    python scaling/verify.py [--cases sod lax ...] [--quick] [--ranks 1] [--stability-ranks 1 2] [--set K=V]
                             [--launcher mpirun] [--jobs 1] [--outdir scaling/results/verification]
    python scaling/verify.py --make-reference [--reference-cells 6400]   # Woodward-Colella reference

For each case it writes ``<outdir>/<case>.csv`` (one row per resolution and rank count), ``<case>.png``
(work-precision: error against wall time, log-log) and ``<outdir>/summary.md`` (one table per case, the
stability table and the targets of issue 3, measured against what was asked).

Cases (decks: the embedded scenes, or ``scaling/cases/*.toml``; each deck's comment names its reference):

=================  ===========================================================================
sod                Sod tube, exact Riemann solution, t = 0.2
lax                Lax tube, exact Riemann solution, t = 0.14 (measured on [0, 1])
einfeldt123        Einfeldt 1-2-3, exact Riemann solution (near-vacuum centre), t = 0.15
leblanc            Leblanc tube (1000:1 density, 1e9 pressure), exact Riemann solution, t = 6
woodward_colella   interacting blast waves, t = 0.038; reference: a fine run of our own
sedov_cylindrical  exact self-similar Sedov solution (planar quadrant), t = 1
sedov_spherical    exact Sedov solution (axisymmetric), t = 1
noh_planar/_cylindrical/_spherical  exact Noh solution, t = 0.6
vacuum_expansion   exact rarefaction into vacuum, t = 0.1
moving_jump        a 1000:1 density jump carried at u = 1 in uniform p = 1, t = 0.25
=================  ===========================================================================

Resolution: quasi-1D cases run in a strip 8 cells across with wall sides; ``cells`` is the number of
cells per unit length along z (1/h).  The 2-D cases (Sedov, Noh cylindrical/spherical) have ``cells``
cells along each side of the quadrant; the Sedov blast keeps its size in cells (2 x 2).

Measures (the same definition for the numerical and the exact profile):

* ``L1_rho, L1_u, L1_p``: volume-weighted L1 norm over the particles, sum_k V_k |q_k - q_exact(x_k)| /
  sum_k V_k (V_k = m_k / rho_k, times r_k in axisymmetric geometry), over the measuring window of the
  case (the whole tube unless said); as :func:`ipmpi.diagnostics.compare.l1_errors`, but windowed.
  For Woodward-Colella q_exact is the fine reference run, interpolated linearly in z.
* shock and contact positions (``x_shock``, ``x_contact`` and their errors ``dx_*`` in units of h):
  the density of the particles is averaged (volume-weighted) in bins of width h along z; the exact
  density is sampled on a 20x finer grid and averaged in the same bins.  For a jump between the
  densities a (left) and b (right) of the exact solution, the position is where the binned profile
  crosses (a + b) / 2, interpolated linearly between bin centres; of all crossings between the
  neighbouring waves of the exact solution (fan edges, contact, shock, window ends), the one nearest
  the exact wave is taken (NaN if there is none).  The same routine
  is applied to the binned exact profile, so a perfect solution scores 0 whatever the binning.
  Woodward-Colella: the jumps (left-facing shock at 0.62, contact at 0.82, right-running shock at 0.87)
  are read off the reference run (:func:`wc_waves`), searched within +-0.025 of it (NaN: none there);
  ``x_shock_rightmost`` is the rightmost falling crossing of the shock's level in [0.84, 0.98], where
  the coarse runs have their right-running shock.
* Sedov: shock radius at half height of the density jump, binned by h
  (:func:`ipmpi.diagnostics.compare.sedov_measures`), peak binned density, L1(rho) over all particles.
* Noh: post-shock density = volume-weighted mean density between 0.25 and 0.75 of the exact shock
  radius (:func:`~ipmpi.diagnostics.compare.noh_measures`), shock radius at half height; width of
  the wall-heating region = the largest radius below 0.8 R_shock at which the binned specific internal
  energy exceeds the exact post-shock value u0^2 / 2 by more than 10% (0 if nowhere); L1 over
  0.25 R_shock < R < 1.5 R_shock (away from the centre and from the gas leaving the outer walls).
* vacuum expansion: front = the point beyond which 0.1% of the mass lies, against the same quantile of
  the exact profile (error in units of the fan length), the outermost particle against the exact
  front, L1 of the fan.
* moving jump: largest relative pressure deviation max |p / p0 - 1| over the particles and over the
  occupied grid nodes within 0.1 of the jump (``p_dev_particles``, ``p_dev_grid``), and over the
  particles of the whole window that no boundary wave can have reached in the exact solution
  (``p_dev_window``, see its deck): there the numerical precursor of the wall rarefaction shows.
* ``min_rho, min_e``: smallest particle density and specific internal energy over the whole run
  (the ledger's per-step minima); ``nan``: a NaN or inf anywhere in the final snapshot or the ledger.
* ``energy_drift``: relative change of the total energy (plus what left through outflow boundaries).
* ``order_*``: log(e_coarse / e_fine) / log(cells_fine / cells_coarse) between successive resolutions.
* ``wall_s``: the whole process (start-up of Python, numba cache and MPI included, about 1 s);
  ``loop_s``: the time loop without snapshot writing (what the peers' timings measure).

Stability (issue 3 item 5): every case at every resolution also runs on each rank count of
``--stability-ranks``; exit status, min rho, min e and NaN are tabulated; a breakdown (exit 3) is
recorded with its message and reported, never hidden.
"""
import argparse
import atexit
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from verification import RESULTS, WC_REFERENCE  # noqa: E402
from verification.cases import CASES, contract_defaults  # noqa: E402
from verification.pictures import peer_lines, plot_case  # noqa: E402
from verification.report import speed_targets, write_summary  # noqa: E402
from verification.runs import make_reference, run_case  # noqa: E402
from verification.tables import load_rows, show, stability_ok, write_csv  # noqa: E402


def verify(cases, quick=False, ranks=1, stability_ranks=(1, 2), launcher="mpirun", jobs=1, outdir=RESULTS,
           peers=True, log=print, sizes=None):
    """Run the cases; write CSVs and pictures into `outdir`; returns ({case: rows}, all rows, Sod's peer lines)."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    results, all_rows = {}, []
    with tempfile.TemporaryDirectory(prefix="ipmpi_verify_") as tmp:
        for name in cases:
            case = CASES[name]
            if name == "woodward_colella" and not WC_REFERENCE.exists():
                log(f"{name}: skipped, no reference ({WC_REFERENCE}); run --make-reference first")
                continue
            t0 = time.time()
            n = (sizes or {}).get(name) or (case.quick if quick else case.default)
            # quick mode (the test suite) runs the other rank counts at the two smallest sizes only: the runs
            # are bitwise the same on any rank count (tests/mpi/test_ranks.py), so larger ones add only time
            rows, every = run_case(case, n, ranks, stability_ranks, tmp, launcher, jobs,
                                   other_sizes=n[:2] if quick else None)
            results[name], all_rows = rows, all_rows + every
            write_csv(outdir / f"{name}.csv", every)
            pl = peer_lines(case) if peers else []
            if name == "sod":
                results["_sod_peers"] = pl
            plot_case(case, rows, outdir / f"{name}.png", pl)
            flags = [f"{r['cells']}/{r['ranks']}: exit {r.get('exit')}" for r in every if not stability_ok(r)]
            log(f"{name}: {len(every)} runs in {time.time() - t0:.0f} s; " + (
                "; ".join(f"{r['cells']}: L1(rho) {show(r.get('L1_rho'))}" for r in rows)) +
                (f"  NOT CLEAN: {', '.join(flags)}" if flags else ""))
    peers_sod = results.pop("_sod_peers", [])
    return results, all_rows, peers_sod


def resummarize(cases, outdir, ranks, stability_ranks, quick=False, peers=True):
    """Pictures and summary.md again from the CSVs already in `outdir` (no ipmpi runs; peers rerun)."""
    results, all_rows, pl = {}, [], []
    for name in cases:
        if not (Path(outdir) / f"{name}.csv").exists():
            continue
        every = load_rows(outdir, name)
        rows = [r for r in every if r["ranks"] == ranks]
        results[name], all_rows = rows, all_rows + every
        lines = peer_lines(CASES[name]) if peers else []
        if name == "sod":
            pl = lines
        plot_case(CASES[name], rows, Path(outdir) / f"{name}.png", lines)
    sp = speed_targets(results.get("sod", []), pl) if pl else []
    write_summary(outdir, results, all_rows, quick, ranks, stability_ranks, sp, None)
    return results, all_rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES), metavar="CASE",
                    help="cases to run (default: all): " + ", ".join(CASES))
    ap.add_argument("--quick", action="store_true", help="small sizes (what the test suite runs)")
    ap.add_argument("--ranks", type=int, default=1, help="rank count of the tables and pictures")
    ap.add_argument("--stability-ranks", type=int, nargs="*", default=[1, 2],
                    help="rank counts every run is repeated on for the stability table (default 1 2)")
    ap.add_argument("--launcher", default="mpirun", help="mpirun | srun | any command taking -n N")
    ap.add_argument("--jobs", type=int, default=1, help="runs at once (timings are only honest with 1)")
    ap.add_argument("--outdir", default=str(RESULTS))
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="a deck override every run gets, e.g. --set numerics.sensor=true (repeatable)")
    ap.add_argument("--contract-defaults", action="store_true",
                    help="run each deck without its [numerics] table and its regions' ppc: CONTRACT.md's defaults, "
                         "what a user who does not tune gets (scaling/defaults_table.py)")
    ap.add_argument("--no-peers", action="store_true", help="leave the Godunov and pyro2 lines out")
    ap.add_argument("--make-reference", action="store_true", help="(re)make the Woodward-Colella reference run")
    ap.add_argument("--reference-cells", type=int, default=6400)
    ap.add_argument("--resummarize", action="store_true",
                    help="redraw the pictures and summary.md from the CSVs in --outdir, without running ipmpi")
    a = ap.parse_args(argv)
    stripped = tempfile.mkdtemp(prefix="ipmpi_defaults_") if a.contract_defaults else None
    if stripped:
        atexit.register(shutil.rmtree, stripped, True)
    for case in CASES.values():
        case.extra = list(a.set)
        if stripped:
            case.deck = contract_defaults(case.deck, stripped)
    if a.resummarize:
        resummarize(a.cases, a.outdir, a.ranks, a.stability_ranks, a.quick, peers=not a.no_peers)
        return 0
    if a.make_reference:
        make_reference(a.reference_cells, a.ranks, a.launcher)
        return 0
    t0 = time.time()
    results, all_rows, peers_sod = verify(a.cases, a.quick, a.ranks, a.stability_ranks, a.launcher, a.jobs,
                                          a.outdir, peers=not a.no_peers)
    sp = speed_targets(results.get("sod", []), peers_sod) if peers_sod else []
    write_summary(a.outdir, results, all_rows, a.quick, a.ranks, a.stability_ranks, sp, time.time() - t0)
    print(f"wrote {a.outdir}/summary.md ({time.time() - t0:.0f} s)")
    return 0 if all(stability_ok(r) for r in all_rows) else 1


if __name__ == "__main__":
    sys.exit(main())
