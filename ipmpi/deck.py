"""TOML deck -> validated, resolved set-up.

One schema of defaults (the pydantic models below) is the only place where a
deck key, its type, its allowed values and its default are written down.
Every problem is reported as one :class:`DeckError` naming the file, the key
(``regions[1].rho``), what was wrong and what is allowed; the command line
turns it into exit status 2.  Validation is deterministic, so under MPI every
rank reaches the same verdict without talking to the others.
"""
from __future__ import annotations

import difflib
import json
import re
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal, Optional, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .materials import eos as eos_mod
from .materials import library

SCENE_DIR = Path(__file__).parent / "scenes"


class DeckError(Exception):
    """A bad deck or bad usage: one message, exit status 2."""

    def __init__(self, source, key, what):
        self.source, self.key, self.what = str(source), key, what
        where = f"{self.source}: " + (f"{key}: " if key else "")
        super().__init__(where + what)

    @classmethod
    def plain(cls, text):
        """A DeckError whose message is `text` as composed elsewhere (on another rank)."""
        exc = cls.__new__(cls)
        Exception.__init__(exc, text)
        exc.source, exc.key, exc.what = "", None, text
        return exc


# ---------------------------------------------------------------- schema
class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


Pair = Annotated[list[float], Field(min_length=2, max_length=2)]
Triple = Annotated[list[float], Field(min_length=3, max_length=3)]
IntPair = Annotated[list[Annotated[int, Field(ge=1)]], Field(min_length=2, max_length=2)]
PosFloat = Annotated[float, Field(gt=0)]
NonNeg = Annotated[float, Field(ge=0)]


class Run(_Table):
    t_end: PosFloat                           # end time
    output: Optional[str] = None              # HDF5 file; default <deck name>.h5
    snapshots: Annotated[int, Field(ge=0, le=100000)] = 4  # evenly spaced after t = 0
    max_steps: Annotated[int, Field(gt=0)] = 1_000_000_000
    progress_every: NonNeg = 2.0              # seconds between progress lines (0: every step)
    checkpoint_every: NonNeg = 0.0            # simulated time between checkpoints (0: none)
    checkpoint_every_steps: Annotated[int, Field(ge=0)] = 0   # steps between checkpoints (0: none)
    keep_checkpoints: Annotated[int, Field(ge=1)] = 2          # the newest this many are kept


class Grid(_Table):
    geometry: Literal["planar", "axisymmetric"] = "planar"
    lo: Pair
    hi: Pair
    h: PosFloat
    decomposition: Union[Literal["auto", "slab", "block"],
                         IntPair] = "auto"
    balance_factor: Annotated[float, Field(ge=1)] = 1.2   # move the cuts when max/mean particles per rank exceeds this
    balance_every: Annotated[int, Field(ge=0)] = 20       # steps between load checks (0: static decomposition)


Side = Optional[Literal["wall", "outflow", "axis"]]


class Boundary(_Table):
    z_lo: Side = None   # default "wall"
    z_hi: Side = None
    r_lo: Side = None   # default "axis" in axisymmetric geometry when lo[1] = 0, else "wall"
    r_hi: Side = None


class Numerics(_Table):
    cfl: Annotated[float, Field(gt=0, le=100)] = 0.5
    viscosity: NonNeg = 0.5                   # B of the linear viscosity, seed (3.5)
    viscosity2: NonNeg = 1.0                  # B2 of the quadratic term (METHOD 10)
    smooth_every: Annotated[int, Field(ge=0)] = 5   # 0: never smooth
    divv_limit: Annotated[float, Field(gt=0, le=1)] = 0.5   # |divV| dt stays below this
    force: Literal["seed", "compatible"] = "seed"   # node force: seed (3.1)-(3.2), or the pdV-compatible one
    theta: Annotated[float, Field(ge=0.5, le=1)] = 1.0   # compatible force: divV of U + theta dt a
    split_area: NonNeg = 0.0                  # split a particle grown past this many cells (0: never)
    split_generations: Annotated[int, Field(ge=0, le=15)] = 4   # at most this many splits of one particle
    normals: bool = False                     # normals at free nodes in a one-material deck too (step/normals.py)


class Radial(_Table):
    radial: float                             # speed along the unit vector from center
    center: Pair


