"""Copies of the neighbours' particles that touch this rank's nodes (METHOD.md section 11; step/order.py).

Each rank sums its own nodes completely, over its own particles and copies of
the neighbours' particles whose footprint touches one of those nodes, in the
global order of step/order.py.  No partial node sums cross a cut, so a node's
sum has the same terms in the same order on every decomposition, and the run
is bitwise the same on any rank count (the forward exchange then copies the
owners' node values into the ghost nodes, as before).

The copies go axis by axis (z, then r, where the r pass also forwards the z
pass's copies), so the diagonal neighbours' particles arrive in two hops.  They
are appended after the rank's own particles, at P.f[:, P.n : P.n + ng]; the
step never moves or writes them, and the next step's exchange replaces them.
``GhostPlan`` remembers what went where, so that a value computed by each owner
for its particles (the compatible form's momentum, schemes.py) reaches the
copies by the same messages (``send_values``).
"""
import numpy as np
from mpi4py import MPI

from ..step.order import touching
from .messages import swap_probed, swap_sized
from .migrate import append, buffer_rows, pack_columns


GHOST_TAG = 71       # the copies' messages (and 72; probed for their size)
VALUES_TAG = 75      # the copies' values (and 76)


class GhostPlan:
    """The copies of one exchange: per pass (axis, direction) the local indices sent and the slice received;
    the passes of an axis in pairs, to the minus neighbour first."""

    def __init__(self):
        self.passes = []          # (to, frm, sent indices, received slice)
        self.ng = 0


def exchange_ghosts(dom, P, geo, ints, bc, shp):
    """Append to P the copies of the neighbours' particles that touch this rank's owned nodes.

    Collective along each cut axis.  Returns (plan, bytes sent).
    """
    plan = GhostPlan()
    sent = 0
    if dom.size == 1:
        return plan, sent
    NB = buffer_rows(P)
    for axis, (minus, plus) in ((0, (dom.zm, dom.zp)), (1, (dom.rm, dom.rp))):
        if dom.dims[axis] == 1:
            continue
        nt = P.n + plan.ng
        c0, c1 = int(dom.cells[2 * axis]), int(dom.cells[2 * axis + 1])
        # the minus neighbour owns the nodes below c0, the plus neighbour those from c1 on
        to_minus, to_plus = np.empty(nt, dtype=np.int64), np.empty(nt, dtype=np.int64)
        nm, npl = touching(P.f, nt, geo, ints, bc, shp, axis, c0, c1, to_minus, to_plus)
        bufs = []
        for to, idx in ((minus, to_minus[:nm]), (plus, to_plus[:npl])):
            if to == MPI.PROC_NULL:
                idx = idx[:0]
            buf = np.empty((NB, idx.size))
            pack_columns(P.f, P.iv, idx, buf)
            bufs.append((to, idx, buf))
            sent += buf.nbytes if to != MPI.PROC_NULL else 0
        # one message each way, both at once, their sizes probed (messages.py)
        from_plus, from_minus = swap_probed(dom.cart, bufs[0][2], bufs[1][2], minus, plus, GHOST_TAG)
        for (to, idx, _), frm, recv in ((bufs[0], plus, from_plus), (bufs[1], minus, from_minus)):
            cnt = recv.shape[1]
            at = P.n + plan.ng
            grow(P, at + cnt)
            append(P.f, P.iv, at, recv, cnt)          # the migration buffer's layout (migrate.buffer_rows)
            plan.passes.append((to, frm, idx, slice(at, at + cnt)))
            plan.ng += cnt
    return plan, sent


def grow(P, need):
    """Make room for need columns, keeping the copies beyond P.n (P.reserve keeps only the first P.n)."""
    if need <= P.capacity:
        return
    n = P.n
    P.n = P.capacity      # keep every column that is there
    P.reserve(need)
    P.n = n


def send_values(dom, plan, a):
    """a[:, k] for the copies: each owner's values of the particles it sent, by the plan's messages in their
    order (a: float64 rows of shape (m, >= P.n + ng)).  Returns the bytes sent."""
    sent = 0
    for (minus, plus, to_m, from_p), (_, _, to_p, from_m) in zip(plan.passes[0::2], plan.passes[1::2]):
        # one axis: its two passes (to the minus and to the plus neighbour) at once (messages.py)
        bm, bp = np.ascontiguousarray(a[:, to_m]), np.ascontiguousarray(a[:, to_p])
        rp = np.empty((a.shape[0], from_p.stop - from_p.start))
        rm = np.empty((a.shape[0], from_m.stop - from_m.start))
        swap_sized(dom.cart, bm, bp, rp, rm, minus, plus, VALUES_TAG)
        sent += (bm.nbytes if minus != MPI.PROC_NULL else 0) + (bp.nbytes if plus != MPI.PROC_NULL else 0)
        a[:, from_p] = rp
        a[:, from_m] = rm
    return sent
