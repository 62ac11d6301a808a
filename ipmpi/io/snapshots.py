"""One HDF5 file per run, written collectively by all ranks (CONTRACT.md "Output").

The file is opened with the MPI-IO driver for each snapshot and closed again,
so that a run that dies leaves every earlier snapshot readable; a snapshot's
attribute ``complete`` is set last.  Dataset creation and attributes are
collective (every rank calls them, also a rank with no particles); the raw
data goes in independent writes of each rank's slice, which an empty rank
simply skips (Dedalus' lesson: a collective write hangs with empty cores).
"""
import os
import signal

import h5py
import numpy as np
from mpi4py import MPI

from .. import __version__
from ..domain.agree import EXIT_IO, Watch, collectively
from ..faults import injected as _fault
from ..step import N_NR, N_NZ, N_PT, N_U, N_V


# tests set IPMPI_FAULT_KILL_SNAPSHOT=N to kill the process in the middle of writing snapshot N
_KILL_AT = int(os.environ.get("IPMPI_FAULT_KILL_SNAPSHOT", "-1"))


def particle_columns(P, p, n):
    """(name, data, dtype) of every particle dataset of a snapshot: the registry's snapshot fields
    (fields.py) and the pressure p of the state, which is derived, not stored."""
    lay = P.layout
    return [(f.name, lay.get(P, f.name, n), np.dtype(f.dtype)) for f in lay.snapshot_fields()] + \
        [("p", p[:n], np.dtype(np.float64))]


