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
from .migrate import append, buffer_rows


GHOST_TAG = 71       # the copies' messages (probed for their size)


class GhostPlan:
    """The copies of one exchange: per pass (axis, direction) the local indices sent and the slice received."""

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
    nf = P.f.shape[0]
    NB = buffer_rows(P)
    for axis, (minus, plus) in ((0, (dom.zm, dom.zp)), (1, (dom.rm, dom.rp))):
        if dom.dims[axis] == 1:
            continue
        nt = P.n + plan.ng
        c0, c1 = int(dom.cells[2 * axis]), int(dom.cells[2 * axis + 1])
        # the minus neighbour owns the nodes below c0, the plus neighbour those from c1 on
        to_minus, to_plus = np.empty(nt, dtype=np.int64), np.empty(nt, dtype=np.int64)
        nm, npl = touching(P.f, nt, geo, ints, bc, shp, axis, c0, c1, to_minus, to_plus)
        out = ((minus, plus, to_minus[:nm]), (plus, minus, to_plus[:npl]))
        for to, frm, idx in out:
            if to == MPI.PROC_NULL:
                idx = idx[:0]
            buf = np.empty((NB, idx.size))
            buf[:nf] = P.f[:, idx]
            buf[nf::2] = P.iv[:, idx] >> 32
            buf[nf + 1::2] = P.iv[:, idx] & 0xFFFFFFFF
            # one message each way: its size is probed (a rank with no neighbour there gets count 0)
            req = dom.cart.Isend(buf, dest=to, tag=GHOST_TAG)
            status = MPI.Status()
            dom.cart.Probe(source=frm, tag=GHOST_TAG, status=status)
            cnt = status.Get_count(MPI.DOUBLE) // NB if frm != MPI.PROC_NULL else 0
            recv = np.empty((NB, cnt))
            dom.cart.Recv(recv, source=frm, tag=GHOST_TAG)
            req.Wait()
            sent += buf.nbytes if to != MPI.PROC_NULL else 0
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
    for to, frm, idx, sl in plan.passes:
        buf = np.ascontiguousarray(a[:, idx])
        recv = np.empty((a.shape[0], sl.stop - sl.start))
        dom.cart.Sendrecv(buf, dest=to, recvbuf=recv, source=frm)
        sent += buf.nbytes if to != MPI.PROC_NULL else 0
        a[:, sl] = recv
    return sent
