"""Normals at free and contact nodes (step/normals.py; seed section 4, Figs. 4.1-4.2) on synthetic node fields:
particles 2 x 2 per cell painted where a shape says, their per-material node masses deposited by the kernel,
the masks and classes from them as stage I and classify_nodes make them.

Measured angle errors (h = 1, planar, 2 x 2 particles a cell, python tests/unit/test_normals.py):
    free, disc of radius 12.3:          before averaging max 40.2, mean 12.3 deg (outer layer: max 18.4, mean 9.6);
                                        after max 18.1, mean 5.4 deg
    free, 14 x 9 box tilted by 30 deg:  before max 15.0, mean 11.3 deg; after max 9.4, mean 4.3 deg
                                        (nodes within 2 h of a corner, where no one normal is exact, left out)
    contact, disc r 9.3 of B in A:      before max 7.5, mean 3.4 deg; after max 3.8, mean 1.5 deg
The seed's pi/8 (22.5 deg) before averaging holds on the outer layer of free nodes (a vacuum node beside
them along z or r).  An inner corner of the staircase, a free node whose only vacuum neighbour is diagonal,
can only be given that diagonal: up to 45 deg off on a disc (40.2 deg here; other radii 21-31 deg).  After
averaging every node is within pi/8.
"""
import math

import numpy as np

from ipmpi.fields import F_M, F_R, F_RHO, F_Z
from ipmpi.step import CONTACT, FREE, VACUUM, G, N_MASK, N_MMAT, N_NR, N_NZ
from ipmpi.step.nodes import classify_nodes
from ipmpi.step.normals import average_normals, deposit_material_mass, material_node_mass, raw_normals

NC = 40                       # cells a side; node (i, j) at (i, j) (h = 1, origin 0)


def node_field(material_at, nmat=2, n_cells=NC, ppc=2):
    """Nodes and classes of particles painted ppc x ppc a cell where material_at(z, r) >= 0 (a material index).
    Returns nodes (the per-material masses, mask and classes as a run makes them), cls and the raw array."""
    zs, rs, ms = [], [], []
    for ci in range(n_cells):
        for cj in range(n_cells):
            for a in range(ppc):
                for b in range(ppc):
                    z, r = ci + (a + 0.5) / ppc, cj + (b + 0.5) / ppc
                    m = material_at(z, r)
                    if m >= 0:
                        zs.append(z), rs.append(r), ms.append(m)
    n = len(zs)
    f = np.zeros((8, n))
    f[F_Z], f[F_R], f[F_RHO], f[F_M] = zs, rs, 1.0, 1.0 / ppc ** 2
    mat = np.array(ms, dtype=np.int32)
    geo = np.array([0.0, 0.0, 1.0, float(n_cells), float(n_cells), 0.0])
    ints = np.array([n_cells, n_cells, 0, 0], dtype=np.int64)
    bc = np.zeros(4, dtype=np.int64)
    shape = (n_cells + 1, n_cells + 1)
    acc = np.zeros(shape + (nmat,))
    deposit_material_mass(f, mat, n, np.arange(n), geo, ints, bc, acc, 0, None)
    nodes = np.zeros(shape + (N_MMAT + nmat,))
    material_node_mass(acc, nodes, 0, nodes.shape[2] - N_MMAT)
    mask = np.zeros(shape, dtype=np.int64)
    for m in range(nmat):
        mask |= np.where(acc[..., m] > 0.0, 1 << m, 0)
    nodes[..., N_MASK] = mask
    cls = np.zeros(shape, dtype=np.int8)
    classify_nodes(nodes, cls)
    return nodes, cls, np.zeros(shape + (2,))


def angles(nodes, cls, raw, kind, exact, keep=lambda z, r: True):
    """Angle errors (radians) of the raw and averaged normals at the nodes of class `kind` against exact(z, r),
    and whether each node is on the outer layer (a vacuum node beside it along z or r, not only diagonally)."""
    raw_normals(nodes, cls, raw, nodes.shape[2] - N_MMAT)
    average_normals(cls, raw, nodes)
    before, after, outer = [], [], []
    for i, j in zip(*np.nonzero(cls == kind)):
        if not keep(float(i), float(j)):
            continue
        outer.append(any(cls[i + di, j + dj] == VACUUM for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))))
        ez, er = exact(float(i), float(j))
        for out, (nz, nr) in ((before, raw[i, j]), (after, nodes[i, j, [N_NZ, N_NR]])):
            assert abs(math.hypot(nz, nr) - 1.0) < 1e-12
            out.append(math.acos(max(-1.0, min(1.0, nz * ez + nr * er))))
    assert len(before) > 20
    return np.array(before), np.array(after), np.array(outer)


