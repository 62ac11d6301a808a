"""The elastic-plastic step's kernels (METHOD.md section 4, with misprints 3, 5, 6, 7 and 8 mended).

A run whose materials have strength (``Setup.solid``: a shear modulus) runs the scheme ``SeedSolid``
(schemes.py), which is the seed gas step with the stress deviator S added:

- stage I also deposits the deviator, sum w S^zz, sum w S^rr, sum w S^zr (``deposit_stress``), and the node
  deviator is S = sum w S / sum w, as the node pressure is (seed 3.1; ``node_stress``); on free and vacuum
  nodes it is zero, like pt: the free surface carries no stress (``free_stress``);
- the force on the node is the divergence of the full stress P^ij = -pt delta_ij + S^ij:

      a_z rho = -dpt/dz + dSzz/dz + dSzr/dr + alpha Szr / r
      a_r rho = -dpt/dr + dSzr/dz + dSrr/dr + alpha (Srr - Sphiphi) / r,    Sphiphi = -(Szz + Srr)

  (METHOD.md 4.8), by central differences.  ``deviator_force`` subtracts the deviator's part from the
  pressure-gradient slots, which then hold -(div P): the gas kernels' U1 = Us - dt / rho * slot (seed 3.5)
  and the node velocity after the step (nodes.velocity_divergence) take the full stress with no change.
  On the axis the hoop terms take their limits (Szr / r -> dSzr/dr; Srr - Sphiphi -> 0 by symmetry).
- the update (update.grid_to_particle_update with ``solid``) also reads dU/dr and dV/dz of the velocity after
  the step (``shear_rates``), adds the deviator's stress power to e (METHOD.md 4.3, misprint 8), and moves S
  by the hypoelastic law with the Jaumann terms in the signs of misprint 7, then the von Mises radial return
  (``deviator_update``).

Node slots: the deviator's three node values go after every other slot of the run's node array (from
``n_s0``), the deposit's three sums and the two shear rates after every accumulator (from ``a_s0``); S^zr
is odd under a reflection at a wall or the axis (halo.forward_exchange's ``odd`` slot), S^zz and S^rr even.
"""
import math

from numba import njit

from ..fields import F_M, F_R, F_RHO, F_Z
from ..materials.library import (SP_A, SP_B, SP_C, SP_CV, SP_KIND, SP_M, SP_N, SP_RATE0, SP_TMELT, SP_TROOM,
                                 ST_JOHNSON_COOK)
from ..deck import BC_OUTFLOW
from .footprint import footprint, n_sub, reflecting, sub_cell, node_r
from .nodes import _adjoint_weight, _velocity_derivative, hold_walls
from . import (A_W, D_DPTDR, D_DPTDZ, FREE, N_M, N_NR, N_NZ, N_PT, SIDE_RHI, SIDE_RLO, SIDE_ZHI, SIDE_ZLO,
               VACUUM)

# the solid's slots, counted from the run's bases: node values from n_s0, sums then shear rates from a_s0
S_ZZ, S_RR, S_ZR, S_X = 0, 1, 2, 3     # S_X: the node pressure pt, then the hoop correction (free_stress)
N_SOLID_NODE = 4
R_DUDR, R_DVDZ = 0, 1
N_SOLID_ACC = 3