class _Region(_Table):
    material: str
    rho: PosFloat
    p: Optional[NonNeg] = None
    e: Optional[NonNeg] = None
    energy: Optional[NonNeg] = None           # total internal energy of the region (per radian if axisymmetric)
    velocity: Union[Pair, Radial] = [0.0, 0.0]
    ppc: Annotated[list[Annotated[int, Field(ge=1, le=16)]], Field(min_length=2, max_length=2)] = [1, 1]


class Box(_Region):
    shape: Literal["box"]
    lo: Pair
    hi: Pair


class Disc(_Region):
    shape: Literal["disc"]
    center: Pair
    radius: PosFloat


class Polygon(_Region):
    shape: Literal["polygon"]
    points: Annotated[list[Pair], Field(min_length=3)]


Region = Annotated[Union[Box, Disc, Polygon], Field(discriminator="shape")]


class RefRiemann(_Table):
    kind: Literal["riemann"]
    x0: float
    left: Triple
    right: Triple
    gamma: Annotated[float, Field(gt=1)]


class RefTwoMaterialRiemann(_Table):
    kind: Literal["two_material_riemann"]    # two stiffened gases (exact/stiffened.py)
    x0: float
    left: Triple                               # rho, u, p
    right: Triple
    gamma: Pair                                # left, right
    p_inf: Pair = [0.0, 0.0]


class RefVacuum(_Table):
    kind: Literal["vacuum"]
    x0: float
    rho: PosFloat
    p: PosFloat
    u: float = 0.0
    gamma: Annotated[float, Field(gt=1)]
    side: Literal["left", "right"] = "left"


class RefSedov(_Table):
    kind: Literal["sedov"]
    j: Literal[1, 2, 3]
    E: PosFloat                                # energy of the full symmetric blast
    rho0: PosFloat
    gamma: Annotated[float, Field(gt=1)]
    center: Pair = [0.0, 0.0]


class RefNoh(_Table):
    kind: Literal["noh"]
    j: Literal[1, 2, 3]
    gamma: Annotated[float, Field(gt=1)]
    rho0: PosFloat = 1.0
    u0: PosFloat = 1.0
    center: Pair = [0.0, 0.0]


class RefPlateImpact(_Table):
    kind: Literal["plate_impact"]              # a flyer on a target of the same Mie-Gruneisen material (Hugoniot)
    x0: float                                  # the impact plane at t = 0
    velocity: PosFloat                         # the flyer's speed
    rho0: PosFloat
    c0: PosFloat
    s: NonNeg


Reference = Annotated[Union[RefRiemann, RefTwoMaterialRiemann, RefVacuum, RefSedov, RefNoh, RefPlateImpact],
                      Field(discriminator="kind")]


class Deck(_Table):
    title: str = ""
    run: Run
    grid: Grid
    boundary: Boundary = Boundary()
    numerics: Numerics = Numerics()
    materials: Annotated[dict[str, dict[str, Any]], Field(min_length=1)]   # materials/library.py checks each
    regions: Annotated[list[Region], Field(min_length=1)]
    reference: Optional[Reference] = None     # exact solution, for plots and tests




def _key(loc):
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _TAG_MODELS or "[" in str(part) or str(part).startswith(("list", "literal", "Radial", "function")):
            continue  # pydantic's union-member labels are not deck keys
        else:
            out += ("." if out else "") + str(part)
    return out


_TAG_MODELS = {"box": Box, "disc": Disc, "polygon": Polygon, "riemann": RefRiemann, "two_material_riemann": RefTwoMaterialRiemann,
               "plate_impact": RefPlateImpact, "vacuum": RefVacuum,
               "sedov": RefSedov, "noh": RefNoh}
_SECTIONS = {"run": Run, "grid": Grid, "boundary": Boundary, "numerics": Numerics}


def _model_at(loc):
    """The schema table that a location points into (for 'did you mean')."""
    model = Deck
    for part in loc[:-1]:
        if part in _TAG_MODELS:
            model = _TAG_MODELS[part]
        elif model is Deck and part in _SECTIONS:
            model = _SECTIONS[part]
        elif part == "velocity":
            model = Radial
    return model


