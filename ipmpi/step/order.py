"""The order in which particles are summed on the grid: the same on every rank count (METHOD.md 11).

A node's sums (stage I and every other deposit) are floating-point sums, and
their last bits depend on the order of the terms.  To make a run's results
bitwise the same on any decomposition, each node is summed over the same
particles in the same order everywhere:

- every rank holds, besides its own particles, copies of its neighbours'
  particles whose footprint touches a node it owns (domain/ghosts.py), so that
  it sums each of its nodes completely itself; no partial sums cross ranks;
- every deposit visits the particles, own and copies, in one global order,
  ``cell_order``: by the global cell of the centre (z-major), then by id.  A
  rank's frame is a rectangle of the grid, so the local z-major order of its
  cells is the global one restricted to them, and every node sees its terms
  in the order a single rank would give them.

``particle_span`` gives the global node range a particle's footprint touches
along one axis, by the same sub-points as the deposits (footprint.sub_cell).
"""
import math

from numba import njit

from ..fields import F_R, F_Z, I_ID
from . import GEO_H, GEO_R0, GEO_Z0, INT_OR, INT_OZ
from .footprint import footprint, n_sub, reflecting, sub_cell


@njit(cache=True)
def cell_order(f, iv, nt, geo, ints, ncz, ncr, order, count):
    """order[:nt]: the particles 0 .. nt - 1 by their centre's cell (local z-major index of the frame's ncz x ncr
    cells, clamped into it), then by id (an insertion sort within each cell: a cell holds a few).  A counting
    sort: count (ncz ncr + 1 ints) is scratch.  Returns nothing; order is written in place."""
    z0, r0, inv_h = geo[GEO_Z0], geo[GEO_R0], 1.0 / geo[GEO_H]
    oz, or_ = ints[INT_OZ], ints[INT_OR]
    nc = ncz * ncr
    for c in range(nc + 1):
        count[c] = 0
    for k in range(nt):
        c = _cell(f[F_Z, k], f[F_R, k], z0, r0, inv_h, oz, or_, ncz, ncr)
        count[c + 1] += 1
    for c in range(nc):
        count[c + 1] += count[c]
    for k in range(nt):
        c = _cell(f[F_Z, k], f[F_R, k], z0, r0, inv_h, oz, or_, ncz, ncr)
        order[count[c]] = k
        count[c] += 1
    # count[c] is now the end of cell c's bucket, and count[c - 1] (0 for c = 0) its start
    start = 0
    for c in range(nc):
        end = count[c]
        for a in range(start + 1, end):       # insertion sort by id within the bucket
            k = order[a]
            pid = iv[I_ID, k]
            b = a - 1
            while b >= start and iv[I_ID, order[b]] > pid:
                order[b + 1] = order[b]
                b -= 1
            order[b + 1] = k
        start = end


@njit(cache=True, inline="always")
def _cell(z, r, z0, r0, inv_h, oz, or_, ncz, ncr):
    """Local z-major cell index of the centre (z, r), clamped into the frame."""
    i = int(math.floor((z - z0) * inv_h)) - oz
    j = int(math.floor((r - r0) * inv_h)) - or_
    i = 0 if i < 0 else (ncz - 1 if i >= ncz else i)
    j = 0 if j < 0 else (ncr - 1 if j >= ncr else j)
    return i * ncr + j


@njit(cache=True)
def particle_span(f, k0, k1, geo, ints, bc, shp, axis, lo, hi):
    """lo[k], hi[k] for k in k0 .. k1 - 1: the smallest and largest global node index along axis (0: z, 1: r) that
    particle k's deposit touches (the two nodes of each sub-point's cell, whatever their weights: a zero
    weight still sets the node's material bit)."""
    refl = reflecting(bc)
    off = ints[INT_OZ] if axis == 0 else ints[INT_OR]
    for k in range(k0, k1):
        fp = footprint(f, k, geo, shp)
        a = 1 << 60
        b = -1
        for sp in range(n_sub(fp)):
            li, lj, _, _, _, _, _ = sub_cell(f[F_Z, k], f[F_R, k], sp, fp, geo, ints, refl, shp)
            i = (li if axis == 0 else lj) + off
            if i < a:
                a = i
            if i + 1 > b:
                b = i + 1
        lo[k] = a
        hi[k] = b
