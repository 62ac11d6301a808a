"""Rigid bodies inside the grid (seed section 4: "a rigid body, stationary or moving, inside the computational
grid"; "not allowing particles to move into the rigid body but allowing them to transfer momentum";
METHOD.md 6).  A deck's ``[[bodies]]`` (deck.py) become a small float table, one row a body; a body moves
rigidly, its position at time t the initial one plus velocity * t.

Two stages, both only in runs whose deck has a body (``Simulation.bodies``):

- Particles (``particle_pass``), on the new state after the scheme's update and before it is committed: a
  particle within l_min = (its size) / 2 = sqrt(M / (rho d)) / 2 of a body's surface (d = 1 planar, r
  axisymmetric; step/footprint.py) or inside it, whose velocity relative to the body points into it
  (Vn < 0 along the outward normal), loses Vn and gains Vn^2 / 2 of internal energy (seed section 4, the
  rigid wall); the velocity along the surface is kept.  A particle that ended inside is put back on the
  surface along the normal: particles never enter a body.  The impulse M dv goes to the body.

- Nodes (``BodyStage.before_classes`` / ``after_classes`` in every scheme; ``after_force``,
  ``after_remap`` and ``after_divergence`` in the compatible one): a node inside a body (or on its surface)
  is a ghost node in the spirit of the seed's "method of reflection" (seed end of section 3, "boundary
  conditions of a designated field (e.g. a rigid inclusion)"; METHOD.md 8), so that the gas beside a body
  sees a wall, not a free surface: with free nodes and pt = 0 there the gas would be sucked into the body,
  and heated by the particle stage every step.  Its mask is not empty, so the material nodes beside it are
  interior, not free; it is interior itself.  Where particles deposited on it, it keeps their values (a
  node like any other: the particles' smoothing stays exact).  The others take pt and velocity from the
  material nodes of the cell that holds the point out along their normal at twice their depth (their
  mirror image; at least one cell out, at most two), by its bilinear weights (the "sources"; on a
  grid-aligned face a single node, as for a grid wall's ghost): pt even (zero normal gradient); the
  velocity the body's plus the sources' relative velocity with its normal part scaled by s_b / s_g (the
  signed distances to the surface: the normal velocity relative to the body goes linearly through zero at
  the surface), the tangential part kept (a slip wall).

  The seed scheme uses these values as they are (its pressure is sum w pt / sum w, so a uniform pressure
  stays uniform however the surface cuts the cells: gas at rest stays at rest to round-off).  Its body
  force is seed_pressure's: the terms of its force dt sum W grad pt (summed by parts) that the pt near the
  body gives.  The seed force is not momentum-conserving to begin with (by 4e-3 of a blob's momentum over
  its run without a body); with a body, its particles lose what the bodies gain to about 5%.

  The compatible scheme (step/compatible.py: the force D^T P is the adjoint of the node divergence D, P the
  pressure-volume sums sum w V pt) would see a body's partly covered nodes as a free surface (their P is
  partial).  So beside a body, P is pt times the node's full volume (``full_volume``): the gas fills the
  control volume up to the body, a uniform pressure gives no force, and gas at rest stays at rest to
  round-off; the divergence that the particles read there is scaled by full / deposited P (and the work at
  a body node that no particle reaches handed to its neighbours' particles, ``scale_divergence``), so that
  their pdV is still exactly the work of the force.  A body node without particles moves with the body
  (``rigid_velocity``) and its node force is the body's (``take_body_force``).  That scheme then conserves
  momentum and energy with bodies to round-off (particles + outflow + bodies; a fixed body does no work).

The impulse a body receives in a step is the particle stage's sum of -M dv and dt times the force above;
the work a moving body does on the gas, -(impulse . velocity) of both.  They are sums over this rank's
particles and owned nodes, added over the ranks with the ledger's sums.
"""
import math

import numpy as np
from numba import njit

from ..fields import F_E, F_M, F_R, F_RHO, F_U, F_V, F_Z
from . import (A_WVOL, D_DPTDR, D_DPTDZ, D_DUDZ, D_DVDR, D_HOOP, FREE, GEO_H, GEO_R0, GEO_RHI, GEO_Z0, GEO_ZHI, INTERIOR,
               INT_OR, INT_OZ, N_K, N_M, N_MASK, N_PT, N_PV, N_RHO, N_U, N_V, VACUUM)
from ..deck import BC_OUTFLOW
from .footprint import mirror, reflecting, node_r
from .update import KEEP, L_IE, L_KE, L_MR, L_MZ

# the body table: one row per body (body_table)
B_KIND, B_VZ, B_VR, B_ZLO, B_RLO, B_ZHI, B_RHI, B_P0, B_P1, B_P2, B_V0, B_NV, B_SKIP = range(13)
N_B = 13
# B_SKIP: the faces of a box that lie on a wall or the axis of the grid, a bit each (z_lo, z_hi, r_lo, r_hi
# faces); a polygon's edges have the flag in their first vertex's third column.  Such a face is not a surface
# that the gas can reach (the grid boundary is one already): distances and normals leave it out, as they
# would for the body joined to its mirror image.
KIND_BOX, KIND_DISC, KIND_POLYGON = 0, 1, 2
# per body, what a step gives it: impulse z, impulse r, work done on the gas
J_Z, J_R, J_W = range(3)
N_J = 3
ON_SURFACE = 1e-9    # a node this close outside a surface (in cells) is on it: the grid's nodes are round-off off
RATIO_MAX = 3.0      # cap of s_b / s_g: a source just outside the surface does not amplify its normal velocity


