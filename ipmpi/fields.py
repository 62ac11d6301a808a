"""The particle field registry (METHOD.md section 2): every per-particle field is declared here once.

A :class:`Field` says its name, its kind (float or int), its default, how a
split shares it among the children, its parity under a wall or axis
reflection, whether snapshots carry it, and which runs need it.  A run's
:class:`Layout` picks the fields its deck needs ("a scene models only the
physics it needs") and gives each a row: float fields are rows of the
``(nf, capacity)`` float matrix ``Particles.f``, int fields rows of the
``(ni, capacity)`` int64 matrix ``Particles.iv``.  The particle arrays,
migration, splitting, checkpoints, snapshots, XDMF, the memory estimate and the
rank-comparison tests all derive from the layout; generic kernels loop over
the arrays' own shape and take the per-row rules as arrays.

The core rows (z, r, u, v, rho, e, q, mass; id, material) come first, in this
order, in every layout, so their row numbers below are the same constants in
every run (the gas kernels use them as numba globals; nothing registered later
can move them).  A field added by a model, or by a test through
:func:`register`, goes after them; a row that a scheme's update does not
write is carried into the new state (``Particles.commit``).

Adding a field is one entry in ``REGISTRY`` (or one ``register`` call).
"""
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

# split rules: how a field of a parent goes to each of its children (step/split.py)
COPY = 0        # the parent's value (times the mirror sign, see parity)
SHARE = 1       # the parent's value times the child's share of the mass (extensive: mass)
HALVE = 2       # half the parent's value (times the mirror sign): lengths, when a particle splits across them
POSITION = 3    # set by the splitter (z, r)
NEW_ID = 4      # a new global id (the splitter's rule)

FLOAT, INT = "float", "int"


def always(setup):
    return True


def _strength(setup):
    return any(m.strength_kind != "none" for m in setup.materials)


def _johnson_cook(setup):
    return any(m.strength_kind == "johnson_cook" for m in setup.materials)


def _room_temperature(P, n, setup):
    from .materials.library import room_temperature
    return room_temperature(setup.materials)[P.iv[I_MAT, :n]]


def _shapes(setup):
    return getattr(setup, "shapes", False)


def _spall(setup):
    return any(m.spall is not None for m in setup.materials)


def _burn(setup):
    return any(m.burn_kind != "none" for m in setup.materials)


def _burn_start(P, n, setup):
    """F = 0 in an explosive (programmed or reactive), 1 in every other material (its pressure is all there from
    the start)."""
    m = P.iv[I_MAT, :n]
    return ((setup.burn_D[m] <= 0.0) & (setup.burn_IG[m, 0] <= 0.0)).astype(float)


def _lighting(P, n, setup):
    from .step.burn import setup_lighting_times
    return setup_lighting_times(P.f[F_Z, :n], P.f[F_R, :n], P.iv[I_MAT, :n], setup)


@dataclass(frozen=True)
class Field:
    name: str                       # the name in snapshots and checkpoints (CONTRACT.md)
    kind: str = FLOAT               # FLOAT (float64 row) or INT (int64 row)
    default: Optional[float] = 0.0  # the value of a new particle, and of a restart file that lacks it (None: refused)
    split: int = COPY               # split rule (above)
    parity: tuple = (1, 1)          # sign under a reflection across a z = const and an r = const line
    snapshot: bool = True           # written into every snapshot
    dtype: str = "float64"          # the dataset type in snapshots and checkpoints
    needed: Callable = always       # needed(setup): does this run carry the field?
    init: Optional[Callable] = None  # init(P, n, setup) -> values of the first n painted particles (else default)
    doc: str = ""


