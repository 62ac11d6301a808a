"""Rigid bodies inside the grid ([[bodies]]; step/bodies.py; seed section 4, METHOD.md 6).

The figures in the comments were measured with the decks below (coarse grids, a few seconds each); each
tolerance is the measured figure with a margin of about 1.5 (round-off: an order of magnitude)."""
import numpy as np
import pytest
from mpi4py import MPI

from conftest import run_ipmpi
from ipmpi.deck import DeckError, load_deck
from ipmpi.fields import F_R, F_U, F_V, F_Z
from ipmpi.simulation import Simulation
from ipmpi.step.bodies import surface

GAS = """
[materials.gas]
eos = "ideal_gas"
gamma = 1.4
"""

# gas at rest, p = rho = 1, around a body in the middle of a walled square (20 x 20 cells)
REST = """
[run]
t_end = 0.2
[grid]
geometry = "{geometry}"
lo = [0.0, 0.0]
hi = [1.0, 1.0]
h = 0.05
""" + GAS + """
[[regions]]
material = "gas"
shape = "box"
lo = [0.0, 0.0]
hi = [1.0, 1.0]
rho = 1.0
p = 1.0
[[bodies]]
shape = "box"
lo = [0.4, 0.4]
hi = [0.6, 0.6]
"""

# a uniform stream (u = 0.5, Mach 0.42) through a walled channel with outflow ends, onto a fixed body
STREAM = """
[run]
t_end = 0.6
[grid]
lo = [0.0, 0.0]
hi = [2.0, 0.5]
h = 0.025
[boundary]
z_lo = "outflow"
z_hi = "outflow"
""" + GAS + """
[[regions]]
material = "gas"
shape = "box"
lo = [0.0, 0.0]
hi = [2.0, 0.5]
rho = 1.0
p = 1.0
velocity = [0.5, 0.0]
[[bodies]]
shape = "box"
lo = [1.0, 0.15]
hi = [1.2, 0.35]
"""

# a blob of gas (p = 0.1, u = 0.3) splashing on a fixed box, far from every grid boundary
BLOB = """
[run]
t_end = 0.5
[grid]
lo = [0.0, 0.0]
hi = [3.0, 3.0]
h = 0.025
""" + GAS + """
[[regions]]
material = "gas"
shape = "box"
lo = [1.0, 1.25]
hi = [1.5, 1.75]
rho = 1.0
p = 0.1
velocity = [0.3, 0.0]
[[bodies]]
shape = "box"
lo = [1.55, 1.35]
hi = [1.75, 1.65]
"""

SHAPES = {"box": 'bodies[0]={shape="box",lo=[0.4,0.4],hi=[0.6,0.6]}',
          "disc": 'bodies[0]={shape="disc",center=[0.5,0.5],radius=0.17}',
          "polygon": 'bodies[0]={shape="polygon",points=[[0.3,0.3],[0.7,0.35],[0.45,0.7]]}',
          "sphere": 'bodies[0]={shape="disc",center=[0.5,0.0],radius=0.17}'}   # axisymmetric, on the axis


