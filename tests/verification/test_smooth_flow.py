"""Smooth flow with the shock sensor (numerics.sensor; issue 15): the standing acoustic wave of
ipmpi/diagnostics/acoustic.py (p = 1 + 1e-3 cos(pi z) between walls, gamma 1.4, half a period), whose exact
state is linear acoustics' (Landau & Lifshitz, Fluid Mechanics, section 64).  scaling/smooth_flow.py writes
the full table (scaling/results/smooth_flow.md)."""
import numpy as np
import pytest
from mpi4py import MPI

from ipmpi.diagnostics.acoustic import standing_wave


@pytest.fixture(scope="module")
def errors(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wave")
    return {key: [standing_wave(n, num, comm=MPI.COMM_SELF, workdir=tmp)[0] for n in (100, 200)]
            for key, num in (("defaults", {}), ("sensor", {"sensor": True}))}


def test_the_sensor_makes_smooth_flow_second_order(errors):
    """Measured: 3.84e-5 and 8.5e-6 (order 2.18); the seed's defaults 1.09e-2 and 5.46e-3 (order 0.99).
    Tolerances: the issue's order 1.8, and the errors within 30% of the measured ones."""
    e = errors["sensor"]
    assert np.log2(e[0] / e[1]) > 1.8
    assert e[0] < 5e-5 and e[1] < 1.1e-5
    d = errors["defaults"]
    assert 0.9 < np.log2(d[0] / d[1]) < 1.1, "the seed's viscosity and smoothing: first order"
    assert d[1] / e[1] > 300
