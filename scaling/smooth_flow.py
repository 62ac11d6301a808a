"""Smooth-flow convergence: the standing acoustic wave (1-D strip and 2-D square, ipmpi.diagnostics.acoustic)
with several numerics settings; error / amplitude and the observed order per refinement, and the wall time.

    mpirun -n 2 python scaling/smooth_flow.py [--quick]  ->  scaling/results/smooth_flow.md
"""
import sys
import tempfile
from pathlib import Path

import numpy as np
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from ipmpi.diagnostics.acoustic import standing_wave  # noqa: E402

SETTINGS = [
    ("defaults", {}),
    ("sensor", {"sensor": True}),
    ("sensor, viscosity only", {"sensor": "viscosity"}),
    ("no viscosity (B = B2 = 0)", {"viscosity": 0.0, "viscosity2": 0.0}),
    ("no smoothing", {"smooth_every": 0}),
    ("neither", {"viscosity": 0.0, "viscosity2": 0.0, "smooth_every": 0}),
    ("compatible force", {"force": "compatible"}),
    ("compatible force, sensor", {"force": "compatible", "sensor": True}),
    ("compatible force, neither", {"force": "compatible", "viscosity": 0.0, "viscosity2": 0.0, "smooth_every": 0}),
]


def main():
    quick = "--quick" in sys.argv
    comm = MPI.COMM_WORLD
    cells_1d = (100, 200) if quick else (100, 200, 400)
    cells_2d = (32, 64) if quick else (32, 64, 128)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = comm.bcast(tmp if comm.rank == 0 else None)
        for dims, amp, cells in ((1, 1e-3, cells_1d), (2, 1e-3, cells_2d), (1, 1e-4, cells_1d), (2, 1e-4, cells_2d)):
            for name, num in SETTINGS:
                if dims == 2 and name not in ("defaults", "sensor", "neither"):
                    continue
                if amp < 1e-3 and name not in ("defaults", "sensor", "neither", "compatible force, neither"):
                    continue
                got = [standing_wave(n, num, amplitude=amp, dims=dims, comm=comm, workdir=tmp) for n in cells]
                errs = [g[0] for g in got]
                orders = [np.log2(errs[i] / errs[i + 1]) for i in range(len(errs) - 1)]
                rows.append(((dims, amp), name, cells, errs, [g[1] for g in got], orders))
                if comm.rank == 0:
                    print(dims, name, errs, orders, flush=True)
    if comm.rank == 0:
        lines = ["# Smooth flow: a standing acoustic wave, half a period", "",
                 f"`mpirun -n {comm.size} python scaling/smooth_flow.py{' --quick' if quick else ''}` "
                 "(ipmpi/diagnostics/acoustic.py: p = 1 + A cos(pi z) between walls, gamma 1.4; the 2-D case "
                 "p = 1 + A cos(pi z) cos(pi r) on the unit square; A in each table's title).  Error: the particles' mean |p - p_exact| "
                 "over the amplitude; order: log2 of the error's ratio per halving of h.  At amplitude 1e-3 the wave's "
                 "own nonlinearity floors the error near 2e-6 (1-D, no viscosity and no smoothing); the amplitude "
                 "1e-4 tables show the scheme's order without it.", ""]
        for dims, amp in ((1, 1e-3), (2, 1e-3), (1, 1e-4), (2, 1e-4)):
            cells = cells_1d if dims == 1 else cells_2d
            lines += [f"## {dims}-D ({'a strip 4 cells wide' if dims == 1 else 'the unit square'}), "
                      f"amplitude {amp:g}", "",
                      "| settings | " + " | ".join(f"{n} cells" for n in cells) + " | orders | seconds |",
                      "|---|" + "---|" * len(cells) + "---|---|"]
            for d, name, _, errs, secs, orders in rows:
                if d == (dims, amp):
                    lines.append(f"| {name} | " + " | ".join(f"{e:.3g}" for e in errs) + " | "
                                 + ", ".join(f"{o:.2f}" for o in orders) + " | "
                                 + ", ".join(f"{s:.1f}" for s in secs) + " |")
            lines.append("")
        out = Path(__file__).parent / "results" / "smooth_flow.md"
        out.write_text("\n".join(lines))
        print(out.read_text())


if __name__ == "__main__":
    main()
