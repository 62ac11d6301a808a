"""Command line (CONTRACT.md "Command line"): rank-0 messages and exit codes.

    ipmpi DECK_OR_SCENE [--out FILE] [--set SECTION.KEY=VALUE ...] [--check] [--restart FILE] [--walltime HH:MM:SS]
    ipmpi scenes
    ipmpi warm          (compile the kernels into numba's cache; batch scripts run it before the ranks start)
    ipmpi plot FILE [--field rho] [--snapshot -1] [-o out.png]

Exit status: 0 done (also: stopped by --walltime, SIGTERM or SIGUSR1 after writing a
checkpoint), 2 bad deck or usage, 3 numerical breakdown (after a final snapshot).
"""
import os

# one numba thread per rank unless the user asks for more; set before numba is imported
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
from pathlib import Path  # noqa: E402

EXIT_OK, EXIT_USAGE, EXIT_BREAKDOWN = 0, 2, 3


class UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")


def _parser():
    p = _Parser(prog="ipmpi", description="Individual Particles method for 2D compressible flow, on MPI.",
                epilog="Other commands: 'ipmpi scenes' lists the embedded scenes; 'ipmpi plot FILE' draws a snapshot; "
                       "'ipmpi warm' fills numba's cache.")
    p.add_argument("deck", metavar="DECK_OR_SCENE", help="a TOML deck or the name of an embedded scene")
    p.add_argument("--out", metavar="FILE", help="HDF5 output file (default: run.output, or <deck>.h5)")
    p.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[],
                   help="override one deck value, e.g. --set grid.h=0.001 or --set regions[1].rho=2.0")
    p.add_argument("--check", action="store_true", help="validate the deck, print the set-up and exit")
    p.add_argument("--restart", metavar="FILE",
                   help="continue from a checkpoint, or from the last complete snapshot of an output file")
    p.add_argument("--walltime", metavar="HH:MM:SS",
                   help="stop cleanly before this wall time: checkpoint, exit 0 (SIGTERM and SIGUSR1 do the same)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    return p


def _walltime(text):
    try:
        parts = [float(x) for x in text.split(":")]
        if len(parts) > 3 or any(x < 0 for x in parts):
            raise ValueError
    except ValueError:
        raise UsageError(f"ipmpi: --walltime: '{text}' is not HH:MM:SS")
    sec = 0.0
    for x in parts:
        sec = sec * 60 + x
    return sec


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "plot":
        from .plot import main_plot
        return main_plot(argv[1:])
    if argv and argv[0] == "warm":
        # fill numba's cache once, before a batch job starts many ranks at once
        t0 = time.time()
        from .warmup import warm
        warm()
        print(f"ipmpi: numba cache warm ({time.time() - t0:.1f} s; NUMBA_CACHE_DIR="
              f"{os.environ.get('NUMBA_CACHE_DIR', 'beside the package')})", file=sys.stderr)
        return EXIT_OK
    if argv and argv[0] == "scenes":
        from .deck import scene_description, scene_names
        for name in scene_names():
            print(f"{name:20s} {scene_description(name)}")
        return EXIT_OK

    from mpi4py import MPI
    comm = MPI.COMM_WORLD
    rank = comm.Get_rank()

    def say(msg):
        if rank == 0:
            print(msg, file=sys.stderr, flush=True)

    from .deck import DeckError, load_deck
    try:
        args = _parser().parse_args(argv)
        wall = _walltime(args.walltime) if args.walltime else _slurm_time_left()
        setup = load_deck(args.deck, args.set, args.out)
        out_dir = Path(setup.output).resolve().parent
        if not out_dir.is_dir():
            raise DeckError(setup.source, "run.output", f"the directory {out_dir} does not exist")
        if args.check:
            from .domain.decomposition import choose_dims
            dims = choose_dims(setup.deck.grid.decomposition, comm.Get_size(), setup.nz, setup.nr, setup.source)
            if rank == 0:
                print(describe_setup(setup, dims, comm.Get_size()))
            return EXIT_OK
        state = None
        if args.restart:
            from .domain.decomposition import choose_dims
            from .io.checkpoint import read_state
            dims = choose_dims(setup.deck.grid.decomposition, comm.Get_size(), setup.nz, setup.nr, setup.source)
            state = read_state(args.restart, comm, setup, (comm.Get_size(), dims))
        from .simulation import Simulation
        sim = Simulation(setup, comm, state)
    except (DeckError, UsageError) as exc:
        say(f"error: {exc}")
        return EXIT_USAGE
    try:
        return run(sim, wall=wall, quiet=args.quiet, say=say, state=state, argv=argv)
    except Exception:
        sys.stderr.write(f"ipmpi: rank {rank} failed:\n{traceback.format_exc()}")
        sys.stderr.flush()
        if comm.Get_size() > 1:
            comm.Abort(1)
        return 1


def describe_setup(setup, dims, size):
    lines = [f"deck        {setup.source}" + (f"  ({setup.title})" if setup.title else ""),
             f"geometry    {'axisymmetric (mass and totals per radian)' if setup.axi else 'planar'}",
             f"grid        {setup.nz} x {setup.nr} cells of h = {setup.h:g} over "
             f"[{setup.lo[0]:g}, {setup.hi[0]:g}] x [{setup.lo[1]:g}, {setup.hi[1]:g}]",
             "boundaries  " + ", ".join(f"{k} {('wall', 'outflow', 'axis')[v]}" for k, v in setup.bc.items())]
    total = 0
    per_mat = {}
    for k, reg in enumerate(setup.deck.regions):
        n = int(setup.region_cells[k]) * reg.ppc[0] * reg.ppc[1]
        per_mat[reg.material] = per_mat.get(reg.material, 0) + n
        total += n
    lines.append("particles   " + ", ".join(f"{m}: {n}" for m, n in per_mat.items()) + f"  (total {total})")
    num = setup.deck.numerics
    lines.append(f"numerics    cfl {num.cfl:g}, viscosity B {num.viscosity:g} (quadratic {num.viscosity2:g}), "
                 f"smooth every {num.smooth_every} steps, "
                 + (f"compatible force (theta {num.theta:g})" if num.force == "compatible" else "seed force")
                 + (f", split past {num.split_area:g} cells ({num.split_generations} generations)"
                    if num.split_area > 0 else ""))
    lines.append(f"run         t_end {setup.t_end:g}, {setup.deck.run.snapshots} snapshots, output {setup.output}")
    r, g = setup.deck.run, setup.deck.grid
    every = [f"every t = {r.checkpoint_every:g}"] if r.checkpoint_every > 0 else []
    every += [f"every {r.checkpoint_every_steps} steps"] if r.checkpoint_every_steps > 0 else []
    lines.append("checkpoints " + (" and ".join(every) + f", the newest {r.keep_checkpoints} kept" if every else
                                   "only on --walltime, SIGTERM or SIGUSR1") +
                 "; load balance " + (f"when max/mean particles > {g.balance_factor:g} (checked every "
                                      f"{g.balance_every} steps)" if g.balance_every > 0 and size > 1 else "off"))
    from .schemes import SCHEMES
    from .step import G
    scheme = SCHEMES[num.force]
    nodes = (setup.nz // dims[0] + 1 + 2 * G) * (setup.nr // dims[1] + 1 + 2 * G)
    # bytes: the particle arrays of the layout (fields.py; grown by 5% and 64 slots), the node arrays
    # (accumulators, node values, materials mask, classes, the second mask)
    per_rank = (total / size * 1.05 + 64) * setup.layout.bytes_per_particle() + nodes * (8 * (scheme.acc_slots + scheme.node_slots) + 9)
    lines.append("fields      " + ", ".join(setup.layout.names))
    lines.append(f"ranks       {dims[0]} x {dims[1]} = {size}; memory about {per_rank / 2**20:.1f} MiB per rank")
    return "\n".join(lines)


def warm_numba(comm):
    """Compile (or load) every kernel: rank 0 first, so the ranks never write numba's cache at once."""
    from .warmup import warm
    if comm.Get_rank() == 0:
        warm()
    comm.Barrier()
    if comm.Get_rank() != 0:
        warm()


STOP_WALLTIME = 1000
STOP_SIGNALS = {signal.SIGTERM: "SIGTERM", signal.SIGUSR1: "SIGUSR1"}


def _install_stop_handlers(sim):
    """SIGTERM and SIGUSR1 (what SLURM sends before the limit) ask for a clean stop;
    the ranks agree on the step in the next dt reduction."""
    def handler(signum, frame):
        sim.stop_request = max(sim.stop_request, int(signum))
    for sig in STOP_SIGNALS:
        signal.signal(sig, handler)


def run(sim, wall=None, quiet=False, say=print, state=None, argv=None):
    from .diagnostics.timings import S_IO
    from .io.checkpoint import write_checkpoint
    from .io.snapshots import OutputFile
    from .io.xdmf import write_xdmf
    from .simulation import Breakdown

    t_start = time.time()
    setup, dom = sim.setup, sim.dom
    comm = dom.world
    runc = setup.deck.run
    _install_stop_handlers(sim)
    warm_numba(comm)
    how = f", restarted from {state.source} of {state.path} at step {state.step}, t = {state.time:.6g}" if state else ""
    say(f"ipmpi: {setup.title or setup.source}: {setup.nz} x {setup.nr} cells, {sim.n_global} particles, "
        f"{dom.describe()}, output {setup.output}{how}")
    out = OutputFile(dom, setup, setup.output, resume=state.snapshot_count if state else None)

    io_time = [0.0]

    def timed_io(write):
        t0 = time.time()
        result = write()
        spent = time.time() - t0
        io_time[0] += spent
        sim.timings.add(S_IO, spent)
        return result

    def snapshot():
        def write():
            held = sim.timings.now.copy()
            sim.grid_stage()                # node fields, and P.p of this state (particle_to_grid)
            sim.timings.now[:] = held       # the grid stage of a snapshot counts as I/O, not as a step
            out.write_snapshot(sim.t, sim.step_count, sim.P, sim.P.p, sim.nodes, sim.cls, sim.ledger,
                               sim.timings)
            if dom.rank == 0:
                write_xdmf(setup.output)
            comm.Barrier()
        timed_io(write)

    def checkpoint():
        return timed_io(lambda: write_checkpoint(sim, out.count, runc.keep_checkpoints))

    if state is None:
        snapshot()
    n_out = runc.snapshots + 1
    times = [setup.t_end * k / n_out for k in range(1, n_out + 1)]
    next_out = next((k for k, tk in enumerate(times) if tk > sim.t * (1 + 1e-12)), len(times))
    chk_dt, chk_steps = runc.checkpoint_every, runc.checkpoint_every_steps
    next_chk = (int(sim.t / chk_dt + 1e-9) + 1) * chk_dt if chk_dt > 0 else None
    last_print = time.time()
    t_loop = time.time()
    io_time[0] = 0.0
    psteps = 0
    status, message = "done", ""
    try:
        while next_out < len(times):
            if sim.step_count >= runc.max_steps:
                status = "stopped"
                message = f"run.max_steps = {runc.max_steps} reached at t = {sim.t:.6g}"
                snapshot()
                break
            if wall is not None and _over_walltime(t_start, wall):
                sim.stop_request = max(sim.stop_request, STOP_WALLTIME)
            t_stop = times[next_out]
            dt = sim.advance(t_stop)
            psteps += sim.n_global
            if sim.t >= t_stop * (1 - 1e-12) or t_stop - sim.t < 1e-9 * dt:
                sim.t = t_stop if abs(sim.t - t_stop) < 1e-9 * max(dt, 1e-300) else sim.t
                snapshot()
                next_out += 1
            due = (next_chk is not None and sim.t >= next_chk * (1 - 1e-12)) or \
                  (chk_steps > 0 and sim.step_count % chk_steps == 0)
            if sim.stop_now and next_out < len(times):
                why = "--walltime reached" if sim.stop_code == STOP_WALLTIME else f"{STOP_SIGNALS.get(sim.stop_code, 'signal')} received"
                path = checkpoint()
                status = "stopped"
                resume = _resume_command(argv or [setup.source], setup.output, path)
                message = (f"{why}: stopped at step {sim.step_count}, t = {sim.t:.6g}; checkpoint {path}; "
                           f"resume with: {resume}")
                break
            if due and next_out < len(times):
                checkpoint()
                while next_chk is not None and next_chk <= sim.t * (1 + 1e-12):
                    next_chk += chk_dt
            now = time.time()
            if not quiet and (now - last_print >= runc.progress_every or next_out == len(times)):
                last_print = now
                el = now - t_loop
                rate = psteps / el if el > 0 else 0.0
                frac = sim.t / setup.t_end
                eta = el * (1 - frac) / frac if frac > 0 else 0.0
                say(f"step {sim.step_count:7d}  t {sim.t:.5e} ({100 * frac:5.1f}%)  dt {dt:.3e}  "
                    f"particles {sim.n_global}  {rate:.3e} particle-steps/s  left {eta:6.1f} s")
    except Breakdown as exc:
        msg = f"numerical breakdown at step {sim.step_count + 1}, t = {sim.t:.6g}: {exc}"
        say(f"error: {msg}; the last good state is the final snapshot in {setup.output}")
        snapshot()
        out.finish("breakdown", msg)
        return EXIT_BREAKDOWN
    if status != "done":
        say(f"ipmpi: {message}" + ("" if "checkpoint" in message else f"; last state written to {setup.output}"))
    out.finish(status, message)
    el = time.time() - t_loop
    steps_time = max(el - io_time[0], 1e-9)
    say(f"ipmpi: {status}: {sim.step_count} steps to t = {sim.t:.6g} in {el:.2f} s "
        f"({psteps / steps_time / dom.size:.3e} particle-steps/s per rank in the steps, "
        f"{io_time[0]:.2f} s writing snapshots); wrote {setup.output}")
    summary = sim.timings.summary()
    if summary:
        say(f"ipmpi: {summary}")
    return EXIT_OK


def _slurm_time_left():
    """Seconds to the end of the SLURM job (SLURM_JOB_END_TIME), when ipmpi runs inside one."""
    end = os.environ.get("SLURM_JOB_END_TIME", "")
    try:
        left = float(end) - time.time()
    except ValueError:
        return None
    return left if left > 0 else None


def _resume_command(argv, output, path):
    """The command line that continues this run: the same arguments, --restart CHECKPOINT."""
    import shlex
    keep, skip = [], False
    for a in argv:
        if skip:
            skip = False
            continue
        if a in ("--restart", "--walltime", "--out"):
            skip = True
            continue
        if a.startswith(("--restart=", "--walltime=", "--out=")):
            continue
        keep.append(a)
    return "ipmpi " + " ".join(shlex.quote(a) for a in keep + ["--out", str(output), "--restart", str(path)])


def _over_walltime(t_start, wall):
    margin = max(5.0, 0.05 * wall)   # room for the final checkpoint
    return time.time() - t_start > wall - margin


if __name__ == "__main__":
    sys.exit(main())