@njit(cache=True)
def deposit_stress(f, n, order, s_row, geo, ints, bc, acc, a_s0, shp, vol):
    """acc[..., a_s0 + (S_ZZ, S_RR, S_ZR)] += w S of each particle's sub-points (the weights of stage I;
    p2g.particle_to_grid zeroes acc first), or w V S with vol (the compatible form: V = M / rho, the volume of
    its pdV work).  A sub-point mirrored at a wall or the axis carries its mirror image's S^zr, of the opposite
    sign under each reflection.  The particles in order[:n] (step/order.py)."""
    refl = reflecting(bc)
    for kk in range(n):
        k = order[kk]
        fp = footprint(f, k, geo, shp)
        ns = n_sub(fp)
        ws = f[F_M, k] / f[F_RHO, k] / ns if vol else 1.0 / ns
        szz, srr, szr = f[s_row, k], f[s_row + 1, k], f[s_row + 2, k]
        for sp in range(ns):
            li, lj, fz, fr, sgz, sgr, _ = sub_cell(f[F_Z, k], f[F_R, k], sp, fp, geo, ints, refl, shp)
            zr = sgz * sgr * szr
            for a in range(2):
                for b in range(2):
                    w = ws * (fz if a == 1 else 1.0 - fz) * (fr if b == 1 else 1.0 - fr)
                    acc[li + a, lj + b, a_s0 + S_ZZ] += w * szz
                    acc[li + a, lj + b, a_s0 + S_RR] += w * srr
                    acc[li + a, lj + b, a_s0 + S_ZR] += w * zr


@njit(cache=True)
def node_stress(acc, nodes, a_s0, n_s0, compat):
    """The node deviator S = sum w S / sum w (as the node pressure, seed 3.1); 0 where no particle is.  S_X keeps
    the node's pt, which nodes.classify_nodes then zeroes at free nodes (free_stress needs it).  compat: the sums
    sum w V S themselves (deviator_node_force)."""
    nz, nr, _ = nodes.shape
    for i in range(nz):
        for j in range(nr):
            w = acc[i, j, A_W]
            for c in range(3):
                if compat:
                    nodes[i, j, n_s0 + c] = acc[i, j, a_s0 + c]
                else:
                    nodes[i, j, n_s0 + c] = acc[i, j, a_s0 + c] / w if w > 0.0 else 0.0
            nodes[i, j, n_s0 + S_X] = nodes[i, j, N_PT]


@njit(cache=True)
def free_stress(nodes, cls, n_s0):
    """The free surface carries no traction (METHOD.md 4; the issue's "at free nodes the normal stress
    vanishes"): at a free node of unit normal n (step/normals.py; pt is 0 there, nodes.classify_nodes) the
    in-plane stress P = -pt I + S becomes Q P Q, Q = I - n n^T, which keeps the stress along the surface (a
    rod's axial stress at its side) and drops P n; the S slots then hold that full stress.  The hoop stress
    P^phiphi = -pt - (Szz + Srr) lies in the surface and is kept: S_X holds its difference from what the slots
    imply, -(S'zz + S'rr) (deviator_force's hoop term adds it), 0 elsewhere.  A free node with no normal (a
    lone one) and a vacuum node carry no stress."""
    nz, nr = cls.shape
    for i in range(nz):
        for j in range(nr):
            c = cls[i, j]
            x = 0.0
            if c == FREE or c == VACUUM:
                nzv, nrv = nodes[i, j, N_NZ], nodes[i, j, N_NR]
                pt = nodes[i, j, n_s0 + S_X]
                a = nodes[i, j, n_s0 + S_ZZ] - pt
                b = nodes[i, j, n_s0 + S_RR] - pt
                zr = nodes[i, j, n_s0 + S_ZR]
                if c == FREE and nzv * nzv + nrv * nrv > 0.5:
                    # Q P Q with the tangent t = (-nr, nz): P' = (t.P t) t t^T
                    ptt = nrv * nrv * a - 2.0 * nzv * nrv * zr + nzv * nzv * b
                    a1, b1, zr1 = ptt * nrv * nrv, ptt * nzv * nzv, -ptt * nzv * nrv
                    x = (-pt - (a + b + 2.0 * pt)) + (a1 + b1)
                else:
                    a1 = b1 = zr1 = 0.0
                nodes[i, j, n_s0 + S_ZZ] = a1
                nodes[i, j, n_s0 + S_RR] = b1
                nodes[i, j, n_s0 + S_ZR] = zr1
            nodes[i, j, n_s0 + S_X] = x


