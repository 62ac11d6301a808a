"""Stage III: grid to particle (seed 3.4) and the particle update (seed 3.5, 3.6;
METHOD.md section 3), with the rigid-wall, axis and outflow treatment of particles."""
import math

import numpy as np

from numba import njit

from ..deck import BC_OUTFLOW
from ..fields import F_E, F_M, F_Q, F_R, F_RHO, F_U, F_V, F_Z
from . import CONTACT, D_DPTDR, D_DPTDZ, D_DUDZ, D_DVDR, D_U1, D_V1, N_K, N_NR, N_NZ, N_PT, N_U, N_V, VACUUM
from .contacts import CONTACT_RATIO, contact_heat, contact_terms, material_derivatives, normal_projection
from .sensor import GATE_SMOOTHING, GATE_VISCOSITY, viscosity_gate
from .solid import R_DUDR, R_DVDZ, solid_update, store_solid
from .footprint import acting_density, footprint, n_sub, reflecting, sub_cell
from . import GEO_ALPHA, GEO_H, SHP_LROW, GEO_R0, GEO_RHI, GEO_Z0, GEO_ZHI, SIDE_RHI, SIDE_RLO, SIDE_ZHI, SIDE_ZLO

# ledger slots filled by the update: N_SUM sums (the caller takes global sums), then two minima
L_MASS, L_MZ, L_MR, L_IE, L_KE, L_OUT_MASS, L_OUT_MZ, L_OUT_MR, L_OUT_IE, L_OUT_KE = range(10)
N_SUM = 10
L_MIN_RHO, L_MIN_E = 10, 11      # smallest rho and e of the particles that stay (global minimum by the caller)
N_LEDGER = 12
KEEP, LEAVE = 0, 1


@njit(cache=True, inline="always")
def _wall(x, u, lo, hi, bc_lo, bc_hi):
    """Reflect a particle that crossed a wall or the axis; flag one that left by an outflow.
    Returns (x, u, gone, mirrored)."""
    gone = False
    mirrored = False
    if x < lo:
        if bc_lo == BC_OUTFLOW:
            gone = True
        else:
            x = 2.0 * lo - x
            u = -u
            mirrored = True
    elif x > hi:
        if bc_hi == BC_OUTFLOW:
            gone = True
        else:
            x = 2.0 * hi - x
            u = -u
            mirrored = True
    return x, u, gone, mirrored


@njit(cache=True, inline="always")
def _store(f_new, k, z1, r1, U1, V1, rho1, e1, q1, M, emin, geo, bc, dest, ledger):
    """Walls and outflow (particles), the new state into f_new, the ledger sums.
    Returns (is the new state bad: rho <= 0, e below the material's emin, or not finite;
    1 if the particle left by an outflow else 0; was it mirrored across an odd number of walls -- a field
    odd under both reflections, the solid's S^zr, then changes sign)."""
    z1, U1, gone_z, mz = _wall(z1, U1, geo[GEO_Z0], geo[GEO_ZHI], bc[SIDE_ZLO], bc[SIDE_ZHI])
    r1, V1, gone_r, mr = _wall(r1, V1, geo[GEO_R0], geo[GEO_RHI], bc[SIDE_RLO], bc[SIDE_RHI])
    odd = mz != mr
    f_new[F_Z, k] = z1
    f_new[F_R, k] = r1
    f_new[F_U, k] = U1
    f_new[F_V, k] = V1
    f_new[F_RHO, k] = rho1
    f_new[F_E, k] = e1
    f_new[F_Q, k] = q1
    f_new[F_M, k] = M
    bad = not (rho1 > 0.0 and e1 >= emin and math.isfinite(e1) and math.isfinite(U1)
               and math.isfinite(V1) and math.isfinite(q1))
    ke = 0.5 * M * (U1 * U1 + V1 * V1)
    if gone_z or gone_r:
        dest[k] = LEAVE
        ledger[L_OUT_MASS] += M
        ledger[L_OUT_MZ] += M * U1
        ledger[L_OUT_MR] += M * V1
        ledger[L_OUT_IE] += M * e1
        ledger[L_OUT_KE] += ke
        return bad, 1, odd
    dest[k] = KEEP
    ledger[L_MASS] += M
    ledger[L_MZ] += M * U1
    ledger[L_MR] += M * V1
    ledger[L_IE] += M * e1
    ledger[L_KE] += ke
    if rho1 < ledger[L_MIN_RHO]:
        ledger[L_MIN_RHO] = rho1
    if e1 < ledger[L_MIN_E]:
        ledger[L_MIN_E] = e1
    return bad, 0, odd


