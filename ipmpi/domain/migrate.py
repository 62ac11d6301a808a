"""Particle migration after every move (METHOD.md section 11, step 5).

Axis by axis: particles whose cell left this rank's range along z go to the z
neighbour, then along r; a particle bound for a diagonal neighbour travels
through the z neighbour.  A particle that jumped past a neighbour's cells
(dt far too large) is counted as a breakdown by the caller.
"""
import math

import numpy as np
from mpi4py import MPI
from numba import njit

from ..fields import F_R, F_Z, I_ID
from .decomposition import particle_cells
from .messages import swap_probed

STAY, TO_MINUS, TO_PLUS = 0, 1, 2
MIGRATE_TAG = 77     # the migrants' messages (and 78; probed for their size)


@njit(cache=True)
def mark_migrants(f, n, row, x0, inv_h, reach, dest):
    """dest[k] = STAY / TO_MINUS / TO_PLUS by the particle's global cell along one axis."""
    lo_nb, c0, c1, hi_nb = reach[0], reach[1], reach[2], reach[3]
    n_minus = 0
    n_plus = 0
    n_far = 0
    for k in range(n):
        i = int(math.floor((f[row, k] - x0) * inv_h))
        if i < c0 and c0 > lo_nb:
            dest[k] = TO_MINUS
            n_minus += 1
            if i < lo_nb:
                n_far += 1
        elif i >= c1 and hi_nb > c1:
            dest[k] = TO_PLUS
            n_plus += 1
            if i >= hi_nb:
                n_far += 1
        else:
            dest[k] = STAY
    return n_minus, n_plus, n_far


def buffer_rows(P):
    """Rows of a migration buffer: the float fields, then each int field in two 32-bit halves
    (each exact in a float64; split children's ids carry a generation in bits 56..59, beyond
    float64's 53-bit mantissa)."""
    return P.f.shape[0] + 2 * P.iv.shape[0]


@njit(cache=True, inline="always")
def _pack_one(f, iv, k, buf, c):
    """Particle k into column c of a buffer (rows: see buffer_rows)."""
    nf = f.shape[0]
    for s in range(nf):
        buf[s, c] = f[s, k]
    for s in range(iv.shape[0]):
        buf[nf + 2 * s, c] = iv[s, k] >> 32
        buf[nf + 2 * s + 1, c] = iv[s, k] & 0xFFFFFFFF


@njit(cache=True)
def pack(f, iv, n, dest, code, buf):
    """Copy the particles with dest == code into buf[:, :count] (rows: see buffer_rows)."""
    c = 0
    for k in range(n):
        if dest[k] == code:
            _pack_one(f, iv, k, buf, c)
            c += 1
    return c


@njit(cache=True)
def pack_columns(f, iv, idx, buf):
    """Copy the particles idx[0], idx[1], ... into buf's columns 0, 1, ... (the neighbours' copies, ghosts.py)."""
    for c in range(idx.size):
        _pack_one(f, iv, idx[c], buf, c)


@njit(cache=True)
def compact(f, iv, n, dest):
    """Keep the particles with dest == 0, in order; returns their count."""
    nf = f.shape[0]
    ni = iv.shape[0]
    c = 0
    for k in range(n):
        if dest[k] == 0:
            if c != k:
                for s in range(nf):
                    f[s, c] = f[s, k]
                for s in range(ni):
                    iv[s, c] = iv[s, k]
            c += 1
    return c


@njit(cache=True)
def append(f, iv, n, buf, count):
    nf = f.shape[0]
    ni = iv.shape[0]
    for c in range(count):
        for s in range(nf):
            f[s, n + c] = buf[s, c]
        for s in range(ni):
            iv[s, n + c] = (np.int64(buf[nf + 2 * s, c]) << 32) | np.int64(buf[nf + 2 * s + 1, c])
    return n + count


def remove_marked(P, dest):
    P.n = compact(P.f, P.iv, P.n, dest)


def migrate(dom, P, setup, dest):
    """Send every particle to the rank that owns its cell.

    Returns (count of far jumps, dest array, bytes this rank sent)."""
    n_far = 0
    sent = 0
    inv_h = 1.0 / setup.h
    if dest.size < P.capacity:          # splitting may have grown the particle arrays
        dest = np.zeros(P.capacity, dtype=np.int8)
    for axis, row, (minus, plus), x0 in ((0, F_Z, (dom.zm, dom.zp), setup.lo[0]),
                                          (1, F_R, (dom.rm, dom.rp), setup.lo[1])):
        if dom.dims[axis] == 1:
            continue
        reach = np.asarray(dom.reach[axis], dtype=np.int64)
        nm, npl, far = mark_migrants(P.f, P.n, row, x0, inv_h, reach, dest)
        n_far += far
        out = {}
        for code, count in ((TO_MINUS, nm), (TO_PLUS, npl)):
            buf = np.empty((buffer_rows(P), count))
            pack(P.f, P.iv, P.n, dest, code, buf)
            out[code] = buf
        if nm or npl:
            P.n = compact(P.f, P.iv, P.n, dest)
        # one message each way, both at once, their sizes probed (messages.py)
        incoming = swap_probed(dom.cart, out[TO_MINUS], out[TO_PLUS], minus, plus, MIGRATE_TAG)
        sent += out[TO_MINUS].nbytes + out[TO_PLUS].nbytes
        total = P.n + sum(b.shape[1] for b in incoming)
        P.reserve(total)
        if dest.size < P.capacity:
            dest = np.zeros(P.capacity, dtype=np.int8)
        for buf in incoming:
            if buf.shape[1]:
                P.n = append(P.f, P.iv, P.n, buf, buf.shape[1])
    return n_far, dest, sent


def redistribute(dom, P, setup):
    """Send every particle to the rank owning its cell, wherever that is (restart on another
    rank count, new cuts after load balancing).  Collective; one all-to-all exchange.

    Afterwards each rank's particles are sorted by id, so the order does not
    depend on where the particles came from.  Returns the bytes this rank sent."""
    n = P.n
    nf, ni = P.f.shape[0], P.iv.shape[0]
    NB = nf + 2 * ni
    to = dom.owner_of_cells(*particle_cells(P, setup))
    order = np.argsort(to, kind="stable")
    send = np.empty((n, NB))
    send[:, :nf] = P.f[:, :n][:, order].T
    send[:, nf::2] = (P.iv[:, :n][:, order] >> 32).T
    send[:, nf + 1::2] = (P.iv[:, :n][:, order] & 0xFFFFFFFF).T
    counts = np.bincount(to, minlength=dom.size).astype(np.int64)
    recv_counts = np.empty_like(counts)
    dom.world.Alltoall(counts, recv_counts)
    total = int(recv_counts.sum())
    recv = np.empty((total, NB))
    sdispl = np.concatenate([[0], np.cumsum(counts)[:-1]]) * NB
    rdispl = np.concatenate([[0], np.cumsum(recv_counts)[:-1]]) * NB
    dom.world.Alltoallv([send, counts * NB, sdispl, MPI.DOUBLE], [recv, recv_counts * NB, rdispl, MPI.DOUBLE])
    iv = (recv[:, nf::2].astype(np.int64) << 32) | recv[:, nf + 1::2].astype(np.int64)
    keep = np.argsort(iv[:, I_ID], kind="stable")
    P.reserve(total)
    P.n = total
    P.f[:, :total] = recv[keep, :nf].T
    P.iv[:, :total] = iv[keep].T
    return int((counts.sum() - counts[dom.rank]) * NB * 8)
