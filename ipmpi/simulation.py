"""The time loop: the same jitted stages on every rank, exchanges between them
(METHOD.md sections 3 and 11).  This module orchestrates; the numerics live in
step/, the MPI in domain/ and io/."""
import numpy as np

from .diagnostics.ledger import Ledger, minima, totals
from .diagnostics.timings import C_MIG_B, S_BALANCE, S_HALO, S_MIGRATE, S_NODES, S_P2G, S_RED, S_UPDATE, Timings
from .domain.balance import balanced_cuts, imbalance, predicted_counts
from .domain.decomposition import Domain
from .domain.ghosts import GhostPlan, exchange_ghosts
from .domain.migrate import migrate, redistribute, remove_marked
from .faults import injected, injected_from
from .fields import F_E, F_R, F_RHO, F_U, F_V, F_Z
from .particles import Particles, paint
from .schemes import SCHEMES
from .step import G, N_MMAT
from .step.bodies import BodyStage
from .step.order import cell_order, permute_columns
from .step.sensor import sensor_gate
from .step.solid import N_SOLID_ACC, N_SOLID_NODE, S_ZR
from .step.burn import REACT_SUBSTEPS, burn_fraction, react
from .step.split import count_shape_splits, count_splits, split_particles, split_shaped
from .step.update import (L_IE, L_KE, L_MASS, L_MIN_RHO, L_MR, L_MZ, L_OUT_IE, L_OUT_KE, L_OUT_MASS,
                          L_OUT_MR, L_OUT_MZ, N_LEDGER, N_SUM)

SHAPE_GENERATIONS = 15      # a shaped particle splits at most this often (the id's generation bits, split.py)
SORT_EVERY = 10     # steps between sorts of the own particles (locality only: the deposits' order is exact anyway)
COLLAPSE, COLLAPSE_STEPS = 1e-5, 1000      # time_step: a step this far below the first, this many steps in a row


class Breakdown(Exception):
    """The run broke down numerically: exit status 3 after a final snapshot."""


