"""The energy-compatible form of the gas step (numerics.force = "compatible"; README Method note 9).

The seed's pair -- the force -grad pt / rho from node pressures sum w pt / sum w
(3.1)-(3.2), and the work -pt/rho divV dt of each particle (3.5) -- does not
conserve energy: the work of the force and the particles' pdV differ by
dt sum pt U . grad(sum w) wherever the particle count per node varies, which
creates heat in every expansion (the Sedov cores).  Here the force is derived
from the work instead, so that the two are exact adjoints:

1. particle_to_grid deposits P = sum w V pt (V = M / rho) and the node mass
   m = sum w M; node_force (nodes.py) gives F = D^T P, D the node divergence
   (central, one-sided at free nodes, + alpha V/r), and a = F / m.
2. ``velocity_update``: each particle takes a_p = sum w a (seed 3.4 weights),
   U1 = Us + dt a_p (Us = U, or the node velocity Ut on a smoothing step, seed
   3.6), and deposits its momentum M U* with U* = (1 - theta) Us + theta U1.
3. The node velocity U* = sum w M U* / m (the simulation exchanges it like the
   node values) and its divergence D U* (``node_divergence``).
4. ``compatible_update``: divV = sum w (D U*), rho1, e1 = es - pt/rho divV dt,
   q, the move with U1.

Then sum_p M a_p . U*_p = sum_nodes F . U* = -sum_nodes P (D U*), i.e. the work
done on the particles equals the pdV they lose, and the kinetic energy's change
dt M a_p . (Us + U1)/2 differs from it by (theta - 1/2) dt^2 M |a_p|^2, which
each particle gets back as heat.  On a smoothing step the kinetic energy that
the averaging removes, Kt - |Ut|^2/2 >= 0, goes to heat as in the seed.  So
energy is conserved to round-off.  theta = 1 (the divergence of the velocity
after the step) keeps the pair symplectic (stable to CFL 1); the node velocity
is a mass average of particle velocities, so a node that a particle barely
touches does not get a wild velocity from a / m (the instability of taking
divV from U + dt a at nodes of small mass).
"""
from numba import njit

from ..fields import F_E, F_M, F_Q, F_R, F_RHO, F_U, F_V, F_Z
from ..materials.eos import floor_energy
from . import (CONTACT, D_DPTDR, D_DPTDZ, D_DUDZ, D_DVDR, D_HOOP, D_U1, D_V1, G, N_K, N_M, N_NR, N_NZ, N_PT, N_U,
               N_V, VACUUM)
from .contacts import contact_terms, normal_projection, paid_projection
from .footprint import footprint, n_sub, reflecting, sub_cell, node_r
from .nodes import _velocity_derivative
from .sensor import GATE_SMOOTHING, GATE_VISCOSITY, viscosity_gate
from .solid import R_DUDR, R_DVDZ, solid_update, store_solid
from .update import _store, gated_start, reset_ledger, smoothed_start, viscosity
from . import GEO_H, SHP_LROW


