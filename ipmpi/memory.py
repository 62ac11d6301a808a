"""Memory per rank (issue 14): the one estimate that ``--check`` prints and that a run checks before it paints.

A rank holds its particles (the arrays of the run's layout, fields.py: two float buffers, the int rows,
pressure, sound speed and the migration mark, allocated 5% and 64 slots above the painted count), the node
arrays of its frame (the scheme's accumulator and node slots, schemes.py, the two materials masks and the
node classes) and a fixed footprint: Python, numpy, numba's kernels, MPI and HDF5.  The set-up itself
paints a strip of cells at a time (deck.STRIP_CELLS), so it adds one strip's working arrays and nothing of
the size of the grid.  The particles per rank are counted by the deck's geometry (deck.count_cells) on the
even cuts a run starts from (domain/decomposition.py).

Measured (README "Benchmark"): 296 B per particle at one particle per cell against 282 B estimated.
"""
import math
import os
import socket

import numpy as np

FIXED = 200 * 2**20         # one rank's footprint beside its arrays (README benchmark: about 205 MB)
WORKING = 16 * 2**20        # paint's working arrays for one strip of STRIP_CELLS cells
HEADROOM = 1.05             # particles.paint allocates the painted count times this, plus 64


def particles_per_rank(setup, dims):
    """Particles each rank paints on the even cuts of a dims[0] x dims[1] decomposition (index = rank)."""
    from .deck import count_cells
    from .domain.decomposition import split
    bz, br = split(setup.nz, dims[0]), split(setup.nr, dims[1])
    cells = count_cells(setup.deck, setup.lo, setup.h, setup.nz, setup.nr, bz, br)
    ppc = np.array([reg.ppc[0] * reg.ppc[1] for reg in setup.deck.regions], dtype=np.int64)
    return (cells * ppc).sum(axis=2).ravel(), bz, br     # Create_cart without reordering: ranks row-major


def breakdown(setup, dims):
    """Per rank (arrays, index = rank): particles, and the bytes of the particle arrays, of the node arrays
    and of the rest (fixed footprint and paint's working arrays)."""
    from .schemes import SCHEMES
    from .step import G
    n, bz, br = particles_per_rank(setup, dims)
    scheme = SCHEMES[setup.deck.numerics.force]
    # node arrays: accumulators and node values (float64 slots), materials mask and second mask (int32), classes
    node_bytes = 8 * (scheme.acc_slots + scheme.node_slots) + 4 + 4 + 1
    nodes = np.outer(np.diff(bz) + 1 + 2 * G, np.diff(br) + 1 + 2 * G).ravel()
    return {"particles": n,
            "particle_bytes": ((n * HEADROOM).astype(np.int64) + 64) * setup.layout.bytes_per_particle(),
            "node_bytes": nodes * node_bytes,
            "other_bytes": np.full(n.size, FIXED + WORKING, dtype=np.int64)}


def estimate(setup, dims, size=None):
    """Bytes each rank needs at the start of a run of `setup` on dims[0] x dims[1] ranks: an int64 array,
    index = rank (its largest is the figure per rank)."""
    if size is not None and size != dims[0] * dims[1]:
        raise ValueError(f"{dims[0]} x {dims[1]} ranks is not {size}")
    b = breakdown(setup, dims)
    return b["particle_bytes"] + b["node_bytes"] + b["other_bytes"]


def available():
    """Bytes this host can still give: MemAvailable of /proc/meminfo, lowered to what a memory cgroup
    (a batch job's or a container's) still allows; None where /proc/meminfo cannot be read."""
    try:
        with open("/proc/meminfo") as f:
            free = next(int(line.split()[1]) * 1024 for line in f if line.startswith("MemAvailable:"))
    except (OSError, ValueError, IndexError, StopIteration):
        return None
    room = _cgroup_room()
    return min(free, room) if room is not None else free


def _read(path):
    try:
        with open(path) as f:
            return f.read()
    except OSError:
        return None


def _stat(text, key):
    for line in (text or "").splitlines():
        k, _, v = line.partition(" ")
        if k == key:
            return int(v)
    return 0