class Simulation:
    def __init__(self, setup, comm, state=None):
        """A new run painted from the deck, or (state from io.checkpoint.read_state) a restarted one."""
        self.setup = setup
        self.dom = dom = Domain(comm, setup, state.cuts if state is not None else None)
        self.timings = Timings(dom.world)
        if state is None:
            self.P = paint(setup, tuple(int(c) for c in dom.cells))
        else:
            n = state.iv.shape[1]
            self.P = P = Particles(setup.layout, int(n * 1.05) + 64)
            P.f[:, :n], P.iv[:, :n], P.n = state.f, state.iv, n
            if not state.same_layout:
                redistribute(dom, P, setup)   # another rank count or decomposition: by position
        self.scheme = SCHEMES[setup.deck.numerics.force]()
        self.bodies = BodyStage(setup) if setup.bodies else None     # rigid bodies (step/bodies.py)
        if self.bodies is not None and state is None:
            self.bodies.place(self.P, 0.0)
        # normals at free and contact nodes (step/normals.py): decided here, once; a one-material run without
        # numerics.normals has neither their arrays nor their kernels
        # (a solid's free surface needs the normals in every step: step/solid.py free_stress)
        self.normals = len(setup.material_names) > 1 or setup.deck.numerics.normals or setup.solid
        # contacts between materials (step/contacts.py: separation beyond p*, sliding) read the normals in every
        # step; a one-material run with numerics.normals computes them only in the grid stage of a snapshot
        self.contacts = len(setup.material_names) > 1 and setup.deck.numerics.contacts
        # each material's spall once: p_min = -spall (-inf without) is the tension at which its particles fail
        # (step/p2g.py; the row of the `failed` field, -1 in a run without spall), p* = -p_min the tension at
        # which its contacts separate (step/contacts.py)
        self.fail_row = setup.layout.row.get("failed", -1)
        # programmed burn (step/burn.py): the burn fraction's and the lighting time's rows, -1 without explosives
        self.burn_row = setup.layout.row.get("burn", -1)
        self.reactive = bool((setup.burn_IG[:, 0] > 0.0).any())
        self.tl_row = setup.layout.row.get("t_light", -1)
        self.p_min = np.array([m.p_min for m in setup.materials])
        self.p_star = -self.p_min
        self.normals_now = self.contacts
        # strength (step/solid.py): the deviator rows szz, srr, szr, eps_p follow the core rows (fields.py's
        # registry order), and the update writes them too
        self.solid = setup.solid
        self.s_row = setup.layout.row.get("szz", 0)
        if self.solid:
            assert [setup.layout.row[x] for x in ("szz", "srr", "szr", "eps_p")] == list(range(8, 12))
            self.scheme.written = 12
        # Johnson-Cook: the temperature row follows them, then the shape's lz, lr; the update writes them too
        # (-1: a run without them)
        self.t_row = setup.layout.row.get("temperature", -1)
        self.l_row = setup.layout.row.get("lz", -1)
        if self.solid:
            extra = [x for x in (self.t_row, self.l_row) if x >= 0]
            extra += [self.l_row + 1] if self.l_row >= 0 else []
            assert extra == list(range(12, 12 + len(extra))), extra
            self.scheme.written = 12 + len(extra)
        self.sensor = sensor_gate(setup.deck.numerics.sensor)    # viscosity and smoothing where a shock is (step/sensor.py)
        self._allocate_grid()
        # the deposits' order (step/order.py) over the own particles and the neighbours' copies (domain/ghosts.py)
        self.nt, self.ghost_plan, self.arranged = self.P.n, GhostPlan(), False
        self.order = np.zeros(self.P.capacity, dtype=np.int64)
        self.mom = np.zeros((2, self.P.capacity))     # the compatible form's momentum M U* (schemes.py)
        self.dest = np.zeros(self.P.capacity, dtype=np.int8)
        self.ledger = Ledger(len(setup.bodies))
        num = setup.deck.numerics
        self.cfl, self.B, self.B2 = num.cfl, num.viscosity, num.viscosity2
        self.smooth_every, self.divv_limit = num.smooth_every, num.divv_limit
        self.theta = num.theta
        self.split_area, self.split_gen = num.split_area, num.split_generations
        b = setup.bc
        self.bc = np.array([b["z_lo"], b["z_hi"], b["r_lo"], b["r_hi"]], dtype=np.int64)
        # the kernels' geometry: [z0, r0, h, z_hi, r_hi, alpha]; the particle shapes' [l_row, eta], or None
        # (step/__init__.py: the kernels are then compiled without the shape's code)
        self.geo = np.array([setup.lo[0], setup.lo[1], setup.h, setup.hi[0], setup.hi[1], setup.alpha])
        # a tuple (passed by value: as an array its reads were not hoisted out of the kernels' loops, which made a
        # shaped particle's single-point footprint cost deposit_stress 3x its time without shapes)
        self.shp = (int(setup.layout.row["lz"]), float(num.eta)) if "lz" in setup.layout.row else None
        self.shape_split = num.shape_split if "lz" in setup.layout.row else 0.0
        self.inv_h = 1.0 / setup.h
        self.local = np.zeros(N_LEDGER)
        self.n_global = int(dom.world.allreduce(self.P.n))
        self.stop_request = 0      # set by a signal handler or the wall clock; agreed on in the dt reduction
        self.stop_now = False
        self.stop_code = 0
        self.dt_min = (np.inf, 0.0, 0, "")    # (dt, t, step, the limit that set it)
        self.dt_first, self.collapsed = None, 0   # the collapse check (time_step)
        if state is None:
            self.t = 0.0
            self.step_count = 0
            self.n_far = 0
            self._record_ledger(0.0)
        else:
            self.t, self.step_count, self.n_far = state.time, state.step, state.n_far if dom.rank == 0 else 0
            self.ledger.rows = list(state.ledger_rows)
            if self.ledger.rows:
                last = self.ledger.table()
                self.ledger.out = np.array([last[c][-1] for c in ("out_mass", "out_momentum_z", "out_momentum_r",
                                                                  "out_energy")])
                if self.bodies is not None:     # the bodies' totals so far (none in a file from before them)
                    names = self.ledger.columns[-self.ledger.bodies.size:]
                    self.ledger.bodies[:] = np.nan_to_num(np.array([last[c][-1] for c in names])).reshape(
                        self.ledger.bodies.shape)
            if state.history is not None:
                self.timings.restore(*state.history)

    def _allocate_grid(self):
        """Node arrays of this rank's frame (again after the cuts move)."""
        dom, sch = self.dom, self.scheme
        # with normals: one accumulator per material after the scheme's (a_mat on), and the node slots
        # N_NZ, N_NR, N_MMAT + m (step/__init__.py)
        self.n_mat = n_mat = len(self.setup.material_names) if self.normals else 0
        self.a_mat = sch.acc_slots
        # strength: the deviator's sums (then its shear rates) after those, and its node values after every node slot
        self.a_s0 = sch.acc_slots + n_mat
        self.acc = np.zeros(dom.shape + (self.a_s0 + (N_SOLID_ACC if self.solid else 0),))
        self.mask = np.zeros(dom.shape, dtype=np.int32)
        self.n_s0 = (N_MMAT + n_mat) if self.normals else sch.node_slots
        self.nodes = np.zeros(dom.shape + (self.n_s0 + (N_SOLID_NODE if self.solid else 0),))
        self.odd_slot = self.n_s0 + S_ZR if self.solid else -1     # S^zr: odd under reflection
        self.raw_normals = np.zeros(dom.shape + (2,)) if self.normals else None   # normals before averaging
        self.cls = np.zeros(dom.shape, dtype=np.int8)
        # the shock sensor (step/sensor.py); None: the kernels are compiled without its code (as shp)
        self.chi = np.ones(dom.shape) if self.sensor else None
        self.separated = np.zeros(dom.shape, dtype=np.int8)   # contacts: nodes separated this step (step/contacts.py)
        self.cell_count = np.zeros((dom.shape[0] - 1) * (dom.shape[1] - 1) + 1, dtype=np.int64)  # cell_order's
        # [nz, nr, oz, or_]: the global node index of local node 0
        self.ints = np.array([self.setup.nz, self.setup.nr, dom.oz, dom.or_], dtype=np.int64)
        # local node index of the physical boundaries [z_lo, z_hi, r_lo, r_hi] on this rank, -1 if not here
        self.bnd = np.array([G if dom.at_zlo else -1, G + dom.ncz if dom.at_zhi else -1,
                             G if dom.at_rlo else -1, G + dom.ncr if dom.at_rhi else -1], dtype=np.int64)
        self.r_node0 = (float(self.setup.lo[1]), float(dom.or_))     # r of local node row j: footprint.node_r

    # ------------------------------------------------------------ stages
    def arrange(self):
        """The own particles sorted by the deposits' order every SORT_EVERY steps (by cell, then id: memory
        locality for every kernel), after them the neighbours' copies of the particles that touch this rank's
        nodes (domain/ghosts.py), and the global order of all of them for the deposits (step/order.py).  Once per
        state of the particles: a retried grid stage (the |divV| dt limit) reuses it (``arranged``, cleared when
        the particles change).  Returns the bytes sent."""
        if self.arranged:
            return 0
        P, dom = self.P, self.dom
        self._per_particle_scratch()
        frame = (dom.shape[0] - 1, dom.shape[1] - 1)
        n = P.n
        sort = self.step_count % SORT_EVERY == 0
        if sort:
            cell_order(P.f, P.iv, n, self.geo, self.ints, *frame, self.order, self.cell_count)
            permute_columns(P.f, self.order, n, np.empty(n))
            permute_columns(P.iv, self.order, n, np.empty(n, dtype=np.int64))
        T = self.timings
        T.lap(S_P2G)                 # the order is stage I's; the copies' messages the halo's
        self.ghost_plan, sent = exchange_ghosts(dom, P, self.geo, self.ints, self.bc, self.shp)
        T.lap(S_HALO)
        self.nt = nt = n + self.ghost_plan.ng
        self._per_particle_scratch()           # the copies may have grown the particle arrays
        if sort and nt == n:        # no copies: the sorted own particles are the order
            self.order[:n] = np.arange(n)
        else:
            cell_order(P.f, P.iv, nt, self.geo, self.ints, *frame, self.order, self.cell_count)
        T.lap(S_P2G)
        self.arranged = True
        return sent

    def _per_particle_scratch(self):
        """The deposits' order and the compatible form's momentum, one column per particle of P's capacity."""
        if self.order.size < self.P.capacity:
            self.order = np.zeros(self.P.capacity, dtype=np.int64)
            self.mom = np.zeros((2, self.P.capacity))

    def grid_stage(self):
        """Stages I and II and the node derivatives, on the current particles (the scheme's grid part)."""
        return self.scheme.grid(self)

    def output_stage(self):
        """The grid stage for a snapshot (node fields, and P.p of this state), charged to no stage:
        the time loop counts it as I/O."""
        held = self.timings.now.copy()
        self.normals_now = self.normals
        self.grid_stage()
        self.normals_now = self.contacts
        self.timings.now[:] = held

    def time_step(self, smax, nbad, max_div, t_stop):
        """Global dt = cfl h / max(c + |v|), limited by |divV| dt <= divv_limit (METHOD.md 3)."""
        dt_cfl = self.cfl * self.setup.h / smax if smax > 0.0 else np.inf
        if injected_from("dt", self.step_count + 1, self.dom.rank):
            dt_cfl *= 1e-9                  # the tests' collapsing step (faults.py)
        dt_div = self.divv_limit / max_div if max_div > 0.0 else np.inf
        red = self.dom.min_array(np.array([dt_cfl, dt_div, -float(nbad + self.n_far), -float(self.stop_request)]))
        dt, bad = min(red[0], red[1]), -red[2]
        self.stop_now = red[3] < 0    # every rank agrees: stop after this step
        self.stop_code = int(-red[3])
        if dt < 0.99 * self.dt_min[0]:    # the run's smallest step and what set it (the summary's "smallest dt";
            self.dt_min = (dt, self.t, self.step_count + 1, self._dt_cause(red[0] <= red[1], red))   # 1% steps)
        if bad > 0:
            raise Breakdown("a particle has a bad state (NaN, rho <= 0 or e < 0) or jumped over a whole subdomain")
        if not np.isfinite(dt):
            dt = t_stop - self.t   # nothing moves: one step to the stop time
        if dt < 1e-12 * max(self.setup.t_end, 1e-300):
            raise Breakdown(f"the time step vanished (dt = {dt:.3e})")
        # a collapsed step is a run that would never end (nothing may hang): COLLAPSE_STEPS steps in a row below
        # COLLAPSE of the first step's dt stop it as a breakdown, with what set the step (every rank agrees: dt is
        # global)
        if self.dt_first is None:
            self.dt_first = dt
        self.collapsed = self.collapsed + 1 if dt < COLLAPSE * self.dt_first else 0
        if self.collapsed >= COLLAPSE_STEPS:
            cause = self._dt_cause(red[0] <= red[1], red)
            raise Breakdown(f"the time step collapsed: {COLLAPSE_STEPS} steps in a row below {COLLAPSE:g} of the "
                            f"first step's ({dt:.3e} against {self.dt_first:.3e}), set by {cause}")
        return min(dt, t_stop - self.t)

    def _dt_cause(self, cfl, red):
        """What set the step (collective: every rank calls it): the CFL limit with the fastest particle's signal
        speed, place and material, or the |divV| dt limit."""
        if not cfl:
            return f"the |divV| dt limit, |divV| = {self.divv_limit / red[1]:.4g}"
        P = self.P
        best = (-1.0, 0.0, 0.0, -1)
        if P.n:
            s = P.c[:P.n] + np.hypot(P.f[F_U, :P.n], P.f[F_V, :P.n])
            k = int(np.argmax(s))
            best = (float(s[k]), float(P.f[F_Z, k]), float(P.f[F_R, k]), int(P.mat[k]))
        s, z, r, m = max(self.dom.world.allgather(best))
        name = self.setup.material_names[m] if m >= 0 else "?"
        return f"cfl h / max(c + |v|): c + |v| = {s:.4g} at (z, r) = ({z:.4g}, {r:.4g}) in {name}"

    def advance(self, t_stop):
        """One step of the IP method (METHOD.md section 3)."""
        s, dom, P, T = self.setup, self.dom, self.P, self.timings
        self.arranged = False
        smax, nbad, max_div = self.grid_stage()
        dt = self.time_step(smax, nbad, max_div, t_stop)
        T.lap(S_RED)
        smooth = self.smooth_every > 0 and (self.step_count + 1) % self.smooth_every == 0
        if self.dest.size < P.capacity:
            self.dest = np.zeros(P.capacity, dtype=np.int8)
        dt_asked = dt
        if injected("update", self.step_count + 1, dom.rank):
            raise RuntimeError("injected failure in the particle update (IPMPI_FAULT_RAISE)")
        if injected("nan", self.step_count + 1, dom.rank):
            self.nodes[:] = np.nan                  # a numerical breakdown on this rank only (the tests')
            self.acc[:] = np.nan
        dt, nbad, first, n_leave = self.scheme.update(self, dt, smooth)
        T.lap(S_UPDATE)
        if dt < dt_asked and dt < 1e-12 * max(s.t_end, 1e-300):     # the |divV| dt limit shortened it to nothing
            raise Breakdown(f"the time step vanished (dt = {dt:.3e}, shortened by the |divV| dt limit)")
        to_bodies = ()
        if self.bodies is not None:     # rigid bodies: the particle stage on the new state, and what the bodies got
            to_bodies = (self.bodies.particles(self, dt),)
        sums = dom.sum_array(np.concatenate([self.local[:N_SUM], [nbad, P.n - n_leave], *to_bodies]))
        T.lap(S_RED)
        if sums[N_SUM] > 0:
            # composed on the rank that found it, the same text on every rank (the file's message is collective)
            where = dom.world.allgather(None if nbad == 0 else self._describe(P.f_new, first))
            where = next((w for w in where if w), "")
            raise Breakdown(f"bad state after the update (NaN, rho <= 0 or e < 0) in {int(sums[N_SUM])} "
                            f"particle(s){': first ' + where if where else ''}")
        P.commit(self.scheme.written)
        if n_leave:
            remove_marked(P, self.dest)
        if self.split_area > 0.0:
            n_split = count_splits(P.f, P.iv, P.n, self.geo, self.split_area, self.split_gen)
            if n_split:
                P.reserve(P.n + 3 * n_split)
                lay = P.layout
                P.n = split_particles(P.f, P.iv, P.n, self.geo, self.split_area, self.split_gen, self.bc,
                                      lay.split_rule, lay.parity_z, lay.parity_r)
        if self.shape_split > 0.0:      # shaped particles stretched to shape_split times their size (METHOD.md 7)
            lay = P.layout
            n_split = count_shape_splits(P.f, P.iv, P.n, self.geo, self.shp, s.shape_size, self.shape_split, SHAPE_GENERATIONS)
            if n_split:
                P.reserve(P.n + n_split)
                P.n = split_shaped(P.f, P.iv, P.n, self.geo, self.shp, s.shape_size, self.shape_split, SHAPE_GENERATIONS,
                                   self.bc, lay.split_rule, lay.parity_z, lay.parity_r)
        T.lap(S_UPDATE)
        self.n_far, self.dest, nbytes = migrate(dom, P, s, self.dest)
        T.bytes(C_MIG_B, nbytes)
        T.lap(S_MIGRATE)
        self.t += dt
        self.step_count += 1
        self.burn(self.t, dt)
        T.lap(S_UPDATE)                                  # the burn is particle work, not a reduction
        self.n_global = int(sums[N_SUM + 1])
        self.ledger.out += [sums[L_OUT_MASS], sums[L_OUT_MZ], sums[L_OUT_MR], sums[L_OUT_IE] + sums[L_OUT_KE]]
        if self.bodies is not None:
            self.ledger.bodies += sums[N_SUM + 2:].reshape(self.ledger.bodies.shape)
        low = dom.min_array(self.local[L_MIN_RHO:])      # the update kernel's minima (splitting keeps rho, e)
        self.ledger.record(self.step_count, self.t, dt, self.n_global, sums[L_MASS], sums[L_MZ], sums[L_MR],
                           sums[L_IE], sums[L_KE], low[0], low[1])
        T.lap(S_RED)
        self.arranged = False        # the particles changed (update, splitting, migration, new cuts)
        self.rebalance()
        T.lap(S_BALANCE)
        T.end_step(self.step_count, self.P.n)
        return dt

    def burn(self, t, dt):
        """The burn fraction F of the explosive particles at time t, after a step dt (step/burn.py): the programmed
        burn's from the lighting times, the reactive explosives' by their rate law; nothing without explosives."""
        if self.burn_row >= 0:
            P, s = self.P, self.setup
            burn_fraction(P.f, P.mat, P.n, self.burn_row, self.tl_row, s.burn_D, t, s.h)
            if self.reactive:
                react(P.f, P.mat, P.n, self.burn_row, s.burn_IG, s.burn_Q, s.eos_kind, s.eos_par, dt, REACT_SUBSTEPS)

    def divv_limited(self, div1, dt):
        """|divV| dt of the velocity after the step, div1 this rank's largest |divV|, stays within the
        limit (METHOD.md 3): None if it does on every rank, else the shorter dt to try."""
        T = self.timings
        T.lap(S_NODES)
        div1 = self.dom.max_array(np.array([div1]))[0] if self.dom.size > 1 else div1
        T.lap(S_RED)
        if div1 * dt <= 1.5 * self.divv_limit:
            return None
        return dt * self.divv_limit / (div1 * dt)

    def rebalance(self):
        """Move the cuts when max/mean particles per rank exceeds grid.balance_factor
        (checked every grid.balance_every steps; domain/balance.py)."""
        g, dom, P, s = self.setup.deck.grid, self.dom, self.P, self.setup
        if dom.size == 1 or g.balance_every == 0 or self.step_count % g.balance_every:
            return False
        ratio, _ = imbalance(dom, P.n)
        if ratio <= g.balance_factor:
            return False
        bz, br = balanced_cuts(dom, P, s)
        if np.array_equal(bz, dom.bz) and np.array_equal(br, dom.br):
            return False
        pred = predicted_counts(dom, P, s, bz, br)
        new = pred.max() / max(pred.mean(), 1e-300)
        if new >= 0.98 * ratio:
            return False                     # not worth the exchange
        dom.set_cuts(bz, br)
        self._allocate_grid()
        nbytes = redistribute(dom, P, s)
        self.timings.bytes(C_MIG_B, nbytes)
        self.timings.rebalances.append((self.step_count, self.t, ratio, new))
        return True

    def _describe(self, f, k):
        P = self.P
        return (f"particle id {P.ids[k]} (rank {self.dom.rank}) at z = {self.P.f[F_Z, k]:.6g}, "
                f"r = {self.P.f[F_R, k]:.6g}: rho {self.P.f[F_RHO, k]:.4g} -> {f[F_RHO, k]:.4g}, "
                f"e {self.P.f[F_E, k]:.4g} -> {f[F_E, k]:.4g}")

    def _record_ledger(self, dt):
        out = np.zeros(5)
        totals(self.P.f, self.P.n, out)
        g = self.dom.sum_array(out)
        low = self.dom.min_array(minima(self.P.f, self.P.n))
        self.ledger.record(self.step_count, self.t, dt, self.n_global, *g, *low)
