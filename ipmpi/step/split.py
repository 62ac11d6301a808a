"""Splitting of particles that a rarefaction has stretched (METHOD.md section 7, for gas).

A gas particle whose area A = M / (rho d) has grown past ``split_area`` cells
is replaced by four children on the corners of a square of side sqrt(A)/2
around it: same velocity, density, energy and viscosity, the mass shared in
proportion to the children's r (axisymmetric) or equally (planar).  Mass,
momentum and energy are conserved exactly; the cells of a rarefied gas stay
filled, which the seed's transfer needs ("each cell contains at least one
particle").  Ids encode the generation in bits 56..59, so children's ids are
unique and the same on any number of ranks.
"""
import math

import numpy as np
from numba import njit

from ..particles import F_M, F_R, F_RHO, F_U, F_V, F_Z, NF
from .footprint import mirror, reflecting

GEN_SHIFT = 56
GEN_MASK = np.int64(0xF) << GEN_SHIFT
BASE_MASK = (np.int64(1) << GEN_SHIFT) - 1


@njit(cache=True, inline="always")
def _area_to_split(f, ids, k, alpha, limit, max_gen):
    """The particle's area if it is to be split, else 0."""
    rho = f[F_RHO, k]
    d = f[F_R, k] if alpha != 0.0 else 1.0
    if d <= 0.0 or rho <= 0.0:
        return 0.0
    A = f[F_M, k] / (rho * d)
    if A <= limit or ((ids[k] >> GEN_SHIFT) & 0xF) >= max_gen:
        return 0.0
    return A


@njit(cache=True)
def count_splits(f, ids, n, geo, split_area, max_gen):
    limit = split_area * geo[2] * geo[2]
    c = 0
    for k in range(n):
        if _area_to_split(f, ids, k, geo[5], limit, max_gen) > 0.0:
            c += 1
    return c


@njit(cache=True)
def split_particles(f, ids, mat, n, geo, split_area, max_gen, bc):
    """Split stretched particles in place (f must have room for 3 more per split); returns the new count.
    A child placed beyond a wall or the axis is mirrored back with its normal velocity reversed,
    as the mirror image of the parent's child would be (bc: the four boundary kinds)."""
    z0, r0, h, zhi, rhi, alpha = geo[0], geo[1], geo[2], geo[3], geo[4], geo[5]
    limit = split_area * h * h
    rz_lo, rz_hi, rr_lo, rr_hi = reflecting(bc)
    m = n
    for k in range(n):
        A = _area_to_split(f, ids, k, alpha, limit, max_gen)
        if A == 0.0:
            continue
        M = f[F_M, k]
        r = f[F_R, k]
        gen = (ids[k] >> GEN_SHIFT) & 0xF
        q = 0.25 * math.sqrt(A)
        z = f[F_Z, k]
        z0m, sz0 = mirror(z - q, z0, zhi, rz_lo, rz_hi)
        z1m, sz1 = mirror(z + q, z0, zhi, rz_lo, rz_hi)
        r0m, sr0 = mirror(r - q, r0, rhi, rr_lo, rr_hi)
        r1m, sr1 = mirror(r + q, r0, rhi, rr_lo, rr_hi)
        zs, sz = (z0m, z1m), (sz0, sz1)
        rs, sr = (r0m, r1m), (sr0, sr1)
        U, V = f[F_U, k], f[F_V, k]
        wsum = 2.0 * (rs[0] + rs[1]) if alpha != 0.0 else 4.0
        base = (ids[k] & BASE_MASK) * 4 + 1
        new_gen = np.int64(gen + 1) << GEN_SHIFT
        c = 0
        for a in range(2):
            for b in range(2):
                slot = k if c == 0 else m + c - 1
                if slot != k:
                    for s in range(NF):
                        f[s, slot] = f[s, k]
                    mat[slot] = mat[k]
                f[F_Z, slot] = zs[a]
                f[F_R, slot] = rs[b]
                f[F_U, slot] = sz[a] * U
                f[F_V, slot] = sr[b] * V
                f[F_M, slot] = M * ((rs[b] if alpha != 0.0 else 1.0) / wsum)
                ids[slot] = new_gen | (base + c)
                c += 1
        m += 3
    return m