def _explain(err):
    loc, typ, msg = err["loc"], err["type"], err["msg"]
    key = _key(loc)
    if typ == "extra_forbidden":
        model = _model_at(loc)
        allowed = list(model.model_fields)
        near = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        hint = f"; did you mean '{near[0]}'?" if near else ""
        return key, f"unknown key{hint} (allowed here: {', '.join(allowed)})"
    if typ == "missing":
        return key, "required key is missing"
    got = err.get("input")
    shown = "" if isinstance(got, dict) else f" (got {got!r})"
    return key, f"{msg[0].lower() + msg[1:]}{shown}"


# ---------------------------------------------------------------- loading
def scene_names():
    return sorted(p.stem for p in SCENE_DIR.glob("*.toml"))


def scene_description(name):
    """First comment line of an embedded scene."""
    for line in (SCENE_DIR / f"{name}.toml").read_text().splitlines():
        if line.startswith("#"):
            return line.lstrip("# ").strip()
    return ""


def locate(deck_or_scene):
    """Path of a deck file or an embedded scene name."""
    p = Path(deck_or_scene)
    if p.is_file():
        return p
    if p.suffix == "" and (SCENE_DIR / f"{deck_or_scene}.toml").is_file():
        return SCENE_DIR / f"{deck_or_scene}.toml"
    if p.exists():
        raise DeckError(p, None, "is not a file")
    raise DeckError(p, None, "no such deck file or embedded scene (scenes: " + ", ".join(scene_names()) + ")")


_PATH_TOKEN = re.compile(r"([A-Za-z_][\w-]*)|\[(\d+)\]|(\.)")


