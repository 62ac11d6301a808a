"""Contacts between materials (issue 11 items 2-4; seed section 4; step/contacts.py): the seed's sliding
velocity (4.1)-(4.2) as misprint 9 mends it, separation beyond p*, a sliding layer that keeps its speed, a
free surface at rest that stays at rest."""
import math

import numpy as np
import pytest
from mpi4py import MPI

from ipmpi.deck import load_deck
from ipmpi.fields import F_R, F_U, F_V, F_Z
from ipmpi.simulation import Simulation
from ipmpi.step import CONTACT, FREE, N_MASK, N_PT, VACUUM
from ipmpi.step.contacts import normal_projection, separate_contacts, sliding_node_velocity


def test_sliding_velocity_keeps_the_nodes_normal_and_the_particles_tangential_part():
    rng = np.random.default_rng(1)
    for _ in range(20):
        a = rng.uniform(0, 2 * math.pi)
        N = np.array([math.cos(a), math.sin(a)])
        T = np.array([-N[1], N[0]])
        node, part = rng.standard_normal(2), rng.standard_normal(2)
        bar = np.array(sliding_node_velocity(node[0], node[1], N[0], N[1], part[0], part[1]))
        assert abs(bar @ N - node @ N) < 1e-14 and abs(bar @ T - part @ T) < 1e-14


def test_normal_projection_replaces_the_normal_part_by_the_weight_of_the_contact_nodes():
    N = np.array([0.6, 0.8])
    w, un, U1 = 0.25, 2.0, np.array([1.0, -1.0])
    Uf, Vf, heat = normal_projection(U1[0], U1[1], w * N[0] ** 2, w * N[0] * N[1], w * N[1] ** 2,
                                     w * un * N[0], w * un * N[1])
    want = U1 + w * (un - U1 @ N) * N
    assert np.allclose([Uf, Vf], want, atol=1e-15)
    assert abs(heat - 0.5 * (U1 @ U1 - want @ want)) < 1e-15


def test_a_contact_in_tension_beyond_p_star_separates():
    nodes = np.zeros((3, 1, 8))
    cls = np.full((3, 1), CONTACT, dtype=np.int8)
    nodes[:, 0, N_MASK] = 3                     # materials 0 and 1
    nodes[:, 0, N_PT] = [-2.0, -0.5, 1.0]
    sep = np.zeros((3, 1), dtype=np.int8)
    assert separate_contacts(nodes, cls, np.array([1.0, np.inf]), sep) == 1 and list(sep[:, 0]) == [1, 0, 0]
    # a one-node crack (VACUUM) between free nodes, pt = 0 on both
    assert list(cls[:, 0]) == [VACUUM, FREE, CONTACT] and nodes[0, 0, N_PT] == 0.0 and nodes[1, 0, N_PT] == 0.0
    cls[:] = CONTACT
    assert separate_contacts(nodes, cls, np.array([np.inf, np.inf]), sep) == 0 and (sep == 2).all()   # bonded   # no spall: never


SLIDE = """
[run]
t_end = {t_end}
snapshots = 1
[grid]
geometry = "planar"
lo = [0.0, 0.0]
hi = [1.0, 0.5]
h = 0.0125
[boundary]
z_lo = "outflow"
z_hi = "outflow"
r_lo = "wall"
r_hi = "wall"
[materials.lower]
eos = "ideal_gas"
gamma = 1.4
[materials.upper]
eos = "ideal_gas"
gamma = 1.4
[[regions]]
material = "lower"
shape = "box"
lo = [0.0, 0.0]
hi = [1.0, 0.25]
rho = 1.0
p = 1.0
[[regions]]
material = "{upper}"
shape = "box"
lo = [0.0, 0.25]
hi = [1.0, 0.5]
rho = 1.0
p = 1.0
velocity = [0.1, 0.0]
"""


def _slide(tmp_path, upper, force="seed", t_end=0.2):
    deck = tmp_path / f"slide_{upper}_{force}.toml"
    deck.write_text(SLIDE.format(t_end=t_end, upper=upper) + f'[numerics]\nforce = "{force}"\n')
    sim = Simulation(load_deck(str(deck)), MPI.COMM_SELF)
    while sim.t < t_end - 1e-12:
        sim.advance(t_end)
    P = sim.P
    f, n = P.f[:, :P.n], P.n
    mid = (f[F_Z] > 0.4) & (f[F_Z] < 0.6)      # beyond the rarefactions from the open ends at t = 0.2
    return f, P.mat[:n], mid