@njit(cache=True)
def deviator_force(nodes, d, inv_h, n_s0, r_node0, h, alpha):
    """Subtract the deviator's divergence (METHOD.md 4.8) from the pressure-gradient slots, which
    nodes.pressure_gradient filled with dpt/dz, dpt/dr: they then hold -(div P) of the full stress.
    Central differences; the hoop terms alpha Szr / r and alpha (2 Srr + Szz) / r (= (Srr - Sphiphi) / r),
    on the axis their limits dSzr/dr and 0."""
    nz, nr, _ = nodes.shape
    zz, rr, zr = n_s0 + S_ZZ, n_s0 + S_RR, n_s0 + S_ZR
    for i in range(1, nz - 1):
        for j in range(1, nr - 1):
            dzr_dr = 0.5 * (nodes[i, j + 1, zr] - nodes[i, j - 1, zr]) * inv_h
            fz = 0.5 * (nodes[i + 1, j, zz] - nodes[i - 1, j, zz]) * inv_h + dzr_dr
            fr = (0.5 * (nodes[i + 1, j, zr] - nodes[i - 1, j, zr]) * inv_h
                  + 0.5 * (nodes[i, j + 1, rr] - nodes[i, j - 1, rr]) * inv_h)
            if alpha != 0.0:
                r = node_r(r_node0, j, h)
                if r > 0.5 * h:
                    fz += alpha * nodes[i, j, zr] / r
                    fr += alpha * (2.0 * nodes[i, j, rr] + nodes[i, j, zz] - nodes[i, j, n_s0 + S_X]) / r
                else:
                    fz += alpha * dzr_dr
            d[i, j, D_DPTDZ] -= fz
            d[i, j, D_DPTDR] -= fr


