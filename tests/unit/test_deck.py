"""Deck validation: one schema, clear messages naming the key, --set and --check."""
import pytest

from ipmpi.deck import DeckError, apply_set, load_deck, scene_names

SCENES = ["sod", "sedov_cylindrical", "sedov_spherical", "noh_planar", "noh_cylindrical",
          "noh_spherical", "vacuum_expansion"]


def test_every_contract_scene_is_embedded_and_valid():
    assert set(SCENES) <= set(scene_names())
    for name in scene_names():
        s = load_deck(name)
        assert s.nz > 0 and s.nr > 0 and (s.cell_owner >= 0).any()


def test_defaults_and_resolution():
    s = load_deck("sod")
    assert (s.nz, s.nr) == (400, 8)
    assert s.bc == {"z_lo": 0, "z_hi": 0, "r_lo": 0, "r_hi": 0}
    s = load_deck("sedov_spherical")
    assert s.axi and s.bc["r_lo"] == 2            # the axis
    assert s.deck.numerics.smooth_every == 5


def test_energy_key_puts_the_energy_in_the_region():
    s = load_deck("sedov_cylindrical")
    k = 1
    assert s.region_e[k] * s.region_mass[k] == pytest.approx(0.25, rel=1e-12)


def test_set_overrides_values_and_reaches_into_arrays():
    raw = {"grid": {"h": 1.0}, "regions": [{"rho": 1.0}, {"rho": 2.0}]}
    apply_set(raw, "grid.h=0.001")
    apply_set(raw, "regions[1].rho=3.5")
    apply_set(raw, "grid.decomposition=slab")
    apply_set(raw, "grid.lo=[0, 1]")
    assert raw["grid"] == {"h": 0.001, "decomposition": "slab", "lo": [0, 1]}
    assert raw["regions"][1]["rho"] == 3.5
    with pytest.raises(DeckError, match="out of range"):
        apply_set(raw, "regions[7].rho=1")


def test_set_changes_the_resolved_grid():
    s = load_deck("sod", ["grid.h=0.005"])
    assert s.nz == 200


@pytest.mark.parametrize("override, key, words", [
    ("grid.hh=1", "grid.hh", "did you mean 'h'"),
    ("grid.h=-0.1", "grid.h", "greater than 0"),
    ("grid.h=0", "grid.h", "greater than 0"),
    ("grid.h=0.0033", "grid.h", "whole number of cells"),
    ("grid.hi=[0.0, 0.02]", "grid.hi[0]", "greater than grid.lo[0]"),
    ("regions[0].rho=\"dense\"", "regions[0].rho", "valid number"),
    ("regions[0].rho=-1", "regions[0].rho", "greater than 0"),
    ("regions[0].material=steel", "regions[0].material", "unknown material"),
    ("regions[0].shape=circle", "regions[0]", "'box', 'disc', 'polygon'"),
    ("materials.gas.eos=vdw", "materials.gas.eos", "allowed: ideal_gas, stiffened_gas, mie_gruneisen"),
    ("materials.gas.gamma=0.9", "materials.gas.gamma", "greater than 1"),
    ("regions[1].lo=[5.0, 5.0]", "regions[1]", "outside the grid"),
    ("boundary.r_lo=axis", "boundary.r_lo", "axisymmetric"),
    ("boundary.z_hi=open", "boundary.z_hi", "'wall', 'outflow' or 'axis'"),
    ("numerics.cfl=0", "numerics.cfl", "greater than 0"),
    ("run.snapshots=-1", "run.snapshots", "greater than or equal to 0"),
    ("run.t_end=true", "run.t_end", "valid number"),
    ("regions[0].ppc=[1, 0]", "regions[0].ppc[1]", "greater than or equal to 1"),
    ("regions[0].e=1.0", "regions[0]", "exactly one of p, e or energy"),
    ("run.output=\"out.txt\"", "run.output", "end in .h5"),
])
def test_bad_values_name_the_key(override, key, words):
    with pytest.raises(DeckError) as err:
        load_deck("sod", [override])
    assert err.value.key == key
    assert words in str(err.value)


def test_axisymmetric_rules(tmp_path):
    with pytest.raises(DeckError) as err:
        load_deck("sedov_spherical", ["grid.lo=[0.0, -0.1]", "regions[0].lo=[0.0, -0.1]"])
    assert err.value.key == "grid.lo[1]"
    with pytest.raises(DeckError) as err:
        load_deck("sedov_spherical", ["boundary.r_lo=wall"])
    assert err.value.key == "boundary.r_lo"


def test_missing_key_and_no_particles(tmp_path):
    deck = tmp_path / "d.toml"
    deck.write_text('[run]\nt_end = 1.0\n[grid]\nlo = [0.0, 0.0]\nhi = [1.0, 1.0]\n'
                    '[materials.a]\neos = "ideal_gas"\ngamma = 1.4\n'
                    '[[regions]]\nmaterial = "a"\nshape = "disc"\ncenter = [0.5, 0.5]\nradius = 0.001\nrho = 1.0\np = 1.0\n')
    with pytest.raises(DeckError) as err:
        load_deck(deck)
    assert err.value.key == "grid.h" and "missing" in str(err.value)
    with pytest.raises(DeckError) as err:
        load_deck(deck, ["grid.h=0.1"])
    assert err.value.key == "regions" and "no particles" in str(err.value)


def test_unreadable_and_missing_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[run\nt_end = ")
    with pytest.raises(DeckError, match="not valid TOML"):
        load_deck(bad)
    with pytest.raises(DeckError, match="no such deck file or embedded scene"):
        load_deck(tmp_path / "nothing.toml")
