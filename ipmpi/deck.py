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
import unicodedata
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated, Any, Literal, Optional, Union

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError

from .materials import eos as eos_mod
from .materials import library

SCENE_DIR = Path(__file__).parent / "scenes"


class DeckError(Exception):
    """A bad deck or bad usage: one message, exit status 2."""

    def __init__(self, source, key, what):
        self.source, self.key, self.what = str(source), key, what
        where = f"{self.source}: " + (f"{key}: " if key else "")
        super().__init__(_one_line(where + what))

    @classmethod
    def plain(cls, text):
        """A DeckError whose message is `text` as composed elsewhere (on another rank)."""
        exc = cls.__new__(cls)
        Exception.__init__(exc, text)
        exc.source, exc.key, exc.what = "", None, text
        return exc


def _one_line(text):
    """The message with its control characters escaped (a deck's bad title or key may hold a NUL or a newline)."""
    return "".join(c if unicodedata.category(c) not in _UNPRINTABLE else repr(c)[1:-1] for c in text)


_UNPRINTABLE = {"Cc", "Cs", "Zl", "Zp"}   # control characters, lone surrogates (undecodable bytes), line breaks


# ---------------------------------------------------------------- schema
class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


# Every float key is `Finite` (library.py: TOML's inf and nan are refused), with a range on top where one
# is physical; tests/unit/test_deck.py walks the schema to keep it so.
Finite, Gamma = library.Finite, library.Gamma
Pair = Annotated[list[Finite], Field(min_length=2, max_length=2)]
# a coordinate or a length of the geometry: |x| <= 1e100 in any units, so that squared distances stay finite
Coord = Annotated[Finite, Field(ge=-1e100, le=1e100)]
Length = Annotated[Coord, Field(gt=0)]
Point = Annotated[list[Coord], Field(min_length=2, max_length=2)]   # (z, r)
IntPair = Annotated[list[Annotated[int, Field(ge=1)]], Field(min_length=2, max_length=2)]
PosFloat = Annotated[Finite, Field(gt=0)]
NonNeg = Annotated[Finite, Field(ge=0)]
Fraction = Annotated[Finite, Field(gt=0, le=1)]


def _state(v):
    if not (v[0] > 0 and v[2] >= 0):
        raise ValueError("(rho, u, p) needs rho > 0 and p >= 0")
    return v


State = Annotated[list[Finite], Field(min_length=3, max_length=3), AfterValidator(_state)]   # rho, u, p


def _printable(s):
    """Strings of a deck (title, names, output) go into HDF5 attributes, file names and messages: one line."""
    bad = next((c for c in s if unicodedata.category(c) in _UNPRINTABLE), None)
    if bad is not None:
        raise ValueError(f"contains the control character U+{ord(bad):04X} at position {s.index(bad)}; "
                         "allowed: printable characters only (no NUL, tab or newline)")
    return s


def _name(s):
    if not s:
        raise ValueError("is empty; allowed: a name of one or more printable characters")
    return _printable(s)


Text = Annotated[str, AfterValidator(_printable)]
Name = Annotated[str, AfterValidator(_name)]


class Run(_Table):
    t_end: PosFloat                           # end time
    output: Optional[Text] = None             # HDF5 file; default <deck name>.h5
    snapshots: Annotated[int, Field(ge=0, le=100000)] = 4  # evenly spaced after t = 0
    max_steps: Annotated[int, Field(gt=0)] = 1_000_000_000
    progress_every: NonNeg = 2.0              # seconds between progress lines (0: every step)
    checkpoint_every: NonNeg = 0.0            # simulated time between checkpoints (0: none)
    checkpoint_every_steps: Annotated[int, Field(ge=0)] = 0   # steps between checkpoints (0: none)
    keep_checkpoints: Annotated[int, Field(ge=1)] = 2          # the newest this many are kept


class Grid(_Table):
    geometry: Literal["planar", "axisymmetric"] = "planar"
    lo: Point
    hi: Point
    h: Length
    decomposition: Union[Literal["auto", "slab", "block"],
                         IntPair] = "auto"
    balance_factor: Annotated[Finite, Field(ge=1)] = 1.2   # move the cuts when max/mean particles per rank exceeds this
    balance_every: Annotated[int, Field(ge=0)] = 20       # steps between load checks (0: static decomposition)


Side = Optional[Literal["wall", "outflow", "axis"]]


class Boundary(_Table):
    z_lo: Side = None   # default "wall"
    z_hi: Side = None
    r_lo: Side = None   # default "axis" in axisymmetric geometry when lo[1] = 0, else "wall"
    r_hi: Side = None


