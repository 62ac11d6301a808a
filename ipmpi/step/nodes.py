"""Node values, node classes, grid boundary conditions and node derivatives
(seed stages I-III; METHOD.md sections 3 and 8)."""
import numpy as np
from numba import njit

from ..deck import BC_OUTFLOW
from . import (A_W, A_WM, A_WMK, A_WMU, A_WMV, A_WPT, A_WPV, A_WVOL, CONTACT, D_DPTDR, D_DPTDZ, D_DUDZ,
               D_DVDR, D_U1, D_V1, FREE, G, INTERIOR, N_K, N_M, N_MASK, N_PT, N_PV, N_RHO, N_U, N_V, SIDE_RHI,
               SIDE_RLO, SIDE_ZHI, SIDE_ZLO, VACUUM)
from .footprint import node_r


@njit(cache=True)
def node_values(acc, mask, nodes, compat):
    """pt = sum w pt / sum w (seed 3.1); U, V = momentum / mass (METHOD.md 3); K likewise by mass;
    rho = sum w M / sum w V; the mass m = sum w M.  compat (compatible force, see node_force): also
    the pressure-volume sum P = sum w V pt into N_PV.  Every slot means the same in both forms."""
    nz, nr = mask.shape
    for i in range(nz):
        for j in range(nr):
            w, wm = acc[i, j, A_W], acc[i, j, A_WM]
            nodes[i, j, N_PT] = acc[i, j, A_WPT] / w if w > 0.0 else 0.0
            if compat:
                nodes[i, j, N_PV] = acc[i, j, A_WPV]
                nodes[i, j, N_M] = wm
            if wm > 0.0:
                nodes[i, j, N_U] = acc[i, j, A_WMU] / wm
                nodes[i, j, N_V] = acc[i, j, A_WMV] / wm
                nodes[i, j, N_K] = acc[i, j, A_WMK] / wm
                nodes[i, j, N_RHO] = wm / acc[i, j, A_WVOL]
            else:
                nodes[i, j, N_RHO] = 0.0
                nodes[i, j, N_U] = 0.0
                nodes[i, j, N_V] = 0.0
                nodes[i, j, N_K] = 0.0
            nodes[i, j, N_MASK] = float(mask[i, j])


@njit(cache=True)
def fill_boundary_ghosts(nodes, axis, side, kind, b, odd):
    """Ghost nodes beyond a grid boundary at local node index b (METHOD.md section 8).

    Wall and axis: reflection, the normal velocity antisymmetric and zero on the
    boundary nodes, and slot ``odd`` (the solid's S^zr, odd under either reflection; -1: none)
    antisymmetric and zero on the boundary nodes too. Outflow: linear extrapolation of pt, U, V; classes copied.
    side = -1 for the low boundary, +1 for the high one; axis 0 is z, 1 is r.
    (A kernel: as numpy slices it cost 70 us a call, most of a small run's step.)
    """
    nz, nr, nf = nodes.shape
    normal = N_U if axis == 0 else N_V
    n_t = nr if axis == 0 else nz          # nodes along the boundary
    if kind == BC_OUTFLOW:
        for g in range(1, G + 1):
            i1, i0, im = b + side * g, b + side * (g - 1), b + side * (g - 2)
            for t in range(n_t):
                for s in range(nf):
                    if s == N_MASK:
                        continue
                    if axis == 0:
                        nodes[i1, t, s] = 2.0 * nodes[i0, t, s] - nodes[im, t, s]
                    else:
                        nodes[t, i1, s] = 2.0 * nodes[t, i0, s] - nodes[t, im, s]
                if axis == 0:
                    nodes[i1, t, N_MASK] = nodes[b, t, N_MASK]
                else:
                    nodes[t, i1, N_MASK] = nodes[t, b, N_MASK]
    else:
        for t in range(n_t):
            if axis == 0:
                nodes[b, t, normal] = 0.0
                if odd >= 0:
                    nodes[b, t, odd] = 0.0
            else:
                nodes[t, b, normal] = 0.0
                if odd >= 0:
                    nodes[t, b, odd] = 0.0
        for g in range(1, G + 1):
            dst, src = b + side * g, b - side * g
            for t in range(n_t):
                for s in range(nf):
                    if axis == 0:
                        nodes[dst, t, s] = nodes[src, t, s]
                    else:
                        nodes[t, dst, s] = nodes[t, src, s]
                if axis == 0:
                    nodes[dst, t, normal] = -nodes[dst, t, normal]
                    if odd >= 0:
                        nodes[dst, t, odd] = -nodes[dst, t, odd]
                else:
                    nodes[t, dst, normal] = -nodes[t, dst, normal]
                    if odd >= 0:
                        nodes[t, dst, odd] = -nodes[t, dst, odd]


