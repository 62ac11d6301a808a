"""The shock sensor (numerics.sensor; issue 15): where the node velocity is shock-like, and only there, the
viscosity and the smoothing act.

The seed's linear viscosity acts on every compression and its smoothing everywhere; each costs smooth flow a
first-order error (a standing acoustic wave: README "Smooth flow").  The sensor chi in [0, 1] is a node field:

    chi = ((1 - psi_z) |dU/dz| + (1 - psi_r) |dV/dr|) / (|dU/dz| + |dV/dr|)

with psi the limiter of Caramana, Shashkov and Whalen (J. Comput. Phys. 144, 1998, 70; their eq. 36) on the
central differences c of the node velocity along its own axis at the node and its two neighbours,

    psi = max(0, min((c_m + c_p) / (2 c_0), 2 c_m / c_0, 2 c_p / c_0, 1)),

which is 1 - O(h^2) where the velocity is smooth, and falls to 0 at a jump (a neighbour's difference small
beside a large one) and at an extremum of the gradient.  chi weights the two directions by their share of the
velocity differences (compression or expansion), so that a direction with no gradient (a planar flow's
transverse velocity) has no say.  At a node that is not INTERIOR, or with a neighbour that is not (free
surfaces, contacts), or with vacuum two nodes away, chi = 1: there the viscosity and the smoothing act as in
the seed; and so at and within two nodes of a rigid body's nodes, which the classes count as INTERIOR
(seed_near_bodies).

Its two uses (step/update.py, step/compatible.py):
- the linear viscosity q = -B chi' rho c h divV, with chi' the larger of chi interpolated to the particle and
  a compression switch (viscosity_gate; the quadratic term, already second order, is unchanged);
- the smoothing (seed 3.6) is gated per node: Us = U + sum w chi (U_n - U), and the heat
  es = e + |U|^2/2 + sum w chi (K_n - |U|^2/2) - |Us|^2/2, which conserve momentum and energy exactly, as the
  ungated smoothing does (sum over particles of M w chi (U_n - U) is 0 node by node), and whose heat is >= 0
  (Jensen's inequality: Us is a convex combination of U and the U_n).
"""
from numba import njit

from . import INTERIOR, N_U, N_V, VACUUM

# what the sensor gates (the kernels' `gate` argument, bits): the linear viscosity, the smoothing
GATE_VISCOSITY, GATE_SMOOTHING = 1, 2
# the compression switch of the viscosity's gate: full linear viscosity where -h divV > SWITCH c (viscosity_gate)
SWITCH = 0.05


def sensor_gate(key):
    """numerics.sensor (false, true, "viscosity", "smoothing") as the kernels' gate bits."""
    return {False: 0, True: GATE_VISCOSITY | GATE_SMOOTHING, "viscosity": GATE_VISCOSITY,
            "smoothing": GATE_SMOOTHING}[key]


@njit(cache=True, inline="always")
def viscosity_gate(chi, h, div, c):
    """The factor of the linear viscosity at a particle: the larger of the sensor chi (interpolated) and the
    compression switch -h divV / (SWITCH c), at most 1.  The limiter alone reads a shock smeared over three or
    four cells as smooth inside its ramp (the Lax tube's shock then overshoots by 12% and rings); a compression
    that strong is no sound wave: in a wave of amplitude dp / p, -h divV / c is about pi h dp / (gamma p), so
    that the switch is O(h) there and the linear term O(h^2), as the quadratic one."""
    if div < 0.0 and c > 0.0:
        s = -h * div / (SWITCH * c)
        if s > chi:
            chi = s
    return chi if chi < 1.0 else 1.0


@njit(cache=True, inline="always")
def _psi(um2, um1, u0, up1, up2):
    """CSW's limiter on the central differences at a node and its two neighbours (1: smooth, 0: a jump);
    1 where the node has no difference (it then has no weight in chi)."""
    c0 = up1 - um1
    if c0 == 0.0:
        return 1.0
    rm = (u0 - um2) / c0
    rp = (up2 - u0) / c0
    psi = min(0.5 * (rm + rp), 2.0 * rm, 2.0 * rp, 1.0)
    return psi if psi > 0.0 else 0.0


@njit(cache=True)
def seed_near_bodies(chi, bidx):
    """chi = 1 (the seed's viscosity and smoothing) at rigid-body nodes (bidx >= 0, step/bodies.py) and within
    two nodes of one along either axis: the classes count body nodes as INTERIOR, and their velocities are the
    body's reflection, not flow that the limiter may judge."""
    nz, nr = bidx.shape
    for i in range(nz):
        for j in range(nr):
            if bidx[i, j] < 0:
                continue
            for s in range(-2, 3):
                if 0 <= i + s < nz:
                    chi[i + s, j] = 1.0
                if 0 <= j + s < nr:
                    chi[i, j + s] = 1.0


@njit(cache=True)
def shock_sensor(nodes, cls, chi):
    """chi at every node with its 5-point stencils inside the frame (1 on the frame's outer two rows)."""
    nz, nr = cls.shape
    chi[:, :] = 1.0
    for i in range(2, nz - 2):
        for j in range(2, nr - 2):
            if cls[i, j] != INTERIOR:
                continue
            # the node and its neighbours interior, the stencil's ends not vacuum: a rank's classes are right to
            # G - 1 ghost nodes (classify_nodes reads the 8 neighbours), its masks to G, so that chi is the same
            # on every decomposition up to G - 2 ghost nodes, beyond the particles' reach
            inside = True
            for s in (-1, 1):
                if cls[i + s, j] != INTERIOR or cls[i, j + s] != INTERIOR:
                    inside = False
                if cls[i + 2 * s, j] == VACUUM or cls[i, j + 2 * s] == VACUUM:
                    inside = False
            if not inside:
                continue
            gz = abs(nodes[i + 1, j, N_U] - nodes[i - 1, j, N_U])
            gr = abs(nodes[i, j + 1, N_V] - nodes[i, j - 1, N_V])
            if gz + gr == 0.0:
                chi[i, j] = 0.0
                continue
            pz = _psi(nodes[i - 2, j, N_U], nodes[i - 1, j, N_U], nodes[i, j, N_U], nodes[i + 1, j, N_U],
                      nodes[i + 2, j, N_U])
            pr = _psi(nodes[i, j - 2, N_V], nodes[i, j - 1, N_V], nodes[i, j, N_V], nodes[i, j + 1, N_V],
                      nodes[i, j + 2, N_V])
            chi[i, j] = ((1.0 - pz) * gz + (1.0 - pr) * gr) / (gz + gr)
