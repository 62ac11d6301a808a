"""Point-to-point messages with both neighbours of one axis at once (METHOD.md section 11).

Every exchange of the step (the particle copies, ghosts.py; the migration, migrate.py; the halo of node
values, halo.py; the copies' values, ghosts.send_values) sends to the minus and the plus neighbour of an
axis in the same round: both sends and both receives are posted together, so an exchange costs one
latency per axis, not two, and a message whose size the receiver does not know is probed, not announced
by a message of its own.  A message to the minus neighbour has tag ``tag``, one to the plus neighbour
``tag + 1``; a rank at the grid's edge has MPI.PROC_NULL there and gets empty arrays.
"""
import numpy as np
from mpi4py import MPI


def swap_probed(cart, to_minus, to_plus, minus, plus, tag):
    """Send the float64 arrays to_minus (rows, k) and to_plus (rows, m); returns (from_plus, from_minus), of
    as many rows and the columns the neighbours sent (their counts probed)."""
    rows = to_minus.shape[0]
    reqs = [cart.Isend(to_minus, dest=minus, tag=tag), cart.Isend(to_plus, dest=plus, tag=tag + 1)]
    got = []
    for source, t in ((plus, tag), (minus, tag + 1)):
        if source == MPI.PROC_NULL:
            got.append(np.empty((rows, 0)))
            continue
        status = MPI.Status()
        cart.Probe(source=source, tag=t, status=status)
        buf = np.empty((rows, status.Get_count(MPI.DOUBLE) // rows))
        cart.Recv(buf, source=source, tag=t)
        got.append(buf)
    MPI.Request.Waitall(reqs)
    return got[0], got[1]


def swap_sized(cart, to_minus, to_plus, from_plus, from_minus, minus, plus, tag):
    """Send to_minus and to_plus, receive into from_plus and from_minus (sizes known to both sides)."""
    reqs = [cart.Irecv(from_plus, source=plus, tag=tag), cart.Irecv(from_minus, source=minus, tag=tag + 1),
            cart.Isend(to_minus, dest=minus, tag=tag), cart.Isend(to_plus, dest=plus, tag=tag + 1)]
    MPI.Request.Waitall(reqs)