class OutputFile:
    def __init__(self, dom, setup, path, resume=None):
        if not h5py.get_config().mpi:
            raise RuntimeError("h5py is not built against parallel HDF5 (h5py.get_config().mpi is false); "
                               "run 'make setup' to rebuild it")
        self.dom, self.setup, self.path = dom, setup, path
        if resume is not None:
            self._resume(resume)
            return

        def body(f, watch):
            a = f.attrs
            a["ipmpi_version"] = __version__
            a["title"] = setup.title
            a["deck"] = setup.to_toml()
            a["source"] = setup.source
            a["geometry"] = "axisymmetric" if setup.axi else "planar"
            a["lo"] = np.array(setup.lo)
            a["hi"] = np.array(setup.hi)
            a["h"] = setup.h
            a["ranks"] = dom.size
            a["decomposition"] = np.array(dom.dims)
            a["materials"] = np.array(setup.material_names, dtype=h5py.string_dtype())
            a["reference"] = setup.reference
            a["physics_hash"] = setup.physics_hash()
            f.create_group("snapshots")
        self._write("the new file", body, mode="w")
        self.count = 0

    def _resume(self, count):
        """Continue an output file after a restart: snapshots from index `count` on
        (written after the restart point, or cut off) are dropped."""
        if not os.path.isfile(self.path):
            self.__init__(self.dom, self.setup, self.path)
            self.count = count
            return

        def body(f, watch):
            if "snapshots" not in f:
                f.create_group("snapshots")
            for name in sorted(f["snapshots"]):
                if int(name) >= count or not f["snapshots"][name].attrs.get("complete", False):
                    del f["snapshots"][name]
            f.attrs["ranks"] = self.dom.size
            f.attrs["decomposition"] = np.array(self.dom.dims)
            f.attrs["restarts"] = int(f.attrs.get("restarts", 0)) + 1
            f.attrs["status"] = "running"
        self._write("the restarted run's start", body)
        self.count = count

    def collective(self, fn, what):
        """fn() on every rank; a failure on any is a Failure (exit 4) on all (domain/agree.py)."""
        return collectively(self.dom.world, fn, EXIT_IO, f"writing {what} of {self.path}")

    def _write(self, what, body, mode="a"):
        """Open the file, body(f, watch), close it: collectively, with the ranks agreeing on any error.
        body defers the errors of its independent writes (watch.keep) and goes on with the collective
        calls, so that no rank waits alone; an error out of a collective call arms the last resort."""
        watch = Watch(self.dom.world, EXIT_IO, f"writing {what} of {self.path}")
        write_file(self.path, mode, self.dom.world, body, watch)
        watch.agree()

    def write_snapshot(self, time, step, P, p, nodes, cls, ledger, timings=None):
        dom, setup = self.dom, self.setup
        if timings is not None:
            timings.reduce()
            rank_totals = timings.per_rank_totals()
        counts = dom.world.allgather(P.n)
        off = int(sum(counts[:dom.rank]))
        total = int(sum(counts))
        n = P.n
        what = f"snapshot {self.count}"
        need = snapshot_bytes(P.layout, total, setup, ledger, timings)
        self.collective(lambda: check_space(self.path, need) if dom.rank == 0 else None, what)

        def body(f, watch):
            g = f["snapshots"].create_group(f"{self.count:06d}")
            g.attrs["time"] = time
            g.attrs["step"] = step
            g.attrs["complete"] = False
            g.attrs["rank_counts"] = np.array(counts, dtype=np.int64)   # a restart on the same ranks is bitwise
            g.attrs["decomposition"] = np.array(dom.dims)
            g.attrs["cuts_z"], g.attrs["cuts_r"] = dom.bz, dom.br
            part = g.create_group("particles")
            for k, (name, data, dtype) in enumerate(particle_columns(P, p, n)):
                ds = part.create_dataset(name, shape=(total,), dtype=dtype)
                if n:
                    _raw(watch, ds, slice(off, off + n), data)
                if k == 4 and self.count == _KILL_AT:
                    f.flush()
                    os.kill(os.getpid(), signal.SIGKILL)   # fault injection for the tests: die mid-snapshot
            grid = g.create_group("grid")
            z0, z1 = dom.own_z
            r0, r1 = dom.own_r
            gz, gr = dom.oz + z0, dom.or_ + r0
            shape = (setup.nz + 1, setup.nr + 1)
            # grid/p is always a node pressure, sum w pt / sum w, in every scheme (step/__init__.py's slots);
            # the normals only in the node arrays of runs that compute them
            columns = [("p", nodes[..., N_PT]), ("u", nodes[..., N_U]), ("v", nodes[..., N_V]), ("node_class", cls)]
            if nodes.shape[-1] > N_NR:
                columns += [("normal_z", nodes[..., N_NZ]), ("normal_r", nodes[..., N_NR])]
            for name, data in columns:
                ds = grid.create_dataset(name, shape=shape, dtype=data.dtype)
                _raw(watch, ds, (slice(gz, gz + (z1 - z0)), slice(gr, gr + (r1 - r0))),
                     np.ascontiguousarray(data[z0:z1, r0:r1]))
            if _fault("snapshot-meta", self.count, dom.rank):
                raise OSError(5, "injected I/O error in a collective call (IPMPI_FAULT_RAISE)")
            if _fault("snapshot", self.count, dom.rank):
                watch.keep(OSError(5, "injected I/O error in this rank's write (IPMPI_FAULT_RAISE)"))
            self._write_ledger(f, ledger, watch)
            if timings is not None:
                self._write_timings(f, timings, rank_totals, watch)
            # an attribute write is collective: every rank writes the same value
            g.attrs["complete"] = bool(dom.world.allreduce(int(watch.error is None), op=MPI.MIN))
        self._write(what, body)
        self.count += 1

    def _write_ledger(self, f, ledger, watch):
        """The whole ledger so far, written beside the old one and then moved over it."""
        table = ledger.table()
        if "ledger.new" in f:
            del f["ledger.new"]
        grp = f.create_group("ledger.new")
        for name, col in table.items():
            ds = grp.create_dataset(name, shape=col.shape, dtype=np.int64 if name in ("step", "particles") else np.float64)
            if self.dom.rank == 0 and col.size:
                _raw(watch, ds, slice(None), col)
        if "ledger" in f:
            del f["ledger"]
        f.move("ledger.new", "ledger")

    def _write_timings(self, f, timings, rank_totals, watch):
        from ..diagnostics.timings import C_HALO_B, C_MIG_B, C_PART, NS, STAGES
        if "timings" in f:
            del f["timings"]
        grp = f.create_group("timings")
        grp.attrs["stages"] = np.array(STAGES, dtype=h5py.string_dtype())
        grp.attrs["description"] = ("per step: seconds per stage (max and mean over ranks), bytes sent per rank "
                                    "(halo, migration; max and mean), particles per rank (max and mean); "
                                    "rank_seconds: each rank's total per stage over the run")
        n = timings.h_count
        shapes = {"step": ((n,), np.int64), "seconds_max": ((n, NS), np.float64), "seconds_mean": ((n, NS), np.float64),
                  "halo_bytes_max": ((n,), np.float64), "halo_bytes_mean": ((n,), np.float64),
                  "migration_bytes_max": ((n,), np.float64), "migration_bytes_mean": ((n,), np.float64),
                  "particles_max": ((n,), np.float64), "particles_mean": ((n,), np.float64)}
        ds = {k: grp.create_dataset(k, shape=sh, dtype=dt) for k, (sh, dt) in shapes.items()}
        reb = grp.create_dataset("rebalance", shape=(len(timings.rebalances), 4), dtype=np.float64)
        reb.attrs["columns"] = np.array(["step", "time", "imbalance_before", "imbalance_after"],
                                        dtype=h5py.string_dtype())
        if self.dom.rank == 0 and timings.rebalances:
            _raw(watch, reb, slice(None), np.array(timings.rebalances))
        tot = grp.create_dataset("rank_seconds", shape=(self.dom.size, NS), dtype=np.float64)
        tb = grp.create_dataset("rank_bytes", shape=(self.dom.size, 2), dtype=np.float64)
        if self.dom.rank == 0:
            every = slice(None)
            _raw(watch, tot, every, rank_totals[:, :NS])
            _raw(watch, tb, every, rank_totals[:, [C_HALO_B, C_MIG_B]])
            if n:
                steps, mx, mean = timings.history()
                _raw(watch, ds["step"], every, steps)
                _raw(watch, ds["seconds_max"], every, mx[:, :NS])
                _raw(watch, ds["seconds_mean"], every, mean[:, :NS])
                for name, col in (("halo_bytes", C_HALO_B), ("migration_bytes", C_MIG_B), ("particles", C_PART)):
                    _raw(watch, ds[name + "_max"], every, mx[:, col])
                    _raw(watch, ds[name + "_mean"], every, mean[:, col])

    def finish(self, status, message="", figures=None):
        """The run's end: status, message (the same text on every rank) and, in /timings' attributes,
        the figures of the end-of-run line (diagnostics.timings.run_figures reads them)."""
        def body(f, watch):
            f.attrs["status"] = status
            f.attrs["message"] = message
            if figures and "timings" in f:
                for k, v in figures.items():
                    f["timings"].attrs[k] = v
        self._write("the run's status", body)


