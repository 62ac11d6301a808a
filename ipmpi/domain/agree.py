"""The ranks agree on a failure before the next collective call (CONTRACT.md "Exit status").

Where I/O or user input can fail on some ranks and not on others (opening or writing the output, a
checkpoint, the XDMF file on rank 0, reading a restart file), every rank catches its error, and one
cheap allreduce of an error flag tells all of them.  Then every rank raises the same `Failure`, with the
message composed on the lowest rank that failed, and the command line prints it once and exits with its
status.  A rank whose partners never reach the agreement (they wait in another collective call) aborts
the job after GRACE seconds: the last resort, so that nothing hangs.
"""
import os
import sys
import threading

# the exit statuses (README "Exit status"): one place, for the command line and the agreed failures
EXIT_OK, EXIT_INTERNAL, EXIT_USAGE, EXIT_BREAKDOWN, EXIT_IO, EXIT_INTERRUPTED = 0, 1, 2, 3, 4, 130
GRACE = float(os.environ.get("IPMPI_AGREE_GRACE", "10"))


class Failure(Exception):
    """A failure every rank agreed on: `code` is the exit status, `message` the same text on every rank,
    `text` the failing rank's own description of its error (without what/where)."""

    def __init__(self, code, message, text=None):
        super().__init__(message)
        self.code, self.message, self.text = code, message, message if text is None else text


def describe(exc):
    """One line for an exception: the OS error's text and file where it has them."""
    if isinstance(exc, Failure):
        return exc.message
    if isinstance(exc, OSError) and exc.strerror:
        where = f" ({exc.filename})" if exc.filename else ""
        return f"{exc.strerror}{where}"
    return f"{exc.__class__.__name__}: {exc}" if str(exc) else exc.__class__.__name__


def _text(error):
    return describe(error) if isinstance(error, BaseException) else str(error)


def last_resort(comm, error, code, what):
    """A started timer that aborts the job (exit `code`) after GRACE seconds unless cancelled."""
    text = f"ipmpi: {what} failed on rank {comm.Get_rank()}: {_text(error)}"

    def fire():
        sys.stderr.write(f"{text}; the other ranks did not answer within {GRACE:g} s: aborting the job\n")
        sys.stderr.flush()
        comm.Abort(code)
    timer = threading.Timer(GRACE, fire)
    timer.daemon = True
    timer.start()
    return timer


class Watch:
    """Errors of a collective operation on this rank (an HDF5 write): `keep` an error of an independent
    part (the other ranks go on, so there is no hurry); `arm` an error that unwinds out of the collective
    calls (the partners may now wait in one: the last-resort timer starts at once); then `agree`."""

    def __init__(self, comm, code, what):
        self.comm, self.code, self.what = comm, code, what
        self.error, self.timer = None, None

    def keep(self, exc):
        if self.error is None:
            self.error = exc

    def arm(self, exc):
        self.keep(exc)
        if self.timer is None and self.comm.Get_size() > 1:
            self.timer = last_resort(self.comm, self.error, self.code, self.what)

    def agree(self):
        agree(self.comm, self.error, self.code, self.what, self.timer)


def agree(comm, error, code, what, timer=None):
    """Collective: raise Failure(code) on every rank if `error` (an exception or a message) is set on any.
    `what` says what was being done ("writing snapshot 3")."""
    from mpi4py import MPI       # here, so that the exit statuses above import without MPI (ipmpi plot)
    mine = 0 if error is None else 1
    if mine and timer is None and comm.Get_size() > 1:
        timer = last_resort(comm, error, code, what)
    try:
        bad = comm.allreduce(mine, op=MPI.MAX) if comm.Get_size() > 1 else mine
        if not bad:
            return
        texts = comm.allgather(None if error is None else _text(error)) if comm.Get_size() > 1 else [_text(error)]
    finally:
        if timer is not None:
            timer.cancel()
    rank = next(k for k, t in enumerate(texts) if t is not None)
    where = f" on rank {rank}" if comm.Get_size() > 1 else ""
    raise Failure(code, f"{what} failed{where}: {texts[rank]}", texts[rank])


def collectively(comm, fn, code, what):
    """Run fn() on every rank and agree on its failure (see `agree`); returns fn's result."""
    result, error = None, None
    try:
        result = fn()
    except Failure:
        raise
    except Exception as exc:      # noqa: BLE001 -- every error becomes the agreed Failure
        error = exc
    agree(comm, error, code, what)
    return result