class Numerics(_Table):
    # dt = cfl h / max(c + |v|) (simulation.py, METHOD.md 3): the explicit step is stable only while no
    # signal (a particle, a sound wave) crosses more than one cell per step, so cfl is at most 1
    cfl: Fraction = 0.5
    viscosity: NonNeg = 0.5                   # B of the linear viscosity, seed (3.5)
    viscosity2: NonNeg = 1.0                  # B2 of the quadratic term (METHOD 10)
    smooth_every: Annotated[int, Field(ge=0)] = 5   # 0: never smooth
    # the shock sensor (step/sensor.py): the linear viscosity and the smoothing act where the node velocity is
    # shock-like only (false: everywhere, as the seed); "viscosity" or "smoothing": that one only
    sensor: Union[bool, Literal["viscosity", "smoothing"]] = False
    divv_limit: Fraction = 0.5   # |divV| dt stays below this
    force: Literal["seed", "compatible"] = "seed"   # node force: seed (3.1)-(3.2), or the pdV-compatible one
    theta: Annotated[Finite, Field(ge=0.5, le=1)] = 1.0   # compatible force: divV of U + theta dt a
    split_area: NonNeg = 0.0                  # split a particle grown past this many cells (0: never)
    split_generations: Annotated[int, Field(ge=0, le=15)] = 4   # at most this many splits of one particle
    normals: bool = False                     # normals at free nodes in a one-material deck too (step/normals.py)
    contacts: bool = True                     # sliding and separating contacts between materials (step/contacts.py)
    # the particle shape (seed section 4, METHOD.md 7; step/footprint.py, step/split.py): the side vector L of
    # each particle, its virtual particles in the transfer, and its split in two when stretched.  Runs with
    # strength only (L moves with the full velocity gradient, which only the solid step computes); None: on in
    # every run with strength
    shapes: Optional[bool] = None
    eta: Annotated[Finite, Field(gt=1.0)] = 1.2      # virtual particles: two when a/b > eta, four when a/h > eta
    shape_split: Annotated[Finite, Field(ge=0.0)] = 2.0   # split a particle whose larger side is this many times
    #                                                   its painted size (0: never)


class Radial(_Table):
    radial: Finite                            # speed along the unit vector from center
    center: Point


class Angular(_Table):
    angular: Finite                           # rigid rotation rate W: U = -W (r - r_c), V = W (z - z_c)
    center: Point


class _Region(_Table):
    material: Name
    rho: PosFloat
    p: Optional[NonNeg] = None
    e: Optional[NonNeg] = None
    energy: Optional[NonNeg] = None           # total internal energy of the region (per radian if axisymmetric)
    velocity: Union[Pair, Radial, Angular] = [0.0, 0.0]
    stress: Optional[Annotated[list[Finite], Field(min_length=3, max_length=3)]] = None   # [Szz, Srr, Szr]
    ppc: Annotated[list[Annotated[int, Field(ge=1, le=16)]], Field(min_length=2, max_length=2)] = [1, 1]
    optional: bool = False                    # true: the region may paint no particle (else that is an error)


# the geometry keys of a shape, shared by regions and bodies (a shape class comes first among the bases, so
# that a region's keys keep their order: material ... optional, then shape and its geometry)
class _BoxShape(_Table):
    shape: Literal["box"]
    lo: Point
    hi: Point


class _DiscShape(_Table):
    shape: Literal["disc"]
    center: Point
    radius: Length


class _PolygonShape(_Table):
    shape: Literal["polygon"]
    points: Annotated[list[Point], Field(min_length=3)]


class Box(_BoxShape, _Region):
    pass


class Disc(_DiscShape, _Region):
    pass


class Polygon(_PolygonShape, _Region):
    pass


Region = Annotated[Union[Box, Disc, Polygon], Field(discriminator="shape")]


class _Body(_Table):
    velocity: Pair = [0.0, 0.0]               # prescribed (U, V); the body moves rigidly, it never turns


class BodyBox(_BoxShape, _Body):
    pass


class BodyDisc(_DiscShape, _Body):
    pass


class BodyPolygon(_PolygonShape, _Body):
    pass


# a rigid body inside the grid (METHOD.md 6; step/bodies.py): the geometry keys of a region, and a velocity
Body = Annotated[Union[BodyBox, BodyDisc, BodyPolygon], Field(discriminator="shape")]


class Detonator(_Table):
    """A programmed burn's detonator (step/burn.py): a point, or a segment (a line of detonators), lit at `time`."""
    point: Optional[Point] = None
    segment: Optional[Annotated[list[Point], Field(min_length=2, max_length=2)]] = None
    time: Finite = 0.0


class RefRiemann(_Table):
    kind: Literal["riemann"]
    x0: Finite
    left: State
    right: State
    gamma: Gamma


class RefTwoMaterialRiemann(_Table):
    kind: Literal["two_material_riemann"]    # two stiffened gases (exact/stiffened.py)
    x0: Finite
    left: State                                # rho, u, p
    right: State
    gamma: Annotated[list[Gamma], Field(min_length=2, max_length=2)]     # left, right
    p_inf: Annotated[list[NonNeg], Field(min_length=2, max_length=2)] = [0.0, 0.0]


class RefVacuum(_Table):
    kind: Literal["vacuum"]
    x0: Finite
    rho: PosFloat
    p: PosFloat
    u: Finite = 0.0
    gamma: Gamma
    side: Literal["left", "right"] = "left"


