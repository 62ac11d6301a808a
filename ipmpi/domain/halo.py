"""The halo exchange of node data (METHOD.md section 11, step 3): the owners' node values into the ghost nodes.

It goes one axis after the other (z, then r, over the full local width), so
corner nodes reach diagonal neighbours in two hops and no diagonal messages are
needed.  No partial node sums cross a cut: each rank sums its own nodes over its
particles and the neighbours' copies (ghosts.py, step/order.py), which makes the
sums bitwise the same on any decomposition.
"""
import numpy as np
from mpi4py import MPI

from ..step import G
from ..step.nodes import fill_boundary_ghosts


def forward_exchange(dom, nodes, bc, odd=-1):
    """Fill ghost nodes from the owners, and beyond grid boundaries by the boundary conditions
    (odd: a node slot odd under reflection at walls and the axis besides the normal velocity, -1: none).
    Returns the bytes this rank sent."""
    sent = 0
    for axis, (minus, plus), n_own, lo_side, hi_side, (blo, bhi) in (
            (0, (dom.zm, dom.zp), dom.ncz, dom.at_zlo, dom.at_zhi, (bc[0], bc[1])),
            (1, (dom.rm, dom.rp), dom.ncr, dom.at_rlo, dom.at_rhi, (bc[2], bc[3]))):
        A = np.moveaxis(nodes, axis, 0)
        if dom.dims[axis] > 1:
            hi = G + n_own
            # to the minus neighbour: my first G + 1 nodes become its nodes hi .. hi + G
            send = np.ascontiguousarray(A[G:2 * G + 1])
            recv = np.empty_like(np.ascontiguousarray(A[hi:hi + G + 1]))
            dom.cart.Sendrecv(send, dest=minus, recvbuf=recv, source=plus)
            sent += send.nbytes if minus != MPI.PROC_NULL else 0
            if plus != MPI.PROC_NULL:
                A[hi:hi + G + 1] = recv
            send = np.ascontiguousarray(A[hi - G:hi])
            recv = np.empty_like(np.ascontiguousarray(A[0:G]))
            dom.cart.Sendrecv(send, dest=plus, recvbuf=recv, source=minus)
            sent += send.nbytes if plus != MPI.PROC_NULL else 0
            if minus != MPI.PROC_NULL:
                A[0:G] = recv
        # a grid narrower than the ghost layer mirrors ghosts into ghosts: repeat until settled
        for _ in range(1 if n_own >= G or not (lo_side and hi_side) else G):
            if lo_side:
                fill_boundary_ghosts(nodes, axis, -1, blo, G, odd)
            if hi_side:
                fill_boundary_ghosts(nodes, axis, +1, bhi, G + n_own, odd)
    return sent