@njit(cache=True)
def deviator_node_force(nodes, cls, d, inv_h, r_node0, h, alpha, bnd, bc, n_s0):
    """The compatible form's deviator force (METHOD.md 4.8 as an adjoint; step/compatible.py for the pressure).
    With the sums S = sum w V S in the node slots (node_stress with compat) the particles' deviatoric work in a
    step is dt sum_nodes [Szz dU/dz + Srr dV/dr + Szr (dU/dr + dV/dz) + Sphiphi hoop] (METHOD.md 4.3), the rates
    those of the node velocity U* by compatible.node_divergence and shear_rates -- a linear map G of U*.  The
    force that does exactly minus this work is -G^T S, which this adds (as +G^T S / m) to the -a slots that
    nodes.node_force filled with -D^T P / m.  Axisymmetric, Srr dV/dr + Sphiphi hoop = (Srr - Sphiphi) dV/dr +
    Sphiphi (r V)'/r, the flux form of node_force (its limit 2 dV/dr on the axis), Sphiphi = -(Szz + Srr).
    Ghosts as nodes._adjoint_weight: the normal velocity odd at a wall or the axis, the tangential one even."""
    nz, nr = cls.shape
    zz, rr, zr = n_s0 + S_ZZ, n_s0 + S_RR, n_s0 + S_ZR
    bz_lo, bz_hi, br_lo, br_hi = bnd[SIDE_ZLO], bnd[SIDE_ZHI], bnd[SIDE_RLO], bnd[SIDE_RHI]
    ez_lo, ez_hi = bc[SIDE_ZLO] != BC_OUTFLOW, bc[SIDE_ZHI] != BC_OUTFLOW    # V is tangential at z = const
    er_lo, er_hi = bc[SIDE_RLO] != BC_OUTFLOW, bc[SIDE_RHI] != BC_OUTFLOW    # U at r = const
    for i in range(2, nz - 2):
        for j in range(2, nr - 2):
            m = nodes[i, j, N_M]
            if m <= 0.0:
                continue
            Fz = 0.0
            Fr = 0.0
            for s in range(-1, 2):
                # the derivatives along z at [i + s, j]: dU/dz (with Szz) and dV/dz (with Szr)
                kk = i + s
                if not (bz_lo >= 0 and kk < bz_lo) and not (bz_hi >= 0 and kk > bz_hi):
                    a, c = nodes[kk, j, zz], nodes[kk, j, zr]
                    cm, c0, cp = cls[kk - 1, j], cls[kk, j], cls[kk + 1, j]
                    if a != 0.0:
                        Fz += a * _adjoint_weight(cm, c0, cp, s, kk, bz_lo, bz_hi, inv_h, 1.0, 1.0, 1.0, False, False)
                    if c != 0.0:
                        Fr += c * _adjoint_weight(cm, c0, cp, s, kk, bz_lo, bz_hi, inv_h, 1.0, 1.0, 1.0, ez_lo, ez_hi)
                # along r at [i, j + s]: dU/dr (Szr), dV/dr (Srr, or Srr - Sphiphi) and (r V)'/r (Sphiphi)
                kk = j + s
                if not (br_lo >= 0 and kk < br_lo) and not (br_hi >= 0 and kk > br_hi):
                    a, b, c = nodes[i, kk, zz], nodes[i, kk, rr], nodes[i, kk, zr]
                    cm, c0, cp = cls[i, kk - 1], cls[i, kk], cls[i, kk + 1]
                    if c != 0.0:
                        Fz += c * _adjoint_weight(cm, c0, cp, s, kk, br_lo, br_hi, inv_h, 1.0, 1.0, 1.0, er_lo, er_hi)
                    if alpha == 0.0:
                        if b != 0.0:
                            Fr += b * _adjoint_weight(cm, c0, cp, s, kk, br_lo, br_hi, inv_h, 1.0, 1.0, 1.0, False,
                                                      False)
                    elif a != 0.0 or b != 0.0:
                        phi = -(a + b)
                        rkk = node_r(r_node0, kk, h)
                        if rkk < 0.5 * h:
                            fm, f0, fp = 2.0, 2.0, 2.0
                        else:
                            fm, f0, fp = (rkk - h) / rkk, 1.0, (rkk + h) / rkk
                        Fr += ((b - phi) * _adjoint_weight(cm, c0, cp, s, kk, br_lo, br_hi, inv_h, 1.0, 1.0, 1.0,
                                                           False, False)
                               + phi * _adjoint_weight(cm, c0, cp, s, kk, br_lo, br_hi, inv_h, fm, f0, fp, False,
                                                       False))
            d[i, j, D_DPTDZ] += Fz / m
            d[i, j, D_DPTDR] += Fr / m
    hold_walls(d, bnd, bc)


@njit(cache=True)
def shear_rates(src, iu, iv, d, cls, inv_h, a_s0, lo):
    """dU/dr and dV/dz of a node velocity (src[..., iu], src[..., iv]: the velocity after the step, D_U1 and D_V1
    of nodes.velocity_divergence, or the compatible form's U* in the nodes' N_U, N_V), central inside and
    one-sided toward the material at free nodes (seed 3.3), into a_s0 + R_DUDR, R_DVDZ, on nodes lo .. n - 1 - lo
    of each axis."""
    nz, nr = cls.shape
    for i in range(lo, nz - lo):
        for j in range(lo, nr - lo):
            c = cls[i, j]
            d[i, j, a_s0 + R_DUDR] = _velocity_derivative(src[i, j - 1, iu], src[i, j, iu], src[i, j + 1, iu],
                                                          cls[i, j - 1], c, cls[i, j + 1], inv_h)
            d[i, j, a_s0 + R_DVDZ] = _velocity_derivative(src[i - 1, j, iv], src[i, j, iv], src[i + 1, j, iv],
                                                          cls[i - 1, j], c, cls[i + 1, j], inv_h)


@njit(cache=True, inline="always")
def rotate(a, b, c, phi):
    """The deviator's in-plane part [[Szz, Szr], [Szr, Srr]] = [[a, c], [c, b]] turned by the angle phi
    (counter-clockwise in the (z, r) plane), R S R^T.  S^phiphi = -(a + b) does not change."""
    cs, sn = math.cos(phi), math.sin(phi)
    c2, s2, cs2 = cs * cs, sn * sn, cs * sn
    return (a * c2 + b * s2 - 2.0 * c * cs2, a * s2 + b * c2 + 2.0 * c * cs2, (a - b) * cs2 + c * (c2 - s2))