REGISTRY = [
    # core float rows, fixed positions 0..7 (F_* below)
    Field("z", split=POSITION, default=None, doc="axial position"),
    Field("r", split=POSITION, default=None, doc="radial position"),
    Field("u", parity=(-1, 1), default=None, doc="axial velocity U"),
    Field("v", parity=(1, -1), default=None, doc="radial velocity V"),
    Field("rho", default=None, doc="density"),
    Field("e", default=None, doc="specific internal energy"),
    Field("q", doc="artificial viscous pressure"),
    Field("mass", split=SHARE, default=None, doc="mass M (per radian in axisymmetric geometry)"),
    # core int rows, fixed positions 0..1 (I_* below)
    Field("id", kind=INT, split=NEW_ID, default=None, dtype="int64", doc="global particle id"),
    Field("material", kind=INT, default=None, dtype="int32", doc="material index (file attribute 'materials')"),
    # model fields (CONTRACT.md "Materials, bodies, detonators"): carried only where a material needs them
    Field("szz", needed=_strength, doc="stress deviator S^zz"),
    Field("srr", needed=_strength, doc="stress deviator S^rr"),
    Field("szr", parity=(-1, -1), needed=_strength, doc="stress deviator S^zr (odd under either reflection)"),
    Field("eps_p", needed=_strength, doc="equivalent plastic strain"),
    Field("temperature", needed=_johnson_cook, init=_room_temperature, doc="temperature (Johnson-Cook), K"),
    Field("lz", parity=(-1, 1), needed=_shapes, doc="the particle's side vector L, axial component (seed 4.5)"),
    Field("lr", parity=(1, -1), needed=_shapes, doc="the particle's side vector L, radial component"),
    Field("burn", needed=_burn, init=_burn_start, doc="reacted fraction, 0 to 1"),
    Field("t_light", needed=_burn, init=_lighting, doc="programmed burn: the particle's lighting time (step/burn.py); "
                                                      "-1e30 in a material without burn, 1e30 where no path reaches"),
    Field("failed", needed=_spall, doc="1 once the particle has failed in tension beyond its material's spall "
                                       "(then it carries no tension: p >= 0), else 0"),
]

CORE_FLOAT = ("z", "r", "u", "v", "rho", "e", "q", "mass")
CORE_INT = ("id", "material")
F_Z, F_R, F_U, F_V, F_RHO, F_E, F_Q, F_M = range(8)
I_ID, I_MAT = 0, 1


def register(field):
    """Add a field to the registry (before a Simulation is made); returns it."""
    if any(f.name == field.name for f in REGISTRY):
        raise ValueError(f"particle field '{field.name}' is already registered")
    if field.kind not in (FLOAT, INT):
        raise ValueError(f"particle field '{field.name}': kind must be '{FLOAT}' or '{INT}'")
    if field.kind == INT and field.split not in (COPY, NEW_ID):
        raise ValueError(f"particle field '{field.name}': an int field can only be copied on a split")
    REGISTRY.append(field)
    return field


class Layout:
    """The fields that one run carries, and their rows."""

    def __init__(self, setup=None):
        """The core fields and those of the registry that the set-up needs (the core alone without one)."""
        core = CORE_FLOAT + CORE_INT
        chosen = [f for f in REGISTRY if f.name in core or (setup is not None and f.needed(setup))]
        self.floats = [f for f in chosen if f.kind == FLOAT]
        self.ints = [f for f in chosen if f.kind == INT]
        assert tuple(f.name for f in self.floats[:8]) == CORE_FLOAT, "the core float fields must come first"
        assert tuple(f.name for f in self.ints[:2]) == CORE_INT, "the core int fields must come first"
        self.nf, self.ni = len(self.floats), len(self.ints)
        self.fields = self.floats + self.ints
        self.row = {f.name: k for k, f in enumerate(self.floats)}
        self.row.update({f.name: k for k, f in enumerate(self.ints)})
        self.by_name = {f.name: f for f in self.fields}
        # per-row rules as arrays for the kernels (step/split.py)
        self.split_rule = np.array([f.split for f in self.floats], dtype=np.int64)
        self.parity_z = np.array([float(f.parity[0]) for f in self.floats])
        self.parity_r = np.array([float(f.parity[1]) for f in self.floats])

    @property
    def names(self):
        return [f.name for f in self.fields]

    def snapshot_fields(self):
        return [f for f in self.fields if f.snapshot]

    def get(self, P, name, n=None):
        """The first n values of a field of particles P (a view, also for writing)."""
        n = P.n if n is None else n
        return (P.f if self.by_name[name].kind == FLOAT else P.iv)[self.row[name], :n]

    def bytes_per_particle(self):
        """Bytes a particle costs: two float buffers, the int rows, pressure and sound speed, the deposits' order
        and the compatible form's momentum (Simulation.arrange), the migration mark."""
        return 8 * (2 * self.nf + self.ni + 2 + 3) + 1