def _cgroup_room():
    """What the memory cgroups of this process still allow (limit - usage + reclaimable file cache), the
    least over the cgroup and its parents; None without a limit."""
    text = _read("/proc/self/cgroup") or ""
    rooms = []
    for line in text.splitlines():
        _, ctrl, path = line.split(":", 2)
        if ctrl == "":                                     # cgroup v2: memory.max of the cgroup and its parents
            parts = [p for p in path.split("/") if p]
            for k in range(len(parts), -1, -1):
                d = os.path.join("/sys/fs/cgroup", *parts[:k])
                limit, used = _read(os.path.join(d, "memory.max")), _read(os.path.join(d, "memory.current"))
                if limit is None or used is None or limit.strip() == "max":
                    continue
                cache = _stat(_read(os.path.join(d, "memory.stat")), "inactive_file")
                rooms.append(int(limit) - int(used) + cache)
        elif "memory" in ctrl.split(","):                  # cgroup v1: the hierarchical limit
            for d in (os.path.join("/sys/fs/cgroup/memory", path.lstrip("/")), "/sys/fs/cgroup/memory"):
                stat, used = _read(os.path.join(d, "memory.stat")), _read(os.path.join(d, "memory.usage_in_bytes"))
                if stat is None or used is None:
                    continue
                limit = _stat(stat, "hierarchical_memory_limit")
                if 0 < limit < 2**60:
                    rooms.append(limit - int(used) + _stat(stat, "total_inactive_file"))
                break
    return max(min(rooms), 0) if rooms else None


def resident():
    """Bytes this process holds now (its resident set), 0 where unreadable."""
    text = _read("/proc/self/statm")
    try:
        return int(text.split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, IndexError, ValueError, OSError):
        return 0


def size_text(b):
    return f"{b / 2**30:.1f} GiB" if b >= 2**30 else f"{b / 2**20:.0f} MiB"


def too_big(setup, est, here, free, held=0, host=None):
    """None when the ranks `here` (indices into est, the ranks that share one node) fit in what the node has
    available (`free` bytes, plus the `held` bytes those ranks hold already, counted in est); else what is
    wrong and what rank count would fit."""
    est = np.asarray(est, dtype=np.int64)
    need = int(est[list(here)].sum())
    room = free + held
    if need <= room:
        return None
    size, L, per = est.size, len(here), int(est.max())
    fit = int(room // per)
    varying = float((est - FIXED).sum())             # the whole job's arrays: about the same at any rank count
    if room > L * FIXED:
        nodes = max(1, math.ceil(varying / (room - L * FIXED)))
        fits = f"it would fit on about {nodes * L} ranks, {L} per node ({nodes} nodes like this one)"
    else:
        fits = f"even the fixed footprint of {L} ranks ({size_text(L * FIXED)}) does not fit: run fewer per node"
    where = f"this node ({host})" if host else "this node"
    ranks = f"the {L} ranks on {where} would need" if L > 1 else f"the rank on {where} would need"
    return (f"{ranks} about {size_text(need)} of memory ({size_text(per)} per rank for {setup.nz} x {setup.nr} "
            f"cells on {size} rank{'s' if size > 1 else ''}), but it has {size_text(free)} available: "
            f"{'no rank of this size fits' if fit == 0 else f'at most {fit} rank of this size fits' if fit == 1 else f'at most {fit} ranks of this size fit'} "
            f"on it; {fits}, or use a coarser grid.h; --force runs it anyway")


def refuse_if_too_big(setup, dims, comm, force=False, ranks_per_node=None):
    """Collective (every rank of comm takes part): raise DeckError (exit 2), the same on every rank, when the
    ranks that share a node would need more memory than the node has available; with force, return that
    message (for a warning) instead.  None when it fits (or the available memory cannot be read).

    The ranks of a node are those of comm.Split_type(COMM_TYPE_SHARED), or blocks of ranks_per_node
    consecutive ranks.  comm may be a rank count instead of a communicator (no MPI: the ranks_per_node, or
    all, largest ranks are taken to share this host)."""
    from .deck import DeckError
    if isinstance(comm, (int, np.integer)):
        size = int(comm)
        est = estimate(setup, dims, size)
        here = np.argsort(est)[::-1][:ranks_per_node or size]
        free = available()
        msg = None if free is None else too_big(setup, est, here, free, 0, socket.gethostname())
    else:
        from mpi4py import MPI
        size, rank = comm.Get_size(), comm.Get_rank()
        est = estimate(setup, dims, size)
        if ranks_per_node:
            node = comm.Split(rank // int(ranks_per_node), rank)
        else:
            node = comm.Split_type(MPI.COMM_TYPE_SHARED, key=rank)
        here = node.allgather(rank)
        held = sum(node.allgather(min(resident(), FIXED)))   # what est counts that the ranks hold already
        free = node.bcast(available() if node.Get_rank() == 0 else None, root=0)
        msg = None
        if node.Get_rank() == 0 and free is not None:
            msg = too_big(setup, est, here, free, held, MPI.Get_processor_name())
        node.Free()
        msg = next((m for m in comm.allgather(msg) if m), None)   # the first node that does not fit, on every rank
    if msg is None:
        return None
    if force:
        return msg
    raise DeckError(setup.source, None, msg)
