"""An output belongs to one run (CONTRACT.md "Command line"; issue 14).

Before a run writes anything, rank 0 checks the output path and takes a lock beside it,
``<output>.lock``, created with O_EXCL and holding the host, pid and start time; the lock lives as long as
the run.  A second run naming the same output is refused (exit 2) while the lock's holder lives.  A lock
left by a run that was killed is taken over when its host is this host and its pid is gone, or when it
names a SLURM job that SLURM no longer runs (a job killed at its limit, resubmitted on another node);
otherwise it must be removed by hand, and the message says so.

Never overwritten: a file that is not an ipmpi output, a checkpoint, and the deck itself.
"""
import errno
import os
import socket
import time

from ..deck import DeckError
from ..domain.agree import EXIT_IO, EXIT_USAGE, Failure



def lock_path(output):
    return str(output) + ".lock"


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _slurm_job_gone(job):
    """True when SLURM answers that job `job` is not running (squeue lists nothing); False if unsure."""
    import shutil
    import subprocess
    if not job or not shutil.which("squeue"):
        return False
    try:
        r = subprocess.run(["squeue", "-h", "-j", job, "-o", "%T"], capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.SubprocessError):
        return False
    return r.stdout.strip() == "" or "Invalid job id" in r.stderr


def _check_path(output, key, deck_path):
    """Rank 0: a DeckError or an OSError for an output path that may not be written."""
    import h5py

    from .checkpoint import KIND
    out = os.path.abspath(output)
    if os.path.isdir(out):
        raise OSError(errno.EISDIR, "the output is a directory", out)
    parent = os.path.dirname(out)
    if not os.path.isdir(parent):
        raise DeckError(output, key, f"the directory {parent} does not exist")
    if deck_path and os.path.exists(out) and os.path.exists(deck_path) and os.path.samefile(out, deck_path):
        raise DeckError(output, key, "the output would overwrite the deck itself: choose another output name")
    if os.path.isfile(out):
        ok = False
        try:
            if h5py.is_hdf5(out):
                with h5py.File(out, "r") as f:
                    ok = "ipmpi_version" in f.attrs and f.attrs.get("kind", "") != KIND
        except OSError:
            ok = False
        if not ok:
            raise DeckError(output, key, "this file exists and is not an ipmpi output (or is a checkpoint): "
                            "ipmpi does not overwrite it; remove it or choose another output name")
        if not os.access(out, os.W_OK):
            raise OSError(errno.EACCES, "permission denied", out)


def _take_lock(output, key):
    """Rank 0: create the lock file, or raise DeckError naming its holder."""
    path = lock_path(output)
    job = os.environ.get("SLURM_JOB_ID", "")
    me = f"{socket.gethostname()} {os.getpid()} {time.strftime('%Y-%m-%dT%H:%M:%S')} {job or '-'}\n"
    for attempt in range(2):
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            try:
                with open(path) as fh:
                    host, pid, started, holder_job = (fh.read().split() + ["?", "0", "?", "-"])[:4]
                pid = int(pid)
            except (OSError, ValueError):
                host, pid, started, holder_job = "?", 0, "?", "-"
            stale = (host == socket.gethostname() and not _alive(pid)) or \
                (holder_job not in ("-", job) and _slurm_job_gone(holder_job))
            if attempt == 0 and stale:
                try:
                    os.unlink(path)          # left by a run that was killed on this host
                except FileNotFoundError:
                    pass
                continue
            where = "" if host == socket.gethostname() else f"; if that run is gone, remove {path}"
            raise DeckError(output, key, f"another run is writing this output (pid {pid} on {host}, "
                            f"started {started}; lock {path}){where}")
        with os.fdopen(fd, "w") as fh:
            fh.write(me)
        return path
    raise DeckError(output, key, f"could not take the lock {path}")


class OutputClaim:
    """Collective: check the output path and lock it for this run (rank 0 decides, all ranks raise the
    same DeckError, exit 2, or Failure, exit 4).  release() at the end of the run (also after an error)."""

    def __init__(self, comm, output, key, deck_path=None):
        self.comm, self.path = comm, None
        error = None
        if comm.Get_rank() == 0:
            try:
                _check_path(output, key, deck_path)
                self.path = _take_lock(output, key)
            except DeckError as exc:
                error = (EXIT_USAGE, str(exc))
            except OSError as exc:
                why = exc.strerror or str(exc)
                error = (EXIT_IO, f"{output}: {key}: cannot write the output here: {why}"
                         + (f" ({exc.filename})" if exc.filename and str(exc.filename) != os.path.abspath(output) else ""))
        error = comm.bcast(error, root=0)
        if error is not None:
            if error[0] == EXIT_USAGE:
                raise DeckError.plain(error[1])
            raise Failure(error[0], error[1])

    def release(self):
        if self.path is not None:
            try:
                os.unlink(self.path)
            except OSError:
                pass
            self.path = None