@pytest.mark.parametrize("force", ["seed", "compatible"])
def test_a_layer_slides_without_friction_along_another(tmp_path, force):
    """Gas layers at the same pressure, the upper one sliding at U = 0.1 along the lower one at rest
    (outflow ends, walls above and below; 0.2 s, about 25 steps with 4 smoothing steps): every particle
    keeps its tangential speed to 1e-3 of it (issue 11 item 3), and the normal velocity stays continuous
    (it is zero on both sides).  The same deck with one material on both sides (no contact) shows the
    friction that smoothing exerts without the seed's (4.1)-(4.2): it fails the test."""
    f, mat, mid = _slide(tmp_path, "upper", force)
    u, v = f[F_U][mid], f[F_V][mid]
    lower, upper = mat[mid] == 0, mat[mid] == 1
    assert np.abs(u[lower]).max() < 1e-4 and np.abs(u[upper] - 0.1).max() < 1e-4   # issue: 1e-3 of 0.1
    assert np.abs(v).max() < 1e-4
    f1, _, mid1 = _slide(tmp_path, "lower", force)          # one material: the layers are smoothed together
    near = mid1 & (np.abs(f1[F_R] - 0.25) < 0.0125)
    assert np.abs(f1[F_U][near & (f1[F_R] > 0.25)] - 0.1).max() > 1e-2


def test_a_free_surface_at_rest_stays_at_rest(tmp_path):
    """A column of water (stiffened gas at p = 0) on a rigid floor with vacuum above and beside it, no
    gravity: 50 steps later nothing has moved beyond round-off (issue 11 item 2)."""
    deck = tmp_path / "column.toml"
    deck.write_text("""
[run]
t_end = 1.0e-3
snapshots = 1
[grid]
geometry = "planar"
lo = [0.0, 0.0]
hi = [0.2, 0.2]
h = 0.005
[materials.water]
eos = "stiffened_gas"
gamma = 4.4
p_inf = 6.0e8
[materials.air]
eos = "ideal_gas"
gamma = 1.4
[[regions]]
material = "water"
shape = "box"
lo = [0.0, 0.05]
hi = [0.1, 0.15]
rho = 1000.0
p = 0.0
""")
    sim = Simulation(load_deck(str(deck)), MPI.COMM_SELF)
    z0 = sim.P.f[F_Z, :sim.P.n].copy()
    r0 = sim.P.f[F_R, :sim.P.n].copy()
    for _ in range(50):
        sim.advance(1.0)
    P = sim.P
    c = math.sqrt(4.4 * 6.0e8 / 1000.0)
    assert np.abs(P.f[F_U, :P.n]).max() < 1e-9 * c and np.abs(P.f[F_V, :P.n]).max() < 1e-9 * c
    by_id = np.argsort(P.ids[:P.n])            # painted in the order of their ids; a step sorts them by cell
    assert np.abs(P.f[F_Z, by_id] - z0).max() < 1e-12 and np.abs(P.f[F_R, by_id] - r0).max() < 1e-12


PULL = """
[run]
t_end = {t_end}
snapshots = 1
[grid]
geometry = "planar"
lo = [-0.01, 0.0]
hi = [0.11, 0.004]
h = 0.001
[materials.steel]
eos = "mie_gruneisen"
rho0 = 7900.0
c0 = 4570.0
s = 1.49
gamma0 = 1.93
[materials.water]
eos = "stiffened_gas"
gamma = 4.4
p_inf = 6.0e8
{spall}
[[regions]]
material = "steel"
shape = "box"
lo = [0.0, 0.0]
hi = [0.05, 0.004]
rho = 7900.0
e = 0.0
velocity = [-10.0, 0.0]
[[regions]]
material = "water"
shape = "box"
lo = [0.05, 0.0]
hi = [0.1, 0.004]
rho = 1000.0
p = 0.0
velocity = [10.0, 0.0]
"""


def _pull(tmp_path, spall, t_end=20e-6):
    deck = tmp_path / f"pull_{bool(spall)}.toml"
    deck.write_text(PULL.format(t_end=t_end, spall=f"spall = {spall!r}" if spall else ""))
    sim = Simulation(load_deck(str(deck)), MPI.COMM_SELF)
    while sim.t < t_end - 1e-15:
        sim.advance(t_end)
    P = sim.P
    f, mat, p = P.f[:, :P.n], P.mat[:P.n], P.p[:P.n]
    gap = f[F_Z][mat == 1].min() - f[F_Z][mat == 0].max()
    return gap, p[mat == 1].min()


