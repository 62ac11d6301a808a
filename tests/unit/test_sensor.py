"""The shock sensor (numerics.sensor, ipmpi/step/sensor.py) and the gated smoothing (update.gated_start)."""
import numpy as np
import pytest
from mpi4py import MPI

from ipmpi.deck import load_deck
from ipmpi.particles import F_E, F_M, F_U, F_V
from ipmpi.simulation import Simulation
from ipmpi.step import FREE, INTERIOR, N_NODE, N_U, N_V, VACUUM, G
from ipmpi.step.sensor import SWITCH, sensor_gate, shock_sensor, viscosity_gate
from ipmpi.step.update import gated_start, smoothed_start


def _nodes(u, v=None):
    nz, nr = u.shape
    nodes = np.zeros((nz, nr, N_NODE))
    nodes[..., N_U] = u
    if v is not None:
        nodes[..., N_V] = v
    return nodes, np.full((nz, nr), INTERIOR, dtype=np.int8)


@pytest.mark.parametrize("n", [50, 100, 200])
def test_the_sensor_is_small_on_smooth_flow_and_falls_as_h_squared(n):
    """A smooth monotone velocity: chi = O(h^2).  (At an extremum of the velocity the differences change
    sign and chi = 1 on a node or two, as CSW's limiter does; there the compression is 0 to first order, and
    the smoothing's error on those nodes is O(h^2) in L1: the standing wave converges at second order.)"""
    z = (np.arange(n + 1) / n)[:, None] * np.ones((1, 12))
    u = np.sin(0.5 * np.pi * z)         # increasing on [0, 1]
    nodes, cls = _nodes(u)
    chi = np.ones(cls.shape)
    shock_sensor(nodes, cls, chi)
    inner = chi[4:-4, 2:-2]
    assert inner.max() < 12.0 / n ** 2      # measured about 2.5 h^2: 9.9e-4 at n = 50
    assert (chi[:2] == 1).all() and (chi[-2:] == 1).all(), "the frame's outer rows stay 1"


def test_the_sensor_is_one_at_a_jump_and_zero_on_linear_flow():
    n = 60
    z = (np.arange(n + 1) / n)[:, None] * np.ones((1, 12))
    u = np.where(z < 0.5, 1.0, 0.0) + 0.01 * z         # a jump between nodes 29 and 30 on a gentle slope
    v = 1e-4 * np.arange(12)[None, :] * np.ones((n + 1, 1))     # linear across: the limiter passes it
    nodes, cls = _nodes(u, v)
    chi = np.ones(cls.shape)
    shock_sensor(nodes, cls, chi)
    assert chi[29, 5] > 0.9 and chi[30, 5] > 0.9         # at the jump's two nodes
    assert chi[10:25, 5].max() < 1e-6 and chi[35:55, 5].max() < 1e-6    # linear there: no limiter
    # a non-interior node in a stencil: the seed's viscosity and smoothing (chi = 1) there
    cls[40, 5] = FREE
    shock_sensor(nodes, cls, chi)
    assert chi[39:42, 5].min() == 1.0 and chi[38, 5] < 1e-6 and chi[42, 5] < 1e-6
    cls[40, 5] = VACUUM                     # vacuum two nodes away, too
    shock_sensor(nodes, cls, chi)
    assert chi[38:43, 5].min() == 1.0 and chi[37, 5] < 1e-6 and chi[43, 5] < 1e-6


def test_gated_smoothing_is_the_seeds_at_chi_1_and_never_cools():
    rng = np.random.default_rng(7)
    for _ in range(2000):
        U, V, e = rng.normal(size=3)
        e = abs(e)
        w = rng.dirichlet(np.ones(4))          # the particle's four node weights
        chi = rng.uniform(size=4)
        Un, Vn = rng.normal(size=4), rng.normal(size=4)
        Kn = 0.5 * (Un ** 2 + Vn ** 2) + abs(rng.normal(size=4))   # a node's mean |U|^2/2 >= |mean U|^2/2
        Us, Vs, es = gated_start(U, V, e, (w * chi * Un).sum(), (w * chi * Vn).sum(), (w * chi * Kn).sum(),
                                 (w * chi).sum())
        assert es >= e
        Ut, Vt, et = smoothed_start(True, U, V, e, (w * Un).sum(), (w * Vn).sum(), (w * Kn).sum())
        U1, V1, e1 = gated_start(U, V, e, (w * Un).sum(), (w * Vn).sum(), (w * Kn).sum(), 1.0)
        assert (U1, V1) == pytest.approx((Ut, Vt), abs=1e-14) and e1 == pytest.approx(et, abs=1e-12)


