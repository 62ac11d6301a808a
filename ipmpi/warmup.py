"""Compile or load every jitted kernel on a tiny problem (numba's cache is then warm)."""
import numpy as np

_DECK = {
    "run": {"t_end": 1e-3},
    "grid": {"lo": [0.0, 0.0], "hi": [0.08, 0.08], "h": 0.01},
    "materials": {"a": {"eos": "ideal_gas", "gamma": 1.4}},
    "regions": [{"material": "a", "shape": "box", "lo": [0.0, 0.0], "hi": [0.04, 0.08], "rho": 1.0, "p": 1.0}],
}


def warm():
    from mpi4py import MPI

    from .deck import Deck, resolve
    from .domain.migrate import NB, append, compact, mark_migrants, pack
    from .simulation import Simulation

    setup = resolve(Deck.model_validate(_DECK), "warm-up", "warmup.h5")
    sim = Simulation(setup, MPI.COMM_SELF)
    sim.smooth_every = 2
    for _ in range(2):
        sim.advance(setup.t_end)
    P = sim.P
    dest = np.zeros(P.capacity, dtype=np.int8)
    mark_migrants(P.f, P.n, 0, 0.0, 100.0, np.array([0, 0, 4, 8], dtype=np.int64), dest)
    buf = np.empty((NB, P.n))
    c = pack(P.f, P.ids, P.mat, P.n, dest, 0, buf)
    n = compact(P.f, P.ids, P.mat, P.n, dest)
    append(P.f, P.ids, P.mat, 0, buf, min(c, n))