@njit(cache=True)
def velocity_update(f, f_new, mat, eos_kind, eos_par, n, d, nodes, geo, ints, dt, smooth, theta, bc, cls, sliding,
                    sep, shp, gate, chi, mom):
    """U1 = Us - dt * (sum w slot), the slots holding -a (nodes.node_force); f_new gets U1, V1 and the
    heat-corrected es in its U, V, E rows; mom[:, k] the momentum M U* that deposit_momentum sums (see the module).
    sliding (runs with contacts): at CONTACT nodes the seed's (4.1)-(4.2) velocity for the smoothing, and
    the normal velocity after the step that of the node, U + dt a (step/contacts.py, as in the seed's form).
    gate (numerics.sensor): the smoothing is gated node by node by the shock sensor chi (update.gated_start)."""
    refl = reflecting(bc)
    for k in range(n):
        M = f[F_M, k]
        fp = footprint(f, k, geo, shp)
        z, r = f[F_Z, k], f[F_R, k]
        ns = n_sub(fp)
        ws = 1.0 / ns
        az = 0.0
        ar = 0.0
        Ut = 0.0
        Vt = 0.0
        Kt = 0.0
        U = f[F_U, k]
        V = f[F_V, k]
        azz = 0.0       # contacts: sum w N N^T and sum w un N of the contact nodes (contacts.normal_projection)
        azr = 0.0
        arr = 0.0
        bz = 0.0
        br = 0.0
        gchi = 0.0      # the sensor (gate): sum w chi
        for s in range(ns):
            li, lj, fz, fr, sgz, sgr, rs = sub_cell(z, r, s, fp, geo, ints, refl, shp)
            gz = 0.0
            gr = 0.0
            uz = 0.0
            vr = 0.0
            for a in range(2):
                wz = ws * (fz if a == 1 else 1.0 - fz)
                for b in range(2):
                    w = wz * (fr if b == 1 else 1.0 - fr)
                    ia, jb = li + a, lj + b
                    gz += w * d[ia, jb, D_DPTDZ]
                    gr += w * d[ia, jb, D_DPTDR]
                    if sliding and cls[ia, jb] == CONTACT:
                        Nz, Nr = nodes[ia, jb, N_NZ], nodes[ia, jb, N_NR]
                        un = ((nodes[ia, jb, N_U] - dt * d[ia, jb, D_DPTDZ]) * Nz
                              + (nodes[ia, jb, N_V] - dt * d[ia, jb, D_DPTDR]) * Nr)
                        cu, cv, ck, c1, c2, c3, c4, c5 = contact_terms(w, nodes[ia, jb, N_U], nodes[ia, jb, N_V],
                                                                       Nz, Nr, un, nodes[ia, jb, N_PT], sep[ia, jb] == 2,
                                                                       U, V, sgz, sgr)
                        uz += cu
                        vr += cv
                        Kt += ck
                        azz += c1
                        azr += c2
                        arr += c3
                        bz += c4
                        br += c5
                    elif sliding and cls[ia, jb] == VACUUM:      # a separated node (contacts.py): its own
                        uz += w * sgz * U
                        vr += w * sgr * V
                        Kt += w * 0.5 * (U * U + V * V)
                    elif smooth:        # the node velocities are read on a smoothing step only (smoothed_start)
                        wg = w
                        if chi is not None and gate & GATE_SMOOTHING:    # chi = 1 at contact, separated nodes
                            wg *= chi[ia, jb]
                        uz += wg * nodes[ia, jb, N_U]
                        vr += wg * nodes[ia, jb, N_V]
                        Kt += wg * nodes[ia, jb, N_K]
                    if chi is not None:
                        gchi += w * chi[ia, jb]
            az -= sgz * gz
            ar -= sgr * gr
            Ut += sgz * uz
            Vt += sgr * vr
        if chi is not None and gate & GATE_SMOOTHING and smooth:
            Us, Vs, es = gated_start(U, V, f[F_E, k], Ut, Vt, Kt, gchi)
        else:
            Us, Vs, es = smoothed_start(smooth, U, V, f[F_E, k], Ut, Vt, Kt)
        U1 = Us + dt * az
        V1 = Vs + dt * ar
        heat = 0.0
        if azz + arr > 0.0:        # beside a contact node: its normal velocity (contacts.py), as far as the
            Uf, Vf, _ = normal_projection(U1, V1, azz, azr, arr, bz, br)    # particle's own e, down to its
            m = mat[k]                                                       # floor, pays for it
            U1, V1, heat = paid_projection(U1, V1, Uf, Vf, es - floor_energy(eos_kind[m], eos_par[m], f[F_RHO, k]))
        f_new[F_U, k] = U1
        f_new[F_V, k] = V1
        f_new[F_E, k] = es + heat + (theta - 0.5) * dt * dt * (az * az + ar * ar)
        # the momentum of U*, which deposit_momentum puts on the nodes
        mom[0, k] = M * ((1.0 - theta) * Us + theta * U1)
        mom[1, k] = M * ((1.0 - theta) * Vs + theta * V1)