@njit(cache=True, inline="always")
def smoothed_start(smooth, U, V, e, Ut, Vt, Kt):
    """(Us, Vs, es): on a smoothing step the interpolated node velocity and e + Kt - |Ut|^2 / 2 (seed 3.6
    as README Method note 2 mends it: never negative), else the particle's own U, V, e."""
    if not smooth:
        return U, V, e
    heat = Kt - 0.5 * (Ut * Ut + Vt * Vt)    # >= 0 but for round-off
    return Ut, Vt, (e + heat if heat > 0.0 else e)


@njit(cache=True, inline="always")
def gated_start(U, V, e, Ug, Vg, Kg, a):
    """(Us, Vs, es) of the smoothing gated by the shock sensor (step/sensor.py): Us = (1 - a) U + sum w chi U_n,
    es = e + (1 - a) |U|^2 / 2 + sum w chi K_n - |Us|^2 / 2, with a = sum w chi (a = 1: smoothed_start's)."""
    Us = (1.0 - a) * U + Ug
    Vs = (1.0 - a) * V + Vg
    heat = 0.5 * (1.0 - a) * (U * U + V * V) + Kg - 0.5 * (Us * Us + Vs * Vs)    # >= 0 but for round-off
    return Us, Vs, (e + heat if heat > 0.0 else e)


@njit(cache=True, inline="always")
def viscosity(rho, rho1, c, h, div_q, B, B2):
    """q1 = -B rho c h div + B2 rho h^2 div^2 where the particle is compressed (seed 3.5, rho mended;
    METHOD.md 10 for B2), else 0."""
    if rho1 > rho and div_q < 0.0:
        return -B * rho * c * h * div_q + B2 * rho * h * h * div_q * div_q
    return 0.0


@njit(cache=True, inline="always")
def reset_ledger(ledger):
    for s in range(N_SUM):
        ledger[s] = 0.0
    ledger[L_MIN_RHO] = np.inf
    ledger[L_MIN_E] = np.inf


