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
from ..fields import F_M, F_R, F_RHO
from . import GEO_ALPHA, GEO_H, GEO_R0, SHP_ETA, SHP_LROW, GEO_RHI, GEO_Z0, GEO_ZHI, INT_NR, INT_NZ, INT_OR, INT_OZ, SIDE_RHI, SIDE_RLO, SIDE_ZHI, SIDE_ZLO

A_MAX = 3.0        # footprint side cap in cells: keeps every sub-point within the ghost layer
NV_MAX = 3


@njit(cache=True, inline="always")
def _square(M, rho, r, alpha, h):
    """(nv, side) of a shapeless particle's sub-point square (the module's text)."""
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
def shape_sides(M, rho, r, alpha, lz, lr):
    """The sides of a particle's rectangle (seed 4.3, METHOD.md 7): a = |L| along its side vector L = (Lz, Lr),
    b = M / (d a rho) across it (d = 1 planar, r axisymmetric: M is per radian)."""
    d = r if alpha != 0.0 else 1.0
    a = math.sqrt(lz * lz + lr * lr)
    if a <= 0.0 or d <= 0.0 or rho <= 0.0:
        return a, 0.0
    return a, M / (d * a * rho)


@njit(cache=True, inline="always")
def _shaped(M, rho, r, alpha, h, lz, lr, eta):
    """The virtual particles of a particle with a shape (seed section 4, METHOD.md 7): with a >= b its larger and
    smaller sides, four in a 2 x 2 layout over the rectangle when a / h > eta, two along the larger side when
    a / b > eta, else the particle itself.  Each stands at the centre of its share of the rectangle, with an
    equal share of the mass."""
    # the common case first, a particle near its painted square, with no sqrt or division: with la2 = |L|^2 and
    # Q = d rho (so that the area is A = M / Q = a b), a / h <= eta and b / h <= eta and a / b, b / a <= eta read
    la2 = lz * lz + lr * lr
    Q = (r if alpha != 0.0 else 1.0) * rho
    e2h2 = eta * eta * h * h
    if (la2 <= e2h2 and M * M <= e2h2 * la2 * Q * Q and la2 * Q <= eta * M and M <= eta * la2 * Q
            and la2 > 0.0 and Q > 0.0):
        return 1, 1, 0.0, 0.0, 0.0, 0.0
    la, b = shape_sides(M, rho, r, alpha, lz, lr)
    if la <= 0.0 or b <= 0.0:
        return 1, 1, 0.0, 0.0, 0.0, 0.0
    tz, tr = lz / la, lr / la
    if la >= b:                       # the larger side along L
        a, az, ar, bb, bz, br = la, tz, tr, b, -tr, tz
    else:                             # the larger side across it
        a, az, ar, bb, bz, br = b, -tr, tz, la, tz, tr
    if a / h > eta:
        na, nb = 2, 2
    elif a / bb > eta:
        na, nb = 2, 1
    else:
        return 1, 1, 0.0, 0.0, 0.0, 0.0
    a = min(a, A_MAX * h)             # the reach of the ghost layer (a particle no split can shorten)
    bb = min(bb, A_MAX * h)
    return na, nb, a * az, a * ar, bb * bz, bb * br


@njit(cache=True, inline="always")
def footprint(f, k, geo, shp):
    """Particle k's footprint on the grid: (na, nb, az, ar, bz, br), na x nb sub-points spread over the
    parallelogram of the side vectors (az, ar) and (bz, br) around it (``sub_cell``).  In a run with shapes
    (shp = [row of lz, eta], step/__init__.py; lr follows lz) the seed's virtual particles (``_shaped``);
    otherwise (shp None: compiled without the shape's code) the square of a rarefied particle (the module's
    text: nv x nv over a side-a square)."""
    M, rho, r, alpha, h = f[F_M, k], f[F_RHO, k], f[F_R, k], geo[GEO_ALPHA], geo[GEO_H]
    if shp is not None:
        l_row = int(shp[SHP_LROW])
        return _shaped(M, rho, r, alpha, h, f[l_row, k], f[l_row + 1, k], shp[SHP_ETA])
    nv, side = _square(M, rho, r, alpha, h)
    return nv, nv, side, 0.0, 0.0, side


