"""Slab and block splits of the cell grid over MPI ranks (METHOD.md section 11)."""
import numpy as np
from mpi4py import MPI

from ..deck import DeckError
from ..fields import F_R, F_Z
from ..step import G

MIN_CELLS = G + 1   # a neighbour must own enough nodes to fill a ghost layer


def _cut_cost(a, b, nz, nr):
    """Number of halo node lines cut by an a x b split (what the exchanges move)."""
    return (a - 1) * nr + (b - 1) * nz


def choose_dims(spec, size, nz, nr, source="deck"):
    """Ranks along (z, r) for decomposition 'auto' | 'slab' | 'block' | [pz, pr]."""
    pairs = [(a, size // a) for a in range(1, size + 1) if size % a == 0]
    if isinstance(spec, (list, tuple)):
        dims = tuple(int(x) for x in spec)
        if dims[0] * dims[1] != size:
            raise DeckError(source, "grid.decomposition", f"{dims[0]} x {dims[1]} ranks, but the job has {size} "
                            f"(allowed: \"auto\", \"slab\", \"block\" or [pz, pr] with pz * pr = {size})")
    elif spec == "slab":
        dims = (size, 1) if nz >= nr else (1, size)
    elif spec == "block":
        blocks = [p for p in pairs if p[0] > 1 and p[1] > 1] or pairs
        dims = min(blocks, key=lambda p: _cut_cost(p[0], p[1], nz, nr))
    else:
        fits = [p for p in pairs if nz // p[0] >= MIN_CELLS and nr // p[1] >= MIN_CELLS] or pairs
        dims = min(fits, key=lambda p: _cut_cost(p[0], p[1], nz, nr))
    for a, (n, name) in enumerate(((nz, "z"), (nr, "r"))):
        if dims[a] > 1 and n // dims[a] < MIN_CELLS:
            raise DeckError(source, "grid.decomposition",
                            f"{dims[a]} ranks along {name} leave fewer than {MIN_CELLS} of its {n} cells per rank "
                            f"(use fewer ranks, a finer grid, or split the other direction)")
    return dims


def split(n, parts):
    """Boundaries of an even split of n cells into parts (as equal as integers allow)."""
    return np.array([(n * k) // parts for k in range(parts + 1)], dtype=np.int64)


def particle_cells(P, setup):
    """Global cell indices (iz, ir) of the particles, clamped to the grid."""
    n = P.n
    iz = np.clip(np.floor((P.f[F_Z, :n] - setup.lo[0]) / setup.h).astype(np.int64), 0, setup.nz - 1)
    ir = np.clip(np.floor((P.f[F_R, :n] - setup.lo[1]) / setup.h).astype(np.int64), 0, setup.nr - 1)
    return iz, ir


class Domain:
    """This rank's rectangle of cells, its neighbours and its local node frame.

    The cuts (cell boundaries between ranks along z and r) start even; the
    load balancer (balance.py) or a restart may move them with set_cuts."""

    def __init__(self, comm, setup, cuts=None):
        self.world = comm
        self.size = comm.Get_size()
        self.rank = comm.Get_rank()
        self.nz, self.nr = setup.nz, setup.nr
        self.dims = choose_dims(setup.deck.grid.decomposition, self.size, self.nz, self.nr, setup.source)
        self.cart = comm.Create_cart(list(self.dims), periods=[False, False], reorder=False)
        self.coords = tuple(self.cart.Get_coords(self.rank))
        self.zm, self.zp = self.cart.Shift(0, 1)
        self.rm, self.rp = self.cart.Shift(1, 1)
        if cuts is None:
            cuts = (split(self.nz, self.dims[0]), split(self.nr, self.dims[1]))
        self.set_cuts(*cuts)

    def set_cuts(self, bz, br):
        """Own the cells bz[cz] .. bz[cz + 1] - 1 along z (and the same along r); rebuild the local frame."""
        self.bz = np.asarray(bz, dtype=np.int64)
        self.br = np.asarray(br, dtype=np.int64)
        nz, nr = self.nz, self.nr
        cz, cr = self.coords
        self.cells = np.array([self.bz[cz], self.bz[cz + 1], self.br[cr], self.br[cr + 1]], dtype=np.int64)
        # global node index of local node 0, and the local node array shape
        self.oz = int(self.cells[0]) - G
        self.or_ = int(self.cells[2]) - G
        self.ncz = int(self.cells[1] - self.cells[0])
        self.ncr = int(self.cells[3] - self.cells[2])
        self.shape = (self.ncz + 1 + 2 * G, self.ncr + 1 + 2 * G)
        self.at_zlo, self.at_zhi = cz == 0, cz == self.dims[0] - 1
        self.at_rlo, self.at_rhi = cr == 0, cr == self.dims[1] - 1
        # owned nodes in local indices (the last rank along an axis owns the end node too)
        self.own_z = (G, G + self.ncz + (1 if self.at_zhi else 0))
        self.own_r = (G, G + self.ncr + (1 if self.at_rhi else 0))
        # neighbours' cell ranges along each axis, for the migration check
        self.reach = []
        for b, c, n in ((self.bz, cz, nz), (self.br, cr, nr)):
            lo = b[c - 1] if c > 0 else 0
            hi = b[c + 2] if c + 2 < len(b) else n
            self.reach.append((int(lo), int(b[c]), int(b[c + 1]), int(hi)))

    def owner_of_cells(self, iz, ir, bz=None, br=None):
        """Rank owning global cells (iz, ir) (arrays), by the current cuts or by cuts (bz, br)."""
        bz = self.bz if bz is None else bz
        br = self.br if br is None else br
        cz = np.clip(np.searchsorted(bz, iz, side="right") - 1, 0, self.dims[0] - 1)
        cr = np.clip(np.searchsorted(br, ir, side="right") - 1, 0, self.dims[1] - 1)
        return cz * self.dims[1] + cr   # Create_cart without reordering numbers ranks row-major

    def describe(self):
        kind = "slab" if 1 in self.dims else "block"
        return f"{self.dims[0]} x {self.dims[1]} ({kind}, {self.size} rank{'s' if self.size > 1 else ''})"

    # --- reductions (METHOD.md 11, step 6)
    def min(self, x):
        return self.world.allreduce(x, op=MPI.MIN)

    def min_array(self, a):
        out = np.empty_like(a)
        self.world.Allreduce(a, out, op=MPI.MIN)
        return out

    def sum_array(self, a):
        out = np.empty_like(a)
        self.world.Allreduce(a, out, op=MPI.SUM)
        return out

    def max_array(self, a):
        out = np.empty_like(a)
        self.world.Allreduce(a, out, op=MPI.MAX)
        return out
