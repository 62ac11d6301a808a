"""Normals at free and contact nodes end to end (step/normals.py; seed section 4): a box of gas A in vacuum with a
disc of gas B inside, on 1 rank and on 3 slab ranks whose cuts pass through the disc; the normals go to the
snapshots as grid/normal_z, grid/normal_r, only in runs that compute them."""
import math

import h5py
import numpy as np

from conftest import run_ipmpi
from ipmpi.step import CONTACT, FREE

H = 0.025
CENTER, RADIUS = (0.5, 0.5), 0.2
BOX = ((0.15, 0.15), (0.85, 0.85))


def _deck(path, disc=True, extra=""):
    lines = ["[run]", "t_end = 0.01", "snapshots = 2", "[grid]", 'geometry = "planar"', "lo = [0.0, 0.0]",
             "hi = [1.0, 1.0]", f"h = {H!r}", extra, "[materials.a]", 'eos = "ideal_gas"', "gamma = 1.4"]
    if disc:
        lines += ["[materials.b]", 'eos = "ideal_gas"', "gamma = 1.4"]
    lines += ["[[regions]]", 'material = "a"', 'shape = "box"', f"lo = [{BOX[0][0]}, {BOX[0][1]}]",
              f"hi = [{BOX[1][0]}, {BOX[1][1]}]", "rho = 1.0", "p = 1.0", "ppc = [2, 2]"]
    if disc:
        lines += ["[[regions]]", 'material = "b"', 'shape = "disc"', f"center = [{CENTER[0]}, {CENTER[1]}]",
                  f"radius = {RADIUS}", "rho = 2.0", "p = 1.0", "ppc = [2, 2]"]
    path.write_text("\n".join(lines) + "\n")
    return path


def _grids(path):
    with h5py.File(path, "r") as f:
        assert f.attrs["status"] == "done"
        return [{k: g["grid"][k][:] for k in g["grid"]} for g in (f["snapshots"][s] for s in sorted(f["snapshots"]))]


def _angle(nz, nr, ez, er):
    return math.acos(max(-1.0, min(1.0, nz * ez + nr * er)))


def test_normals_on_one_and_three_ranks(tmp_path, warm_cache):
    deck = _deck(tmp_path / "disc.toml")
    run_ipmpi([deck, "--out", tmp_path / "r1.h5", "--quiet"], check=0)
    run_ipmpi([deck, "--set", "grid.decomposition=slab", "--out", tmp_path / "r3.h5", "--quiet"], ranks=3, check=0)
    one, three = _grids(tmp_path / "r1.h5"), _grids(tmp_path / "r3.h5")
    with h5py.File(tmp_path / "r3.h5", "r") as f:
        cuts = f["snapshots"][sorted(f["snapshots"])[0]].attrs["cuts_z"] * H
        assert list(f.attrs["decomposition"]) == [3, 1]
    assert any(CENTER[0] - RADIUS < c < CENTER[0] + RADIUS for c in cuts), cuts   # a cut through the disc
    assert len(one) == len(three) >= 2
    for a, b in zip(one, three):
        assert np.array_equal(a["node_class"], b["node_class"])
        for k in ("normal_z", "normal_r"):
            assert np.array_equal(a[k], b[k])         # bitwise (step/order.py)
    # the initial state: contact normals point from a (index 0) into b (index 1), toward the centre;
    # free normals out of the box (nodes within 2 h of a corner left out)
    g = one[0]
    cls, nz, nr = g["node_class"], g["normal_z"], g["normal_r"]
    worst_contact, worst_free, n_contact, n_free = 0.0, 0.0, 0, 0
    for i, j in zip(*np.nonzero((cls == CONTACT) | (cls == FREE))):
        z, r = i * H, j * H
        if cls[i, j] == CONTACT:
            d = math.hypot(z - CENTER[0], r - CENTER[1])
            worst_contact = max(worst_contact, _angle(nz[i, j], nr[i, j], (CENTER[0] - z) / d, (CENTER[1] - r) / d))
            n_contact += 1
            continue
        dz = min(abs(z - BOX[0][0]), abs(z - BOX[1][0]))
        dr = min(abs(r - BOX[0][1]), abs(r - BOX[1][1]))
        if dz < 2 * H and dr < 2 * H:
            continue
        ez, er = ((1.0 if z > 0.5 else -1.0), 0.0) if dz < dr else (0.0, (1.0 if r > 0.5 else -1.0))
        worst_free = max(worst_free, _angle(nz[i, j], nr[i, j], ez, er))
        n_free += 1
    assert n_contact > 40 and n_free > 80
    assert worst_contact < math.pi / 8, math.degrees(worst_contact)
    assert worst_free < math.pi / 8, math.degrees(worst_free)
    # not a boundary node: no normal
    other = (cls != CONTACT) & (cls != FREE)
    assert not nz[other].any() and not nr[other].any()


def test_one_material_runs_have_no_normals_unless_asked(tmp_path, warm_cache):
    deck = _deck(tmp_path / "box.toml", disc=False)
    run_ipmpi([deck, "--out", tmp_path / "plain.h5", "--quiet"], check=0)
    g = _grids(tmp_path / "plain.h5")[0]
    assert sorted(g) == ["node_class", "p", "u", "v"]
    run_ipmpi([deck, "--set", "numerics.normals=true", "--out", tmp_path / "asked.h5", "--quiet"], check=0)
    g = _grids(tmp_path / "asked.h5")[0]
    assert "normal_z" in g and "normal_r" in g
    free = g["node_class"] == FREE
    assert np.allclose(np.hypot(g["normal_z"], g["normal_r"])[free], 1.0)