class RefSedov(_Table):
    kind: Literal["sedov"]
    j: Literal[1, 2, 3]
    E: PosFloat                                # energy of the full symmetric blast
    rho0: PosFloat
    gamma: Gamma
    center: Point = [0.0, 0.0]


class RefNoh(_Table):
    kind: Literal["noh"]
    j: Literal[1, 2, 3]
    gamma: Gamma
    rho0: PosFloat = 1.0
    u0: PosFloat = 1.0
    center: Point = [0.0, 0.0]


class RefPlateImpact(_Table):
    kind: Literal["plate_impact"]              # a flyer on a target of the same Mie-Gruneisen material (Hugoniot)
    x0: Finite                                 # the impact plane at t = 0
    velocity: PosFloat                         # the flyer's speed
    rho0: PosFloat
    c0: PosFloat
    s: NonNeg


Reference = Annotated[Union[RefRiemann, RefTwoMaterialRiemann, RefVacuum, RefSedov, RefNoh, RefPlateImpact],
                      Field(discriminator="kind")]


class Deck(_Table):
    title: Text = ""
    run: Run
    grid: Grid
    boundary: Boundary = Boundary()
    numerics: Numerics = Numerics()
    materials: Annotated[dict[Name, dict[str, Any]], Field(min_length=1)]   # materials/library.py checks each
    regions: Annotated[list[Region], Field(min_length=1)]
    bodies: list[Body] = []                   # rigid bodies inside the grid (step/bodies.py)
    detonators: list[Detonator] = []          # programmed burn (step/burn.py)
    reference: Optional[Reference] = None     # exact solution, for plots and tests




def _key(loc):
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _TAG_MODELS or "[" in str(part) or str(part).startswith(("list", "literal", "Radial", "Angular", "function")):
            continue  # pydantic's union-member labels are not deck keys
        else:   # a name that is not a bare TOML key is quoted as TOML quotes it: materials."my gas"
            part = str(part) if re.fullmatch(r"[A-Za-z0-9_-]+", str(part)) else json.dumps(str(part))
            out += ("." if out else "") + part
    return out


_TAG_MODELS = {"box": Box, "disc": Disc, "polygon": Polygon, "riemann": RefRiemann, "two_material_riemann": RefTwoMaterialRiemann,
               "plate_impact": RefPlateImpact, "vacuum": RefVacuum,
               "sedov": RefSedov, "noh": RefNoh}
_BODY_MODELS = {"box": BodyBox, "disc": BodyDisc, "polygon": BodyPolygon}
_SECTIONS = {"run": Run, "grid": Grid, "boundary": Boundary, "numerics": Numerics}


def _model_at(loc):
    """The schema table that a location points into (for 'did you mean')."""
    model = Deck
    for part in loc[:-1]:
        if part in _TAG_MODELS:
            model = (_BODY_MODELS if loc[0] == "bodies" else _TAG_MODELS)[part]
        elif model is Deck and part in _SECTIONS:
            model = _SECTIONS[part]
        elif part == "velocity":
            model = Radial
    return model


