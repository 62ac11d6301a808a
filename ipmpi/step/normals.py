"""Normal vectors at free and contact nodes (seed section 4, Figs. 4.1-4.2; METHOD.md 6 and misprint 11).

"We use a single normal vector N that assigns orientation of the boundary surface at each node on the
(pre-marked) free surfaces and contact boundaries."  The nodes are pre-marked by ``nodes.classify_nodes``
(seed Fig. 3.3); these kernels run after it, only in runs that need normals (``Simulation.normals``: a deck
with more than one material, or ``numerics.normals``), so a one-material gas run pays nothing for them.

- Free node (material on one side, vacuum on the other): the normalised sum of the unit vectors from the
  node toward its vacuum neighbours among its 8 neighbours (the seed's second rule, misprint 11: "toward the
  nearest vacuum nodes"; Fig. 4.1).  It points out of the body.
- Contact node (two or more materials): the normalised sum of the unit vectors toward its 8 neighbours
  weighted by material (the seed's first rule, "after taking into account their material contents").  Of
  the node's two heaviest materials a < b (deck order; the node masses m_a, m_b of each material's particles,
  sum w M), a neighbour k weighs (m_b - m_a) / (m_b + m_a) at k: +1 where only b is, -1 where only a is, 0
  at a vacuum neighbour or one of a third material only.  The normal points from the lower material index to
  the higher (out of material a, into b).  The weight is continuous in the masses, so that round-off in the
  sums (another rank count) cannot flip it.
- Then (the seed: "the accuracy can be enhanced by using normal directions at adjacent boundary nodes") each
  is averaged with those of its 8 neighbours of the same class whose normals point the same way (a positive
  dot product: the two sides of a one-cell sliver do not cancel), and renormalised.

Nodes of other classes, and a boundary node whose sum vanishes, get the zero vector.
Reach: a raw normal reads the classes (which read the masks) of its neighbours, the average the raw normals of
its neighbours: 3 nodes in all, so the normals are right to G - 3 = 2 nodes into the ghost layer, the
footprint's reach (step/__init__.py's G).
"""
import math

from numba import njit

from ..fields import F_M, F_R, F_Z
from .footprint import footprint, n_sub, reflecting, sub_cell
from . import CONTACT, FREE, N_MMAT, N_NR, N_NZ, VACUUM

_INV_SQRT2 = 1.0 / math.sqrt(2.0)


@njit(cache=True)
def deposit_material_mass(f, mat, n, order, geo, ints, bc, acc, a0, shp):
    """Per-material node mass: acc[..., a0 + m] += w M of material m's particles, by the bilinear weights and
    sub-points of stage I (p2g.particle_to_grid, which zeroes acc first), over the particles in order[:n]
    (step/order.py).  Only runs with normals call it."""
    refl = reflecting(bc)
    for kk in range(n):
        k = order[kk]
        M = f[F_M, k]
        fp = footprint(f, k, geo, shp)
        slot = a0 + mat[k]
        ns = n_sub(fp)
        wM = M / ns
        for sp in range(ns):
            li, lj, fz, fr, _, _, _ = sub_cell(f[F_Z, k], f[F_R, k], sp, fp, geo, ints, refl, shp)
            acc[li, lj, slot] += wM * (1.0 - fz) * (1.0 - fr)
            acc[li + 1, lj, slot] += wM * fz * (1.0 - fr)
            acc[li, lj + 1, slot] += wM * (1.0 - fz) * fr
            acc[li + 1, lj + 1, slot] += wM * fz * fr


@njit(cache=True)
def material_node_mass(acc, nodes, a0, nmat):
    """Copy the per-material mass sums (complete on owned nodes: domain/ghosts.py) into the node
    slots N_MMAT + m, which the forward exchange then carries to the ghosts."""
    nz, nr, _ = nodes.shape
    for i in range(nz):
        for j in range(nr):
            for m in range(nmat):
                nodes[i, j, N_MMAT + m] = acc[i, j, a0 + m]


@njit(cache=True, inline="always")
def _unit(di, dj):
    """The unit vector from a node toward its neighbour (di, dj) along (z, r)."""
    if di != 0 and dj != 0:
        return di * _INV_SQRT2, dj * _INV_SQRT2
    return float(di), float(dj)


@njit(cache=True)
def raw_normals(nodes, cls, raw, nmat):
    """The seed's normals before averaging, raw[i, j] = (Nz, Nr) (module docstring): at a free node toward
    its vacuum neighbours, at a contact node toward the neighbours of the higher material index."""
    nz, nr = cls.shape
    raw[:] = 0.0
    for i in range(1, nz - 1):
        for j in range(1, nr - 1):
            c = cls[i, j]
            sz = 0.0
            sr = 0.0
            if c == FREE:
                for di in range(-1, 2):
                    for dj in range(-1, 2):
                        if (di != 0 or dj != 0) and cls[i + di, j + dj] == VACUUM:
                            uz, ur = _unit(di, dj)
                            sz += uz
                            sr += ur
            elif c == CONTACT:
                # the node's two heaviest materials, a < b
                m1, m2 = -1, -1
                w1, w2 = 0.0, 0.0
                for m in range(nmat):
                    w = nodes[i, j, N_MMAT + m]
                    if w > w1:
                        m2, w2 = m1, w1
                        m1, w1 = m, w
                    elif w > w2:
                        m2, w2 = m, w
                if m2 < 0:
                    continue
                a, b = min(m1, m2), max(m1, m2)
                for di in range(-1, 2):
                    for dj in range(-1, 2):
                        if di == 0 and dj == 0:
                            continue
                        ma = nodes[i + di, j + dj, N_MMAT + a]
                        mb = nodes[i + di, j + dj, N_MMAT + b]
                        if ma + mb > 0.0:
                            wk = (mb - ma) / (mb + ma)
                            uz, ur = _unit(di, dj)
                            sz += wk * uz
                            sr += wk * ur
            else:
                continue
            s = math.sqrt(sz * sz + sr * sr)
            if s > 0.0:
                raw[i, j, 0] = sz / s
                raw[i, j, 1] = sr / s


@njit(cache=True)
def average_normals(cls, raw, nodes):
    """N at a free or contact node: its raw normal averaged with those of its 8 neighbours of the same class
    that point the same way (positive dot product), renormalised, into N_NZ, N_NR (0 elsewhere)."""
    nz, nr = cls.shape
    for i in range(nz):
        for j in range(nr):
            nodes[i, j, N_NZ] = 0.0
            nodes[i, j, N_NR] = 0.0
    for i in range(1, nz - 1):
        for j in range(1, nr - 1):
            c = cls[i, j]
            if c != FREE and c != CONTACT:
                continue
            z0, r0 = raw[i, j, 0], raw[i, j, 1]
            sz, sr = z0, r0
            for di in range(-1, 2):
                for dj in range(-1, 2):
                    if (di != 0 or dj != 0) and cls[i + di, j + dj] == c:
                        zk, rk = raw[i + di, j + dj, 0], raw[i + di, j + dj, 1]
                        if zk * z0 + rk * r0 > 0.0:
                            sz += zk
                            sr += rk
            s = math.sqrt(sz * sz + sr * sr)
            if s > 0.0:
                nodes[i, j, N_NZ] = sz / s
                nodes[i, j, N_NR] = sr / s


def node_normals(nodes, cls, raw, nmat):
    """Both passes: raw normals into `raw` (nz, nr, 2), averaged ones into nodes' N_NZ, N_NR."""
    raw_normals(nodes, cls, raw, nmat)
    average_normals(cls, raw, nodes)

