"""Dynamic load balance: move the slab or block cuts where the particles are (issue 4).

Particles crowd into part of the grid in impacts and implosions.  Every
`grid.balance_every` steps the ranks compare their particle counts; when the
largest exceeds the mean by more than `grid.balance_factor`, the global
particle counts per cell column (along z) and per cell row (along r) are
summed over all ranks, and the cuts along each axis are placed where the
cumulative count reaches equal shares (at least MIN_CELLS cells per rank, so a
neighbour can still fill a ghost layer).  Every rank computes the same cuts
from the same sums; the particles then go to their new owners in one
all-to-all exchange (migrate.redistribute).  The step itself never sees the
cuts, so results do not change beyond round-off.
"""
import numpy as np
from mpi4py import MPI

from .decomposition import MIN_CELLS, particle_cells


def imbalance(dom, n_local):
    """Collective: (max / mean particles per rank, all counts)."""
    counts = np.array(dom.world.allgather(int(n_local)), dtype=np.int64)
    mean = counts.mean()
    return (counts.max() / mean if mean > 0 else 1.0), counts


def weighted_cuts(weights, parts, min_cells=MIN_CELLS):
    """Cuts 0 = b0 < b1 < ... < b_parts = n so that each part holds about an equal share
    of sum(weights), every part at least min_cells wide (or as wide as n allows)."""
    n = weights.size
    if parts == 1:
        return np.array([0, n], dtype=np.int64)
    width = min(min_cells, n // parts)
    cum = np.concatenate([[0.0], np.cumsum(weights, dtype=np.float64)])
    total = cum[-1]
    cuts = [0]
    for k in range(1, parts):
        target = total * k / parts
        b = int(np.searchsorted(cum, target, side="left"))
        # the nearer of the two cell edges around the target
        if b > 0 and abs(cum[b - 1] - target) <= abs(cum[min(b, n)] - target):
            b -= 1
        b = max(b, cuts[-1] + width)
        b = min(b, n - (parts - k) * width)
        cuts.append(b)
    cuts.append(n)
    return np.array(cuts, dtype=np.int64)


def balanced_cuts(dom, P, setup):
    """Collective: new cuts (bz, br) from the global particle counts per column and row."""
    iz, ir = particle_cells(P, setup)
    hist = np.concatenate([np.bincount(iz, minlength=setup.nz), np.bincount(ir, minlength=setup.nr)]).astype(np.float64)
    total = np.empty_like(hist)
    dom.world.Allreduce(hist, total, op=MPI.SUM)
    cols, rows = total[:setup.nz], total[setup.nz:]
    return weighted_cuts(cols, dom.dims[0]), weighted_cuts(rows, dom.dims[1])


def predicted_counts(dom, P, setup, bz, br):
    """Collective: particle count every rank would own under cuts (bz, br)."""
    iz, ir = particle_cells(P, setup)
    local = np.bincount(dom.owner_of_cells(iz, ir, bz, br), minlength=dom.size).astype(np.int64)
    out = np.empty_like(local)
    dom.world.Allreduce(local, out, op=MPI.SUM)
    return out