def write_file(path, mode, comm, body, watch):
    """Open `path` collectively (MPI-IO), run body(f, watch), close it; every error goes into `watch`
    (an error out of the collective calls arms its last resort), for the caller's watch.agree()."""
    f = None
    try:
        f = h5py.File(path, mode, driver="mpio", comm=comm)
        body(f, watch)
    except Exception as exc:         # noqa: BLE001
        watch.arm(exc)
    finally:
        if f is not None:
            try:
                f.close()
            except Exception as exc:  # noqa: BLE001
                watch.arm(exc)


def snapshot_bytes(layout, total, setup, ledger, timings):
    """A generous estimate of what one snapshot adds to the file: its particle and grid datasets, the
    ledger and timings rewritten beside the old ones (HDF5 does not give freed space back), metadata."""
    from ..diagnostics.timings import ROW
    particles = total * (len(layout.snapshot_fields()) + 1) * 8
    grid = (setup.nz + 1) * (setup.nr + 1) * (5 * 8 + 1)     # p, u, v, node_class and the normals if any
    rows = len(ledger.rows) + 1
    steps = timings.h_count if timings is not None else 0
    return int(1.1 * (particles + grid + 2 * rows * 16 * 8 + 2 * steps * 2 * ROW * 8) + 256 * 1024)


def check_space(path, need):
    """Refuse (OSError ENOSPC) a write of `need` bytes to a filesystem with less free."""
    import errno
    st = os.statvfs(os.path.dirname(os.path.abspath(path)) or ".")
    free = st.f_bavail * st.f_frsize
    if free < need:
        raise OSError(errno.ENOSPC, f"no space left on the device: about {need} bytes needed, {free} free",
                      os.path.dirname(os.path.abspath(path)))


def _raw(watch, ds, where, data):
    """An independent write of this rank's part: an error is kept for the agreement, later raw writes
    are skipped, and the collective calls go on."""
    if watch.error is None:
        try:
            ds[where] = data
        except Exception as exc:  # noqa: BLE001
            watch.keep(exc)