@njit(cache=True, inline="always")
def deviator_update(szz, srr, szr, dudz, dvdr, dudr, dvdz, div, mu, sigma0, dt):
    """The deviator after the step (METHOD.md 4.5-4.6): the hypoelastic law with the Jaumann rotation in the
    signs of misprint 7 (the seed's printed signs turn the stress against the body),

        dSzz/dt = 2 mu (dU/dz - divV/3) + Szr (dU/dr - dV/dz)
        dSrr/dt = 2 mu (dV/dr - divV/3) - Szr (dU/dr - dV/dz)
        dSzr/dt = mu (dU/dr + dV/dz) + (Szz - Srr) / 2 (dV/dz - dU/dr)                   (misprint 5)

    The rotation terms are those of a turn of S by the spin w = (dV/dz - dU/dr) / 2: in each step S is turned by
    the angle w dt exactly (``rotate``; to first order in w dt it is the Jaumann terms above, and a rigid
    rotation turns the stress by its own angle, where forward Euler on the terms grows |S| by
    (1 + 4 w^2 dt^2)^(1/2) a step), then the strain rate's increment is added.  Then von Mises:
    J = Szz^2 + Srr^2 + Szr^2 + Szz Srr (J2, misprint 3); where 3 J > sigma0^2 every component is scaled by
    sigma0 / sqrt(3 J), and the equivalent plastic strain grows by (sqrt(3 J) - sigma0) / (3 mu) (the radial
    return's plastic strain).  Returns (Szz1, Srr1, Szr1, d eps_p)."""
    a, b, c = rotate(szz, srr, szr, 0.5 * (dvdz - dudr) * dt)
    a += 2.0 * mu * (dudz - div / 3.0) * dt
    b += 2.0 * mu * (dvdr - div / 3.0) * dt
    c += mu * (dudr + dvdz) * dt
    J = a * a + b * b + c * c + a * b
    deps = 0.0
    if 3.0 * J > sigma0 * sigma0:
        s_eq = math.sqrt(3.0 * J)
        f = sigma0 / s_eq
        a *= f
        b *= f
        c *= f
        deps = (s_eq - sigma0) / (3.0 * mu)
    return a, b, c, deps


@njit(cache=True, inline="always")
def strain_rate(dudz, dvdr, dudr, dvdz, hoop, div):
    """The equivalent strain rate sqrt(2/3 D':D') of the deviatoric rate of deformation D' (D'zz = dU/dz - divV/3,
    D'rr = dV/dr - divV/3, D'phiphi = alpha V/r - divV/3, D'zr = (dU/dr + dV/dz)/2): Johnson-Cook's rate."""
    a = dudz - div / 3.0
    b = dvdr - div / 3.0
    c = hoop - div / 3.0
    g = 0.5 * (dudr + dvdz)
    return math.sqrt(2.0 / 3.0 * (a * a + b * b + c * c + 2.0 * g * g))


@njit(cache=True, inline="always")
def flow_stress(sp, eps_p, rate, T):
    """The yield stress sigma0 of a material's strength row sp (library.strength_tables; METHOD.md 12): von Mises'
    constant, or Johnson-Cook's

        sigma0 = (A + B eps_p^n) (1 + C ln(max(rate / rate0, 1))) (1 - T*^m),  T* = (T - T_room) / (T_melt - T_room)

    with no thermal softening below T_room and no strength at or above T_melt."""
    if sp[SP_KIND] != ST_JOHNSON_COOK:
        return sp[SP_A]
    Ts = (T - sp[SP_TROOM]) / (sp[SP_TMELT] - sp[SP_TROOM])
    if Ts >= 1.0:
        return 0.0
    thermal = 1.0 - Ts ** sp[SP_M] if Ts > 0.0 else 1.0
    hard = sp[SP_A] + (sp[SP_B] * eps_p ** sp[SP_N] if eps_p > 0.0 else (sp[SP_B] if sp[SP_N] == 0.0 else 0.0))
    x = rate / sp[SP_RATE0]
    return hard * ((1.0 + sp[SP_C] * math.log(x)) if x > 1.0 else 1.0) * thermal


