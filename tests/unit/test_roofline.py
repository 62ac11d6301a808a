"""scaling/roofline.py (issue 15 part 3): the stripped prototype is the reference of the full step's rate only if it
does the same transfers, so its particle-to-grid sums, as node values, must be the full step's."""
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scaling"))
import roofline  # noqa: E402
from ipmpi.fields import F_E, F_M, F_Q, F_R, F_RHO, F_U, F_V, F_Z  # noqa: E402
from ipmpi.step import G, N_PT, N_RHO, N_U, N_V  # noqa: E402


def test_the_prototype_has_the_full_steps_node_values(warm_cache):
    n = 24
    sim, _ = roofline.full_step(n)
    for _ in range(5):                      # a moving state: velocities, q and a shock in the sums
        sim.advance(sim.setup.t_end)
    sim.grid_stage()
    P = sim.P
    proto = roofline.Prototype(n)
    for name, row in (("z", F_Z), ("r", F_R), ("u", F_U), ("v", F_V), ("rho", F_RHO), ("e", F_E), ("M", F_M),
                      ("q", F_Q)):
        setattr(proto, name, P.f[row, :P.n].copy())
    proto.p, proto.c = np.zeros(P.n), np.zeros(P.n)
    assert abs(sim.ints[2]) == G and abs(sim.ints[3]) == G          # local node G is the grid's corner
    smax = roofline.proto_p2g(proto.z, proto.r, proto.u, proto.v, proto.rho, proto.e, proto.M, proto.q, proto.p,
                              proto.c, proto.acc, 1.0 / proto.h)
    roofline.proto_nodes(proto.acc, proto.nodes, proto.grad, 1.0 / proto.h)
    # the inner nodes (the walls' nodes: the full step's boundary conditions set their normal velocity to 0)
    full = sim.nodes[G + 1:G + n, G + 1:G + n]
    for s, slot in enumerate((N_PT, N_U, N_V, N_RHO)):
        want = full[..., slot]
        np.testing.assert_allclose(proto.nodes[1:n, 1:n, s], want, rtol=1e-12, atol=1e-13 * np.abs(want).max(),
                                   err_msg=f"node slot {slot}")
    np.testing.assert_allclose(proto.p, P.p[:P.n], rtol=1e-13)
    assert smax > 0 and np.isfinite(smax)


def test_the_quick_mode_runs_both_steps_side_by_side(warm_cache):
    out = roofline.main(["--quick"])
    assert out["finite"] and out["prototype_rate"] > 0 and out["full_rate"] > 0
    assert 300 < out["prototype_bytes_per_particle_step"] < 800
