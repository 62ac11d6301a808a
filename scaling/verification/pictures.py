"""The work-precision pictures of the verification: error against time (log-log), one per case.

The first panel has the case's primary error against the whole run's wall time and against the time
loop, with the peers' curves where they ran (peer_lines: the first-order Godunov and pyro2 on Sod);
the second, where the case has one, a second measure against the wall time.
"""
import os
import sys

import numpy as np

from . import ROOT


def peer_lines(case):
    """Optional peer curves for the work-precision picture: [(label, [(seconds, error)], style)]."""
    out = []
    if case.name != "sod" and not case.name.startswith("sedov_cyl"):
        return out
    try:
        sys.path.insert(0, str(ROOT / "scaling"))
        from peers import godunov  # noqa: F401
    except Exception:
        godunov = None
    if godunov is not None and case.name == "sod":
        try:
            pts = []
            for n in (100, 200, 400, 800, 1600, 3200):
                res = godunov.run_godunov(n, 0.2, (1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4, x0=0.5, cfl=0.9,
                                          flux="exact", bc="reflective", repeat=3)
                pts.append((res["wall_s"], godunov.l1_errors(res, 0.2, (1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4,
                                                             0.5)["L1_rho"], n))
            out.append(("1st-order Godunov (exact flux, CFL 0.9, 1D, time loop)", pts, "s--"))
        except Exception as exc:
            print(f"  (Godunov peer skipped: {exc})")
    if os.environ.get("IPMPI_VERIFY_PYRO", "1") == "1":
        try:
            from peers import pyro
            if case.name == "sod":
                pts = [(r["wall_s"], r["L1_rho"], n) for n in (64, 128, 256, 512)
                       for r in [pyro.run_pyro_sod(n)]]
                out.append(("pyro2 compressible (nx x 4, time loop)", pts, "^--"))
        except Exception as exc:
            print(f"  (pyro2 peer skipped: {exc.__class__.__name__}: {exc})")
    return out


def plot_case(case, rows, path, peers=()):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ok = [r for r in rows if r.get("exit") == 0 and r.get(case.primary) is not None and r.get("wall_s")]
    bad = [r for r in rows if r.get("exit") not in (0, None) and r.get(case.primary) is not None]
    ncols = 2 if case.secondary else 1
    fig, axes = plt.subplots(1, ncols, figsize=(5.2 * ncols, 4.2), squeeze=False)
    ax = axes[0][0]
    for key, style, label in ((("wall_s"), "o-", "ipmpi, whole run"), ("loop_s", "o:", "ipmpi, time loop")):
        pts = [(r[key], r[case.primary], r["cells"]) for r in ok if r.get(key)]
        if pts:
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], style, label=label,
                      color="C0" if key == "wall_s" else "C1")
            for s, e, n in pts:
                ax.annotate(str(n), (s, e), textcoords="offset points", xytext=(3, 3), fontsize=7)
    for r in bad:
        ax.loglog([r["wall_s"]], [r[case.primary]], "rx", ms=9)
        ax.annotate(f"exit {r['exit']}", (r["wall_s"], r[case.primary]), fontsize=7, color="r")
    for k, (label, pts, style) in enumerate(peers):
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], style, label=label, color=f"C{k + 2}")
    ax.set_xlabel("seconds")
    ax.set_ylabel(case.primary.replace("_", "(") + ")")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    if case.secondary:
        key, label = case.secondary
        ax2 = axes[0][1]
        pts = [(r["wall_s"], abs(r[key]), r["cells"]) for r in ok if r.get(key) is not None and np.isfinite(r[key])]
        pts = [p for p in pts if p[1] > 0]
        if pts:
            ax2.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", color="C0")
            for s, e, n in pts:
                ax2.annotate(str(n), (s, e), textcoords="offset points", xytext=(3, 3), fontsize=7)
        ax2.set_xlabel("wall seconds (whole run)")
        ax2.set_ylabel(label)
        ax2.grid(True, which="both", alpha=0.3)
    fig.suptitle(case.title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
