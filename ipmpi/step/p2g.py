"""Stage I: particle to grid (seed (3.1); METHOD.md section 3)."""
import math

import numpy as np

from numba import njit

from ..materials.eos import pressure_sound
from ..fields import F_E, F_M, F_Q, F_R, F_RHO, F_U, F_V, F_Z
from .burn import IG_FLAG, reactive_pressure
from .footprint import acting_density, footprint, n_sub, reflecting, sub_cell
from . import A_W, A_WM, A_WMK, A_WMU, A_WMV, A_WPT, A_WPV, A_WVOL
from . import GEO_ALPHA


@njit(cache=True, inline="always")
def _deposit(acc, mask, li, lj, wz0, wz1, wr0, wr1, pt, M, U, V, K, Vol, bit):
    """Bilinear sums of one (sub-)point on the 4 nodes of its cell."""
    for a in range(2):
        wz = wz1 if a == 1 else wz0
        for b in range(2):
            w = wz * (wr1 if b == 1 else wr0)
            wM = w * M
            ii = li + a
            jj = lj + b
            acc[ii, jj, A_W] += w
            acc[ii, jj, A_WPT] += w * pt
            acc[ii, jj, A_WM] += wM
            acc[ii, jj, A_WMU] += wM * U
            acc[ii, jj, A_WMV] += wM * V
            acc[ii, jj, A_WMK] += wM * K
            acc[ii, jj, A_WVOL] += w * Vol
            mask[ii, jj] |= bit


@njit(cache=True, inline="always")
def _deposit_pv(acc, li, lj, wz0, wz1, wr0, wr1, ptv):
    """The compatible force's pressure-volume sum of one (sub-)point (only that scheme pays for it)."""
    for a in range(2):
        wz = wz1 if a == 1 else wz0
        for b in range(2):
            acc[li + a, lj + b, A_WPV] += wz * (wr1 if b == 1 else wr0) * ptv


@njit(cache=True)
def particle_to_grid(f, mat, n, order, eos_kind, eos_par, e_min, geo, ints, bc, acc, mask, p_out, c_out, compat, fail_row,
                     p_min, shear, shp, burn_row, burn_ig, burn_Q):
    """Deposit bilinear (cloud-in-cell) sums of each particle (each of its sub-points) on the 4 nodes around it.

    acc[..., A_W] = sum w, A_WPT = sum w pt (seed 3.1, pt = p + q; weighting by
    particle volume instead was tried and made starved cores unstable),
    A_WM = sum w M, A_WMU / A_WMV = sum w M U / V (momentum, METHOD.md 3),
    A_WMK = sum w M (U^2 + V^2)/2 (for the energy of smoothing, see update.py),
    A_WVOL = sum w M / rho (node density, for the node acceleration, see nodes.py);
    mask collects the set of materials touching each node (a bit per material).
    geo = [z0, r0, h, zhi, rhi, alpha], ints = [nz, nr, oz, or_] (grid cells, local node origin).
    p_out, c_out get each particle's pressure and sound speed.  A sub-point mirrored back at a
    wall or the axis (bc: the four boundary kinds) carries the mirror image's reversed normal velocity.
    shp: the particle shapes' rows (step/__init__.py; None without shapes).
    shear: each material's shear modulus G (0 without strength): a solid's sound speed is sqrt(c^2 + 4/3 G / rho).
    compat: A_WPV also collects sum w V pt, V the particle's own volume M / rho (nodes.node_force; 0 otherwise).
    fail_row (the row of the ``failed`` field, -1 in a run without spall): a particle whose law gives a tension
    at or beyond its material's cutoff p_min = -spall fails (the row becomes 1; METHOD.md 12, seed section 4:
    "the particle's normal stress component is set equal to zero"), and a failed particle carries no tension
    from then on, p >= 0: a spall, once open, stops pulling.
    burn_row (the row of the ``burn`` field, -1 in a run without explosives): the pressure is F p (programmed
    burn, step/burn.py; F = 1 in other materials), the sound speed that of the products; in a reactive explosive
    (burn_ig's flag, ignition and growth) the closure's mixture of the unreacted and products' laws
    (burn.reactive_pressure, burn_Q the detonation energy per mass).
    A particle is bad if its rho <= 0, its e is below its material's e_min, or pt or c + |v| is not finite.
    The particles are visited as order[:n] gives them (step/order.py: own particles and the neighbours'
    copies, in the global order that makes every node's sum the same on any decomposition).
    Returns the largest signal speed c + |v| and the number of bad particles.
    """
    acc[:] = 0.0
    mask[:] = 0
    alpha = geo[GEO_ALPHA]
    smax = 0.0
    nbad = 0
    refl = reflecting(bc)
    for kk in range(n):
        k = order[kk]
        m = mat[k]
        rho = f[F_RHO, k]
        e = f[F_E, k]
        U = f[F_U, k]
        V = f[F_V, k]
        M = f[F_M, k]
        K = 0.5 * (U * U + V * V)
        p, c = pressure_sound(eos_kind[m], eos_par[m], rho, e)
        if burn_row >= 0:      # programmed burn: F p; reactive: the closure's mixture (step/burn.py)
            if burn_ig[m, IG_FLAG] > 0.0:
                p, c = reactive_pressure(burn_ig, m, rho, e, burn_Q[m], f[burn_row, k], p, c)
            else:
                p *= f[burn_row, k]
        if shear[m] > 0.0:     # a solid: c^2 = (K + 4/3 G) / rho for dt and q (METHOD.md 12)
            c = math.sqrt(c * c + 4.0 / 3.0 * shear[m] / rho)
        if fail_row >= 0:
            if p <= p_min[m]:
                f[fail_row, k] = 1.0
            if f[fail_row, k] > 0.0 and p < 0.0:
                p = 0.0
        p_out[k] = p          # the update uses them again
        c_out[k] = c
        pt = p + f[F_Q, k]
        s = c + math.sqrt(U * U + V * V)
        if s > smax:
            smax = s
        if not (rho > 0.0 and e >= e_min[m] and math.isfinite(pt) and math.isfinite(s)):
            nbad += 1
        z = f[F_Z, k]
        r = f[F_R, k]
        fp = footprint(f, k, geo, shp)
        bit = np.int32(1 << m)
        Vol = M / acting_density(M, rho, r, alpha, fp)
        ptv = pt * (M / rho) if compat else 0.0   # compatible force: A_WPV = sum w V pt (nodes.node_force)
        ns = n_sub(fp)
        ws = 1.0 / ns
        for sp in range(ns):
            li, lj, fz, fr, sgz, sgr, _ = sub_cell(z, r, sp, fp, geo, ints, refl, shp)
            _deposit(acc, mask, li, lj, ws * (1.0 - fz), ws * fz, 1.0 - fr, fr, pt, M, sgz * U, sgr * V, K, Vol, bit)
            if compat:
                _deposit_pv(acc, li, lj, ws * (1.0 - fz), ws * fz, 1.0 - fr, fr, ptv)
    return smax, nbad
