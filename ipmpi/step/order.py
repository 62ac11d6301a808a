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

``touching`` finds the particles whose footprint touches a neighbour's nodes
along one axis, by the same sub-points as the deposits (footprint.sub_cell).
"""
import math

import numpy as np
from numba import njit

from ..fields import F_R, F_Z, I_ID
from . import G, GEO_H, GEO_R0, GEO_Z0, INT_OR, INT_OZ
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
    key = np.empty(nt, dtype=np.int64)
    for k in range(nt):
        c = _cell(f[F_Z, k], f[F_R, k], z0, r0, inv_h, oz, or_, ncz, ncr)
        key[k] = c
        count[c + 1] += 1
    for c in range(nc):
        count[c + 1] += count[c]
    for k in range(nt):
        c = key[k]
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
def particle_span(f, k, geo, ints, refl, shp, axis):
    """The smallest and largest global node index along axis (0: z, 1: r) that particle k's deposit touches (the
    two nodes of each sub-point's cell, whatever their weights: a zero weight still sets the node's material
    bit)."""
    off = ints[INT_OZ] if axis == 0 else ints[INT_OR]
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
    return a, b


@njit(cache=True)
def touching(f, n, geo, ints, bc, shp, axis, c0, c1, to_minus, to_plus):
    """The particles 0 .. n - 1 whose deposit touches a node below c0 (to_minus[:nm]) or from c1 on
    (to_plus[:np]) along axis: the minus neighbour's and the plus neighbour's nodes (domain/ghosts.py).  Only a
    particle whose centre is within G cells of c0 or c1 can (a footprint reaches 3 nodes from its centre's cell,
    step/footprint.py), so only those are looked at.  Returns (nm, np)."""
    refl = reflecting(bc)
    x0 = geo[GEO_Z0] if axis == 0 else geo[GEO_R0]
    row = F_Z if axis == 0 else F_R
    inv_h = 1.0 / geo[GEO_H]
    nm = 0
    npl = 0
    for k in range(n):
        i = int(math.floor((f[row, k] - x0) * inv_h))
        if i < c0 + G or i >= c1 - G:
            a, b = particle_span(f, k, geo, ints, refl, shp, axis)
            if a < c0:
                to_minus[nm] = k
                nm += 1
            if b >= c1:
                to_plus[npl] = k
                npl += 1
    return nm, npl


@njit(cache=True)
def permute_columns(a, perm, n, scratch):
    """a[:, :n] = a[:, perm[:n]], row by row through scratch (n values; numpy's a[:, perm] on a 2-D array is
    several times slower)."""
    for s in range(a.shape[0]):
        for k in range(n):
            scratch[k] = a[s, perm[k]]
        for k in range(n):
            a[s, k] = scratch[k]