@njit(cache=True)
def classify_nodes(nodes, cls):
    """Node classes (seed Fig. 3.3, METHOD.md 10: the 8 surrounding nodes), then
    pt = 0 on free and vacuum nodes (gas: the free surface carries no pressure)."""
    nz, nr = cls.shape
    for i in range(nz):
        for j in range(nr):
            m = np.int64(nodes[i, j, N_MASK])
            if m == 0:
                cls[i, j] = VACUUM
                continue
            edge = i == 0 or j == 0 or i == nz - 1 or j == nr - 1
            free = False
            if not edge:
                for di in range(-1, 2):
                    for dj in range(-1, 2):
                        if nodes[i + di, j + dj, N_MASK] == 0.0:
                            free = True
            if free:
                cls[i, j] = FREE
            elif m & (m - 1):
                cls[i, j] = CONTACT
            else:
                cls[i, j] = INTERIOR
    # pt = 0 after all classes are known (the classes read the masks, never pt); the compatible
    # force's pressure-volume sums N_PV of free nodes are kept: their partial sums are the free surface
    for i in range(nz):
        for j in range(nr):
            if cls[i, j] == FREE or cls[i, j] == VACUUM:
                nodes[i, j, N_PT] = 0.0


@njit(cache=True, inline="always")
def toward(Am, A0, Ap, has_m, has_p, inv_h):
    """The derivative at a node from its neighbours' values: central where both neighbours count, one-sided
    toward the one that does, 0 where neither does (seed 3.3; contacts.material_derivatives uses it too)."""
    if has_m and has_p:
        return 0.5 * (Ap - Am) * inv_h
    if has_p:
        return (Ap - A0) * inv_h
    if has_m:
        return (A0 - Am) * inv_h
    return 0.0


@njit(cache=True, inline="always")
def _velocity_derivative(Am, A0, Ap, cm, c, cp, inv_h):
    """Central difference inside; at a free node one-sided toward the material (seed 3.3)."""
    if c != FREE:
        return 0.5 * (Ap - Am) * inv_h
    return toward(Am, A0, Ap, cm != VACUUM, cp != VACUUM, inv_h)


@njit(cache=True, inline="always")
def _div_measure(dudz, dvdr, v, r, h, alpha):
    """|dU/dz| + |dV/dr| (+ alpha |V/r|, or alpha |dV/dr| on the axis), for the |divV| dt limit."""
    div = abs(dudz) + abs(dvdr)
    if alpha != 0.0:
        div += alpha * (abs(v) / r if r > 0.5 * h else abs(dvdr))
    return div


@njit(cache=True)
def pressure_gradient(nodes, cls, inv_h, d, r_node0, h, alpha, gradient):
    """dpt/dz, dpt/dr by central differences (seed 3.2); not if `gradient` is false (the compatible
    form's node_force fills those slots), when only the divergence measure below is wanted.

    Returns the largest |dU/dz| + |dV/dr| + alpha |V/r| of the current node
    velocities over the nodes that the rank's particles use, for the time-step
    limit on |divV| dt (METHOD.md 3).  r_node0 = (r_lo, j0) gives the r of local node row j (footprint.node_r).
    """
    nz, nr = cls.shape
    max_div = 0.0
    for i in range(1, nz - 1):
        for j in range(1, nr - 1):
            if gradient:
                d[i, j, D_DPTDZ] = 0.5 * (nodes[i + 1, j, N_PT] - nodes[i - 1, j, N_PT]) * inv_h
                d[i, j, D_DPTDR] = 0.5 * (nodes[i, j + 1, N_PT] - nodes[i, j - 1, N_PT]) * inv_h
            c = cls[i, j]
            if G <= i < nz - G and G <= j < nr - G and c != VACUUM:
                dudz = _velocity_derivative(nodes[i - 1, j, N_U], nodes[i, j, N_U], nodes[i + 1, j, N_U],
                                            cls[i - 1, j], c, cls[i + 1, j], inv_h)
                dvdr = _velocity_derivative(nodes[i, j - 1, N_V], nodes[i, j, N_V], nodes[i, j + 1, N_V],
                                            cls[i, j - 1], c, cls[i, j + 1], inv_h)
                div = _div_measure(dudz, dvdr, nodes[i, j, N_V], node_r(r_node0, j, h), h, alpha)
                if div > max_div:
                    max_div = div
    return max_div