def test_a_contact_in_tension_separates_beyond_the_spall_of_water(tmp_path):
    """Steel and water at p = 0 pulled apart at 10 m/s each (1-D strip, 1 mm cells): bonded, the contact
    goes into tension, about rho c v = 2e7 Pa in the water (measured -3.6e7 Pa, and no gap: 0.998 mm between
    the last steel and the first water particle at 20 us, from 1.0 mm).  With the water's spall p* = 1e6 Pa
    the water fails (its EOS's cutoff, then no tension: p2g's `failed`), the contact separates (a one-node
    crack between two free surfaces, contacts.separate_contacts; a contact not in compression is not held
    by the normal velocity) and the bodies part as the kinematics say, by 2 v t = 0.4 mm in 20 us:
    measured 1.4001 mm (1.8001 mm at 40 us, kinematic 1.8)."""
    gap, p_min = _pull(tmp_path, 1.0e6)
    gap0, p_min0 = _pull(tmp_path, None)
    assert p_min >= -1.0e6 * (1 + 1e-12) and p_min0 < -1.0e7
    assert abs(gap - 1.4e-3) < 0.01e-3 and abs(gap0 - 1.0e-3) < 0.01e-3     # a hundredth of a cell


def test_the_compatible_forms_projection_is_paid_by_the_particle():
    """contacts.paid_projection: a particle sped up by the contact's normal velocity pays the kinetic energy from
    its own e, and only as far as e reaches: its total energy (kinetic + e) is unchanged to round-off and e stays
    >= 0; with e enough it takes the full projection.  (Before: a particle whose e could not pay kept its e and
    gained the speed, which made 2.4% of the energy in gurney_sandwich and 2.2% in shaped_charge.)"""
    from ipmpi.step.contacts import paid_projection
    rng = np.random.default_rng(3)
    for _ in range(200):
        U1, V1, Uf, Vf = rng.normal(size=4)
        e = abs(rng.normal()) * rng.choice([1e-3, 1.0, 10.0])
        U, V, heat = paid_projection(U1, V1, Uf, Vf, e)
        assert 0.5 * (U * U + V * V) + e + heat == pytest.approx(0.5 * (U1 * U1 + V1 * V1) + e, abs=1e-12)
        assert e + heat >= -1e-12
        if 0.5 * (Uf * Uf + Vf * Vf - U1 * U1 - V1 * V1) <= e:
            assert (U, V) == (Uf, Vf)
        else:               # stopped on the segment toward (Uf, Vf), where e is spent
            s = ((U - U1) * (Uf - U1) + (V - V1) * (Vf - V1)) / ((Uf - U1) ** 2 + (Vf - V1) ** 2)
            assert 0.0 <= s < 1.0 and e + heat == pytest.approx(0.0, abs=1e-12)


def test_the_floor_a_contact_may_cool_a_particle_to():
    """materials.eos.floor_energy: JWL products down to their 0 K isotherm (A/R1 exp(-R1 v) + B/R2 exp(-R2 v))
    / rho0 (Comp B at v = 1.29: 0.0130, where e = 0 would still give 0.036 Mbar and is colder than absolute
    zero); a Mie-Gruneisen metal to its zero-pressure energy but never below 0 (compressed copper's is negative);
    an ideal gas to 0."""
    from ipmpi.materials import eos as E
    from ipmpi.deck import load_deck
    s = load_deck("shaped_charge", [])
    cb, cu = s.material_names.index("compb"), s.material_names.index("copper")
    rho = 1.717 / 1.29
    cold = (5.242 / 4.2 * math.exp(-4.2 * 1.29) + 0.07678 / 1.1 * math.exp(-1.1 * 1.29)) / 1.717
    assert E.floor_energy(s.eos_kind[cb], s.eos_par[cb], rho) == pytest.approx(cold, rel=1e-12)
    assert cold == pytest.approx(0.0130, abs=1e-4)
    assert E.floor_energy(s.eos_kind[cu], s.eos_par[cu], 1.2 * 8.93) == 0.0
    assert E.energy_from_pressure(s.eos_kind[cu], s.eos_par[cu], 1.2 * 8.93, 0.0) < 0.0
    gas = load_deck("sod", [])
    assert E.floor_energy(gas.eos_kind[0], gas.eos_par[0], 0.5) == 0.0