@njit(cache=True, inline="always")
def n_sub(fp):
    """The number of a footprint's sub-points."""
    return fp[0] * fp[1]


@njit(cache=True, inline="always")
def acting_density(M, rho, r, alpha, fp):
    """The density with which a particle acts on the grid: its own, or for a particle whose
    footprint is capped, its mass over the footprint (it pushes and is pushed only there)."""
    d = r if alpha != 0.0 else 1.0
    area = abs(fp[2] * fp[5] - fp[3] * fp[4])
    if area <= 0.0 or d <= 0.0:
        return rho
    cap = M / (area * d)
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
def node_r(rn, j, h):
    """The r of local node row j, rn = (r_lo, j0) with j0 the global index of local row 0 (Simulation.r_node0): the
    same arithmetic, from the global origin, on every rank (a local origin r_lo + j0 h plus j h would differ in the
    last bit between decompositions)."""
    return rn[0] + (rn[1] + j) * h


@njit(cache=True, inline="always")
def _sub_point(x, k, nv, a, lo, hi, refl_lo, refl_hi):
    """(coordinate, sign) of sub-point k of nv along one axis of a square footprint, mirrored back into [lo, hi]."""
    if nv == 1:
        return x, 1.0
    return mirror(x + ((k + 0.5) / nv - 0.5) * a, lo, hi, refl_lo, refl_hi)


@njit(cache=True, inline="always")
def sub_cell(z, r, sp, fp, geo, ints, refl, shp):
    """Sub-point sp (0 .. na nb - 1) of a particle of footprint fp: (li, lj) the local index of its cell's
    lower-left node, (fz, fr) its fractions in the cell, (sgz, sgr) the mirror signs of the normal components
    (see mirror) and its r.  Sub-point (ia, ib) = divmod(sp, nb) sits at the particle's centre plus
    ((ia + 1/2)/na - 1/2) (az, ar) + ((ib + 1/2)/nb - 1/2) (bz, br).  Without shapes (shp None) the footprint is
    an axis-aligned square and the kernels are compiled with that form only (the general one made the gas
    update 13% slower).  Every transfer kernel walks a particle's sub-points with this (scalars only: a scratch
    array of them made particle_to_grid twice as slow)."""
    z0, r0, inv_h = geo[GEO_Z0], geo[GEO_R0], 1.0 / geo[GEO_H]
    if shp is None:
        nv, side = fp[0], fp[2]
        sz = sp // nv
        zs, sgz = _sub_point(z, sz, nv, side, z0, geo[GEO_ZHI], refl[SIDE_ZLO], refl[SIDE_ZHI])
        rs, sgr = _sub_point(r, sp - sz * nv, nv, side, r0, geo[GEO_RHI], refl[SIDE_RLO], refl[SIDE_RHI])
    else:
        na, nb = fp[0], fp[1]
        sgz = sgr = 1.0
        zs, rs = z, r
        if na * nb > 1:
            ia = sp // nb
            ib = sp - ia * nb
            ca = (ia + 0.5) / na - 0.5
            cb = (ib + 0.5) / nb - 0.5
            zs, sgz = mirror(z + ca * fp[2] + cb * fp[4], z0, geo[GEO_ZHI], refl[SIDE_ZLO], refl[SIDE_ZHI])
            rs, sgr = mirror(r + ca * fp[3] + cb * fp[5], r0, geo[GEO_RHI], refl[SIDE_RLO], refl[SIDE_RHI])
    i, fz = locate(zs, z0, inv_h, ints[INT_NZ])
    j, fr = locate(rs, r0, inv_h, ints[INT_NR])
    return i - ints[INT_OZ], j - ints[INT_OR], fz, fr, sgz, sgr, rs