@njit(cache=True)
def velocity_divergence(nodes, cls, inv_h, d, dt, r_node0, h, alpha):
    """dU/dz, dV/dr of the node velocity after the step (seed 3.2 inside, 3.3 at free nodes).

    The seed's (3.5) takes divV from the old velocities, which makes the
    acoustic part of the step forward Euler and unstable (each mode grows by
    sqrt(1 + (c dt / h)^2) per step; the Sedov energy grew tenfold).  Taking it
    from U + dt a, a = -grad pt / rho at the nodes, makes the pair symplectic
    Euler, stable up to CFL 1 (README "Method notes").  Also stores V after the
    step (D_V1) for the alpha V/r term.  Needs ``pressure_gradient`` first.
    Returns the largest |dU/dz| + |dV/dr| (+ alpha |V/r|) of it over the nodes the
    rank's particles use, so that the caller can shorten dt if it grew too large.
    """
    nz, nr = cls.shape
    max_div = 0.0
    # the node velocity after the step, U + dt a with a = -grad pt / rho_node (0 at vacuum nodes)
    for i in range(1, nz - 1):
        for j in range(1, nr - 1):
            rho = nodes[i, j, N_RHO]
            if rho > 0.0:
                f = dt / rho
                d[i, j, D_U1] = nodes[i, j, N_U] - f * d[i, j, D_DPTDZ]
                d[i, j, D_V1] = nodes[i, j, N_V] - f * d[i, j, D_DPTDR]
            else:
                d[i, j, D_U1] = 0.0
                d[i, j, D_V1] = 0.0
    # (scalars, not row views: a write through a view made every later read reload; 4x slower)
    for i in range(2, nz - 2):
        for j in range(2, nr - 2):
            c = cls[i, j]
            dudz = _velocity_derivative(d[i - 1, j, D_U1], d[i, j, D_U1], d[i + 1, j, D_U1],
                                        cls[i - 1, j], c, cls[i + 1, j], inv_h)
            dvdr = _velocity_derivative(d[i, j - 1, D_V1], d[i, j, D_V1], d[i, j + 1, D_V1],
                                        cls[i, j - 1], c, cls[i, j + 1], inv_h)
            d[i, j, D_DUDZ] = dudz
            d[i, j, D_DVDR] = dvdr
            if G <= i < nz - G and G <= j < nr - G and c != VACUUM:
                div = _div_measure(dudz, dvdr, d[i, j, D_V1], node_r(r_node0, j, h), h, alpha)
                if div > max_div:
                    max_div = div
    return max_div


@njit(cache=True, inline="always")
def _velocity_coefficients(cm, c, cp, inv_h):
    """The weights (on A[-1], A[0], A[+1]) of _velocity_derivative, a linear map of the node values."""
    if c != FREE:
        return -0.5 * inv_h, 0.0, 0.5 * inv_h
    has_m = cm != VACUUM
    has_p = cp != VACUUM
    if has_m and has_p:
        return -0.5 * inv_h, 0.0, 0.5 * inv_h
    if has_p:
        return 0.0, -inv_h, inv_h
    if has_m:
        return -inv_h, inv_h, 0.0
    return 0.0, 0.0, 0.0


@njit(cache=True, inline="always")
def _adjoint_weight(cm, c0, cp, s, kk, b_lo, b_hi, inv_h, fm, f0, fp, even_lo, even_hi):
    """The weight of A[kk - s] in the derivative at node kk (_velocity_coefficients, each times its
    factor f), with the ghost beyond a physical boundary at kk written out: A[b-1] = -A[b+1] (the normal
    velocity at a wall or the axis, A[b] = 0 there) or 2 A[b] - A[b+1] (outflow) -- one form serves both --,
    and A[b-1] = A[b+1] where even_lo (a wall's tangential velocity, fill_boundary_ghosts); likewise at the
    high side."""
    am, a0, ap = _velocity_coefficients(cm, c0, cp, inv_h)
    am *= fm
    a0 *= f0
    ap *= fp
    if kk == b_lo:
        if even_lo:
            ap += am
        else:
            ap, a0 = ap - am, a0 + 2.0 * am
        am = 0.0
    elif kk == b_hi:
        if even_hi:
            am += ap
        else:
            am, a0 = am - ap, a0 + 2.0 * ap
        ap = 0.0
    if s == -1:
        return ap
    if s == 0:
        return a0
    return am