@njit(cache=True)
def grid_to_particle_update(f, f_new, mat, e_min, n, pres, sound, d, nodes, geo, ints, dt, smooth, B, B2, bc,
                            dest, ledger, cls, sliding, sep, eos_kind, eos_par, solid, s_row, shear, spar, t_row, a_s0,
                            shp, gate, chi):
    """New particle state in f_new from f and the node derivatives d.

    Bilinear interpolation (averaged over the particle's sub-points, see footprint.py) of dpt/dz, dpt/dr, dU/dz, dV/dr and of the node
    velocities Ut, Vt (seed 3.4); divV = dU/dz + dV/dr + alpha V/r of the node
    velocity after the step (see nodes.velocity_divergence); then

        U1 = Us - dt/rho dpt/dz,  V1 = Vs - dt/rho dpt/dr,  z1 = z + U1 dt, r1 = r + V1 dt,
        rho1 = rho / (1 + divV dt),  e1 = es - (p + q-)/rho divV dt,
        q1 = -B rho c h div + B2 rho h^2 div^2  if rho1 > rho and div < 0 else 0   (seed 3.5, rho mended;
                                                                        div = dU/dz + dV/dr, see below)

    with Us, Vs = Ut, Vt on a smoothing step, else the particle's own U, V, e.
    Two deliberate departures from the printed seed (README "Method notes"):
    - the heat of smoothing is es - e = Kt - (Ut^2 + Vt^2)/2, Kt the interpolated
      node mass-averaged kinetic energy, instead of (U^2 + V^2 - Ut^2 - Vt^2)/2
      (seed 3.6): the same total, so energy is conserved as in the seed, but never
      negative, whereas (3.6) cools a particle that smoothing speeds up and drives
      cold gas (Sedov, Noh) to negative e at the first smoothing step;
    - q- = q only where the particle is compressed (divV < 0): the viscosity heats,
      it never cools a particle that has begun to expand;
    - divV is that of the node velocity after the step (nodes.velocity_divergence),
      not before it as printed: the seed's form is forward Euler on the acoustic
      waves and unstable; this one is symplectic Euler;
    - a particle whose footprint is capped (footprint.py) is pushed, and does pdV
      work, with the density M / (footprint area): it acts on the grid over its
      footprint only, and with its own far lower density it gained energy from
      nothing and broke down in rarefied cores;
    - a sub-point mirrored back at a wall or the axis reads the normal components (dpt/dz or
      dpt/dr, Ut or Vt) with reversed sign, as its mirror image would (footprint.mirror).
    sliding (runs with contacts; cls the node classes, nodes' N_NZ, N_NR the normals): at CONTACT nodes the
    smoothing uses the seed's (4.1)-(4.2) velocity, and the normal velocity after the step is the node's
    (step/contacts.py).
    solid (runs with strength, step/solid.py): the slots hold -(div P) of the full stress; the update also reads
    dU/dr, dV/dz (a_s0 on), adds the deviator's stress power to e and moves the deviator rows s_row ..
    s_row + 3 (Szz, Srr, Szr, eps_p) by solid.deviator_update, with each material's shear modulus and its flow
    stress (solid.flow_stress, from its row of spar: von Mises' yield, or Johnson-Cook's of eps_p, the equivalent
    strain rate and the temperature, at the step's start); with Johnson-Cook (t_row >= 0) the temperature row
    rises by the plastic work (solid.plastic_heating).  With shapes (shp not None) the side vector
    L = (lz, lr) moves by dL/dt = grad(U) L (seed 4.5), the gradient that of the velocity after the step.
    gate (numerics.sensor): the linear viscosity is B times the shock sensor chi (step/sensor.py, node values)
    interpolated to the particle, and the smoothing is gated node by node by chi (gated_start).
    Returns (number of bad new states, index of the first, particles that left).
    """
    h, alpha = geo[GEO_H], geo[GEO_ALPHA]
    l_row = int(shp[SHP_LROW]) if shp is not None else -1    # the particle shape's rows (-1: none)
    reset_ledger(ledger)
    nbad = 0
    first_bad = -1
    refl = reflecting(bc)
    n_leave = 0
    inv_h = 1.0 / h
    ratio = 1.0 / CONTACT_RATIO
    for k in range(n):
        bit = np.int64(1) << mat[k]
        z = f[F_Z, k]
        r = f[F_R, k]
        rho = f[F_RHO, k]
        M = f[F_M, k]
        fp = footprint(f, k, geo, shp)
        ns = n_sub(fp)
        ws = 1.0 / ns
        dptdz = 0.0
        dptdr = 0.0
        dUdz = 0.0
        dVdr = 0.0
        Ut = 0.0
        Vt = 0.0
        Kt = 0.0
        hoop = 0.0      # alpha V/r of the new velocity, averaged over the sub-points
        dUdr = 0.0      # solids: the shear rates
        dVdz = 0.0
        U = f[F_U, k]
        V = f[F_V, k]
        azz = 0.0       # contacts: sum w N N^T and sum w un N of the contact nodes (contacts.normal_projection)
        azr = 0.0
        arr = 0.0
        bz = 0.0
        br = 0.0
        gchi = 0.0      # the sensor (gate): chi at the particle, sum w chi
        for sp in range(ns):
            li, lj, fz, fr, sgz, sgr, rs = sub_cell(z, r, sp, fp, geo, ints, refl, shp)
            v1s = 0.0
            gz = 0.0         # the normal components, reversed at a mirrored sub-point
            gr = 0.0
            uz = 0.0
            vr = 0.0
            sh = 0.0         # solids: dU/dr and dV/dz, odd under either reflection
            sv = 0.0
            for a in range(2):
                wz = ws * (fz if a == 1 else 1.0 - fz)
                for b in range(2):
                    w = wz * (fr if b == 1 else 1.0 - fr)
                    ia, jb = li + a, lj + b
                    v1s += w * d[ia, jb, D_V1]
                    if chi is not None:
                        gchi += w * chi[ia, jb]
                    gz += w * d[ia, jb, D_DPTDZ]
                    gr += w * d[ia, jb, D_DPTDR]
                    if solid:
                        sh += w * d[ia, jb, a_s0 + R_DUDR]
                        sv += w * d[ia, jb, a_s0 + R_DVDZ]
                    if sliding and cls[ia, jb] == CONTACT:     # each side its own (contacts.material_derivatives)
                        du, dv = material_derivatives(d, nodes, ia, jb, bit, rho * ratio, inv_h, D_U1, D_V1)
                    else:
                        du, dv = d[ia, jb, D_DUDZ], d[ia, jb, D_DVDR]
                    dUdz += w * du
                    dVdr += w * dv
                    if sliding and cls[ia, jb] == CONTACT:
                        Nz, Nr = nodes[ia, jb, N_NZ], nodes[ia, jb, N_NR]
                        cu, cv, ck, c1, c2, c3, c4, c5 = contact_terms(
                            w, nodes[ia, jb, N_U], nodes[ia, jb, N_V], Nz, Nr,
                            d[ia, jb, D_U1] * Nz + d[ia, jb, D_V1] * Nr, nodes[ia, jb, N_PT], sep[ia, jb] == 2, U, V,
                            sgz, sgr)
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
            dptdz += sgz * gz
            dptdr += sgr * gr
            dUdr += sgz * sgr * sh
            dVdz += sgz * sgr * sv
            Ut += sgz * uz
            Vt += sgr * vr
            if alpha != 0.0 and rs > 0.0:
                hoop += alpha * v1s / rs       # V / r is the same in the mirror image
        divV = dUdz + dVdr + hoop
        e = f[F_E, k]
        p = pres[k]           # from particle_to_grid, same state
        c = sound[k]
        q = f[F_Q, k]
        if chi is not None and gate & GATE_SMOOTHING and smooth:
            Us, Vs, es = gated_start(U, V, e, Ut, Vt, Kt, gchi)
        else:
            Us, Vs, es = smoothed_start(smooth, U, V, e, Ut, Vt, Kt)
        rho_a = acting_density(M, rho, r, alpha, fp)
        U1 = Us - dt / rho_a * dptdz
        V1 = Vs - dt / rho_a * dptdr
        heat = 0.0
        if azz + arr > 0.0:        # beside a contact node: its normal velocity (contacts.py)
            U1, V1, heat = normal_projection(U1, V1, azz, azr, arr, bz, br)
        z1 = z + U1 * dt
        r1 = r + V1 * dt
        rho1 = rho / (1.0 + divV * dt)
        pw = p + q if divV < 0.0 else p
        e1 = es - pw / rho_a * divV * dt
        if heat != 0.0:
            e1 += contact_heat(heat, e1, eos_kind[mat[k]], eos_par[mat[k]], rho1)
        szz = srr = szr = eps = T = lz = lr = 0.0
        if solid:      # the deviator's stress power and its new value (step/solid.py)
            de, szz, srr, szr, eps, T, lz, lr = solid_update(f, k, mat[k], s_row, t_row, l_row, shear, spar, dUdz,
                                                             dVdr, dUdr, dVdz, hoop, divV, rho_a, rho1, dt)
            e1 += de
        # the viscosity sees the compression in the (z, r) plane only: the alpha V/r part of divV is the
        # geometric convergence of an axisymmetric flow, which would heat cold gas long before a shock
        Bq = B
        if chi is not None and gate & GATE_VISCOSITY:
            Bq = B * viscosity_gate(gchi, h, dUdz + dVdr, c)
        q1 = viscosity(rho, rho1, c, h, dUdz + dVdr, Bq, B2)
        bad, gone, odd = _store(f_new, k, z1, r1, U1, V1, rho1, e1, q1, M, e_min[mat[k]], geo, bc, dest, ledger)
        if solid:
            store_solid(f_new, k, s_row, t_row, l_row, szz, srr, szr, eps, T, lz, lr, odd)
        if bad:
            if nbad == 0:
                first_bad = k
            nbad += 1
        n_leave += gone
    return nbad, first_bad, n_leave
