"""Memory per rank (issue 14): painting, ownership and --check work on each rank's own cells, the set-up's
peak memory falls with the rank count, the estimate that --check prints, and the refusal of a run that
cannot fit (memory.refuse_if_too_big)."""
import json
import os
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from mpi4py import MPI

import ipmpi.deck as deck_mod
from conftest import run_ipmpi
from ipmpi import memory
from ipmpi.deck import DeckError, count_cells, load_deck
from ipmpi.domain.decomposition import split
from ipmpi.launch import MPI_ENV, command
from ipmpi.particles import paint

SHAPES = """
[run]
t_end = 0.1
[grid]
geometry = "{geometry}"
lo = [0.0, 0.0]
hi = [1.0, 0.6]
h = 0.02
[materials.gas]
eos = "ideal_gas"
gamma = 1.4
[[regions]]
material = "gas"
shape = "box"
lo = [0.0, 0.0]
hi = [1.0, 0.6]
rho = 1.0
p = 1.0
[[regions]]
material = "gas"
shape = "disc"
center = [0.4, 0.0]
radius = 0.23
rho = 2.0
energy = 0.7
ppc = [2, 3]
[[regions]]
material = "gas"
shape = "polygon"
points = [[0.5, 0.1], [0.9, 0.05], [0.7, 0.5], [0.62, 0.2], [0.55, 0.45]]
rho = 3.0
energy = 0.3
velocity = {{ radial = -1.0, center = [0.3, 0.0] }}
[[regions]]
material = "gas"
shape = "box"
lo = [0.35, 0.0]
hi = [0.6, 0.13]
rho = 0.5
energy = 1.1
ppc = [3, 2]
"""


def _decks(tmp_path):
    out = [("sod", []), ("sedov_spherical", ["grid.h=0.04"]), ("water_air", [])]
    for geometry in ("planar", "axisymmetric"):
        path = tmp_path / f"shapes_{geometry}.toml"
        path.write_text(SHAPES.format(geometry=geometry))
        out.append((str(path), []))
    return out


def test_counts_by_geometry_and_strips_match_the_cell_by_cell_painting(tmp_path):
    """count_cells (boxes by geometry, discs and polygons strip by strip) gives the counts of the whole-grid
    painting, per block of any cuts, and per column (the axisymmetric mass)."""
    for name, sets in _decks(tmp_path):
        s = load_deck(name, sets)
        K = len(s.deck.regions)
        full = s.cell_owner                       # the whole grid: only for small decks like these
        assert np.array_equal(s.region_cells, np.bincount(full[full >= 0], minlength=K))
        for dims in ((1, 1), (3, 2), (2, 3), (5, 1)):
            bz, br = split(s.nz, dims[0]), split(s.nr, dims[1])
            counts, cols = count_cells(s.deck, s.lo, s.h, s.nz, s.nr, bz, br, columns=True)
            for i in range(dims[0]):
                for j in range(dims[1]):
                    blk = full[bz[i]:bz[i + 1], br[j]:br[j + 1]]
                    assert np.array_equal(counts[i, j], np.bincount(blk[blk >= 0], minlength=K)), (name, dims)
            assert np.array_equal(cols, np.array([(full == k).sum(axis=0) for k in range(K)]))


def test_painting_does_not_depend_on_the_strip_size(tmp_path, monkeypatch):
    """The same particles, ids and order (and capacity) whether a rank paints its cells in one strip or in
    strips of one cell: paint never needs more than one strip of working arrays."""
    for name, sets in _decks(tmp_path):
        s = load_deck(name, sets)
        bz, br = split(s.nz, 2), split(s.nr, 2)
        for i in range(2):
            for j in range(2):
                cells = (bz[i], bz[i + 1], br[j], br[j + 1])
                monkeypatch.setattr(deck_mod, "STRIP_CELLS", 1 << 30)
                P = paint(s, cells)
                assert (np.diff(P.ids[:P.n]) > 0).all()
                for most in (1, 7, 100):
                    monkeypatch.setattr(deck_mod, "STRIP_CELLS", most)
                    Q = paint(s, cells)
                    assert (Q.n, Q.capacity) == (P.n, P.capacity)
                    assert np.array_equal(Q.f[:, :Q.n], P.f[:, :P.n]) and np.array_equal(Q.iv[:, :Q.n], P.iv[:, :P.n])