_BOUNDS = {"greater_than": "greater than", "greater_than_equal": "greater than or equal to",
           "less_than": "less than", "less_than_equal": "less than or equal to"}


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
    if typ == "value_error":                  # a validator of ours: its own words, not "Value error, ..."
        msg = str(err["ctx"]["error"])
    elif typ in _BOUNDS:                      # 1e+100, not pydantic's 1000...0
        bound = next(iter(err["ctx"].values()))
        msg = f"input should be {_BOUNDS[typ]} {bound:g}" if isinstance(bound, float) else msg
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
    """Apply one ``SECTION.KEY=VALUE`` override to the raw deck dict (CONTRACT.md); returns the key it set,
    spelt as error messages spell keys (``regions[1].rho``)."""
    if "=" not in assignment:
        raise _set_error(source, assignment, assignment, "expected SECTION.KEY=VALUE, e.g. grid.h=0.001")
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
        raise _set_error(source, assignment, path, "cannot read this key path (use e.g. grid.h or regions[1].rho)")
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    node = raw
    for here, nxt in zip(tokens[:-1], tokens[1:]):
        if isinstance(here, int):
            if not isinstance(node, list) or here >= len(node):
                raise _set_error(source, assignment, path, f"index {here} is out of range" + _entries(node))
            node = node[here]
        else:
            if not isinstance(node, dict):
                raise _set_error(source, assignment, path, f"'{here}' is not a table")
            node = node.setdefault(here, [] if isinstance(nxt, int) else {})
    last = tokens[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise _set_error(source, assignment, path, f"index {last} is out of range" + _entries(node))
    elif not isinstance(node, dict):
        raise _set_error(source, assignment, path, "does not name a key in a table")
    node[last] = parsed
    return "".join(f"[{t}]" if isinstance(t, int) else ("." if i else "") + t for i, t in enumerate(tokens))


def _set_error(source, assignment, key, what):
    """A DeckError about a --set: the message names the key once (a source "--set KEY=VALUE" names it)."""
    exc = DeckError(source, None if assignment in source else key, what)
    exc.key = key
    return exc


def _entries(node):
    if not isinstance(node, list):
        return " (not a list)"
    return f" (the list has {len(node)} entries" + (f": indices 0 to {len(node) - 1})" if node else ")")


def _blame(exc, path, sets):
    """The error, told against the --set that gave the value at fault (sets: [(key, assignment)], in order):
    the key itself, a key inside it (--set grid.hi=[..] -> grid.hi[0]) or the table it is in (--set
    regions[0].lo=.. -> regions[0]).  An error that no --set explains stays the deck's, saying which were
    applied."""
    if not sets or exc.source != str(path) or not exc.key:
        return exc
    key = exc.key

    def inside(a, b):
        return a == b or a.startswith((b + ".", b + "["))
    for k, a in reversed(sets):
        if inside(key, k) or inside(k, key):   # the --set names the key, unless the key is a part of it
            blamed = DeckError(f"--set {a}", key if key != k and inside(key, k) else None, exc.what)
            blamed.key = key
            return blamed
    return DeckError(f"{path} (with --set {', --set '.join(a for _, a in sets)})", key, exc.what)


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
    sets = [(apply_set(raw, a, source=f"--set {a}"), a) for a in overrides]
    if output is not None:
        try:
            _printable(str(output))
        except ValueError as exc:
            raise DeckError("--out", None, f"{output!r} {exc}") from None
    try:
        try:
            deck = Deck.model_validate(raw)
        except ValidationError as exc:
            errs = exc.errors()
            # a dict given where a union also allows a list: the dict member's complaint is the useful one
            best = next((e for e in errs if e["type"] not in ("list_type", "tuple_type")), errs[0])
            key, what = _explain(best)
            raise DeckError(path, key, what) from None
        check_deck(deck, path)
        return resolve(deck, path, output)
    except DeckError as exc:
        raise _blame(exc, path, sets) from None


# ---------------------------------------------------------------- checks across keys
MAX_CELLS = 2_000_000_000   # resolve's limit on nz nr


def check_deck(deck, src):
    """What the schema's per-key types cannot say: a grid of a finite number of cells, simple polygons."""
    g = deck.grid
    for a, name in ((0, "z"), (1, "r")):
        cells = (g.hi[a] - g.lo[a]) / g.h      # at most 2e100 / h: it may be inf
        if not cells <= MAX_CELLS:
            raise DeckError(src, "grid", f"the {name} extent {g.hi[a] - g.lo[a]:g} over h = {g.h:g} is {cells:.4g} "
                            f"cells; allowed: at most {MAX_CELLS} cells in all")
    shapes = [(f"regions[{k}]", reg) for k, reg in enumerate(deck.regions)]
    for key, reg in shapes + [(f"bodies[{k}]", body) for k, body in enumerate(deck.bodies)]:
        if reg.shape == "polygon":
            what = polygon_fault(reg.points)
            if what:
                raise DeckError(src, f"{key}.points", what + "; allowed: a simple polygon, its points "
                                "in order around its boundary (no edge may cross or touch an edge other than its "
                                "two neighbours)")
        elif reg.shape == "box" and key.startswith("bodies"):    # (a region's: resolve, after its grid check)
            for a in (0, 1):
                if not reg.hi[a] > reg.lo[a]:
                    raise DeckError(src, f"{key}.hi[{a}]", f"must be greater than lo[{a}]")


def polygon_fault(points):
    """Why the closed polygon through `points` is not simple (None if it is): a repeated point, two
    neighbouring edges that fold back onto each other, two non-neighbouring edges that cross or touch,
    or no area.  A last point equal to the first only closes the polygon."""
    P = np.asarray(points, dtype=float)
    if len(P) > 3 and (P[-1] == P[0]).all():
        P = P[:-1]
    n = len(P)
    Q = np.roll(P, -1, axis=0)                  # edge i runs from P[i] to Q[i] = P[i + 1]
    D = Q - P

    def pt(i):
        return f"points[{i % n}] = [{P[i % n][0]:g}, {P[i % n][1]:g}]"
    for i in range(n):
        if (D[i] == 0).all():
            return f"{pt(i)} and points[{(i + 1) % n}] are the same point"
    for i in range(n):                          # neighbours meet at P[i + 1]: they overlap if they fold back
        j = (i + 1) % n
        if D[i][0] * D[j][1] - D[i][1] * D[j][0] == 0 and D[i] @ D[j] < 0:
            return f"the edges on either side of {pt(j)} fold back onto each other"
    lo, hi = np.minimum(P, Q), np.maximum(P, Q)

    def orient(a, b, c):                        # sign of the turn a -> b -> c, per row
        return np.sign((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    # the pairs of edges whose z ranges overlap: edges sorted by their least z, each against those after it
    # that start before it ends; then the r ranges, the neighbours, and the exact test, a chunk at a time
    order = np.argsort(lo[:, 0], kind="stable")
    ends = np.searchsorted(lo[order, 0], hi[order, 0], side="right")
    count = np.maximum(ends - np.arange(n) - 1, 0)
    start = 0
    while start < n:
        stop = start + max(1, int(np.searchsorted(np.cumsum(count[start:]), 1_000_000, side="right")))
        a = np.repeat(np.arange(start, stop), count[start:stop])
        b = a + 1 + np.arange(len(a)) - np.repeat(np.cumsum(count[start:stop]) - count[start:stop], count[start:stop])
        i, j = np.minimum(order[a], order[b]), np.maximum(order[a], order[b])
        keep = ((j - i > 1) & ~((i == 0) & (j == n - 1))          # not neighbours (edge n-1 meets edge 0)
                & (lo[j, 1] <= hi[i, 1]) & (hi[j, 1] >= lo[i, 1]))
        i, j = i[keep], j[keep]
        meet = ((orient(P[j], Q[j], P[i]) * orient(P[j], Q[j], Q[i]) <= 0)
                & (orient(P[i], Q[i], P[j]) * orient(P[i], Q[i], Q[j]) <= 0))
        if meet.any():
            k = np.flatnonzero(meet)
            k = k[np.lexsort((j[k], i[k]))[0]]
            return (f"the polygon crosses itself: the edge from {pt(i[k])} to {pt(i[k] + 1)} meets the edge "
                    f"from {pt(j[k])} to {pt(j[k] + 1)}")
        start = stop
    area = 0.5 * abs(np.sum(P[:, 0] * Q[:, 1] - Q[:, 0] * P[:, 1]))
    if not area > 0:
        return "the polygon has no area (its points lie on one line)"
    return None


def check_bodies(deck, src, bc):
    """A rigid body lies inside the grid from t = 0 to t_end (its bounding box, moved by its velocity), but
    for what lies beyond a wall or the axis (a symmetry line: the grid cuts the body there, e.g. a sphere
    centred on the axis, a disc in a quadrant); in axisymmetric geometry it moves along the axis only (a body
    of revolution that moved radially would be a ring changing its shape)."""
    g = deck.grid
    for k, body in enumerate(deck.bodies):
        (z0, r0), (z1, r1) = region_bbox(body)
        if deck.grid.geometry == "axisymmetric" and body.velocity[1] != 0.0:
            raise DeckError(src, f"bodies[{k}].velocity[1]", f"is {body.velocity[1]:g}: in axisymmetric geometry a "
                            "body (of revolution about the axis) can move along z only; allowed: 0")
        cut = [bc[side] != BC_OUTFLOW for side in ("z_lo", "z_hi", "r_lo", "r_hi")]
        for when, t in (("at t = 0", 0.0), (f"at t_end = {deck.run.t_end:g}", deck.run.t_end)):
            a, b = (z0 + body.velocity[0] * t, r0 + body.velocity[1] * t), (z1 + body.velocity[0] * t, r1 + body.velocity[1] * t)
            inside = all((a[x] >= g.lo[x] or cut[2 * x]) and (b[x] <= g.hi[x] or cut[2 * x + 1]) for x in (0, 1))
            meets = all(a[x] < g.hi[x] and b[x] > g.lo[x] for x in (0, 1))
            if not (inside and meets):
                raise DeckError(src, f"bodies[{k}]", f"the {_shape_text(body)} lies {'partly ' if meets else ''}"
                                f"outside the grid {when} (its extent [{a[0]:g}, {b[0]:g}] x [{a[1]:g}, {b[1]:g}], "
                                f"the grid [{g.lo[0]:g}, {g.hi[0]:g}] x [{g.lo[1]:g}, {g.hi[1]:g}]); allowed: a body "
                                "inside the grid for the whole run, or cut by a wall or the axis")


def check_regions_paint(deck, src, cells_won):
    """Every region paints at least one particle (cells_won[k]: the cells whose centre region k paints,
    after the later regions painted over it), unless it says optional = true."""
    g = deck.grid
    for k, reg in enumerate(deck.regions):
        if cells_won[k] > 0 or reg.optional:
            continue
        covered = _centres_inside(reg, g)
        why = ("no cell centre lies inside it" if covered == 0 else
               f"later regions{' or bodies' if deck.bodies else ''} paint over all {covered} cell centres inside it"
               if covered else "no cell centre that it covers is left to it by the later regions"
               + (" or bodies" if deck.bodies else ""))
        raise DeckError(src, f"regions[{k}]", f"the {_shape_text(reg)} paints no particle: {why} (grid "
                        f"[{g.lo[0]:g}, {g.hi[0]:g}] x [{g.lo[1]:g}, {g.hi[1]:g}], h = {g.h:g}: the cell centres "
                        f"are at lo + (i + 1/2) h); allowed: a region that paints at least one cell, or one that "
                        f"says optional = true")


def _shape_text(reg):
    if reg.shape == "box":
        return f"box lo = {list(reg.lo)}, hi = {list(reg.hi)}"
    if reg.shape == "disc":
        return f"disc center = {list(reg.center)}, radius = {reg.radius:g}"
    (z0, r0), (z1, r1) = region_bbox(reg)
    return f"polygon of {len(reg.points)} points within [{z0:g}, {z1:g}] x [{r0:g}, {r1:g}]"


def _centres_inside(reg, g, most=16_000_000):
    """How many cell centres lie inside the region by its own geometry, a strip at a time (the spans and
    strips of count_cells); None if its bounding box holds more than `most` cells (not worth the time)."""
    n = [int(round((g.hi[a] - g.lo[a]) / g.h)) for a in (0, 1)]
    alone = SimpleNamespace(regions=[reg])       # a deck of this one region
    ((box, (za, zb), (ra, rb)),) = _region_spans(alone, g.lo, g.h, *n)
    size = max(zb - za, 0) * max(rb - ra, 0)
    if box or size > most:
        return size if box else None          # a box's span is its cells exactly
    return sum(int((cell_regions(alone, g.lo, g.h, c) == 0).sum()) for c in strips((za, zb, ra, rb)))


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
        if d.get("bodies"):      # (a deck without bodies keeps the hash it had before bodies existed)
            keep["bodies"] = d["bodies"]
        return hashlib.sha1(json.dumps(keep, sort_keys=True).encode()).hexdigest()

    def regions_of(self, cells):
        """The painting region of each cell of the rectangle ``cells = (cz0, cz1, cr0, cr1)`` (-1 = vacuum)."""
        return cell_regions(self.deck, self.lo, self.h, cells)

    @property
    def cell_owner(self):
        """The painting region of every cell of the whole grid, for tests and small decks: nothing in a run
        builds it (painting, counts and the memory estimate work on rectangles and strips)."""
        if self.nz * self.nr > 4_000_000:
            raise ValueError(f"{self.nz} x {self.nr} cells: use regions_of(cells) on a rectangle")
        return self.regions_of((0, self.nz, 0, self.nr))


def _drop_none(obj):
    if isinstance(obj, dict):
        return {k: _drop_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [_drop_none(v) for v in obj]
    return obj


STRIP_CELLS = 1 << 16   # cells looked at in one go: painting and counting hold O(this), never O(grid)


def cell_regions(deck, lo, h, cells):
    """Index of the region painting each cell of the rectangle ``cells = (cz0, cz1, cr0, cr1)`` of global
    cell indices (last one wins; -1 = vacuum), by cell centre ``lo + (i + 1/2) h``: a (cz1 - cz0, cr1 - cr0)
    int32 array.  The centres of a rectangle are the same numbers as those of the whole grid, so a cell
    gets the same region whatever rectangle it is painted in."""
    cz0, cz1, cr0, cr1 = (int(c) for c in cells)
    zc = lo[0] + (np.arange(cz0, cz1) + 0.5) * h
    rc = lo[1] + (np.arange(cr0, cr1) + 0.5) * h
    Z, R = np.meshgrid(zc, rc, indexing="ij")
    owner = np.full(Z.shape, -1, dtype=np.int32)
    for k, reg in enumerate(deck.regions):
        owner[region_contains(reg, Z, R)] = k
    for body in getattr(deck, "bodies", None) or ():   # a body is vacuum, over every region (its particles removed)
        owner[region_contains(body, Z, R)] = -1
    return owner


def strips(cells, most=None):
    """The rectangle ``cells`` as rectangles of at most `most` cells (default STRIP_CELLS; one row cut along
    r where a row is longer), in row-major order: the order of the particle ids (particles.paint)."""
    most = STRIP_CELLS if most is None else most
    cz0, cz1, cr0, cr1 = (int(c) for c in cells)
    width = cr1 - cr0
    if width <= 0:
        return
    rows = max(1, most // width)
    for a in range(cz0, cz1, rows):
        b = min(a + rows, cz1)
        if rows > 1 or width <= most:
            yield a, b, cr0, cr1
        else:
            for c in range(cr0, cr1, most):
                yield a, b, c, min(c + most, cr1)


def _first_centre(lo, h, n, x, above=False):
    """The least i in 0 .. n whose cell centre lo + (i + 1/2) h is >= x (> x with above); n if none.
    The same float expression as cell_regions (the centres never decrease with i)."""
    a, b = 0, n
    while a < b:
        m = (a + b) // 2
        c = lo + (m + 0.5) * h
        if c > x or (c == x and not above):
            b = m
        else:
            a = m + 1
    return a


def _region_spans(deck, lo, h, nz, nr, shapes=None):
    """Per region (or per shape of `shapes`, e.g. the bodies): (is a box, [z0, z1), [r0, r1)): the cells of a
    box exactly (its test is a product of a test on z and one on r), for a disc or polygon cells around its
    bounding box, one cell wider each way."""
    out = []
    for reg in (deck.regions if shapes is None else shapes):
        if reg.shape == "box":
            out.append((True, (_first_centre(lo[0], h, nz, reg.lo[0]), _first_centre(lo[0], h, nz, reg.hi[0])),
                        (_first_centre(lo[1], h, nr, reg.lo[1]), _first_centre(lo[1], h, nr, reg.hi[1]))))
        else:
            blo, bhi = region_bbox(reg)
            out.append((False, (max(_first_centre(lo[0], h, nz, blo[0]) - 1, 0),
                                min(_first_centre(lo[0], h, nz, bhi[0], above=True) + 1, nz)),
                        (max(_first_centre(lo[1], h, nr, blo[1]) - 1, 0),
                         min(_first_centre(lo[1], h, nr, bhi[1], above=True) + 1, nr))))
    return out


def count_cells(deck, lo, h, nz, nr, zcuts, rcuts, columns=False):
    """Cells that each region paints (after the later regions painted over it) in each block of the grid cut
    at ``zcuts`` x ``rcuts`` (increasing cell indices; the blocks cover zcuts[0] .. zcuts[-1] along z, the
    same along r): an int64 array [len(zcuts) - 1, len(rcuts) - 1, regions].  With columns, also the cells of
    each region per cell column r (an int64 array [regions, nr]; for the axisymmetric mass).

    By geometry where it can: the edges of the boxes and the bounding boxes of the other shapes cut the grid
    into tiles that one box paints whole or that no region reaches; only tiles that a disc or a polygon may
    reach are looked at cell by cell, STRIP_CELLS at a time.  Memory O(tiles + one strip), not O(nz nr)."""
    K = len(deck.regions)
    zcuts, rcuts = np.asarray(zcuts, dtype=np.int64), np.asarray(rcuts, dtype=np.int64)
    counts = np.zeros((len(zcuts) - 1, len(rcuts) - 1, K), dtype=np.int64)
    cols = np.zeros((K, nr), dtype=np.int64) if columns else None
    spans = _region_spans(deck, lo, h, nz, nr)
    edges = spans + _region_spans(deck, lo, h, nz, nr, getattr(deck, "bodies", None) or [])
    tz = np.unique(np.clip(np.concatenate([zcuts, [x for s in edges for x in s[1]]]), zcuts[0], zcuts[-1]))
    tr = np.unique(np.clip(np.concatenate([rcuts, [x for s in edges for x in s[2]]]), rcuts[0], rcuts[-1]))
    z0, z1, r0, r1 = tz[:-1, None], tz[1:, None], tr[None, :-1], tr[None, 1:]
    LOOK = -2
    tile = np.full((len(tz) - 1, len(tr) - 1), -1, dtype=np.int64)   # the region painting each tile, LOOK: look
    for k, (box, (za, zb), (ra, rb)) in enumerate(spans):
        # a box's edges are tile edges: a box that reaches a tile paints all of it
        reach = (za < z1) & (z0 < zb) & (ra < r1) & (r0 < rb)
        tile[reach] = k if box else LOOK
    bodies = getattr(deck, "bodies", None) or []
    for box, (za, zb), (ra, rb) in _region_spans(deck, lo, h, nz, nr, bodies):
        # a body is vacuum over the regions (cell_regions): a box body empties its tiles, another shape is looked at
        reach = (za < z1) & (z0 < zb) & (ra < r1) & (r0 < rb)
        tile[reach & (tile != -1)] = -1 if box else LOOK
    bz = np.searchsorted(zcuts, tz[:-1], side="right") - 1    # the block of each tile
    br = np.searchsorted(rcuts, tr[:-1], side="right") - 1
    for i, j in zip(*np.nonzero(tile >= 0)):
        k = tile[i, j]
        rows = int(tz[i + 1] - tz[i])
        counts[bz[i], br[j], k] += rows * int(tr[j + 1] - tr[j])
        if columns:
            cols[k, tr[j]:tr[j + 1]] += rows
    for i, j in zip(*np.nonzero(tile == LOOK)):
        for a, b, c, d in strips((tz[i], tz[i + 1], tr[j], tr[j + 1])):
            owner = cell_regions(deck, lo, h, (a, b, c, d))
            counts[bz[i], br[j]] += np.bincount(owner.ravel() + 1, minlength=K + 1)[1:]
            if columns:
                for k in range(K):
                    cols[k, c:d] += (owner == k).sum(axis=0)
    return (counts, cols) if columns else counts


def _sum_of_products(counts, x):
    """sum(counts[j] * x[j]) of integers and floats, exactly, rounded once (so the same for any order)."""
    terms = [(int(c), float(v).as_integer_ratio()) for c, v in zip(counts, x) if c]
    den = max((q for _, (_, q) in terms), default=1)
    return sum(c * p * (den // q) for c, (p, q) in terms) / den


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
        if not reg.optional and (blo[0] >= g.hi[0] or bhi[0] <= g.lo[0] or blo[1] >= g.hi[1] or bhi[1] <= g.lo[1]):
            raise DeckError(src, f"regions[{k}]", f"lies outside the grid [{g.lo[0]}, {g.hi[0]}] x [{g.lo[1]}, {g.hi[1]}]")
        if reg.shape == "box":
            for a in (0, 1):
                if not reg.hi[a] > reg.lo[a]:
                    raise DeckError(src, f"regions[{k}].hi[{a}]", f"must be greater than lo[{a}]")
        if isinstance(reg.velocity, Angular) and axi:
            raise DeckError(src, f"regions[{k}].velocity.angular", "a rigid rotation is planar only (in axisymmetric "
                            "geometry it would turn particles off the axis); use geometry = \"planar\"")
        if reg.stress is not None and materials[names.index(reg.material)].strength_kind == "none":
            raise DeckError(src, f"regions[{k}].stress", f"material '{reg.material}' has no strength, so it carries "
                            "no deviatoric stress; give the material a strength or drop the key")
        if isinstance(reg.velocity, Radial) and axi and reg.velocity.center[1] != 0.0:
            raise DeckError(src, f"regions[{k}].velocity.center", "a spherical velocity field in axisymmetric geometry is centred on the axis (r = 0)")

    check_bodies(deck, src, bnd)

    # the cells of each region over the whole grid, by geometry or strip by strip: no nz x nr array
    counted = count_cells(deck, g.lo, g.h, nz, nr, [0, nz], [0, nr], columns=axi)
    region_cells = (counted[0] if axi else counted)[0, 0]
    if not region_cells.any():
        raise DeckError(src, "regions", "no region covers the centre of any cell: the deck has no particles at all")
    check_regions_paint(deck, src, region_cells)
    rc = g.lo[1] + (np.arange(nr) + 0.5) * g.h
    kinds, pars, e_min = library.material_tables(materials)
    shear, spar = library.strength_tables(materials)
    solid = bool((shear > 0.0).any())
    shapes = solid if deck.numerics.shapes is None else deck.numerics.shapes
    # each material's painted particle size (the larger side, h / ppc): a particle splits at shape_split times it
    shape_size = np.array([min([g.h / min(reg.ppc) for reg in deck.regions if reg.material == nm] or [g.h])
                           for nm in names])
    if shapes and not solid:
        raise DeckError(src, "numerics.shapes", "is true, but no material has strength: particle shapes move with "
                        "the full velocity gradient, which only the solid step computes; give a material a strength "
                        "or drop the key")
    if solid and deck.bodies:
        raise DeckError(src, "bodies", "rigid bodies with materials of strength are not in this version yet (the "
                        "bodies' nodes carry the pressure only, not the deviator); remove the bodies or the strength")
    burn_D, burn_Q, burn_IG = library.burn_tables(materials)
    explosive = bool((burn_D > 0.0).any())
    if explosive and not deck.detonators:
        raise DeckError(src, "detonators", "the deck has an explosive (burn = \"programmed\") but no detonator; add "
                        "[[detonators]] with a point = [z, r] or a segment = [[z, r], [z, r]] and a time")
    if deck.detonators and not explosive:
        raise DeckError(src, "detonators", "the deck has detonators but no explosive; give a material "
                        "burn = \"programmed\" or drop the detonators")
    for k, det in enumerate(deck.detonators):
        if (det.point is None) == (det.segment is None):
            raise DeckError(src, f"detonators[{k}]", "give exactly one of point = [z, r] or segment = [[z, r], [z, r]]")
    region_e = np.zeros(len(deck.regions))
    region_mass = np.zeros(len(deck.regions))
    for k, reg in enumerate(deck.regions):
        # sum over the region's cells of r (axisymmetric; exact, then rounded once) or of 1
        weight = _sum_of_products(counted[1][k], rc) if axi else float(region_cells[k])
        region_mass[k] = reg.rho * g.h * g.h * weight
        m = names.index(reg.material)
        if (burn_D[m] > 0.0 or burn_IG[m, 0] > 0.0) and reg.p is not None:
            raise DeckError(src, f"regions[{k}].p", f"material '{reg.material}' is an explosive: paint it with e (the "
                            "unreacted explosive's energy, 0 at rest) or energy; its pressure is the burn's (step/burn.py)")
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
        region_e[k] += burn_Q[m]      # an explosive's e holds its detonation energy from the start (METHOD.md 12)

    out = output or deck.run.output or (Path(path).stem + ".h5")
    if not str(out).endswith(".h5"):
        raise DeckError(src, "run.output", f"'{out}' should end in .h5")
    ref = json.dumps(deck.reference.model_dump(mode="json")) if deck.reference else ""
    setup = Setup(deck=deck, source=str(path), title=deck.title, axi=axi, alpha=1.0 if axi else 0.0,
                 lo=tuple(g.lo), hi=tuple(g.hi), h=g.h, nz=nz, nr=nr, bc=bnd,
                 material_names=names, materials=materials, eos_kind=kinds, eos_par=pars, e_min=e_min,
                 region_e=region_e, region_cells=region_cells, region_mass=region_mass,
                 output=str(out), reference=ref, t_end=deck.run.t_end, bodies=list(deck.bodies),
                 shear=shear, strength=spar, solid=solid, shapes=shapes,
                 shape_size=shape_size, burn_D=burn_D, burn_Q=burn_Q, burn_IG=burn_IG, explosive=explosive,
                 detonators=list(deck.detonators))
    from .fields import Layout
    setup.layout = Layout(setup)
    return setup