@njit(cache=True)
def deposit_momentum(f, mom, n, order, geo, ints, bc, shp, d):
    """d[..., D_U1 / D_V1] = sum w M U* (mom, from velocity_update; the neighbours' copies get theirs from their
    owners, domain/ghosts.send_values), by the same weights and mirror signs as the force was read, over the
    particles in order[:n] (step/order.py)."""
    refl = reflecting(bc)
    d[:, :, D_U1] = 0.0
    d[:, :, D_V1] = 0.0
    for kk in range(n):
        k = order[kk]
        fp = footprint(f, k, geo, shp)
        z, r = f[F_Z, k], f[F_R, k]
        ns = n_sub(fp)
        ws = 1.0 / ns
        Uw, Vw = mom[0, k], mom[1, k]
        for s in range(ns):
            li, lj, fz, fr, sgz, sgr, rs = sub_cell(z, r, s, fp, geo, ints, refl, shp)
            uw, vw = sgz * Uw, sgr * Vw
            for a in range(2):
                wz = ws * (fz if a == 1 else 1.0 - fz)
                for b in range(2):
                    w = wz * (fr if b == 1 else 1.0 - fr)
                    d[li + a, lj + b, D_U1] += w * uw
                    d[li + a, lj + b, D_V1] += w * vw


@njit(cache=True)
def remap_velocity(d, nodes):
    """Node velocity U* = sum w M U* / m into the nodes' U, V slots (m = sum w M, the N_M slot)."""
    nz, nr = d.shape[0], d.shape[1]
    for i in range(nz):
        for j in range(nr):
            m = nodes[i, j, N_M]
            if m > 0.0:
                nodes[i, j, N_U] = d[i, j, D_U1] / m
                nodes[i, j, N_V] = d[i, j, D_V1] / m
            else:
                nodes[i, j, N_U] = 0.0
                nodes[i, j, N_V] = 0.0


@njit(cache=True)
def node_divergence(nodes, cls, inv_h, d, r_node0, h, alpha):
    """dU/dz, dV/dr (central, one-sided at free nodes, seed 3.2-3.3) and the hoop part of the node
    velocity U*'s divergence: (r V)'/r - dV/dr by the same stencil in flux form (dV/dr on the axis) --
    the operator D whose adjoint node_force applies to P.
    Returns the largest |dU/dz| + |dV/dr| + |alpha V/r| over the nodes the rank's particles use."""
    nz, nr = cls.shape
    max_div = 0.0
    for i in range(1, nz - 1):
        for j in range(1, nr - 1):
            c = cls[i, j]
            dudz = _velocity_derivative(nodes[i - 1, j, N_U], nodes[i, j, N_U], nodes[i + 1, j, N_U],
                                        cls[i - 1, j], c, cls[i + 1, j], inv_h)
            dvdr = _velocity_derivative(nodes[i, j - 1, N_V], nodes[i, j, N_V], nodes[i, j + 1, N_V],
                                        cls[i, j - 1], c, cls[i, j + 1], inv_h)
            hoop = 0.0
            if alpha != 0.0:      # (r V)' / r in flux form (node_force), its limit 2 dV/dr on the axis
                rj = node_r(r_node0, j, h)
                if rj > 0.5 * h:
                    hoop = _velocity_derivative((rj - h) * nodes[i, j - 1, N_V], rj * nodes[i, j, N_V],
                                                (rj + h) * nodes[i, j + 1, N_V], cls[i, j - 1], c, cls[i, j + 1],
                                                inv_h) / rj - dvdr
                else:
                    hoop = dvdr
            d[i, j, D_DUDZ] = dudz
            d[i, j, D_DVDR] = dvdr
            d[i, j, D_HOOP] = hoop
            if G <= i < nz - G and G <= j < nr - G and c != VACUUM:
                div = abs(dudz) + abs(dvdr) + abs(hoop)
                if div > max_div:
                    max_div = div
    return max_div


