"""A particle's footprint on the grid: virtual sub-points (METHOD.md section 7, for gas).

A particle of area A = M / (rho d) (d = 1 planar, d = r axisymmetric) that
has grown beyond a cell would leave empty cells, vacuum nodes and pt = 0 inside
a gas that is only rarefied (Sedov's core, a rarefaction into vacuum), and its
pressure would never be felt.  As the seed's virtual particles, it is sampled
at nv x nv sub-points spread over a square of side a = sqrt(A) (at most
A_MAX h): its mass, momentum, pressure and material go to the grid from every
sub-point, and it takes back the average of what the grid gives at them
(force = mean pressure gradient over its area, divV = mean divergence).  A
particle no larger than about a cell has nv = 1, the plain bilinear transfer.
"""
import math

from numba import njit

from ..deck import BC_OUTFLOW
from . import GEO_H, GEO_R0, GEO_RHI, GEO_Z0, GEO_ZHI, INT_NR, INT_NZ, INT_OR, INT_OZ, SIDE_RHI, SIDE_RLO, SIDE_ZHI, SIDE_ZLO

A_MAX = 3.0        # footprint side cap in cells: keeps every sub-point within the ghost layer
NV_MAX = 3


@njit(cache=True, inline="always")
def footprint(M, rho, r, alpha, h):
    """(nv, side) of a particle's sub-point square."""
    d = r if alpha != 0.0 else 1.0
    if d <= 0.0 or rho <= 0.0:
        return 1, 0.0
    A = M / (rho * d)
    if A <= 1.5625 * h * h:          # side <= 1.25 h: one point, the common case (no sqrt)
        return 1, 0.0
    a = math.sqrt(A)
    if a > A_MAX * h:
        a = A_MAX * h
    nv = int(math.ceil(a / h - 0.25))
    if nv < 1:
        nv = 1
    elif nv > NV_MAX:
        nv = NV_MAX
    return nv, a


@njit(cache=True, inline="always")
def acting_density(M, rho, r, alpha, side):
    """The density with which a particle acts on the grid: its own, or for a particle whose
    footprint is capped, its mass over the footprint (it pushes and is pushed only there)."""
    d = r if alpha != 0.0 else 1.0
    if side <= 0.0 or d <= 0.0:
        return rho
    cap = M / (side * side * d)
    return cap if cap > rho else rho


@njit(cache=True, inline="always")
def reflecting(bc):
    """Which of the four grid boundaries [z_lo, z_hi, r_lo, r_hi] reflect (wall, axis), not outflow."""
    return bc[SIDE_ZLO] != BC_OUTFLOW, bc[SIDE_ZHI] != BC_OUTFLOW, bc[SIDE_RLO] != BC_OUTFLOW, bc[SIDE_RHI] != BC_OUTFLOW


@njit(cache=True, inline="always")
def mirror(x, lo, hi, refl_lo, refl_hi):
    """x mirrored back into [lo, hi], and the sign that the normal components of what sits there take
    (velocity, momentum, pressure gradient): -1 if it was mirrored at a reflecting boundary, where
    the mirror image has them reversed; +1 inside and at an outflow boundary."""
    if x < lo:
        return 2.0 * lo - x, (-1.0 if refl_lo else 1.0)
    if x > hi:
        return 2.0 * hi - x, (-1.0 if refl_hi else 1.0)
    return x, 1.0


@njit(cache=True, inline="always")
def sub_point(x, k, nv, a, lo, hi, refl_lo, refl_hi):
    """(coordinate, sign) of sub-point k of nv along one axis, mirrored back into [lo, hi] (see mirror)."""
    if nv == 1:
        return x, 1.0
    return mirror(x + ((k + 0.5) / nv - 0.5) * a, lo, hi, refl_lo, refl_hi)


@njit(cache=True, inline="always")
def locate(x, x0, inv_h, n):
    """Global cell index of x (clamped to the grid's n cells) and the fraction in it.

    The same arithmetic on every rank, from the global origin, so that a
    particle's cell and weights do not depend on the decomposition.
    """
    s = (x - x0) * inv_h
    i = int(math.floor(s))
    if i < 0:
        i = 0
    elif i >= n:
        i = n - 1
    w = s - i
    if w < 0.0:
        w = 0.0
    elif w > 1.0:
        w = 1.0
    return i, w


@njit(cache=True, inline="always")
def sub_cell(z, r, sp, nv, side, geo, ints, refl):
    """Sub-point sp (0 .. nv^2 - 1) of a particle: (li, lj) the local index of its cell's lower-left node,
    (fz, fr) its fractions in the cell, (sgz, sgr) the mirror signs of the normal components (see mirror)
    and its r.  Every transfer kernel walks a particle's sub-points with this (scalars only: a scratch
    array of them made particle_to_grid twice as slow)."""
    z0, r0, inv_h = geo[GEO_Z0], geo[GEO_R0], 1.0 / geo[GEO_H]
    sz = sp // nv
    sr = sp - sz * nv
    zs, sgz = sub_point(z, sz, nv, side, z0, geo[GEO_ZHI], refl[SIDE_ZLO], refl[SIDE_ZHI])
    i, fz = locate(zs, z0, inv_h, ints[INT_NZ])
    rs, sgr = sub_point(r, sr, nv, side, r0, geo[GEO_RHI], refl[SIDE_RLO], refl[SIDE_RHI])
    j, fr = locate(rs, r0, inv_h, ints[INT_NR])
    return i - ints[INT_OZ], j - ints[INT_OR], fz, fr, sgz, sgr, rs