@njit(cache=True)
def node_force(nodes, cls, d, inv_h, r_node0, h, alpha, bnd, bc):
    """Node acceleration compatible with the particles' pdV work (step/compatible.py; README Method note 9).

    With P = sum w V pt on the nodes (particle_to_grid, compatible mode) the particles' work in a step
    is -dt sum_nodes P (D . U*), D the node divergence of compatible.node_divergence (central, one-sided
    at free nodes as in seed 3.3, + the hoop term).  The force that does exactly this work is the adjoint F = D^T P:
        F_z[i, j] = sum over i' = i-1, i, i+1 of P[i', j] * (weight of U[i, j] in dU/dz at [i', j]),
    likewise F_r, with the radial divergence in flux form (r V)' / r in axisymmetric geometry; a = F / m,
    m = sum w M.  The flux form makes F vanish in a gas at rest at uniform pressure also beside the
    axis (with dV/dr + V/r it pushed the nodes next to the axis outward by p h^2 / 2).
    In the interior F = -(P[i+1] - P[i-1]) / 2h, the seed's central gradient of a pressure sum.
    Stores -a in the pressure-gradient slots (compatible.velocity_update reads them).
    bnd: local index of the [z_lo, z_hi, r_lo, r_hi] physical boundary nodes, -1 where the rank has none.
    """
    nz, nr = cls.shape
    bz_lo, bz_hi, br_lo, br_hi = bnd[SIDE_ZLO], bnd[SIDE_ZHI], bnd[SIDE_RLO], bnd[SIDE_RHI]
    # one pass, rows in memory order (the lines-per-axis form was 8x slower: strided along z)
    for i in range(nz):
        for j in range(nr):
            Fz = 0.0
            Fr = 0.0
            m = nodes[i, j, N_M]         # node mass sum w M
            if not (2 <= i < nz - 2 and 2 <= j < nr - 2 and m > 0.0):
                d[i, j, D_DPTDZ] = 0.0
                d[i, j, D_DPTDR] = 0.0
                continue
            # the common case: no free node, no physical boundary and not the axis in the stencil (central weights)
            if (cls[i - 1, j] != FREE and cls[i, j] != FREE and cls[i + 1, j] != FREE and cls[i, j - 1] != FREE
                    and cls[i, j + 1] != FREE and i - 1 > bz_lo and (bz_hi < 0 or i + 1 < bz_hi)
                    and j - 1 > br_lo and (br_hi < 0 or j + 1 < br_hi)
                    and (alpha == 0.0 or node_r(r_node0, j - 1, h) > 0.5 * h)):
                Fz = 0.5 * inv_h * (nodes[i - 1, j, N_PV] - nodes[i + 1, j, N_PV])
                if alpha != 0.0:
                    rj = node_r(r_node0, j, h)
                    Fr = 0.5 * inv_h * rj * (nodes[i, j - 1, N_PV] / (rj - h) - nodes[i, j + 1, N_PV] / (rj + h))
                else:
                    Fr = 0.5 * inv_h * (nodes[i, j - 1, N_PV] - nodes[i, j + 1, N_PV])
                d[i, j, D_DPTDZ] = -Fz / m
                d[i, j, D_DPTDR] = -Fr / m
                continue
            for s in range(-1, 2):
                # F_z: the weight of U[i, j] in dU/dz at [i + s, j]
                kk = i + s
                Pk = nodes[kk, j, N_PV]
                if Pk != 0.0 and not (bz_lo >= 0 and kk < bz_lo) and not (bz_hi >= 0 and kk > bz_hi):
                    Fz += Pk * _adjoint_weight(cls[kk - 1, j], cls[kk, j], cls[kk + 1, j], s, kk, bz_lo, bz_hi,
                                               inv_h, 1.0, 1.0, 1.0, False, False)
                # F_r: the weight of V[i, j] in the radial part of the divergence at [i, j + s]
                kk = j + s
                Pk = nodes[i, kk, N_PV]
                if Pk != 0.0 and not (br_lo >= 0 and kk < br_lo) and not (br_hi >= 0 and kk > br_hi):
                    fm, f0, fp = 1.0, 1.0, 1.0
                    if alpha != 0.0:
                        # flux form (r V)' / r, and 2 dV/dr on the axis (compatible.node_divergence)
                        rkk = node_r(r_node0, kk, h)
                        if rkk < 0.5 * h:
                            fm, f0, fp = 2.0, 2.0, 2.0
                        else:
                            fm, fp = (rkk - h) / rkk, (rkk + h) / rkk
                    Fr += Pk * _adjoint_weight(cls[i, kk - 1], cls[i, kk], cls[i, kk + 1], s, kk, br_lo, br_hi,
                                               inv_h, fm, f0, fp, False, False)
            d[i, j, D_DPTDZ] = -Fz / m       # stored as -a
            d[i, j, D_DPTDR] = -Fr / m
    hold_walls(d, bnd, bc)


@njit(cache=True)
def hold_walls(d, bnd, bc):
    """Walls and the axis: no normal acceleration (the -a slots D_DPTDZ, D_DPTDR) on the boundary nodes, whose
    normal velocity is held at 0 (fill_boundary_ghosts); then sum_p M a_p . U*_p = sum_nodes F . U* holds there
    too (node_force, solid.deviator_node_force)."""
    nz, nr = d.shape[0], d.shape[1]
    for axis in range(2):
        n_t = nr if axis == 0 else nz
        slot = D_DPTDZ if axis == 0 else D_DPTDR
        for side in range(2):
            b = bnd[2 * axis + side]
            if b < 0 or bc[2 * axis + side] == BC_OUTFLOW:
                continue
            for t in range(n_t):
                if axis == 0:
                    d[b, t, slot] = 0.0
                else:
                    d[t, b, slot] = 0.0
