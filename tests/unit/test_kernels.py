"""Kernel-level checks: equation of state, transfers, smoothing heat, splitting, decomposition."""
import numpy as np
import pytest
from mpi4py import MPI

from ipmpi.deck import load_deck
from ipmpi.domain.decomposition import choose_dims, split
from ipmpi.materials.eos import EOS_IDEAL_GAS, EOS_STIFFENED_GAS, internal_energy, pressure_sound
from ipmpi.particles import F_E, F_M, F_R, F_RHO, F_U, F_V, F_Z
from ipmpi.simulation import Simulation
from ipmpi.step import FREE, INTERIOR, VACUUM, G
from ipmpi.step.split import count_splits, split_particles


def test_eos_round_trip_and_sound_speed():
    par = np.array([1.4, 0.0, 0.0, 0.0])
    e = internal_energy(EOS_IDEAL_GAS, par, 2.0, 3.0)
    p, c = pressure_sound(EOS_IDEAL_GAS, par, 2.0, e)
    assert p == pytest.approx(3.0) and c == pytest.approx(np.sqrt(1.4 * 3.0 / 2.0))
    par = np.array([4.4, 6e8, 0.0, 0.0])      # water-like stiffened gas
    e = internal_energy(EOS_STIFFENED_GAS, par, 1000.0, 1e5)
    p, c = pressure_sound(EOS_STIFFENED_GAS, par, 1000.0, e)
    assert p == pytest.approx(1e5) and c == pytest.approx(np.sqrt(4.4 * (1e5 + 6e8) / 1000.0))


def test_decomposition_choices():
    assert choose_dims("slab", 3, 400, 8) == (3, 1)
    assert choose_dims("auto", 4, 400, 8) == (4, 1)
    assert choose_dims("block", 4, 120, 120) == (2, 2)
    assert choose_dims([1, 2], 2, 100, 100) == (1, 2)
    assert list(split(10, 3)) == [0, 3, 6, 10]


def _sim(scene, *sets):
    return Simulation(load_deck(scene, list(sets)), MPI.COMM_SELF)


def test_uniform_gas_at_rest_stays_at_rest_and_nodes_are_classified():
    sim = _sim("vacuum_expansion", "grid.h=0.01")
    sim.grid_stage()
    cls = sim.cls
    # gas fills z < 0.5: interior nodes inside, free nodes on the surface, vacuum beyond
    i_in, i_surf, i_out = G + 20, G + 50, G + 60
    assert cls[i_in, 4] == INTERIOR and cls[i_surf, 4] == FREE and cls[i_out, 4] == VACUUM
    f0 = sim.P.f[:, :sim.P.n].copy()
    sim.advance(1.0)
    inside = f0[F_Z] < 0.4
    P = sim.P
    order = np.argsort(P.ids[:P.n])
    f1 = P.f[:, :P.n][:, order]
    assert np.abs(f1[F_U][inside]).max() < 1e-12 and np.abs(f1[F_RHO][inside] - 1).max() < 1e-12


def test_smoothing_heat_is_never_negative_and_conserves_energy():
    """With a vanishing time step only the smoothing acts: energy exactly conserved, no particle cooled."""
    sim = _sim("sedov_cylindrical", "grid.h=0.04", "regions[1].hi=[0.08, 0.08]", "numerics.smooth_every=1")
    for _ in range(30):
        sim.advance(1.0)
    e0 = sim.P.f[F_E, :sim.P.n].copy()
    E0 = sim.ledger.rows[-1][9]
    sim.cfl = 1e-9
    sim.advance(1.0)
    E1 = sim.ledger.rows[-1][9]
    assert abs(E1 / E0 - 1) < 1e-8
    assert (sim.P.f[F_E, :sim.P.n] >= e0 - 1e-12 * np.abs(e0).max()).all()


def test_splitting_conserves_mass_momentum_energy():
    """Mass and energy exactly; momentum exactly but for the children mirrored back at a wall or
    the axis, whose normal velocity is reversed (their mirror images' children)."""
    setup = load_deck("sedov_spherical")
    sim = Simulation(setup, MPI.COMM_SELF)
    P = sim.P
    P.f[F_RHO, :P.n] *= 0.2                     # every particle now covers 5 cells
    P.f[F_U, :P.n] = np.linspace(-1, 1, P.n)
    P.f[F_V, :P.n] = np.linspace(0.5, 2, P.n)

    def totals():
        f = P.f[:, :P.n]
        M = f[F_M]
        return np.array([M.sum(), (M * (f[F_E] + 0.5 * (f[F_U] ** 2 + f[F_V] ** 2))).sum()])
    before = totals()
    n0 = P.n
    parent_u = dict(zip(P.ids[:n0], P.f[F_U, :n0]))
    parent_v = dict(zip(P.ids[:n0], P.f[F_V, :n0]))
    parent_zr = {i: (z, r) for i, z, r in zip(P.ids[:n0], P.f[F_Z, :n0], P.f[F_R, :n0])}
    k = count_splits(P.f, P.ids, P.n, sim.geo, 2.0, 4)
    assert k == n0
    P.reserve(P.n + 3 * k)
    P.n = split_particles(P.f, P.ids, P.mat, P.n, sim.geo, 2.0, 4, sim.bc)
    assert P.n == 4 * n0
    assert len(np.unique(P.ids[:P.n])) == P.n
    np.testing.assert_allclose(totals(), before, rtol=1e-12)
    # each child: the parent's velocity, the normal component reversed where it was mirrored at z = 0 or r = 0
    base = (P.ids[:P.n] & ((1 << 56) - 1)) - 1
    parent = base // 4
    pid = {i & ((1 << 56) - 1): i for i in parent_u}
    n_flipped = 0
    for c in range(P.n):
        p = pid[parent[c]]
        U, V = parent_u[p], parent_v[p]
        z, r = parent_zr[p]
        flip_z = P.f[F_U, c] == -U and U != 0.0
        if flip_z:
            assert min(z, 1.2 - z) < 0.5 * np.sqrt(5.0) * 0.01
        flip_r = P.f[F_V, c] == -V
        assert P.f[F_U, c] == U or flip_z
        assert P.f[F_V, c] == V or flip_r
        if flip_r:
            assert min(r, 1.2 - r) < 0.5 * np.sqrt(5.0) * 0.01     # only a parent beside the axis or the wall
            n_flipped += 1
    assert n_flipped > 0
    assert (P.f[F_R, :P.n] >= 0).all() and (P.f[F_Z, :P.n] >= 0).all()