def _deck(tmp_path, text, name="deck.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _sim(path, *sets):
    return Simulation(load_deck(path, list(sets)), MPI.COMM_SELF)


def _deepest(sim):
    """The largest depth (>= 0) of a particle inside a body, in cells."""
    B, P = sim.bodies, sim.P
    worst = 0.0
    for k in range(B.nb):
        for p in range(P.n):
            s, _, _ = surface(B.table, B.verts, k, sim.t, P.f[F_Z, p], P.f[F_R, p])
            worst = max(worst, -s)
    return worst / sim.setup.h


def _run(sim, each=None):
    while sim.t < sim.setup.t_end * (1 - 1e-12):
        sim.advance(sim.setup.t_end)
        if each is not None:
            each(sim)


def _closure(sim):
    """Relative drift of particles + outflow + bodies: (momentum z, total energy less the bodies' work)."""
    L = sim.ledger.table()
    P = L["momentum_z"] + L["out_momentum_z"] + L["body_momentum_z"]
    E = L["total_energy"] + L["out_energy"] - L["body_work"]
    return abs(P[-1] - P[0]) / abs(P[0]), abs(E[-1] - E[0]) / abs(E[0])


# ---------------------------------------------------------------- the deck
@pytest.mark.parametrize("override, key, words", [
    ("bodies[0].lo2=[0.4, 0.4]", "bodies[0].lo2", "did you mean 'lo'"),
    ("bodies[0].material=gas", "bodies[0].material", "allowed here: velocity, shape, lo, hi"),
    ("bodies[0].shape=circle", "bodies[0]", "'box', 'disc', 'polygon'"),
    ("bodies[0].hi=[0.3, 0.6]", "bodies[0].hi[0]", "greater than lo[0]"),
    ("bodies[0].velocity=[1.0]", "bodies[0].velocity", "at least 2 items"),
    ("bodies[0].velocity=[5.0, 0.0]", "bodies[0]", "outside the grid at t_end"),
    ("bodies[0]={shape=\"disc\",center=[1.5,0.5],radius=0.1}", "bodies[0]", "outside the grid at t = 0"),
    ("bodies[0]={shape=\"disc\",center=[0.5,0.5],radius=-0.1}", "bodies[0].radius", "greater than 0"),
    ("bodies[0]={shape=\"polygon\",points=[[0.3,0.3],[0.7,0.7],[0.7,0.3],[0.3,0.7]]}", "bodies[0].points",
     "crosses itself"),
])
def test_bad_bodies_are_refused_naming_the_key(tmp_path, override, key, words):
    path = _deck(tmp_path, REST.format(geometry="planar"))
    with pytest.raises(DeckError) as err:
        load_deck(path, [override])
    assert err.value.key == key and words in str(err.value), str(err.value)


def test_a_body_moves_along_the_axis_only_and_a_bad_body_exits_2(tmp_path):
    path = _deck(tmp_path, REST.format(geometry="axisymmetric"))
    with pytest.raises(DeckError) as err:
        load_deck(path, ["bodies[0].velocity=[0.0, 0.1]"])
    assert err.value.key == "bodies[0].velocity[1]"
    proc = run_ipmpi([path, "--check", "--set", "bodies[0].lo2=1"])
    assert proc.returncode == 2 and "bodies[0].lo2" in proc.stderr and "Traceback" not in proc.stderr
    proc = run_ipmpi([path, "--check"], check=0)
    assert "bodies      box lo = [0.4, 0.4], hi = [0.6, 0.6], at rest" in proc.stdout + proc.stderr


def test_cells_inside_a_body_are_vacuum_and_a_body_may_be_cut_by_the_axis(tmp_path):
    """The cells whose centre lies in a body are painted by no region (removed, whatever the regions say):
    4 x 4 of the 400 for the box; a sphere on the axis (a disc centred at r = 0) is cut there."""
    path = _deck(tmp_path, REST.format(geometry="planar"))
    s = load_deck(path)
    assert s.region_cells[0] == 400 - 16 and (s.cell_owner[8:12, 8:12] == -1).all()
    s = load_deck(_deck(tmp_path, REST.format(geometry="axisymmetric"), "axi.toml"), [SHAPES["sphere"]])
    centres = 0.05 * (np.arange(20) + 0.5)
    Z, R = np.meshgrid(centres, centres, indexing="ij")
    assert np.array_equal(s.cell_owner == -1, (Z - 0.5) ** 2 + R ** 2 <= 0.17 ** 2)


def test_particles_painted_inside_a_body_go_onto_its_surface(tmp_path):
    """ppc 2 x 2: a cell whose centre is outside a disc can have particles inside it; they start on the surface."""
    sim = _sim(_deck(tmp_path, REST.format(geometry="planar")), SHAPES["disc"], "regions[0].ppc=[2, 2]")
    assert _deepest(sim) < 1e-12


# ---------------------------------------------------------------- at rest
@pytest.mark.parametrize("force", ["seed", "compatible"])
@pytest.mark.parametrize("shape", ["box", "disc", "polygon", "sphere"])
def test_gas_at_rest_around_a_body_stays_at_rest(tmp_path, force, shape):
    """No particle moves: the body's nodes are walls to the gas, not a free surface.  Measured largest
    |U|: seed 6e-17 (any shape); compatible 1.8e-15 (planar).  In axisymmetric geometry the compatible
    force moves the gas by 2.9e-3 at the outer wall r = 1 without any body (not the bodies'), and by as much
    beside the sphere, so that case is the seed's only."""
    if shape == "sphere" and force == "compatible":
        pytest.skip("the compatible force's own 2.9e-3 at an axisymmetric outer wall, with or without a body")
    geometry = "axisymmetric" if shape == "sphere" else "planar"
    sim = _sim(_deck(tmp_path, REST.format(geometry=geometry)), SHAPES[shape], f"numerics.force={force}")
    _run(sim)
    P = sim.P
    assert np.abs(P.f[[F_U, F_V], :P.n]).max() < 2e-14
    assert np.abs(sim.ledger.table()["body_momentum_z"]).max() < 1e-14


# ---------------------------------------------------------------- a stream
@pytest.mark.parametrize("body", [None, 'bodies[0].lo=[1.0, 0.0]',                 # a box; one on the wall r = 0
                                  'bodies[0]={shape="disc",center=[1.0,0.25],radius=0.1}'])
def test_a_stream_on_a_fixed_body_gives_it_the_momentum_the_particles_lose(tmp_path, body):
    """The compatible force: particles + outflow + body conserve momentum and energy to round-off (measured
    1.9e-14 and 3.0e-14 in all three; the seed force is not momentum-conserving at an open boundary, see
    the blob below), and no particle is ever inside the body (measured: none)."""
    sets = ["numerics.force=compatible"] + ([body] if body else [])
    sim = _sim(_deck(tmp_path, STREAM), *sets)
    depth = []
    _run(sim, lambda s: depth.append(_deepest(s)))
    momentum, energy = _closure(sim)
    assert momentum < 1e-13 and energy < 1e-13
    assert max(depth) < 1e-12
    assert sim.ledger.table()["body_momentum_z"][-1] > 0.04     # the body is pushed downstream (measured 0.052 .. 0.2)


@pytest.mark.parametrize("force, tol", [("compatible", 1e-13), ("seed", 0.11)])
def test_a_blob_splashing_on_a_body(tmp_path, force, tol):
    """Far from every grid boundary the ledger's momentum is the particles' and the body's.  Compatible:
    closes to round-off (measured 1e-14 of the loss).  Seed: its body impulse (the pt at the body's nodes
    and near them in its force dt sum W grad pt, plus the particle stage) is the particles' loss to 7.4%
    (measured 0.0332 against 0.0309); the rest is the seed force's own departure from momentum
    conservation (4e-3 of the blob's momentum over the run without the body)."""
    sim = _sim(_deck(tmp_path, BLOB), f"numerics.force={force}")
    _run(sim)
    L = sim.ledger.table()
    lost = L["momentum_z"][0] - L["momentum_z"][-1]
    assert lost > 0.025                                               # measured 0.031
    assert abs(L["body_momentum_z"][-1] - lost) < tol * lost


# ---------------------------------------------------------------- a moving body
def _shock(sim, rho0, rho1):
    """The shock's z: where the density, averaged over each column of cells, crosses (rho0 + rho1) / 2 last."""
    P, h = sim.P, sim.setup.h
    z, rho = P.f[F_Z, :P.n], P.f[4, :P.n]
    col = np.floor(z / h).astype(int)
    mean = np.bincount(col, rho, minlength=col.max() + 1) / np.maximum(np.bincount(col, minlength=col.max() + 1), 1)
    mid = 0.5 * (rho0 + rho1)
    k = np.nonzero(mean > mid)[0].max()
    return h * (k + 0.5 + (mean[k] - mid) / (mean[k] - mean[k + 1]))


# measured (speed, rho behind, u behind, energy closure): seed -4.1e-4, 8.0e-4, -1.7e-4, 2.6e-3; compatible
# 1.6e-3, -7.5e-3, 2.7e-2 (its particles behind the shock scatter by 4.7% in rho, from the impulsive start:
# with a grid wall instead of the piston, 1.4%; the seed's 0.03%), 1.9e-15
@pytest.mark.parametrize("force, speed, rho, u, energy", [("seed", 1e-3, 2e-3, 5e-4, 4e-3),
                                                          ("compatible", 2.5e-3, 1.2e-2, 4e-2, 1e-13)])
def test_a_piston_drives_the_rankine_hugoniot_shock(force, speed, rho, u, energy):
    """The embedded piston scene: the shock speed between t = 0.5 and 1 against the exact piston problem
    (Us = 1.52066; scenes/piston.toml), the mean state behind it (clear of the piston's face, where the
    wall heating is), the piston's work against p1 u_p A t (measured 1.008 and 1.010 of it: the impulsive
    start does more), and the energy ledger with that work."""
    sim = Simulation(load_deck("piston", [f"numerics.force={force}"]), MPI.COMM_SELF)
    rho0, up, (rho1, _, p1) = 1.0, 0.5, sim.setup.deck.reference.left
    us = 0.3 + np.sqrt(0.09 + 1.4)
    z = []
    for t in (0.5, 1.0):
        while sim.t < t * (1 - 1e-12):
            sim.advance(t)
        z.append(_shock(sim, rho0, rho1))
    assert abs((z[1] - z[0]) / 0.5 / us - 1) < speed
    P = sim.P
    behind = (P.f[F_Z, :P.n] > 0.1 + up + 0.25) & (P.f[F_Z, :P.n] < z[1] - 0.1)
    assert abs(P.f[4, :P.n][behind].mean() / rho1 - 1) < rho
    assert abs(P.f[F_U, :P.n][behind].mean() / up - 1) < u
    L = sim.ledger.table()
    assert 0.99 < L["body_work"][-1] / (p1 * up * 0.05 * 1.0) < 1.02
    E = L["total_energy"] + L["out_energy"] - L["body_work"]
    assert abs(E[-1] / E[0] - 1) < energy


def test_the_shock_sensor_keeps_the_seeds_terms_beside_a_body(tmp_path):
    """numerics.sensor: chi = 1 at the body's nodes and within two nodes of them (the classes count them as
    interior; sensor.seed_near_bodies), small in the gas at rest away from it."""
    from ipmpi.step import G
    sim = _sim(_deck(tmp_path, STREAM), "numerics.sensor=true")
    for _ in range(5):
        sim.advance(sim.setup.t_end)
    body = sim.bodies.bidx >= 0
    assert body.any()
    chi = sim.chi
    assert (chi[body] == 1.0).all()
    near = np.zeros_like(body)
    for s in (-2, -1, 1, 2):
        near |= np.roll(body, s, axis=0) | np.roll(body, s, axis=1)
    assert (chi[near] == 1.0).all()
    far = ~near & ~body
    far[:G + 3] = far[-G - 3:] = False
    far[:, :G + 3] = far[:, -G - 3:] = False
    assert np.median(chi[far]) < 0.1
