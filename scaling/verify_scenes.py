#!/usr/bin/env python3
"""Run every embedded scene at its default resolution and tabulate the errors against the exact solutions.

    python scaling/verify_scenes.py [--ranks 1]

Writes scaling/results/verification.md (the README quotes it).  Measures
(ipmpi/diagnostics/compare.py): Sod L1 norms; Sedov shock radius at half height
of the density jump, binned by h, against the exact radius; Noh mean density
between 0.25 and 0.75 of the shock radius; vacuum front where the last 0.1% of
the mass lies, against the same quantile of the exact profile.
"""
import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from ipmpi.diagnostics.compare import (conservation, l1_errors, noh_measures, read_snapshot,  # noqa: E402
                                       sedov_measures, vacuum_measures)

from ipmpi.launch import command, mpi_env  # noqa: E402

ENV = mpi_env()
SCENES = ["sod", "sedov_cylindrical", "sedov_spherical", "noh_planar", "noh_cylindrical", "noh_spherical",
          "vacuum_expansion"]


def measure(scene, path):
    if scene == "sod":
        e = l1_errors(path)
        return f"L1(rho) {e['rho']:.2e}, L1(u) {e['u']:.2e}, L1(p) {e['p']:.2e}"
    if scene.startswith("sedov"):
        m = sedov_measures(path)
        return (f"shock radius {m['R']:.4f} vs {m['R_exact']:.4f} ({100 * m['R_error']:+.1f}%), "
                f"peak rho {m['peak_rho']:.2f} vs {m['peak_rho_exact']:.0f}")
    if scene.startswith("noh"):
        m = noh_measures(path)
        return (f"post-shock rho {m['rho_post']:.2f} vs {m['rho_post_exact']:.0f} ({100 * m['rho_error']:+.1f}%), "
                f"shock radius {m['R']:.3f} vs {m['R_exact']:.3f}")
    m = vacuum_measures(path)
    return (f"front (0.1% mass) {m['front_quantile']:.3f} vs {m['front_quantile_exact']:.3f} "
            f"({100 * m['front_error']:+.1f}% of the fan), L1(rho) {m['L1']['rho']:.2e}")


def _pct(x, sign):
    """A drift in percent, or in plain numbers where it is round-off."""
    return f"{x:{sign}.1e}" if abs(x) < 1e-6 else f"{100 * x:{sign}.1f}%"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ranks", type=int, default=1)
    a = ap.parse_args()
    lines = [f"Every embedded scene at its default resolution, {a.ranks} rank(s); `python scaling/verify_scenes.py`", "",
             "| scene | particles (start / end) | steps | wall s | against the exact solution | energy drift (end / largest) |",
             "|---|---:|---:|---:|---|---:|"]
    with tempfile.TemporaryDirectory() as tmp:
        for scene in SCENES:
            out = f"{tmp}/{scene}.h5"
            cmd = command([scene, "--out", out, "--quiet"], a.ranks)
            t0 = time.time()
            proc = subprocess.run(cmd, env=ENV, capture_output=True, text=True)
            wall = time.time() - t0
            status = "" if proc.returncode == 0 else f" (exit {proc.returncode})"
            n0, n1 = read_snapshot(out, 0)[2]["id"].size, read_snapshot(out, -1)[2]["id"].size
            c = conservation(out)
            lines.append(f"| {scene}{status} | {n0} / {n1} | {c['steps']} | {wall:.1f} | {measure(scene, out)} | "
                         f"{_pct(c['energy_drift'], '+')} / {_pct(c['energy_drift_max'], '')} |")
            print(lines[-1], flush=True)
    res = ROOT / "scaling" / "results"
    res.mkdir(parents=True, exist_ok=True)
    (res / "verification.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
