"""Schemes: the IP step as a sequence of stages (METHOD.md sections 3 and 11).

A scheme is what one step does between the particles and the grid, written as
its stages in order.  ``Simulation`` picks the scheme named by the deck
(``numerics.force``) from ``SCHEMES`` and never branches on a mode flag; the
elastic-plastic scheme of the solids issue is one more class here.

Each scheme has two parts:
- ``grid(sim)``: the neighbours' particle copies (domain/ghosts.py), stage I
  (particle to grid) in the global order of step/order.py, node values, the
  forward exchange, node classes and stage II/III's node derivatives or
  node force.  Returns (largest signal speed, bad particles, largest |divV|).
- ``update(sim, dt, smooth)``: grid to particle and the particle update into
  ``P.f_new``, with the |divV| dt limit.  Returns (dt, bad, first bad, left).
and declares what it needs of the arrays: ``acc_slots`` and ``node_slots`` (step/__init__.py), and
``written``, how many leading float rows its update writes (``Particles.commit`` carries the others).
A run with normals (``Simulation.normals``: more than one material, or numerics.normals) adds the
per-material node masses and the normals at free and contact nodes to the deposit (step/normals.py), in
either scheme, where ``Simulation.normals_now`` asks for them (every step of a run with contacts, whose
separation and sliding read them: step/contacts.py; else only a snapshot's grid stage); the kernels of other
runs never see it.
"""
from .diagnostics.timings import C_HALO_B, S_HALO, S_NODES, S_P2G, S_UPDATE
from .domain.ghosts import send_values
from .domain.halo import forward_exchange
from .faults import injected
from .fields import CORE_FLOAT
from .step import (D_DPTDR, D_DPTDZ, D_DUDZ, D_DVDR, D_U1, D_V1, N_ACC, N_ACC_COMPATIBLE, N_NODE, N_NODE_COMPATIBLE,
                   N_U, N_V)
from .step.compatible import compatible_update, deposit_momentum, node_divergence, remap_velocity, velocity_update
from .step.nodes import classify_nodes, node_force, node_values, pressure_gradient, velocity_divergence
from .step.contacts import cut_separated, separate_contacts
from .step.normals import deposit_material_mass, material_node_mass, node_normals
from .step.p2g import particle_to_grid
from .step.sensor import seed_near_bodies, shock_sensor
from .step.solid import (R_DUDR, R_DVDZ, deposit_stress, deviator_force, deviator_node_force, free_stress, node_stress,
                         shear_rates)
from .step.update import grid_to_particle_update

MAX_TRIES = 8       # shorter steps tried for the |divV| dt limit before the step is taken anyway