C = (20.0, 20.0)


def _radial(z, r, sign=1.0):
    dz, dr = z - C[0], r - C[1]
    d = math.hypot(dz, dr)
    return sign * dz / d, sign * dr / d


def disc_case():
    R = 12.3
    nodes, cls, raw = node_field(lambda z, r: 0 if math.hypot(z - C[0], r - C[1]) < R else -1, nmat=1)
    return angles(nodes, cls, raw, FREE, _radial)


TILT = math.radians(30.0)
HALF = (7.0, 4.5)
_AXES = ((math.cos(TILT), math.sin(TILT)), (-math.sin(TILT), math.cos(TILT)))


def _local(z, r):
    dz, dr = z - C[0], r - C[1]
    return dz * _AXES[0][0] + dr * _AXES[0][1], dz * _AXES[1][0] + dr * _AXES[1][1]


def _box_normal(z, r):
    """The outward normal of the tilted box's face nearest to (z, r)."""
    u, v = _local(z, r)
    du, dv = abs(abs(u) - HALF[0]), abs(abs(v) - HALF[1])
    if du < dv:
        s = math.copysign(1.0, u)
        return s * _AXES[0][0], s * _AXES[0][1]
    s = math.copysign(1.0, v)
    return s * _AXES[1][0], s * _AXES[1][1]


def box_case():
    def inside(z, r):
        u, v = _local(z, r)
        return 0 if abs(u) < HALF[0] and abs(v) < HALF[1] else -1

    def away_from_corners(z, r):
        u, v = _local(z, r)
        return not (abs(abs(u) - HALF[0]) < 2.0 and abs(abs(v) - HALF[1]) < 2.0)

    nodes, cls, raw = node_field(inside, nmat=1)
    return angles(nodes, cls, raw, FREE, _box_normal, away_from_corners)


def contact_case():
    """Material 1 (B) in a disc inside material 0 (A) filling the grid: the normal points from the lower index to
    the higher, from A into B, toward the centre."""
    R = 9.3
    nodes, cls, raw = node_field(lambda z, r: 1 if math.hypot(z - C[0], r - C[1]) < R else 0, nmat=2)
    return angles(nodes, cls, raw, CONTACT, lambda z, r: _radial(z, r, -1.0))


def _summary(b, a, outer):
    deg = math.degrees
    o = f" (outer layer: max {deg(b[outer].max()):.1f}, mean {deg(b[outer].mean()):.1f})" if outer.any() else ""
    return (f"before: max {deg(b.max()):.1f}, mean {deg(b.mean()):.1f} deg{o}; "
            f"after: max {deg(a.max()):.1f}, mean {deg(a.mean()):.1f} deg")


def _check_free(before, after, outer):
    """The seed's pi/8 before averaging on the outer layer; an inner corner of the staircase (only a diagonal
    neighbour vacuum) can only get the diagonal, 45 deg; after averaging every node within pi/8, and closer."""
    assert before[outer].max() < math.pi / 8
    assert before.max() < math.pi / 4 + 1e-12
    assert after.max() < math.pi / 8
    assert after.max() <= before.max() and after.mean() < before.mean()


def test_free_normals_on_a_disc():
    _check_free(*disc_case())


def test_free_normals_on_a_tilted_box():
    _check_free(*box_case())


def test_contact_normals_on_a_disc_of_b_in_a():
    before, after, _ = contact_case()
    assert before.max() < math.pi / 8
    assert after.max() < before.max() and after.mean() < before.mean()


def test_ghost_width_covers_the_normals():
    """The normals reach 3 nodes (classes 1, raw normals 1, averaging 1): the ghost layer keeps 2 good nodes
    beyond the owned ones, the footprint's reach."""
    assert G - 3 >= 2


if __name__ == "__main__":
    for name, case in (("disc", disc_case), ("box", box_case), ("contact", contact_case)):
        print(name, _summary(*case()))