@njit(cache=True, inline="always")
def plastic_heating(sigma0, deps, rho, sp):
    """The temperature rise of the plastic work, sigma0 d(eps_p) / (rho specific_heat) (METHOD.md 12); 0 for a
    model without temperature."""
    if sp[SP_KIND] != ST_JOHNSON_COOK:
        return 0.0
    return sigma0 * deps / (rho * sp[SP_CV])


@njit(cache=True, inline="always")
def stress_power(szz, srr, szr, dudz, dvdr, dudr, dvdz, hoop):
    """The deviator's stress power per volume, S^zz dU/dz + S^zr (dU/dr + dV/dz) + S^rr dV/dr + S^phiphi alpha V/r
    (METHOD.md 4.3 with misprint 8; the pressure's part is the gas step's -pt divV)."""
    return szz * dudz + szr * (dudr + dvdz) + srr * dvdr - (szz + srr) * hoop


@njit(cache=True, inline="always")
def solid_update(f, k, m, s_row, t_row, l_row, shear, spar, dUdz, dVdr, dUdr, dVdz, hoop, divV, rho_a, rho1, dt):
    """One particle's solid state after the step, from its velocity gradient (the velocity after the step):
    the side vector L = (lz, lr) by dL/dt = grad(U) L (seed 4.5; l_row < 0: no shapes), the deviator's stress
    power per mass (METHOD.md 4.3, rho_a the density its work acts with), then the deviator by deviator_update
    with the material's shear modulus and flow stress (flow_stress of eps_p, the equivalent strain rate and T
    at the step's start), eps_p, and T raised by the plastic work (t_row < 0: no temperature).
    Returns (de, Szz, Srr, Szr, eps_p, T, lz, lr)."""
    T = f[t_row, k] if t_row >= 0 else 0.0
    lz = lr = 0.0
    if l_row >= 0:
        lz, lr = f[l_row, k], f[l_row + 1, k]
        lz, lr = lz + (dUdz * lz + dUdr * lr) * dt, lr + (dVdz * lz + dVdr * lr) * dt
    mu = shear[m]
    szz, srr, szr = f[s_row, k], f[s_row + 1, k], f[s_row + 2, k]
    eps = f[s_row + 3, k]
    de = 0.0
    if mu > 0.0:
        de = dt / rho_a * stress_power(szz, srr, szr, dUdz, dVdr, dUdr, dVdz, hoop)
        sp = spar[m]
        sigma0 = flow_stress(sp, eps, strain_rate(dUdz, dVdr, dUdr, dVdz, hoop, divV), T)
        szz, srr, szr, deps = deviator_update(szz, srr, szr, dUdz, dVdr, dUdr, dVdz, divV, mu, sigma0, dt)
        eps += deps
        T += plastic_heating(sigma0, deps, rho1, sp)
    return de, szz, srr, szr, eps, T, lz, lr


@njit(cache=True, inline="always")
def store_solid(f_new, k, s_row, t_row, l_row, szz, srr, szr, eps, T, lz, lr, odd):
    """The solid rows of f_new; a particle mirrored across an odd number of walls (update._store's odd) takes
    S^zr and lr with the opposite sign, as its mirror image would."""
    f_new[s_row, k] = szz
    f_new[s_row + 1, k] = srr
    f_new[s_row + 2, k] = -szr if odd else szr
    f_new[s_row + 3, k] = eps
    if t_row >= 0:
        f_new[t_row, k] = T
    if l_row >= 0:
        f_new[l_row, k] = lz
        f_new[l_row + 1, k] = -lr if odd else lr
