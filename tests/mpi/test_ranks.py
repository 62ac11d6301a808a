"""Results are bitwise the same on any rank count and decomposition (METHOD.md 11, step/order.py: every node is
summed over the same particles in the same order everywhere), and a rank without particles takes part in
everything."""
import h5py
import numpy as np
import pytest

from conftest import run_ipmpi


def _last(path):
    with h5py.File(path, "r") as f:
        g = f["snapshots"][sorted(f["snapshots"])[-1]]
        p = g["particles"]
        order = np.argsort(p["id"][:])
        return int(g.attrs["step"]), {k: p[k][:][order] for k in p}, f.attrs["decomposition"][:]


def _differ(a, b):
    """The fields that are not bitwise equal, with how many values differ and the largest difference."""
    assert np.array_equal(a["id"], b["id"])
    return {k: (int(np.count_nonzero(a[k] != b[k])), float(np.abs(a[k] - b[k]).max()))
            for k in a if not np.array_equal(a[k], b[k])}


CASES = {
    "sod": ["sod", "--set", "grid.h=0.005", "--set", "grid.hi=[1.0, 0.06]", "--set", "regions[0].hi=[0.5, 0.06]",
            "--set", "regions[1].hi=[1.0, 0.06]", "--set", "run.t_end=0.25", "--set", "run.snapshots=0"],
    # gas expanding into vacuum with particle splitting: children migrate across rank boundaries
    "vacuum": ["vacuum_expansion", "--set", "run.snapshots=0"],
    # the shock sensor's node field across rank cuts (step/sensor.py)
    "sod_sensor": ["sod", "--set", "grid.h=0.005", "--set", "grid.hi=[1.0, 0.06]", "--set", "regions[0].hi=[0.5, 0.06]",
                   "--set", "regions[1].hi=[1.0, 0.06]", "--set", "run.t_end=0.25", "--set", "run.snapshots=0",
                   "--set", "numerics.sensor=true"],
    # load balancing: the cuts move every 10 steps (Noh's gas gathers at the centre)
    "noh_balanced": ["noh_cylindrical", "--set", "grid.h=0.02", "--set", "run.t_end=0.6", "--set", "numerics.cfl=0.18",
                     "--set", "grid.balance_every=10", "--set", "grid.balance_factor=1.02", "--set", "run.snapshots=0"],
    "sedov": ["sedov_cylindrical", "--set", "grid.h=0.02", "--set", "regions[1].hi=[0.04, 0.04]",
              "--set", "run.t_end=0.4", "--set", "run.snapshots=0"],
    # the compatible force in axisymmetric geometry (the axis and the flux form across rank cuts), splitting
    "sedov_spherical": ["sedov_spherical", "--set", "grid.h=0.02", "--set", "regions[1].hi=[0.04, 0.04]",
                        "--set", "run.t_end=0.05", "--set", "run.snapshots=0"],
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_ranks_agree_with_one_rank(tmp_path, case, warm_cache):
    args = CASES[case]
    run_ipmpi(args + ["--out", tmp_path / "r1.h5", "--quiet"], check=0)
    step1, ref, _ = _last(tmp_path / "r1.h5")
    assert step1 >= 200
    layouts = [(2, "slab"), (3, "slab"), (4, "[2, 2]")]
    if case == "vacuum":
        layouts = layouts[:2]       # its strip is 8 cells across: too narrow for 2 ranks along r (MIN_CELLS)
    for ranks, dec in layouts:
        out = tmp_path / f"r{ranks}.h5"
        run_ipmpi(args + ["--set", f"grid.decomposition={dec}", "--out", out, "--quiet"], ranks=ranks, check=0)
        step, got, dims = _last(out)
        assert int(np.prod(dims)) == ranks and (dec != "[2, 2]" or list(dims) == [2, 2])
        assert step == step1
        assert sorted(got) == sorted(ref)
        assert not _differ(ref, got), (ranks, dec, _differ(ref, got))


def test_ranks_without_particles_take_part(tmp_path, warm_cache):
    """Gas only in the left sixth of the grid: on 3 slab ranks two own no particle at first."""
    out = tmp_path / "empty.h5"
    args = ["vacuum_expansion", "--set", "grid.hi=[3.0, 0.02]", "--set", "regions[0].hi=[0.5, 0.02]",
            "--set", "run.t_end=0.05", "--set", "boundary.z_hi=wall", "--set", "grid.decomposition=slab", "--out", out]
    run_ipmpi(args, ranks=3, check=0, timeout=300)
    with h5py.File(out, "r") as f:
        assert f.attrs["status"] == "done"
        assert list(f.attrs["decomposition"]) == [3, 1]
        snaps = sorted(f["snapshots"])
        assert len(snaps) == 6
        n = [f["snapshots"][s]["particles"]["id"].shape[0] for s in snaps]
        assert n[-1] >= n[0] > 0          # particles split as the gas rarefies
    run_ipmpi(args[:-1] + [tmp_path / "empty1.h5"], check=0)
    assert not _differ(_last(tmp_path / "empty1.h5")[1], _last(out)[1])