DRIVER = textwrap.dedent("""
    import json, resource, sys
    from mpi4py import MPI
    from ipmpi import memory
    from ipmpi.deck import load_deck
    from ipmpi.domain.decomposition import Domain
    from ipmpi.particles import paint
    comm = MPI.COMM_WORLD
    load_deck("sod")                                 # numba loads (or compiles) the kernels that resolving uses
    base = memory.resident()                         # resident now (a compilation may have peaked above it)
    setup = load_deck("sod", sys.argv[1:])
    dom = Domain(comm, setup)
    resolved = memory.resident()
    P = paint(setup, tuple(int(c) for c in dom.cells))
    painted = memory.resident()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    est = memory.breakdown(setup, dom.dims)
    rows = comm.gather({"rank": dom.rank, "n": P.n, "base": base, "resolved": resolved, "painted": painted,
                        "peak": peak,
                        "particle_bytes": int(est["particle_bytes"][dom.rank]),
                        "estimate": int(memory.estimate(setup, dom.dims)[dom.rank])}, root=0)
    if dom.rank == 0:
        print("ROWS " + json.dumps(rows))
""")


def _setup_memory(tmp_path, ranks, sets):
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    cmd = [sys.executable, str(driver)] + sets
    if ranks > 1:
        cmd = command([], ranks)[:-1] + cmd       # mpirun --oversubscribe -n N, then the driver
    proc = subprocess.run(cmd, env=dict(os.environ, **MPI_ENV), capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    line = next(x for x in proc.stdout.splitlines() if x.startswith("ROWS "))
    return json.loads(line[5:])


def test_setup_peak_memory_per_rank_falls_with_the_rank_count(tmp_path, warm_cache):
    """Sod at 10000 x 200 cells (3 million particles): resolving the deck holds nothing of the grid's size,
    the memory each rank holds after painting its particles falls as the ranks grow, and each rank's peak
    resident memory stays below the estimate."""
    sets = ["grid.h=1e-4"]
    grown = {}
    for ranks in (1, 2, 4):
        rows = _setup_memory(tmp_path, ranks, sets)
        assert sum(r["n"] for r in rows) == 3_000_000
        for r in rows:
            assert r["peak"] <= r["estimate"], r                   # the estimate is an upper bound
            assert r["resolved"] - r["base"] < 16 * 2**20, r      # resolving holds nothing of the grid's size
        grown[ranks] = max(r["painted"] - r["resolved"] for r in rows)
        print(f"{ranks} ranks: painting adds {grown[ranks] / 2**20:.0f} MiB on the largest rank; "
              + ", ".join(f"rank {r['rank']}: {r['n']} particles, +{(r['painted'] - r['resolved']) / 2**20:.0f} MiB, "
                          f"peak {r['peak'] / 2**20:.0f} MiB "
                          f"(estimate {r['estimate'] / 2**20:.0f} MiB)" for r in rows))
    # sod's left half has two particles per cell: the largest slab holds 3, 2 and 1 million particles on 1, 2
    # and 4 ranks; painting touches about 80 B a particle (the rows it writes and the ids; the second float
    # buffer and the headroom are not touched before the first step) and one strip's working arrays
    assert grown[2] < 0.8 * grown[1] and grown[4] < 0.65 * grown[2]
    assert grown[1] - grown[2] > 40 * 2**20 and grown[2] - grown[4] > 40 * 2**20


WRAP = ("import resource, subprocess, sys, time; t = time.time(); p = subprocess.run(sys.argv[1:]); "
        "u = resource.getrusage(resource.RUSAGE_CHILDREN); "
        "print('USAGE', u.ru_maxrss, u.ru_utime + u.ru_stime, time.time() - t, file=sys.stderr); sys.exit(p.returncode)")


def test_check_of_a_huge_grid_is_quick_and_warns(tmp_path):
    """--check at h = 1e-5 (100000 x 2000 cells, 3e8 particles, about 69 GiB on one rank): it counts the
    particles by geometry, holds nothing of the grid's size and warns that the machine has too little memory."""
    cmd = command(["sod", "--check", "--set", "grid.h=1e-5"], 1)
    proc = subprocess.run([sys.executable, "-c", WRAP] + cmd, env=dict(os.environ, **MPI_ENV),
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    rss_kib, cpu, wall = proc.stderr.split("USAGE")[1].split()
    print(f"--check at h = 1e-5: {float(cpu):.1f} s of CPU, {float(wall):.1f} s wall, peak {int(rss_kib) / 2**10:.0f} MiB")
    assert float(cpu) < 6.0, "the check does not paint the grid"      # it took 11 s (43 s on a busy machine)
    assert int(rss_kib) < 600 * 2**10                                  # it held 4.4 GB
    assert "100000 x 2000 cells" in proc.stdout and "total 300000000" in proc.stdout
    assert "GiB per rank" in proc.stdout
    free = memory.available()
    if free is not None and free < 60 * 2**30:
        assert "warning:" in proc.stdout and "--force" in proc.stdout and "would fit on about" in proc.stdout


def test_refusal_names_a_rank_count_that_fits(monkeypatch):
    setup = load_deck("sod", ["grid.h=2.5e-4"])              # 1.2 million particles: about 380 MiB on one rank
    est = memory.estimate(setup, (1, 1), 1)
    free = memory.available()
    if free is not None and free > 2 * est[0]:
        assert memory.refuse_if_too_big(setup, (1, 1), MPI.COMM_SELF) is None
    monkeypatch.setattr(memory, "available", lambda: int(est[0] // 3))
    with pytest.raises(DeckError) as err:
        memory.refuse_if_too_big(setup, (1, 1), MPI.COMM_SELF)
    text = str(err.value)
    assert text.startswith(setup.source) and "--force" in text and "no rank of this size fits" in text
    assert "it would fit on about" in text and "ranks, 1 per node" in text
    # --force: no error, the message for a warning
    assert memory.refuse_if_too_big(setup, (1, 1), MPI.COMM_SELF, force=True) == text.split(": ", 1)[1]
    # a rank count instead of a communicator; four ranks, two per node
    est4 = memory.estimate(setup, (4, 1), 4)
    monkeypatch.setattr(memory, "available", lambda: int(est4.max() * 1.5))
    with pytest.raises(DeckError, match="at most 1 rank of this size fits on it"):
        memory.refuse_if_too_big(setup, (4, 1), 4, ranks_per_node=2)
    assert memory.refuse_if_too_big(setup, (4, 1), 4, ranks_per_node=1) is None
    # unreadable meminfo: no verdict
    monkeypatch.setattr(memory, "available", lambda: None)
    assert memory.refuse_if_too_big(setup, (1, 1), MPI.COMM_SELF) is None


REFUSE = textwrap.dedent("""
    import sys
    from mpi4py import MPI
    from ipmpi import memory
    from ipmpi.deck import DeckError, load_deck
    comm = MPI.COMM_WORLD
    setup = load_deck("sod", ["grid.h=2.5e-4"])
    est = memory.estimate(setup, (2, 1), 2)
    # one rank per "node"; the second node has too little memory
    memory.available = lambda: int(est.max() * (0.01 if comm.Get_rank() == 1 else 4))
    try:
        memory.refuse_if_too_big(setup, (2, 1), comm, ranks_per_node=1)
        text = None
    except DeckError as exc:
        text = str(exc)
    texts = comm.gather(text, root=0)
    if comm.Get_rank() == 0:
        print("TEXTS", len(set(texts)), texts[0])
""")


def test_every_rank_raises_the_same_refusal(tmp_path):
    driver = tmp_path / "refuse.py"
    driver.write_text(REFUSE)
    cmd = command([], 2)[:-1] + [sys.executable, str(driver)]
    proc = subprocess.run(cmd, env=dict(os.environ, **MPI_ENV), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    line = next(x for x in proc.stdout.splitlines() if x.startswith("TEXTS "))
    assert line.startswith("TEXTS 1 ") and "the rank on this node" in line and "--force" in line


def _cli_refuses():
    return "--force" in run_ipmpi(["--help"]).stdout


def test_a_run_that_cannot_fit_exits_2_before_it_paints(tmp_path):
    """Without --check, a deck of about 275 GiB stops with exit 2 and the message, without painting (an
    address-space limit of 8 GiB stops the test's ranks should the check not come first)."""
    if not _cli_refuses():
        pytest.skip("cli.main does not call memory.refuse_if_too_big yet (no --force)")
    free = memory.available()
    if free is None or free > 200 * 2**30:
        pytest.skip("this machine could hold the deck")
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (8 * 2**30, 8 * 2**30))
    t0 = time.time()
    proc = subprocess.run(command(["sod", "--set", "grid.h=5e-6", "--out", tmp_path / "big.h5"], 1),
                          env=dict(os.environ, **MPI_ENV), capture_output=True, text=True, timeout=300,
                          preexec_fn=limit, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr[-3000:]
    assert "would need about" in proc.stderr and "--force" in proc.stderr and proc.stderr.count("--force") == 1
    assert time.time() - t0 < 60