def _wave(sensor):
    """The smooth-flow deck (ipmpi.diagnostics.acoustic) but with a strong wave (A = 0.3), 40 steps."""
    from ipmpi.diagnostics.acoustic import _deck
    import tomli_w
    import tempfile
    import os
    d = _deck(50, 1, {"sensor": sensor, "smooth_every": 1, "force": "compatible"})
    d["run"]["t_end"] = 0.3
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "w.toml")
        with open(path, "wb") as fh:
            tomli_w.dump(d, fh)
        sim = Simulation(load_deck(path), MPI.COMM_SELF)
    return sim


def test_the_gated_smoothing_conserves_momentum_and_energy_node_by_node():
    """1-D particles with random masses, velocities and energies, hat weights to their two nodes, node values
    mass-weighted (as nodes.node_values), random chi: the gated smoothing (gated_start on the sums the update
    kernels form) keeps sum M U and sum M (e + |U|^2 / 2) to round-off, and never cools a particle."""
    rng = np.random.default_rng(11)
    n_nodes, n = 40, 300
    x = rng.uniform(0.0, n_nodes - 1.0, n)
    M = rng.uniform(0.5, 2.0, n)
    U, V = rng.normal(size=n), rng.normal(size=n)
    e = rng.uniform(0.1, 1.0, n)
    i0 = np.minimum(x.astype(int), n_nodes - 2)
    f = x - i0
    W = np.zeros((n, n_nodes))
    W[np.arange(n), i0] = 1.0 - f
    W[np.arange(n), i0 + 1] = f
    Mn = W.T @ M
    Un, Vn = (W.T @ (M * U)) / Mn, (W.T @ (M * V)) / Mn
    Kn = (W.T @ (M * 0.5 * (U * U + V * V))) / Mn
    chi = rng.uniform(size=n_nodes)
    Us, Vs, es = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        w = W[k] * chi
        Us[k], Vs[k], es[k] = gated_start(U[k], V[k], e[k], w @ Un, w @ Vn, w @ Kn, w.sum())
    assert (M * Us).sum() == pytest.approx((M * U).sum(), abs=1e-11)
    assert (M * Vs).sum() == pytest.approx((M * V).sum(), abs=1e-11)
    E0 = (M * (e + 0.5 * (U * U + V * V))).sum()
    assert (M * (es + 0.5 * (Us * Us + Vs * Vs))).sum() == pytest.approx(E0, rel=1e-13)
    assert (es >= e).all()
    assert np.abs(Us - U).max() > 0.1, "the smoothing acted"


def test_the_gated_run_keeps_the_compatible_forces_energy():
    """Walls all round and the compatible force, whose ledger closes to round-off: the total energy stays
    exact with the gated smoothing every step, where chi is small on most nodes and 1 at the shocks."""
    out = {}
    for sensor in (False, True):
        sim = _wave(sensor)
        P = sim.P
        n = P.n
        z = P.f[0, :n]
        P.f[F_U, :n] = 0.3 * np.sin(np.pi * z) * np.sqrt(1.4)      # a strong wave: shocks form, chi > 0

        def energy():
            k = P.n
            return float((P.f[F_M, :k] * (P.f[F_E, :k] + 0.5 * (P.f[F_U, :k] ** 2 + P.f[F_V, :k] ** 2))).sum())
        e0 = energy()
        while sim.t < 0.3 * (1 - 1e-12):
            sim.advance(0.3)
        out[sensor] = abs(energy() / e0 - 1.0), sim.chi.copy() if sensor else None
    assert out[True][0] < 1e-10 and out[False][0] < 1e-10
    chi = out[True][1]
    assert chi.shape == sim.cls.shape and 0.0 <= chi.min() and chi.max() <= 1.0
    inner = chi[G + 2:-G - 2, G:-G]                     # the strip's own nodes, off its walls
    assert (inner < 0.5).mean() > 0.3 and (inner > 0.5).any(), "the gate acted, and not everywhere"


def test_the_viscosity_gate_takes_the_compression_switch_and_the_deck_key():
    h, c = 0.01, 2.0
    assert viscosity_gate(0.3, h, 0.0, c) == 0.3                     # no compression: the sensor's value
    assert viscosity_gate(0.0, h, +50.0, c) == 0.0                    # expansion: none
    div = -0.5 * SWITCH * c / h                                       # half the switch's compression
    assert viscosity_gate(0.1, h, div, c) == pytest.approx(0.5)
    assert viscosity_gate(0.0, h, 10 * div, c) == 1.0                 # a shock: the full linear term
    assert viscosity_gate(0.2, h, div, 0.0) == 0.2                    # no sound speed (vacuum): the sensor's
    assert [sensor_gate(k) for k in (False, True, "viscosity", "smoothing")] == [0, 3, 1, 2]