class Scheme:
    name = ""
    compatible = False          # the pressure-volume sums and the adjoint force (step/compatible.py)
    acc_slots, node_slots = N_ACC, N_NODE
    written = len(CORE_FLOAT)   # the gas updates write the core rows z, r, u, v, rho, e, q, mass

    def _deposit(self, sim):
        """The neighbours' particle copies, stage I, the forward exchange, node values and classes (seed 3.1;
        METHOD.md 11).  Every deposit sums the own particles and the copies in the global order (step/order.py)."""
        s, dom, P, T = sim.setup, sim.dom, sim.P, sim.timings
        T.start()
        if injected("p2g", sim.step_count + 1, dom.rank):
            raise RuntimeError("injected failure in stage I (IPMPI_FAULT_RAISE)")
        T.bytes(C_HALO_B, sim.arrange())        # (its own laps: the order to p2g, the copies to halo)
        nt, order = sim.nt, sim.order
        smax, nbad = particle_to_grid(P.f, P.mat, nt, order, s.eos_kind, s.eos_par, s.e_min, sim.geo, sim.ints, sim.bc,
                                      sim.acc, sim.mask, P.p, P.c, self.compatible, sim.fail_row, sim.p_min,
                                      s.shear, sim.shp, sim.burn_row, s.burn_IG, s.burn_Q)
        T.lap(S_P2G)
        if sim.solid:            # the stress deviator's sums (step/solid.py)
            deposit_stress(P.f, nt, order, sim.s_row, sim.geo, sim.ints, sim.bc, sim.acc, sim.a_s0, sim.shp, self.compatible)
            T.lap(S_P2G)
        if sim.normals_now:      # the per-material node masses of the contact normals (step/normals.py)
            deposit_material_mass(P.f, P.mat, nt, order, sim.geo, sim.ints, sim.bc, sim.acc, sim.a_mat, sim.shp)
            T.lap(S_P2G)
        node_values(sim.acc, sim.mask, sim.nodes, self.compatible)
        if sim.normals_now:
            material_node_mass(sim.acc, sim.nodes, sim.a_mat, sim.n_mat)
        if sim.solid:            # the node deviator (step/solid.py)
            node_stress(sim.acc, sim.nodes, sim.a_s0, sim.n_s0, self.compatible)
        T.lap(S_NODES)
        # S^zr is odd under a reflection: 0 on a wall's nodes -- but not the compatible form's sum w V S^zr, whose
        # work with the one-sided shear rate of a free node on the wall must stay (solid.deviator_node_force)
        T.bytes(C_HALO_B, forward_exchange(dom, sim.nodes, sim.bc, -1 if self.compatible else sim.odd_slot))
        T.lap(S_HALO)
        if sim.bodies is not None:   # rigid bodies (step/bodies.py): their nodes are no vacuum to the classes ...
            sim.bodies.before_classes(sim)
        classify_nodes(sim.nodes, sim.cls)
        if sim.bodies is not None:   # ... and are ghost nodes, filled by reflection of the material beside them
            sim.bodies.after_classes(sim, self.compatible)
        if sim.contacts:         # seed section 4: contacts in tension beyond p* separate (step/contacts.py)
            separate_contacts(sim.nodes, sim.cls, sim.p_star, sim.separated)
        traction = sim.solid and not self.compatible
        if sim.normals_now or traction:     # seed section 4: normals at free and contact nodes
            node_normals(sim.nodes, sim.cls, sim.raw_normals, sim.n_mat)
        if traction:             # a free surface (and a crack: after the separation) carries no traction
            free_stress(sim.nodes, sim.cls, sim.n_s0)     # (the compatible force's adjoint needs no projection)
        if sim.sensor:           # where the node velocity is shock-like (step/sensor.py)
            shock_sensor(sim.nodes, sim.cls, sim.chi)
            if sim.bodies is not None:
                seed_near_bodies(sim.chi, sim.bodies.bidx)
        return smax, nbad

    @staticmethod
    def _limited(sim, dt, divergence):
        """The |divV| dt limit (METHOD.md 3): divergence(attempt, dt) gives this rank's largest |divV| of the
        velocity after a step dt; the step is shortened until every rank is within the limit."""
        for attempt in range(MAX_TRIES):
            shorter = sim.divv_limited(divergence(attempt, dt), dt)
            if shorter is None:
                break
            dt = shorter
        return dt


class SeedGas(Scheme):
    """The seed's gas step (3.1)-(3.6) with README Method notes 1-8: node pressure sum w pt / sum w,
    -grad pt / rho at the particles, divV of the node velocity after the step.  With strength
    (``Simulation.solid``) it is the elastic-plastic step of METHOD.md 4 (step/solid.py): the deviator goes
    to the nodes with the pressure, the force is the full stress's divergence, and the update moves the
    deviator (its rows, after the core ones, are written too: ``Simulation`` sets ``written``)."""
    name = "seed"

    def grid(self, sim):
        s = sim.setup
        smax, nbad = self._deposit(sim)
        max_div = pressure_gradient(sim.nodes, sim.cls, sim.inv_h, sim.acc, sim.r_node0, s.h, s.alpha, True)
        if sim.solid:            # the slots then hold -(div P) of the full stress (step/solid.py)
            deviator_force(sim.nodes, sim.acc, sim.inv_h, sim.n_s0, sim.r_node0, s.h, s.alpha)
        if sim.contacts:
            cut_separated(sim.acc, sim.separated, D_DPTDZ, D_DPTDR)
        sim.timings.lap(S_NODES)
        return smax, nbad, max_div

    def update(self, sim, dt, smooth):
        s, P = sim.setup, sim.P
        dt = self._limited(sim, dt, lambda attempt, dt: velocity_divergence(
            sim.nodes, sim.cls, sim.inv_h, sim.acc, dt, sim.r_node0, s.h, s.alpha))
        if sim.contacts:
            cut_separated(sim.acc, sim.separated, D_DUDZ, D_DVDR)
        if sim.solid:            # dU/dr and dV/dz of the velocity after the step (step/solid.py)
            shear_rates(sim.acc, D_U1, D_V1, sim.acc, sim.cls, sim.inv_h, sim.a_s0, 2)
            if sim.contacts:
                cut_separated(sim.acc, sim.separated, sim.a_s0 + R_DUDR, sim.a_s0 + R_DVDZ)
        return (dt,) + grid_to_particle_update(P.f, P.f_new, P.mat, s.e_min, P.n, P.p, P.c, sim.acc, sim.nodes,
                                               sim.geo, sim.ints, dt, smooth, sim.B, sim.B2, sim.bc, sim.dest,
                                               sim.local, sim.cls, sim.contacts, sim.separated, s.eos_kind,
                                               s.eos_par, sim.solid, sim.s_row, s.shear, s.strength, sim.t_row,
                                               sim.a_s0, sim.shp, sim.sensor, sim.chi)


