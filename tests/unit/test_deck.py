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


# ---------------------------------------------------------------- issue 14: the hostile tester's decks
import math  # noqa: E402
import os  # noqa: E402
import subprocess  # noqa: E402
import typing  # noqa: E402

import annotated_types  # noqa: E402
from pydantic import BaseModel, ValidationError  # noqa: E402

from ipmpi import deck as D  # noqa: E402
from ipmpi.deck import polygon_fault  # noqa: E402
from ipmpi.launch import MPI_ENV, command  # noqa: E402
from ipmpi.materials import library  # noqa: E402


def _models():
    """Every schema class of a deck: the deck's tables (found from Deck down) and the material library's."""
    seen, todo = [], [D.Deck] + list(library.EOS_MODELS.values()) + list(library.STRENGTH_MODELS.values()) \
        + list(library.BURN_MODELS.values())
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.append(m)
        for f in m.model_fields.values():
            todo += [t for t in _leaves(f.annotation) if isinstance(t, type) and issubclass(t, BaseModel)]
    return seen


def _leaves(tp):
    args = typing.get_args(tp)
    if typing.get_origin(tp) is typing.Annotated:
        return _leaves(args[0])
    return [tp] if not args else [x for a in args for x in _leaves(a)]


def _bad(tp, x, meta=()):
    """A value of annotation `tp` with x in every float (lists of their least length), or None if none."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is typing.Annotated:
        return _bad(args[0], x, tuple(tp.__metadata__) + tuple(meta))
    if tp is float:
        return x
    if origin is list:
        item = _bad(args[0], x)
        n = max([m.min_length for m in meta if isinstance(m, annotated_types.MinLen)] + [1])
        return None if item is None else [item] * n
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        return next((v for a in args if (v := _bad(a, x)) is not None), None)
    return None


FLOAT_FIELDS = [(m, name, f) for m in _models() for name, f in m.model_fields.items()
                if _bad(f.annotation, 1.0, f.metadata) is not None]


def test_the_walk_finds_the_float_keys():
    names = {(m.__name__, n) for m, n, _ in FLOAT_FIELDS}
    assert {("Numerics", "cfl"), ("Run", "t_end"), ("Grid", "hi"), ("Radial", "radial"), ("Polygon", "points"),
            ("Box", "velocity"), ("IdealGas", "gamma"), ("JWL", "A"), ("JohnsonCook", "T_melt"),
            ("RefTwoMaterialRiemann", "left")} <= names
    assert len(FLOAT_FIELDS) > 80


@pytest.mark.parametrize("x", [math.inf, -math.inf, math.nan])
def test_every_float_key_of_the_schema_is_finite(x):
    """Walks every table of the schema (deck and materials): inf and nan are refused in each float key."""
    for model, name, f in FLOAT_FIELDS:
        key = f.alias or name
        with pytest.raises(ValidationError) as err:
            model.model_validate({key: _bad(f.annotation, x, f.metadata)})
        hits = [e for e in err.value.errors() if e["loc"][0] == key and e["type"] == "finite_number"]
        assert hits, f"{model.__name__}.{key} takes {x}"


@pytest.mark.parametrize("override, key", [
    ("regions[0].p=inf", "regions[0].p"),
    ("regions[0].rho=inf", "regions[0].rho"),
    ("regions[0].velocity=[inf, 0.0]", "regions[0].velocity[0]"),
    ("regions[0].velocity=[nan, 0.0]", "regions[0].velocity[0]"),
    ("regions[0].velocity={ radial = nan, center = [0.0, 0.0] }", "regions[0].velocity.radial"),
    ("materials.gas.gamma=inf", "materials.gas.gamma"),
    ("materials.gas.gamma=nan", "materials.gas.gamma"),
    ("materials.gas.spall=inf", "materials.gas.spall"),
    ("numerics.viscosity=inf", "numerics.viscosity"),
    ("run.t_end=inf", "run.t_end"),
    ("run.progress_every=inf", "run.progress_every"),
    ("grid.hi=[inf, 0.05]", "grid.hi[0]"),
    ("grid.lo=[-inf, 0.0]", "grid.lo[0]"),
    ("reference.x0=inf", "reference.x0"),
])
def test_non_finite_values_are_refused(override, key):
    with pytest.raises(DeckError) as err:
        load_deck("sod", [override])
    assert err.value.key == key
    assert "finite" in str(err.value)


def test_finite_but_huge_geometry_is_refused_without_overflow(tmp_path):
    """|coordinates| and lengths stay below 1e100 (squared distances stay finite); cells at most 2e9."""
    with pytest.raises(DeckError) as err:
        load_deck("sod", ["grid.lo=[-1e308, 0.0]"])
    assert err.value.key == "grid.lo[0]" and "greater than or equal to -1e+100" in str(err.value)
    with pytest.raises(DeckError) as err:
        load_deck("sod", ["grid.hi=[1e100, 0.02]"])
    assert str(err.value).startswith("--set grid.hi=[1e100, 0.02]: the z extent 1e+100 over h = 0.0025 "
                                     "is 4e+102 cells; allowed: at most 2000000000 cells")
    with pytest.raises(DeckError, match="is inf cells"):
        load_deck("sod", ["grid.hi=[1e100, 0.02]", "grid.lo=[-1e100, 0.0]", "grid.h=1e-300"])
    big = 'shape = "disc"\ncenter = [0.5, 0.25]\nradius = 1e200'
    with pytest.raises(DeckError) as err:
        load_deck(_deck(tmp_path, [big]))
    assert err.value.key == "regions[1].radius"
    s = load_deck(_deck(tmp_path, [big.replace("1e200", "1e100")]), ["regions[0].optional=true"])
    assert list(s.region_cells) == [0, 50]


@pytest.mark.parametrize("override, key, words", [
    ("numerics.cfl=50", "numerics.cfl", "less than or equal to 1"),
    ("numerics.cfl=1.01", "numerics.cfl", "less than or equal to 1"),
    ("reference.gamma=1.0", "reference.gamma", "greater than 1"),
    ("reference.left=[0.0, 0.0, 1.0]", "reference.left", "rho > 0"),
])
def test_ranges(override, key, words):
    with pytest.raises(DeckError) as err:
        load_deck("sod", [override])
    assert err.value.key == key and words in str(err.value)
    assert load_deck("sod", ["numerics.cfl=1"]).deck.numerics.cfl == 1.0


def _deck(tmp_path, regions=None, title="t", extra="", name="d.toml", material="gas"):
    """A small planar deck of ideal gas on [0, 1] x [0, 0.5], h = 0.1, one box filling it, then `regions`."""
    text = (f'title = "{title}"\n[run]\nt_end = 0.1\n[grid]\nlo = [0.0, 0.0]\nhi = [1.0, 0.5]\nh = 0.1\n{extra}\n'
            f'[materials."{material}"]\neos = "ideal_gas"\ngamma = 1.4\n'
            f'[[regions]]\nmaterial = "{material}"\nshape = "box"\nlo = [0.0, 0.0]\nhi = [1.0, 0.5]\nrho = 1.0\np = 1.0\n')
    for r in regions or []:
        text += f'[[regions]]\nmaterial = "{material}"\nrho = 2.0\np = 2.0\n{r}\n'
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("title, material", [("a\\u0000b", "gas"), ("line\\nbreak", "gas"), ("tab\\there", "gas"),
                                             ("ok", "g\\u0000as"), ("ok", "")])
def test_control_characters_and_empty_names_are_refused(tmp_path, title, material):
    with pytest.raises(DeckError) as err:
        load_deck(_deck(tmp_path, title=title, material=material))
    msg = str(err.value)
    assert err.value.key in ("title", 'materials."g\\u0000as"', 'materials.""')
    assert "\x00" not in msg and "\n" not in msg and "\t" not in msg
    assert "control character" in msg or "is empty" in msg


def test_control_characters_in_output_and_out_are_refused():
    with pytest.raises(DeckError) as err:
        load_deck("sod", ['run.output="a\\u0000.h5"'])
    assert err.value.key == "run.output" and "U+0000" in str(err.value)
    with pytest.raises(DeckError) as err:
        load_deck("sod", [], output="x\x01.h5")
    assert str(err.value).startswith("--out: 'x\\x01.h5' contains the control character U+0001")


@pytest.mark.parametrize("override, key, shown", [
    ("grid.h=-0.1", "grid.h", ""),                               # the schema's verdict
    ("grid.h=0.0033", "grid.h", ""),                             # resolve's
    ("grid.hi=[inf, 0.02]", "grid.hi[0]", "grid.hi[0]: "),       # a key inside the one set
    ("regions[1].lo=[5.0, 5.0]", "regions[1]", ""),              # the table of the key set
    ("materials.gas.gamma=0.5", "materials.gas.gamma", ""),
])
def test_set_errors_name_the_set_not_the_deck(override, key, shown):
    with pytest.raises(DeckError) as err:
        load_deck("sod", ["run.snapshots=2", override, "numerics.cfl=0.4"])
    assert err.value.key == key
    assert str(err.value).startswith(f"--set {override}: {shown}")
    assert str(err.value).count(key) == 1 and "sod.toml" not in str(err.value)


def test_deck_errors_stay_the_decks_and_list_the_sets(tmp_path):
    bad = _deck(tmp_path, ['shape = "box"\nlo = [0.0, 0.0]\nhi = [0.5, 0.5]\ncfl = 1'])
    with pytest.raises(DeckError) as err:
        load_deck(bad, ["grid.h=0.05"])
    assert str(err.value).startswith(f"{bad} (with --set grid.h=0.05): regions[1].cfl: unknown key")
    with pytest.raises(DeckError) as err:
        load_deck("sod", ["regions[5].rho=1"])
    assert str(err.value) == ("--set regions[5].rho=1: index 5 is out of range "
                              "(the list has 2 entries: indices 0 to 1)")


def test_a_region_that_paints_no_particle_is_an_error_unless_optional(tmp_path):
    between = 'shape = "disc"\ncenter = [0.5, 0.25]\nradius = 0.04'       # between the cell centres
    with pytest.raises(DeckError) as err:
        load_deck(_deck(tmp_path, [between]))
    msg = str(err.value)
    assert err.value.key == "regions[1]"
    assert "disc center = [0.5, 0.25], radius = 0.04 paints no particle: no cell centre lies inside it" in msg
    assert "grid [0, 1] x [0, 0.5], h = 0.1" in msg and "optional = true" in msg
    s = load_deck(_deck(tmp_path, [between + "\noptional = true"]))
    assert list(s.region_cells) == [50, 0]
    # painted over by a later region
    with pytest.raises(DeckError) as err:
        load_deck(_deck(tmp_path, ['shape = "box"\nlo = [0.0, 0.0]\nhi = [1.0, 0.5]']))
    assert err.value.key == "regions[0]" and "later regions paint over all 50 cell centres" in str(err.value)
    # outside the grid: an error, or nothing when optional
    outside = 'shape = "box"\nlo = [2.0, 0.0]\nhi = [3.0, 0.5]'
    with pytest.raises(DeckError, match="outside the grid"):
        load_deck(_deck(tmp_path, [outside]))
    assert list(load_deck(_deck(tmp_path, [outside + "\noptional = true"])).region_cells) == [50, 0]


def test_a_self_intersecting_polygon_is_refused(tmp_path):
    bowtie = 'shape = "polygon"\npoints = [[0.2, 0.1], [0.8, 0.4], [0.8, 0.1], [0.2, 0.4]]'
    with pytest.raises(DeckError) as err:
        load_deck(_deck(tmp_path, [bowtie]))
    assert err.value.key == "regions[1].points" and "crosses itself" in str(err.value)
    square = 'shape = "polygon"\npoints = [[0.2, 0.1], [0.8, 0.1], [0.8, 0.4], [0.2, 0.4]]'
    assert list(load_deck(_deck(tmp_path, [square])).region_cells) == [32, 18]


@pytest.mark.parametrize("points, words", [
    ([[0, 0], [1, 1], [1, 0], [0, 1]], "crosses itself"),                  # a bow tie
    ([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]], "crosses itself"),          # a vertex on an edge
    ([[0, 0], [2, 0], [2, 1], [0, 1], [0, 0.5], [3, 0.5]], "crosses itself"),
    ([[0, 0], [1, 0], [1, 0], [0, 1]], "the same point"),
    ([[0, 0], [2, 0], [1, 0], [1, 1]], "fold back"),
    ([[0, 0], [1, 1], [2, 2]], "fold back"),
])
def test_polygon_faults(points, words):
    assert words in polygon_fault(points)


@pytest.mark.parametrize("points", [
    [[0, 0], [1, 0], [0, 1]],
    [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]],                             # closed by repeating the first point
    [[0, 0], [4, 0], [4, 4], [3, 4], [3, 1], [1, 1], [1, 4], [0, 4]],     # concave
])
def test_simple_polygons_pass(points):
    assert polygon_fault(points) is None


def test_bad_decks_exit_2_with_one_line_through_the_cli(tmp_path):
    """The console script, as a user runs it: exit 2, one line on standard error, no traceback, no file."""
    cases = [["sod", "--set", "numerics.cfl=50"],
             ["sod", "--set", "regions[0].velocity=[nan, 0.0]"],
             ["sod", "--set", "grid.hi=[inf, 0.05]"],
             [_deck(tmp_path, title="a\\u0000b", name="nul.toml"), "--out", tmp_path / "nul.h5"],
             [_deck(tmp_path, ['shape = "disc"\ncenter = [0.5, 0.25]\nradius = 0.04'], name="r.toml")],
             [_deck(tmp_path, ['shape = "polygon"\npoints = [[0.2, 0.1], [0.8, 0.4], [0.8, 0.1], [0.2, 0.4]]'],
                    name="p.toml")]]
    env = dict(os.environ, **MPI_ENV)
    procs = [subprocess.Popen(command(c + ([] if "--out" in c else ["--check"])), env=env, cwd=tmp_path,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for c in cases]
    for c, proc in zip(cases, procs):
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 2, (c, err)
        assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err, (c, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nul.toml", "p.toml", "r.toml"]   # no output begun