@njit(cache=True)
def compatible_update(f, f_new, mat, e_min, n, pres, sound, d, geo, ints, dt, B, B2, bc, dest, ledger, solid, s_row,
                      shear, spar, t_row, a_s0, shp, gate, chi):
    """divV = sum w (D U*), rho1 = rho / (1 + divV dt), e1 = es - (p + q)/rho divV dt, q1, and the move
    z1 = z + U1 dt with U1, es from velocity_update (in f_new).  solid (runs with strength): also dU/dr, dV/dz
    of U* (solid.shear_rates, a_s0 on), the deviator's stress power with the same V = M / rho as its deposit
    (so that it is the work of solid.deviator_node_force), and the deviator, eps_p, T and the shape as in the
    seed's update (solid.solid_update).  gate (numerics.sensor): the linear viscosity is B times the shock sensor
    chi at the particle (step/sensor.py).  Returns as grid_to_particle_update."""
    h = geo[GEO_H]
    l_row = int(shp[SHP_LROW]) if shp is not None else -1
    reset_ledger(ledger)
    nbad = 0
    first_bad = -1
    n_leave = 0
    refl = reflecting(bc)
    for k in range(n):
        z = f[F_Z, k]
        r = f[F_R, k]
        rho = f[F_RHO, k]
        M = f[F_M, k]
        fp = footprint(f, k, geo, shp)
        ns = n_sub(fp)
        ws = 1.0 / ns
        dUdz = 0.0
        dVdr = 0.0
        hoop = 0.0
        dUdr = 0.0
        dVdz = 0.0
        gchi = 0.0
        for s in range(ns):
            li, lj, fz, fr, sgz, sgr, rs = sub_cell(z, r, s, fp, geo, ints, refl, shp)
            sh = 0.0
            sv = 0.0
            for a in range(2):
                wz = ws * (fz if a == 1 else 1.0 - fz)
                for b in range(2):
                    w = wz * (fr if b == 1 else 1.0 - fr)
                    dUdz += w * d[li + a, lj + b, D_DUDZ]
                    dVdr += w * d[li + a, lj + b, D_DVDR]
                    hoop += w * d[li + a, lj + b, D_HOOP]
                    if chi is not None:
                        gchi += w * chi[li + a, lj + b]
                    if solid:
                        sh += w * d[li + a, lj + b, a_s0 + R_DUDR]
                        sv += w * d[li + a, lj + b, a_s0 + R_DVDZ]
            if solid:      # odd under either reflection, as the deposit's S^zr
                dUdr += sgz * sgr * sh
                dVdz += sgz * sgr * sv
        divV = dUdz + dVdr + hoop
        U1 = f_new[F_U, k]
        V1 = f_new[F_V, k]
        rho1 = rho / (1.0 + divV * dt)
        e1 = f_new[F_E, k] - (pres[k] + f[F_Q, k]) / rho * divV * dt
        szz = srr = szr = eps = T = lz = lr = 0.0
        if solid:
            de, szz, srr, szr, eps, T, lz, lr = solid_update(f, k, mat[k], s_row, t_row, l_row, shear, spar, dUdz,
                                                             dVdr, dUdr, dVdz, hoop, divV, rho, rho1, dt)
            e1 += de
        Bq = B
        if chi is not None and gate & GATE_VISCOSITY:
            Bq = B * viscosity_gate(gchi, h, dUdz + dVdr, sound[k])
        q1 = viscosity(rho, rho1, sound[k], h, dUdz + dVdr, Bq, B2)
        bad, gone, odd = _store(f_new, k, z + U1 * dt, r + V1 * dt, U1, V1, rho1, e1, q1, M, e_min[mat[k]], geo,
                                bc, dest, ledger)
        if solid:
            store_solid(f_new, k, s_row, t_row, l_row, szz, srr, szr, eps, T, lz, lr, odd)
        if bad:
            if nbad == 0:
                first_bad = k
            nbad += 1
        n_leave += gone
    return nbad, first_bad, n_leave