class CompatibleGas(Scheme):
    """The energy-compatible gas step (step/compatible.py; README Method note 9): node force F = D^T P
    from P = sum w V pt, velocities first, their momentum remapped to the nodes (the copies' momentum from
    their owners, and a second forward exchange), density and energy from the divergence of that node velocity.  With strength the
    deviator's sums sum w V S go to the nodes too, the force is D^T P - G^T S (solid.deviator_node_force) and
    the update takes the deviator's work from the same rates G U* (solid.shear_rates of U*)."""
    name = "compatible"
    compatible = True
    acc_slots, node_slots = N_ACC_COMPATIBLE, N_NODE_COMPATIBLE

    def grid(self, sim):
        s = sim.setup
        smax, nbad = self._deposit(sim)
        max_div = pressure_gradient(sim.nodes, sim.cls, sim.inv_h, sim.acc, sim.r_node0, s.h, s.alpha, False)
        node_force(sim.nodes, sim.cls, sim.acc, sim.inv_h, sim.r_node0, s.h, s.alpha, sim.bnd, sim.bc)
        if sim.solid:            # - G^T S, the deviator's adjoint force (step/solid.py)
            deviator_node_force(sim.nodes, sim.cls, sim.acc, sim.inv_h, sim.r_node0, s.h, s.alpha, sim.bnd, sim.bc,
                                sim.n_s0)
        if sim.bodies is not None:   # the force on the body nodes is the bodies' (step/bodies.py)
            sim.bodies.after_force(sim)
        sim.timings.lap(S_NODES)
        return smax, nbad, max_div

    def _velocities(self, sim, attempt, dt, smooth):
        """Velocities, their momentum on the nodes (exchanged as the first deposit), the divergence of that
        node velocity; a retry redoes the grid stage first (rare: a few steps of a blast's start)."""
        s, dom, P, T = sim.setup, sim.dom, sim.P, sim.timings
        if attempt:
            self.grid(sim)
        velocity_update(P.f, P.f_new, P.mat, s.eos_kind, s.eos_par, P.n, sim.acc, sim.nodes, sim.geo, sim.ints, dt,
                        smooth, sim.theta, sim.bc, sim.cls, sim.contacts, sim.separated, sim.shp, sim.sensor, sim.chi,
                        sim.mom)
        T.lap(S_UPDATE)
        T.bytes(C_HALO_B, send_values(dom, sim.ghost_plan, sim.mom))     # the copies' momentum, from their owners
        T.lap(S_HALO)
        deposit_momentum(P.f, sim.mom, sim.nt, sim.order, sim.geo, sim.ints, sim.bc, sim.shp, sim.acc)
        T.lap(S_UPDATE)
        remap_velocity(sim.acc, sim.nodes)
        T.bytes(C_HALO_B, forward_exchange(dom, sim.nodes, sim.bc))
        T.lap(S_HALO)
        if sim.bodies is not None:   # U* at the body nodes: the body's; the divergence beside them: of the full volume
            sim.bodies.after_remap(sim)
        div = node_divergence(sim.nodes, sim.cls, sim.inv_h, sim.acc, sim.r_node0, s.h, s.alpha)
        if sim.bodies is not None:
            sim.bodies.after_divergence(sim)
        if sim.solid:            # dU/dr and dV/dz of U* (step/solid.py)
            shear_rates(sim.nodes, N_U, N_V, sim.acc, sim.cls, sim.inv_h, sim.a_s0, 1)
        return div

    def update(self, sim, dt, smooth):
        s, P = sim.setup, sim.P
        dt = self._limited(sim, dt, lambda attempt, dt: self._velocities(sim, attempt, dt, smooth))
        if sim.contacts:
            cut_separated(sim.acc, sim.separated, D_DUDZ, D_DVDR)
        if sim.solid and sim.contacts:
            cut_separated(sim.acc, sim.separated, sim.a_s0 + R_DUDR, sim.a_s0 + R_DVDZ)
        return (dt,) + compatible_update(P.f, P.f_new, P.mat, s.e_min, P.n, P.p, P.c, sim.acc, sim.geo, sim.ints, dt,
                                         sim.B, sim.B2, sim.bc, sim.dest, sim.local, sim.solid, sim.s_row, s.shear,
                                         s.strength, sim.t_row, sim.a_s0, sim.shp, sim.sensor, sim.chi)


SCHEMES = {cls.name: cls for cls in (SeedGas, CompatibleGas)}
