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
from .messages import swap_sized

HALO_TAG = 73       # the node values' messages (and 74)


def forward_exchange(dom, nodes, bc, odd=-1):
    """Fill ghost nodes from the owners, and beyond grid boundaries by the boundary conditions
    (odd: a node slot odd under reflection at walls and the axis besides the normal velocity, -1: none).
    Returns the bytes this rank sent."""
    sent = 0
    for axis, (minus, plus), n_own, lo_side, hi_side, (blo, bhi) in (
            (0, (dom.zm, dom.zp), dom.ncz, dom.at_zlo, dom.at_zhi, (bc[0], bc[1])),
            (1, (dom.rm, dom.rp), dom.ncr, dom.at_rlo, dom.at_rhi, (bc[2], bc[3]))):
        if dom.dims[axis] > 1:
            hi = G + n_own

            def rows(a, b):          # node rows a .. b - 1 along this axis
                return nodes[a:b] if axis == 0 else nodes[:, a:b]
            # my first G + 1 nodes become the minus neighbour's nodes hi .. hi + G; my last G own nodes the plus
            # neighbour's ghosts 0 .. G - 1
            to_minus, to_plus = np.ascontiguousarray(rows(G, 2 * G + 1)), np.ascontiguousarray(rows(hi - G, hi))
            from_plus, from_minus = np.empty(to_minus.shape), np.empty(to_plus.shape)
            swap_sized(dom.cart, to_minus, to_plus, from_plus, from_minus, minus, plus, HALO_TAG)
            sent += (to_minus.nbytes if minus != MPI.PROC_NULL else 0) + (to_plus.nbytes if plus != MPI.PROC_NULL else 0)
            if plus != MPI.PROC_NULL:
                rows(hi, hi + G + 1)[...] = from_plus
            if minus != MPI.PROC_NULL:
                rows(0, G)[...] = from_minus
        # a grid narrower than the ghost layer mirrors ghosts into ghosts: repeat until settled
        for _ in range(1 if n_own >= G or not (lo_side and hi_side) else G):
            if lo_side:
                fill_boundary_ghosts(nodes, axis, -1, blo, G, odd)
            if hi_side:
                fill_boundary_ghosts(nodes, axis, +1, bhi, G + n_own, odd)
    return sent