def body_table(bodies, lo=None, hi=None, reflect=(False, False, False, False)):
    """(table, vertices) of the deck's bodies: a float (n, N_B) table (kind, velocity, the bounding box at
    t = 0, the shape's numbers: disc centre and radius; polygon orientation, first vertex, count; and the
    faces on a reflecting grid boundary, B_SKIP) and a float (m, 3) array of all polygon vertices (z, r,
    whether the edge from it to the next lies on a reflecting grid boundary).  lo, hi: the grid's corners;
    reflect: whether its [z_lo, z_hi, r_lo, r_hi] boundaries reflect (wall, axis)."""
    lines = []                                  # (axis, coordinate) of the reflecting grid boundaries
    if lo is not None:
        for side, line in enumerate(((0, lo[0]), (0, hi[0]), (1, lo[1]), (1, hi[1]))):
            if reflect[side]:
                lines.append(line)
    table = np.zeros((len(bodies), N_B))
    verts = []
    for k, b in enumerate(bodies):

        def on_wall(axis, value, extent):       # (a face that moves off the wall is a surface after t = 0)
            return b.velocity[axis] == 0.0 and any(a == axis and abs(value - x) <= 1e-12 * extent for a, x in lines)
        row = table[k]
        row[B_VZ], row[B_VR] = b.velocity
        if b.shape == "box":
            row[B_KIND] = KIND_BOX
            (row[B_ZLO], row[B_RLO]), (row[B_ZHI], row[B_RHI]) = b.lo, b.hi
            if lo is not None:                  # a box that a wall or the axis cuts ends there (deck.check_bodies)
                for side, (col, x, keep) in enumerate(((B_ZLO, lo[0], max), (B_ZHI, hi[0], min),
                                                       (B_RLO, lo[1], max), (B_RHI, hi[1], min))):
                    if reflect[side] and b.velocity[side // 2] == 0.0:
                        row[col] = keep(row[col], x)
            ext = (row[B_ZHI] - row[B_ZLO]) + (row[B_RHI] - row[B_RLO])
            row[B_SKIP] = sum(1 << f for f, (axis, x) in enumerate(((0, row[B_ZLO]), (0, row[B_ZHI]), (1, row[B_RLO]),
                                                                       (1, row[B_RHI]))) if on_wall(axis, x, ext))
        elif b.shape == "disc":
            row[B_KIND] = KIND_DISC
            row[B_P0], row[B_P1], row[B_P2] = b.center[0], b.center[1], b.radius
            row[B_ZLO], row[B_RLO] = b.center[0] - b.radius, b.center[1] - b.radius
            row[B_ZHI], row[B_RHI] = b.center[0] + b.radius, b.center[1] + b.radius
        else:
            P = np.asarray(b.points, dtype=float)
            if len(P) > 3 and (P[-1] == P[0]).all():
                P = P[:-1]                      # a last point equal to the first only closes it (deck.polygon_fault)
            Q = np.roll(P, -1, axis=0)
            row[B_KIND] = KIND_POLYGON
            row[B_P0] = 1.0 if np.sum(P[:, 0] * Q[:, 1] - Q[:, 0] * P[:, 1]) > 0 else -1.0
            row[B_V0], row[B_NV] = sum(len(v) for v in verts), len(P)
            (row[B_ZLO], row[B_RLO]), (row[B_ZHI], row[B_RHI]) = P.min(axis=0), P.max(axis=0)
            ext = float((P.max(axis=0) - P.min(axis=0)).sum())
            skip = [float(any(on_wall(a, P[e, a], ext) and on_wall(a, Q[e, a], ext) for a in (0, 1)))
                    for e in range(len(P))]
            verts.append(np.column_stack([P, skip]))
    return table, (np.concatenate(verts) if verts else np.zeros((0, 3)))


@njit(cache=True, inline="always")
def surface(table, verts, k, t, z, r):
    """(s, nz, nr): the signed distance of (z, r) to body k's surface at time t (negative inside, 0 on it)
    and the outward unit normal there (at the nearest point of the surface)."""
    z = z - table[k, B_VZ] * t
    r = r - table[k, B_VR] * t
    kind = table[k, B_KIND]
    if kind == KIND_BOX:
        z0, r0, z1, r1 = table[k, B_ZLO], table[k, B_RLO], table[k, B_ZHI], table[k, B_RHI]
        tie = 1e-12 * (z1 - z0 + r1 - r0)       # a point this close to a face is on it (grid nodes: round-off)
        if abs(z - z0) <= tie:
            z = z0
        elif abs(z - z1) <= tie:
            z = z1
        if abs(r - r0) <= tie:
            r = r0
        elif abs(r - r1) <= tie:
            r = r1
        cz = min(max(z, z0), z1)
        cr = min(max(r, r0), r1)
        if cz != z or cr != r:                  # outside: toward the nearest point of the box
            dz, dr = z - cz, r - cr
            d = math.sqrt(dz * dz + dr * dr)
            return d, dz / d, dr / d
        # inside or on it: the nearest face; the normals of faces equally near are added (a corner node, or
        # one on a diagonal, gets the bisector: the box's nodes stay as symmetric as the box)
        skip = int(table[k, B_SKIP])
        big = np.inf
        a0 = big if skip & 1 else z - z0        # the distances to the faces the gas can reach
        a1 = big if skip & 2 else z1 - z
        a2 = big if skip & 4 else r - r0
        a3 = big if skip & 8 else r1 - r
        s = min(min(a0, a1), min(a2, a3))
        nz = (-1.0 if a0 <= s + tie else 0.0) + (1.0 if a1 <= s + tie else 0.0)
        nr = (-1.0 if a2 <= s + tie else 0.0) + (1.0 if a3 <= s + tie else 0.0)
        q = math.sqrt(nz * nz + nr * nr)
        if q == 0.0:                            # (a box thinner than the tie: opposite faces cancel)
            return -s, 1.0, 0.0
        return -s, nz / q, nr / q
    if kind == KIND_DISC:
        dz, dr = z - table[k, B_P0], r - table[k, B_P1]
        q = math.sqrt(dz * dz + dr * dr)
        if q > 0.0:
            return q - table[k, B_P2], dz / q, dr / q
        return -table[k, B_P2], 1.0, 0.0
    v0, nv, orient = int(table[k, B_V0]), int(table[k, B_NV]), table[k, B_P0]
    best = np.inf
    bz, br, ez, er = 0.0, 0.0, 1.0, 0.0
    inside = False
    for a in range(nv):
        b = a + 1 if a + 1 < nv else 0
        az, ar = verts[v0 + a, 0], verts[v0 + a, 1]
        qz, qr = verts[v0 + b, 0], verts[v0 + b, 1]
        if (ar > r) != (qr > r) and z < az + (r - ar) * (qz - az) / (qr - ar):
            inside = not inside                 # crossings of a ray toward +z
        if verts[v0 + a, 2] != 0.0:
            continue                            # an edge on a wall or the axis of the grid (B_SKIP)
        dz, dr = qz - az, qr - ar
        u = ((z - az) * dz + (r - ar) * dr) / (dz * dz + dr * dr)
        u = min(max(u, 0.0), 1.0)
        cz, cr = az + u * dz, ar + u * dr
        d2 = (z - cz) * (z - cz) + (r - cr) * (r - cr)
        if d2 < best:
            best, bz, br, ez, er = d2, cz, cr, dz, dr
    d = math.sqrt(best)
    if d > 0.0:
        sg = -1.0 if inside else 1.0
        return sg * d, sg * (z - bz) / d, sg * (r - br) / d
    e = math.sqrt(ez * ez + er * er)            # on an edge: its outward normal
    return 0.0, orient * er / e, -orient * ez / e


@njit(cache=True, inline="always")
def _near(table, k, t, z, r, reach):
    """Whether (z, r) lies within `reach` of body k's bounding box at time t (a cheap test before surface)."""
    oz, or_ = table[k, B_VZ] * t, table[k, B_VR] * t
    return (table[k, B_ZLO] + oz - reach <= z <= table[k, B_ZHI] + oz + reach
            and table[k, B_RLO] + or_ - reach <= r <= table[k, B_RHI] + or_ + reach)


# ---------------------------------------------------------------- particles
@njit(cache=True)
def particle_pass(f, n, dest, table, verts, t, alpha, ledger, impulse):
    """The rigid-wall rule of seed section 4 for the bodies at time t, on the new state f of the n particles
    (module docstring).  Particles marked to leave (dest != KEEP) are left alone.  The update's ledger sums
    (L_MZ, L_MR, L_KE, L_IE) are corrected by each change, so that they stay the totals of the state that is
    committed; impulse[k] gets body k's (J_Z, J_R) = sum -M dv and J_W, the work it did on the gas,
    -M Vn (v_body . n).  Returns the number of particles changed."""
    nb = table.shape[0]
    changed = 0
    for p in range(n):
        if dest[p] != KEEP:
            continue
        z, r = f[F_Z, p], f[F_R, p]
        M, rho = f[F_M, p], f[F_RHO, p]
        d = r if alpha != 0.0 else 1.0
        lmin = 0.5 * math.sqrt(M / (rho * d)) if d > 0.0 and rho > 0.0 else 0.0
        for k in range(nb):
            if not _near(table, k, t, z, r, lmin):
                continue
            s, nz, nr = surface(table, verts, k, t, z, r)
            if not s < lmin:
                continue
            vz, vr = table[k, B_VZ], table[k, B_VR]
            U, V = f[F_U, p], f[F_V, p]
            Vn = (U - vz) * nz + (V - vr) * nr
            if Vn < 0.0:
                U1, V1 = U - Vn * nz, V - Vn * nr
                heat = 0.5 * Vn * Vn
                ledger[L_MZ] += M * (U1 - U)
                ledger[L_MR] += M * (V1 - V)
                ledger[L_KE] += 0.5 * M * ((U1 * U1 + V1 * V1) - (U * U + V * V))
                ledger[L_IE] += M * heat
                impulse[k, J_Z] += M * (U - U1)
                impulse[k, J_R] += M * (V - V1)
                impulse[k, J_W] -= M * Vn * (vz * nz + vr * nr)
                f[F_U, p], f[F_V, p] = U1, V1
                f[F_E, p] += heat
                changed += 1
            if s < 0.0:                         # inside: back to the surface along the normal
                z, r = z - s * nz, r - s * nr
                f[F_Z, p], f[F_R, p] = z, r
                changed += 1
    return changed


@njit(cache=True)
def place_outside(f, n, table, verts, t):
    """Put the particles that lie inside a body at time t on its surface (positions only): the painted
    particles of a cell whose centre is outside a body but which it covers in part (ppc > 1)."""
    moved = 0
    for p in range(n):
        z, r = f[F_Z, p], f[F_R, p]
        for k in range(table.shape[0]):
            if _near(table, k, t, z, r, 0.0):
                s, nz, nr = surface(table, verts, k, t, z, r)
                if s < 0.0:
                    z, r = z - s * nz, r - s * nr
                    f[F_Z, p], f[F_R, p] = z, r
                    moved += 1
    return moved


# ---------------------------------------------------------------- nodes
@njit(cache=True, inline="always")
def _span(lo_b, hi_b, x0, x1, o, h, n, which):
    """Local node indices [a, b) whose position (which = 0), or mirror image beyond the low (1) or high (2)
    grid boundary, may lie in [lo_b, hi_b]: the nodes to look at for a body's bounding box."""
    if which == 1:
        lo_b, hi_b = 2.0 * x0 - hi_b, min(2.0 * x0 - lo_b, x0)
    elif which == 2:
        lo_b, hi_b = max(2.0 * x1 - hi_b, x1), 2.0 * x1 - lo_b
    if hi_b < lo_b:
        return 0, 0
    a = int(math.floor((lo_b - x0) / h)) - o - 1
    b = int(math.ceil((hi_b - x0) / h)) - o + 2
    return max(a, 0), min(b, n)


@njit(cache=True)
def mark_nodes(table, verts, t, geo, ints, bc, bidx, sd, nrm):
    """bidx[i, j]: the body whose inside (or surface) holds local node (i, j) at time t (the first such body
    of the deck), else -1; sd, nrm: its signed distance and outward normal there.  A ghost node beyond a
    wall or the axis is marked by its mirror image (the ghost holds the mirror's values, nodes.py), with the
    normal mirrored.  Returns the local index range [i0, i1, j0, j1] of the marked nodes (empty: i0 >= i1)."""
    nz, nr = bidx.shape
    h = geo[GEO_H]
    z0, r0 = geo[GEO_Z0], geo[GEO_R0]
    refl = reflecting(bc)
    box = np.array([nz, 0, nr, 0], dtype=np.int64)
    bidx[:, :] = -1
    for k in range(table.shape[0] - 1, -1, -1):
        oz, or_ = table[k, B_VZ] * t, table[k, B_VR] * t
        for wz in range(3):
            ia, ib = _span(table[k, B_ZLO] + oz, table[k, B_ZHI] + oz, z0, geo[GEO_ZHI], ints[INT_OZ], h, nz, wz)
            for wr in range(3):
                ja, jb = _span(table[k, B_RLO] + or_, table[k, B_RHI] + or_, r0, geo[GEO_RHI], ints[INT_OR], h,
                               nr, wr)
                for i in range(ia, ib):
                    zn, sgz = mirror(z0 + (i + ints[INT_OZ]) * h, z0, geo[GEO_ZHI], refl[0], refl[1])
                    for j in range(ja, jb):
                        rn, sgr = mirror(r0 + (j + ints[INT_OR]) * h, r0, geo[GEO_RHI], refl[2], refl[3])
                        if not _near(table, k, t, zn, rn, ON_SURFACE * h):
                            continue
                        s, cz, cr = surface(table, verts, k, t, zn, rn)
                        if s <= ON_SURFACE * h:   # (12 * 0.05 is 0.6000000000000001: a face at 0.6 has the node)
                            bidx[i, j] = k
                            sd[i, j] = min(s, 0.0)
                            nrm[i, j, 0] = sgz * cz
                            nrm[i, j, 1] = sgr * cr
                            box[0], box[1] = min(box[0], i), max(box[1], i + 1)
                            box[2], box[3] = min(box[2], j), max(box[3], j + 1)
    return box


@njit(cache=True)
def body_masks(nodes, bidx, box):
    """A body node with no material of its own gets a material bit, so that the classes (nodes.classify_nodes)
    do not take it for vacuum: the material nodes beside a body are interior, not free."""
    for i in range(box[0], box[1]):
        for j in range(box[2], box[3]):
            if bidx[i, j] >= 0 and nodes[i, j, N_MASK] == 0.0:
                nodes[i, j, N_MASK] = 1.0


@njit(cache=True, inline="always")
def _signed(table, verts, k, t, geo, ints, refl, i, j):
    """Signed distance to body k of local node (i, j) (by its mirror image beyond a wall or the axis)."""
    h = geo[GEO_H]
    zn, _ = mirror(geo[GEO_Z0] + (i + ints[INT_OZ]) * h, geo[GEO_Z0], geo[GEO_ZHI], refl[0], refl[1])
    rn, _ = mirror(geo[GEO_R0] + (j + ints[INT_OR]) * h, geo[GEO_R0], geo[GEO_RHI], refl[2], refl[3])
    s, _, _ = surface(table, verts, k, t, zn, rn)
    return s


@njit(cache=True)
def find_sources(cls, bidx, sd, nrm, table, verts, t, geo, ints, bc, box, open_bnd, first, last, src, coef):
    """The sources of every body node in box (module docstring): the material nodes (not vacuum, in no body,
    not beyond an outflow boundary: open_bnd, the local index of the [z_lo, z_hi, r_lo, r_hi] outflow
    boundaries, -1 where none) of the cell holding the point x_b + L n out along the node's normal,
    L = 2 depth (the mirror image) but at least h and at most 2h, with their bilinear weights there.  On a
    grid-aligned face that point is a node: a single source, the reflection of a grid wall's ghost node.
    Node (i, j)'s are the entries first[i, j] .. last[i, j] - 1 of src (their local i, j) and coef (weight /
    sum of weights; -s_b / s_g capped at RATIO_MAX, the normal factor).  Returns how many entries there are;
    when that is more than src holds, nothing is usable and the caller calls again with room for them."""
    nz, nr = cls.shape
    h = geo[GEO_H]
    refl = reflecting(bc)
    count = 0
    cap = src.shape[0]
    for i in range(box[0], box[1]):
        for j in range(box[2], box[3]):
            first[i, j] = count
            last[i, j] = count
            k = bidx[i, j]
            if k < 0:
                continue
            L = min(max(-2.0 * sd[i, j], h), 2.0 * h) / h     # in cells
            xi, xj = i + L * nrm[i, j, 0], j + L * nrm[i, j, 1]
            ci, cj = int(math.floor(xi)), int(math.floor(xj))
            fi, fj = xi - ci, xj - cj
            wsum = 0.0
            for a in range(2):
                for b in range(2):
                    w = (fi if a == 1 else 1.0 - fi) * (fj if b == 1 else 1.0 - fj)
                    ii, jj = ci + a, cj + b
                    if not w > 1e-12 or not (0 <= ii < nz and 0 <= jj < nr):
                        continue
                    if bidx[ii, jj] >= 0 or cls[ii, jj] == VACUUM:
                        continue
                    if ((open_bnd[0] >= 0 and ii < open_bnd[0]) or (open_bnd[1] >= 0 and ii > open_bnd[1])
                            or (open_bnd[2] >= 0 and jj < open_bnd[2]) or (open_bnd[3] >= 0 and jj > open_bnd[3])):
                        continue
                    if count < cap:
                        sg = _signed(table, verts, k, t, geo, ints, refl, ii, jj)
                        ratio = -sd[i, j] / sg if sg > 0.0 else RATIO_MAX
                        src[count, 0], src[count, 1] = ii, jj
                        coef[count, 0] = w
                        coef[count, 1] = min(ratio, RATIO_MAX)
                    wsum += w
                    count += 1
            last[i, j] = count
            if count <= cap:
                for e in range(first[i, j], count):
                    coef[e, 0] /= wsum
    return count


@njit(cache=True, inline="always")
def _extend(nodes, src, coef, a, b, vz, vr, nz, nr):
    """(pt, U, V) at a body node from its sources a .. b - 1: pt even, the velocity relative to the body with
    its normal part scaled by -s_b / s_g, i.e. times M = I - (1 + ratio) n n^T (module docstring)."""
    pt = 0.0
    wz = 0.0
    wr = 0.0
    for e in range(a, b):
        ii, jj = src[e, 0], src[e, 1]
        c, ratio = coef[e, 0], coef[e, 1]
        pt += c * nodes[ii, jj, N_PT]
        uz, ur = nodes[ii, jj, N_U] - vz, nodes[ii, jj, N_V] - vr
        un = (1.0 + ratio) * (uz * nz + ur * nr)
        wz += c * (uz - un * nz)
        wr += c * (ur - un * nr)
    return pt, vz + wz, vr + wr


@njit(cache=True, inline="always")
def _pushing_body(bidx, i, j):
    """The body whose pressure values node (i, j) carries in the seed's force: its own, or for a material
    node within two nodes of a body node (the 5 x 5 around it) the nearest such body's; -1 for neither."""
    nz, nr = bidx.shape
    if bidx[i, j] >= 0:
        return bidx[i, j]
    best, k = 9, -1
    for di in range(-2, 3):
        for dj in range(-2, 3):
            ii, jj = i + di, j + dj
            if 0 <= ii < nz and 0 <= jj < nr and bidx[ii, jj] >= 0 and di * di + dj * dj < best:
                best, k = di * di + dj * dj, bidx[ii, jj]
    return k


@njit(cache=True)
def seed_pressure(nodes, acc, bidx, box, own, h, out):
    """The seed scheme's force of each body on the particles (per unit time; out[k] = (z, r)).  The seed's
    force takes the particles' momentum by dt sum_n W_n grad pt_n (W = sum w M / rho_acting, acc[A_WVOL];
    grad central, seed 3.2) = dt sum_m pt_m (D^T W)_m, and (D^T W)_m = (W[m - 1] - W[m + 1]) / 2h (per axis)
    vanishes wherever W is uniform: the terms of the nodes of a body and of the material nodes within two
    nodes of it (where W falls to the body's side: the free-surface terms that the body's pressure answers)
    are that body's push.  Against a flat face at rest they add up to exactly p times its area, and around a
    closed body in a uniform pressure to zero (the set ends where W is full again on every side).  The rest,
    the sum over the other nodes, is the seed force's own departure from momentum conservation (no body's).
    Written as a sum over the owned nodes n of W (complete there: domain/ghosts.py) times the
    central difference of those pt; called after fill_body_nodes (the pt the update uses)."""
    nz, nr = bidx.shape
    out[:, :] = 0.0
    inv2h = 0.5 / h
    for i in range(max(box[0] - 3, own[0]), min(box[1] + 3, own[1])):
        for j in range(max(box[2] - 3, own[2]), min(box[3] + 3, own[3])):
            W = acc[i, j, A_WVOL]
            if W == 0.0:
                continue
            for d in range(4):
                ii = i + (1 if d == 0 else -1 if d == 1 else 0)
                jj = j + (1 if d == 2 else -1 if d == 3 else 0)
                if not (0 <= ii < nz and 0 <= jj < nr):
                    continue
                k = _pushing_body(bidx, ii, jj)
                if k < 0:
                    continue
                g = W * nodes[ii, jj, N_PT] * (inv2h if d == 0 or d == 2 else -inv2h)
                out[k, 0 if d < 2 else 1] += g


@njit(cache=True)
def fill_body_nodes(nodes, cls, bidx, nrm, table, box, first, last, src, coef, compat, fake):
    """The values of the body nodes (module docstring), after the classes.  Every body node is interior and
    has an infinite rho (a rigid body does not accelerate: the seed's node velocity after the step,
    U - dt grad pt / rho, stays U).  A body node where particles deposited keeps their pt, velocity and K:
    a particle reads only the nodes it deposited on, so its smoothing (seed 3.6) stays the exact exchange
    among the particles that it is (giving it the reflected velocity made the smoothing heat
    K - |U|^2 / 2 negative, clipped, and energy appeared).  The others get the pt and velocity of their mirror
    point (_extend; no sources: pt 0 and the body's velocity), K = |U|^2 / 2.  In the compatible scheme a body node
    without mass gets N_M = 1 (fake = 1) so that node_force gives its force, which take_body_force takes
    back."""
    for i in range(box[0], box[1]):
        for j in range(box[2], box[3]):
            k = bidx[i, j]
            fake[i, j] = 0
            if k < 0:
                continue
            cls[i, j] = INTERIOR
            if nodes[i, j, N_RHO] <= 0.0:              # no deposit (the same on every rank: node values are exchanged)
                vz, vr = table[k, B_VZ], table[k, B_VR]
                if last[i, j] > first[i, j]:
                    pt, U, V = _extend(nodes, src, coef, first[i, j], last[i, j], vz, vr, nrm[i, j, 0],
                                       nrm[i, j, 1])
                else:
                    pt, U, V = 0.0, vz, vr
                nodes[i, j, N_PT] = pt
                nodes[i, j, N_U] = U
                nodes[i, j, N_V] = V
                nodes[i, j, N_K] = 0.5 * (U * U + V * V)
            nodes[i, j, N_RHO] = np.inf
            if compat and nodes[i, j, N_M] == 0.0:
                nodes[i, j, N_M] = 1.0
                fake[i, j] = 1


@njit(cache=True)
def full_volume(nodes, cls, bidx, box, h, r_node0, alpha, refl_bnd, phi):
    """The compatible scheme, after fill_body_nodes: on the nodes of a body and the material nodes next to
    one (the 8 neighbours; not free or vacuum: a free surface keeps its partial sums), the pressure-volume
    sum N_PV becomes pt times the node's full volume h^2 d (d = r axisymmetric, at least h / 2; halved on a
    wall or the axis, whose adjoint counts the mirror half): the gas fills the node's control volume up to
    the body, so a uniform pressure gives no force however the surface cuts the cells.  phi = full /
    deposited sum, by which add_divergence scales the divergence that the particles read there, so that
    their pdV stays the work of the force (1 elsewhere; 0 where nothing was deposited)."""
    nz, nr = bidx.shape
    for i in range(max(box[0] - 1, 0), min(box[1] + 1, nz)):
        for j in range(max(box[2] - 1, 0), min(box[3] + 1, nr)):
            phi[i, j] = 1.0
            near = False
            for di in range(-1, 2):
                for dj in range(-1, 2):
                    if 0 <= i + di < nz and 0 <= j + dj < nr and bidx[i + di, j + dj] >= 0:
                        near = True
            c = cls[i, j]
            if not near or c == VACUUM or (c == FREE and bidx[i, j] < 0):
                continue
            if (refl_bnd[0] >= 0 and i < refl_bnd[0]) or (refl_bnd[1] >= 0 and i > refl_bnd[1]) or \
                    (refl_bnd[2] >= 0 and j < refl_bnd[2]) or (refl_bnd[3] >= 0 and j > refl_bnd[3]):
                continue                                   # a mirror ghost: node_force does not read it
            rn = node_r(r_node0, j, h)
            vol = h * h * (max(rn, 0.5 * h) if alpha != 0.0 else 1.0)
            for side in range(4):
                if refl_bnd[side] >= 0 and (i if side < 2 else j) == refl_bnd[side]:
                    vol *= 0.5
            full = nodes[i, j, N_PT] * vol
            dep = nodes[i, j, N_PV]
            phi[i, j] = full / dep if dep != 0.0 else (1.0 if full == 0.0 else 0.0)
            nodes[i, j, N_PV] = full


@njit(cache=True)
def take_body_force(nodes, d, bidx, box, own, fake, out):
    """The compatible scheme, after node_force: the force F_b = m_b a_b that node_force put on each body node
    without particles (fake: given N_M = 1 by fill_body_nodes, undone here) is the body's: such a node moves
    with the body (rigid_velocity), its velocity does not depend on the particles', so none of its force
    comes back to them; its acceleration is zeroed (d holds -a, nodes.node_force).  A body node where
    particles deposited is a node like any other.  node_force's F sums to zero over all nodes (it is D^T P,
    and D takes no divergence of a uniform velocity), so the particles lose what the bodies gain.
    out[k] (owned nodes): the force on body k."""
    out[:, :] = 0.0
    for i in range(box[0], box[1]):
        for j in range(box[2], box[3]):
            k = bidx[i, j]
            if k < 0 or not fake[i, j]:
                continue
            if own[0] <= i < own[1] and own[2] <= j < own[3]:
                out[k, 0] -= d[i, j, D_DPTDZ]          # F = -d m, with m = 1
                out[k, 1] -= d[i, j, D_DPTDR]
            d[i, j, D_DPTDZ] = 0.0
            d[i, j, D_DPTDR] = 0.0
            nodes[i, j, N_M] = 0.0


@njit(cache=True)
def rigid_velocity(nodes, bidx, table, box, fake):
    """The compatible scheme, after the node velocity U* is remapped and exchanged: U* at the body nodes
    without particles (fake) is the body's velocity, that the divergence of the material nodes beside them
    takes (and the particles' pdV with it)."""
    for i in range(box[0], box[1]):
        for j in range(box[2], box[3]):
            k = bidx[i, j]
            if k >= 0 and fake[i, j]:
                nodes[i, j, N_U] = table[k, B_VZ]
                nodes[i, j, N_V] = table[k, B_VR]


@njit(cache=True)
def scale_divergence(nodes, d, phi, box, refl_bnd, extra):
    """The compatible scheme, after node_divergence: the divergence at the nodes of full_volume times phi, so
    that sum_p V_p pt_p divV_p = sum_n P_n (D U*)_n, the work of the force, holds with the full sums P.  A
    node where no particle deposited but whose P is not zero (a body node beside the gas that no particle's
    cell reaches) has its P (D U*) handed to the particles of its neighbours: each of their divergences
    gains P_b (D U*)_b / (sum of the neighbours' deposited sums), which adds up to it exactly (not a mirror
    ghost beyond a wall or the axis: refl_bnd, as full_volume's)."""
    nz, nr = phi.shape
    i0, i1, j0, j1 = max(box[0] - 1, 0), min(box[1] + 1, nz), max(box[2] - 1, 0), min(box[3] + 1, nr)
    # (the mirror ghosts are outside [i0, i1) x [j0, j1) from here on)
    if refl_bnd[0] >= 0:
        i0 = max(i0, refl_bnd[0])
    if refl_bnd[1] >= 0:
        i1 = min(i1, refl_bnd[1] + 1)
    if refl_bnd[2] >= 0:
        j0 = max(j0, refl_bnd[2])
    if refl_bnd[3] >= 0:
        j1 = min(j1, refl_bnd[3] + 1)
    for i in range(i0, i1):
        for j in range(j0, j1):
            extra[i, j] = 0.0
    for i in range(i0, i1):
        for j in range(j0, j1):
            if phi[i, j] != 0.0 or nodes[i, j, N_PV] == 0.0:
                continue
            work = nodes[i, j, N_PV] * (d[i, j, D_DUDZ] + d[i, j, D_DVDR] + d[i, j, D_HOOP])
            dep = 0.0
            for di in range(-1, 2):
                for dj in range(-1, 2):
                    ii, jj = i + di, j + dj
                    if (di != 0 or dj != 0) and i0 <= ii < i1 and j0 <= jj < j1 and phi[ii, jj] != 0.0:
                        dep += nodes[ii, jj, N_PV] / phi[ii, jj]
            if dep == 0.0:
                continue
            for di in range(-1, 2):
                for dj in range(-1, 2):
                    ii, jj = i + di, j + dj
                    if (di != 0 or dj != 0) and i0 <= ii < i1 and j0 <= jj < j1 and phi[ii, jj] != 0.0 \
                            and nodes[ii, jj, N_PV] != 0.0:
                        extra[ii, jj] += work / dep
    for i in range(i0, i1):
        for j in range(j0, j1):
            f = phi[i, j]
            if f != 1.0:
                d[i, j, D_DUDZ] *= f
                d[i, j, D_DVDR] *= f
                d[i, j, D_HOOP] *= f
            d[i, j, D_DUDZ] += extra[i, j]


# ---------------------------------------------------------------- the stage
class BodyStage:
    """The bodies of a run (Simulation.bodies; None in a deck without bodies, which runs none of this): the
    body table, this rank's node arrays (made again when the frame changes), and what the bodies received.

    Hooks: before_classes / after_classes in every scheme's deposit (schemes.Scheme._deposit); after_force,
    after_remap and after_divergence in the compatible scheme (schemes.CompatibleGas); particles in
    Simulation.advance, after the update and before the ledger's sums.
    ``step`` is this rank's [body, (J_Z, J_R, J_W)] of the step (summed over ranks with the ledger's sums;
    the ledger keeps the totals since t = 0)."""

    def __init__(self, setup):
        b = setup.bc
        self.reflect = tuple(b[side] != BC_OUTFLOW for side in ("z_lo", "z_hi", "r_lo", "r_hi"))
        self.table, self.verts = body_table(setup.bodies, setup.lo, setup.hi, self.reflect)
        self.nb = len(setup.bodies)
        self.step = np.zeros((self.nb, N_J))
        self.force = np.zeros((self.nb, 2))       # of the last grid stage: the force of the grid on each body
        self.shape = None
        self.src = np.zeros((256, 2), dtype=np.int64)
        self.coef = np.zeros((256, 2))

    def _frame(self, shape):
        if self.shape != shape:
            self.shape = shape
            self.bidx = np.full(shape, -1, dtype=np.int32)
            self.sd = np.zeros(shape)
            self.nrm = np.zeros(shape + (2,))
            self.first = np.zeros(shape, dtype=np.int64)
            self.last = np.zeros(shape, dtype=np.int64)
            self.fake = np.zeros(shape, dtype=np.int8)
            self.phi = np.ones(shape)
            self.extra = np.zeros(shape)

    def before_classes(self, sim):
        """Mark the body nodes at the grid stage's time and give them a mask (body_masks)."""
        self._frame(sim.cls.shape)
        self.box = mark_nodes(self.table, self.verts, sim.t, sim.geo, sim.ints, sim.bc, self.bidx, self.sd, self.nrm)
        body_masks(sim.nodes, self.bidx, self.box)

    def after_classes(self, sim, compat):
        """The body nodes' sources and values (find_sources, fill_body_nodes); the seed's pressure force."""
        dom = sim.dom
        self.refl_bnd = np.where(self.reflect, sim.bnd, -1)
        open_bnd = np.where(self.reflect, -1, sim.bnd)
        args = (sim.cls, self.bidx, self.sd, self.nrm, self.table, self.verts, sim.t, sim.geo, sim.ints, sim.bc,
                self.box, open_bnd, self.first, self.last)
        count = find_sources(*args, self.src, self.coef)
        if count > self.src.shape[0]:
            self.src = np.zeros((2 * count, 2), dtype=np.int64)
            self.coef = np.zeros((2 * count, 2))
            find_sources(*args, self.src, self.coef)
        own = np.array([dom.own_z[0], dom.own_z[1], dom.own_r[0], dom.own_r[1]], dtype=np.int64)
        self.own = own
        fill_body_nodes(sim.nodes, sim.cls, self.bidx, self.nrm, self.table, self.box, self.first, self.last,
                        self.src, self.coef, compat, self.fake)
        if compat:               # the full pressure-volume sums beside the bodies (its force: after_force)
            full_volume(sim.nodes, sim.cls, self.bidx, self.box, sim.setup.h, sim.r_node0, sim.setup.alpha,
                        self.refl_bnd, self.phi)
        else:
            seed_pressure(sim.nodes, sim.acc, self.bidx, self.box, own, sim.setup.h, self.force)

    def after_force(self, sim):
        """The compatible scheme's node force on the body nodes: the bodies'."""
        take_body_force(sim.nodes, sim.acc, self.bidx, self.box, self.own, self.fake, self.force)

    def after_remap(self, sim):
        """The compatible scheme's remapped node velocity U* at the body nodes: the body's."""
        rigid_velocity(sim.nodes, self.bidx, self.table, self.box, self.fake)

    def after_divergence(self, sim):
        """The compatible scheme's node divergence beside the bodies: scaled as full_volume says."""
        scale_divergence(sim.nodes, sim.acc, self.phi, self.box, self.refl_bnd, self.extra)

    def particles(self, sim, dt):
        """The particle stage on the new state (before the commit) at the time t + dt, and what this rank's
        particles and nodes gave each body in the step (self.step, flat: the ledger's sums take it)."""
        P = sim.P
        self.step[:] = 0.0
        particle_pass(P.f_new, P.n, sim.dest, self.table, self.verts, sim.t + dt, sim.setup.alpha, sim.local,
                      self.step)
        vz, vr = self.table[:, B_VZ], self.table[:, B_VR]
        self.step[:, J_Z] += dt * self.force[:, 0]
        self.step[:, J_R] += dt * self.force[:, 1]
        self.step[:, J_W] -= dt * (self.force[:, 0] * vz + self.force[:, 1] * vr)
        return self.step.ravel()

    def place(self, P, t):
        """Particles painted inside a body (a cell it covers in part, ppc > 1) go onto its surface."""
        return place_outside(P.f, P.n, self.table, self.verts, t)