def apply_set(raw, assignment, source="--set"):
    """Apply one ``SECTION.KEY=VALUE`` override to the raw deck dict (CONTRACT.md)."""
    if "=" not in assignment:
        raise DeckError(source, assignment, "expected SECTION.KEY=VALUE, e.g. grid.h=0.001")
    path, value = assignment.split("=", 1)
    path = path.strip()
    tokens, pos = [], 0
    for m in _PATH_TOKEN.finditer(path):
        if m.start() != pos:
            break
        pos = m.end()
        if m.group(1):
            tokens.append(m.group(1))
        elif m.group(2):
            tokens.append(int(m.group(2)))
    if pos != len(path) or not tokens or isinstance(tokens[0], int):
        raise DeckError(source, path, "cannot read this key path (use e.g. grid.h or regions[1].rho)")
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    node = raw
    for here, nxt in zip(tokens[:-1], tokens[1:]):
        if isinstance(here, int):
            if not isinstance(node, list) or here >= len(node):
                raise DeckError(source, path, f"index {here} is out of range")
            node = node[here]
        else:
            if not isinstance(node, dict):
                raise DeckError(source, path, f"'{here}' is not a table")
            node = node.setdefault(here, [] if isinstance(nxt, int) else {})
    last = tokens[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise DeckError(source, path, f"index {last} is out of range")
    elif not isinstance(node, dict):
        raise DeckError(source, path, "does not name a key in a table")
    node[last] = parsed


def load_deck(deck_or_scene, overrides=(), output=None):
    """Read, override, validate and resolve a deck: returns a :class:`Setup`."""
    path = locate(deck_or_scene)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise DeckError(path, None, f"cannot read the file ({exc.__class__.__name__}: {exc})")
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DeckError(path, None, f"is not valid TOML: {exc}")
    for a in overrides:
        apply_set(raw, a, source=f"{path} (--set {a})")
    try:
        deck = Deck.model_validate(raw)
    except ValidationError as exc:
        errs = exc.errors()
        # a dict given where a union also allows a list: the dict member's complaint is the useful one
        best = next((e for e in errs if e["type"] not in ("list_type", "tuple_type")), errs[0])
        key, what = _explain(best)
        raise DeckError(path, key, what) from None
    return resolve(deck, path, output)


# ---------------------------------------------------------------- resolving
BC_WALL, BC_OUTFLOW, BC_AXIS = 0, 1, 2
BC_CODES = {"wall": BC_WALL, "outflow": BC_OUTFLOW, "axis": BC_AXIS}


class Setup:
    """The resolved set-up: plain numbers and arrays the simulation uses."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    def to_toml(self):
        import tomli_w
        return tomli_w.dumps(_drop_none(self.deck.model_dump(mode="python")))

    def physics_hash(self):
        """A hash of what a restart must keep (CONTRACT.md --restart): the grid, the boundaries and the
        materials of the deck.  The run section, numerics and regions may change between the parts."""
        import hashlib
        import json
        d = self.deck.model_dump(mode="json")
        keep = {"grid": {k: d["grid"][k] for k in ("geometry", "lo", "hi", "h")},
                "boundary": d.get("boundary"), "materials": d.get("materials")}
        return hashlib.sha1(json.dumps(keep, sort_keys=True).encode()).hexdigest()


def _drop_none(obj):
    if isinstance(obj, dict):
        return {k: _drop_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [_drop_none(v) for v in obj]
    return obj


def cell_regions(deck, nz, nr, lo, h):
    """Index of the region painting each cell (last one wins; -1 = vacuum), by cell centre."""
    zc = lo[0] + (np.arange(nz) + 0.5) * h
    rc = lo[1] + (np.arange(nr) + 0.5) * h
    Z, R = np.meshgrid(zc, rc, indexing="ij")
    owner = np.full((nz, nr), -1, dtype=np.int32)
    for k, reg in enumerate(deck.regions):
        owner[region_contains(reg, Z, R)] = k
    return owner


def region_contains(reg, Z, R):
    if reg.shape == "box":
        return (Z >= reg.lo[0]) & (Z < reg.hi[0]) & (R >= reg.lo[1]) & (R < reg.hi[1])
    if reg.shape == "disc":
        return (Z - reg.center[0]) ** 2 + (R - reg.center[1]) ** 2 <= reg.radius ** 2
    from matplotlib.path import Path as MplPath
    pts = np.column_stack([Z.ravel(), R.ravel()])
    return MplPath(np.asarray(reg.points)).contains_points(pts).reshape(Z.shape)


def region_bbox(reg):
    if reg.shape == "box":
        return reg.lo, reg.hi
    if reg.shape == "disc":
        c, a = reg.center, reg.radius
        return (c[0] - a, c[1] - a), (c[0] + a, c[1] + a)
    pts = np.asarray(reg.points)
    return tuple(pts.min(axis=0)), tuple(pts.max(axis=0))


def resolve(deck, path, output=None):
    g = deck.grid
    src = path
    axi = g.geometry == "axisymmetric"
    for a in (0, 1):
        if not g.hi[a] > g.lo[a]:
            raise DeckError(src, f"grid.hi[{a}]", f"must be greater than grid.lo[{a}] (lo = {g.lo[a]}, hi = {g.hi[a]})")
    if axi and g.lo[1] < 0:
        raise DeckError(src, "grid.lo[1]", f"r_lo = {g.lo[1]} < 0: in axisymmetric geometry r >= 0")
    n = []
    for a, name in ((0, "z"), (1, "r")):
        cells = (g.hi[a] - g.lo[a]) / g.h
        if abs(cells - round(cells)) > 1e-6 * max(1.0, cells) or round(cells) < 1:
            raise DeckError(src, "grid.h", f"the {name} extent {g.hi[a] - g.lo[a]} is not a whole number of cells "
                            f"of size {g.h} ({cells:.4f}); allowed: h that divides both extents")
        n.append(int(round(cells)))
    nz, nr = n
    if nz * nr > 2_000_000_000:
        raise DeckError(src, "grid.h", f"{nz} x {nr} cells is more than this code handles")

    bnd = {}
    for side in ("z_lo", "z_hi", "r_lo", "r_hi"):
        kind = getattr(deck.boundary, side)
        if kind is None:
            kind = "axis" if (side == "r_lo" and axi and g.lo[1] == 0.0) else "wall"
        if kind == "axis":
            if not axi:
                raise DeckError(src, f"boundary.{side}", "'axis' needs grid.geometry = \"axisymmetric\" (allowed: wall, outflow)")
            if side != "r_lo":
                raise DeckError(src, f"boundary.{side}", "only r_lo can be the axis (allowed here: wall, outflow)")
            if g.lo[1] != 0.0:
                raise DeckError(src, "boundary.r_lo", f"the axis is at r = 0 but grid.lo[1] = {g.lo[1]}")
        elif axi and side == "r_lo" and g.lo[1] == 0.0:
            raise DeckError(src, "boundary.r_lo", f"'{kind}' at r = 0 in axisymmetric geometry: the boundary at r = 0 is the axis (allowed: axis)")
        bnd[side] = BC_CODES[kind]

    names = list(deck.materials)
    if len(names) > 30:
        raise DeckError(src, "materials", f"{len(names)} materials; at most 30 are allowed")

    def material_error(key, what):
        raise DeckError(src, key, what)
    materials = [library.parse_material(name, deck.materials[name], material_error) for name in names]
    for k, reg in enumerate(deck.regions):
        if reg.material not in deck.materials:
            raise DeckError(src, f"regions[{k}].material", f"unknown material '{reg.material}' (defined: {', '.join(names)})")
        given = [x for x in ("p", "e", "energy") if getattr(reg, x) is not None]
        if len(given) != 1:
            raise DeckError(src, f"regions[{k}]", "give exactly one of p, e or energy" + (f" (got {', '.join(given)})" if given else ""))
        blo, bhi = region_bbox(reg)
        if blo[0] >= g.hi[0] or bhi[0] <= g.lo[0] or blo[1] >= g.hi[1] or bhi[1] <= g.lo[1]:
            raise DeckError(src, f"regions[{k}]", f"lies outside the grid [{g.lo[0]}, {g.hi[0]}] x [{g.lo[1]}, {g.hi[1]}]")
        if reg.shape == "box":
            for a in (0, 1):
                if not reg.hi[a] > reg.lo[a]:
                    raise DeckError(src, f"regions[{k}].hi[{a}]", f"must be greater than lo[{a}]")
        if isinstance(reg.velocity, Radial) and axi and reg.velocity.center[1] != 0.0:
            raise DeckError(src, f"regions[{k}].velocity.center", "a spherical velocity field in axisymmetric geometry is centred on the axis (r = 0)")

    owner = cell_regions(deck, nz, nr, g.lo, g.h)
    if not (owner >= 0).any():
        raise DeckError(src, "regions", "no region covers the centre of any cell: the deck has no particles at all")
    rc = g.lo[1] + (np.arange(nr) + 0.5) * g.h
    d = rc if axi else np.ones(nr)
    kinds, pars, e_min = library.material_tables(materials)
    region_e = np.zeros(len(deck.regions))
    region_cells = np.zeros(len(deck.regions), dtype=np.int64)
    region_mass = np.zeros(len(deck.regions))
    for k, reg in enumerate(deck.regions):
        cells = owner == k
        region_cells[k] = cells.sum()
        region_mass[k] = reg.rho * g.h * g.h * (cells * d[None, :]).sum()
        m = names.index(reg.material)
        if reg.e is not None:
            region_e[k] = reg.e
        elif reg.p is not None:
            region_e[k] = eos_mod.internal_energy(kinds[m], pars[m], reg.rho, reg.p)
        else:
            if region_cells[k] == 0:
                raise DeckError(src, f"regions[{k}].energy", "the region covers no cell centre, so its energy has nowhere to go; make it larger than h")
            region_e[k] = reg.energy / region_mass[k]
        if not np.isfinite(region_e[k]):
            raise DeckError(src, f"regions[{k}].p", f"material '{reg.material}' ({materials[m].eos_kind}) has no "
                            f"state of pressure {reg.p} at density {reg.rho}; give e instead")
        if region_e[k] < e_min[m]:
            raise DeckError(src, f"regions[{k}]", f"gives negative specific internal energy {region_e[k]}")

    out = output or deck.run.output or (Path(path).stem + ".h5")
    if not str(out).endswith(".h5"):
        raise DeckError(src, "run.output", f"'{out}' should end in .h5")
    ref = json.dumps(deck.reference.model_dump(mode="json")) if deck.reference else ""
    setup = Setup(deck=deck, source=str(path), title=deck.title, axi=axi, alpha=1.0 if axi else 0.0,
                 lo=tuple(g.lo), hi=tuple(g.hi), h=g.h, nz=nz, nr=nr, bc=bnd,
                 material_names=names, materials=materials, eos_kind=kinds, eos_par=pars, e_min=e_min,
                 cell_owner=owner, region_e=region_e, region_cells=region_cells, region_mass=region_mass,
                 output=str(out), reference=ref, t_end=deck.run.t_end)
    from .fields import Layout
    setup.layout = Layout(setup)
    return setup
