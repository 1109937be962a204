"""The scene: every input of a simulation, as typed dataclasses with SI defaults.

The defaults are the paper baseline (see docs/scene.md). Each field carries its
allowed values in ``metadata["check"]``: a :class:`Check` that both validates a
value and says in words what is allowed, so the error message and the rule are
one piece of code.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from collections.abc import Iterator


@dataclass(frozen=True)
class Check:
    """A predicate on one value plus the phrase that describes what it allows."""

    allows: str
    ok: Callable[[Any], bool]


def positive() -> Check:
    return Check("a number > 0", lambda v: v > 0)


def nonnegative() -> Check:
    return Check("a number >= 0", lambda v: v >= 0)


def between(lo: float, hi: float, closed: bool = False) -> Check:
    if closed:
        return Check(f"a number in [{lo}, {hi}]", lambda v: lo <= v <= hi)
    return Check(f"a number in ({lo}, {hi}) (exclusive)", lambda v: lo < v < hi)


def one_of(*names: str) -> Check:
    return Check("one of " + ", ".join(f'"{n}"' for n in names), lambda v: v in names)


def each_one_of(*names: str) -> Check:
    return Check("a list of " + ", ".join(f'"{n}"' for n in names), lambda v: all(x in names for x in v))


def positive_pair() -> Check:
    return Check("two numbers > 0", lambda v: all(x > 0 for x in v))


def boolean() -> Check:
    return Check("true or false", lambda v: isinstance(v, bool))


ANY = Check("any value of the right type", lambda v: True)


def key(default: Any = None, check: Check = ANY, doc: str = "", factory: Callable[[], Any] | None = None) -> object:
    """A scene key: its default, its allowed values and a one-line description (with units)."""
    meta = {"check": check, "doc": doc}
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)


@dataclass
class Geometry:
    shape: str = key("ring", one_of("ring", "rectangle"), "specimen shape")
    center: tuple[float, float] = key((0.0, 0.0), doc="borehole centre, m")
    inner_radius: float = key(1.6125e-3, nonnegative(), "borehole radius, m (rectangle: 0 = no borehole)")
    outer_radius: float = key(10.0e-3, positive(), "specimen radius (ring), m")
    size: tuple[float, float] = key((50e-3, 50e-3), positive_pair(), "rectangle width and height, m")
    h_inner: float = key(0.5e-3, positive(), "element size at the borehole wall, m")
    h_outer: float = key(1.0e-3, positive(), "element size at the outer boundary, m")


@dataclass
class Microstructure:
    kind: str = key("voronoi", one_of("voronoi", "homogeneous", "file"), "how grains are made")
    box: tuple[float, float] = key((50e-3, 50e-3), positive_pair(), "tessellated square, m")
    file: str = key("", doc="Neper .tess or gmsh .msh (kind = file)")
    fractions_by: str = key("count", one_of("count", "area"),
                            "what the minerals' area_fraction shares: the grains by number (count), or the box's area")


@dataclass
class Mineral:
    name: str = key("", doc="mineral name")
    area_fraction: float = key(0.5, between(0.0, 1.0, closed=True), "share of the area, 0..1")
    grain_size: float = key(4.0e-3, positive(), "mean equivalent-circle diameter, m")
    density: float = key(2600.0, positive(), "kg/m^3")
    youngs_modulus: float = key(60e9, positive(), "Pa")
    poisson_ratio: float = key(0.25, between(-1.0, 0.5), "Poisson ratio")


#: Built-in minerals: a [[minerals]] entry with one of these names takes its
#: missing keys from here (Barre granite, scaled x4 as in the paper).
KNOWN_MINERALS = {
    "feldspar": dict(area_fraction=0.65, grain_size=4.0e-3, density=2570.0, youngs_modulus=60.0e9, poisson_ratio=0.29),
    "quartz": dict(area_fraction=0.35, grain_size=5.0e-3, density=2650.0, youngs_modulus=94.5e9, poisson_ratio=0.08),
}


def default_minerals() -> list[Mineral]:
    return [Mineral(name=n, **v) for n, v in KNOWN_MINERALS.items()]


@dataclass
class CohesiveParameters:
    tensile_strength: float = key(30e6, positive(), "t_n, Pa")
    shear_strength: float = key(60e6, positive(), "t_s, Pa")
    mode_I_energy: float = key(0.5, positive(), "G_I, J/m^2")
    mode_II_energy: float = key(0.5, positive(), "G_II, J/m^2")
    normal_stiffness: float | None = key(None, positive(), "K_n, Pa/m (default stiffness_factor*E/h)")
    shear_stiffness: float | None = key(None, positive(), "K_s, Pa/m (default stiffness_factor*E/h)")
    friction_angle: float = key(30.0, between(0.0, 90.0),
                                "degrees, Mohr-Coulomb: shear strength + tan(angle) * pressure")


@dataclass
class Interfaces:
    model: str = key("intrinsic", one_of("intrinsic", "extrinsic", "none"),
                     "cohesive model: penalty edges from t = 0, edges cut where the material fails, or none")
    stiffness_factor: float = key(20.0, positive(), "penalty K = stiffness_factor*E/h")
    stiffness: float | None = key(None, positive(),
                                  "Pa, Abaqus' E_nn = E_ss: penalty K = stiffness / constitutive_thickness "
                                  "(instead of stiffness_factor)")
    constitutive_thickness: float = key(1.0, positive(), "m, Abaqus' constitutive thickness T0 (with stiffness)")
    consistency: str = key("raise", one_of("raise", "brittle"),
                           "where G < t0^2/(2K): raise K to t0^2/G_min, or let the edge fail at once at initiation")
    criterion: str = key("maxs", one_of("maxs", "mohr-coulomb"), "damage initiation criterion")
    on_failure: str = key("contact", one_of("contact", "delete"),
                          "a fully damaged edge: its faces go to contact, or it is deleted (transmits nothing)")
    separation_limit: float = key(0.5, positive(),
                                  "an edge whose faces separate at a point by more than this fraction of its "
                                  "length breaks outright (its frame is no longer defined)")
    intragranular: CohesiveParameters = key(factory=CohesiveParameters, doc="edges inside a grain")
    grain_boundary: CohesiveParameters = key(factory=CohesiveParameters, doc="edges between grains")


@dataclass
class Explosive:
    load: str = key("jwl", one_of("jwl", "pulse", "table", "none"), "borehole load")
    A: float = key(5.86e11, positive(), "JWL A, Pa")
    B: float = key(2.16e10, positive(), "JWL B, Pa")
    R1: float = key(5.81, positive(), "JWL R1")
    R2: float = key(1.77, positive(), "JWL R2")
    omega: float = key(0.282, positive(), "JWL omega")
    E0: float = key(7.38e9, positive(), "energy per unit initial volume, Pa")
    density: float = key(1320.0, positive(), "kg/m^3")
    detonation_velocity: float = key(6690.0, positive(), "m/s")
    cj_pressure: float = key(1.60e10, positive(), "Pa")
    initial_pressure: float = key(1.6e9, positive(), "borehole pressure when the products fill the hole, Pa")
    rise_time: float = key(1.0e-6, positive(), "linear ramp, s")
    peak_pressure: float = key(1.6e9, positive(), "pulse peak, Pa")
    decay_time: float = key(5.0e-6, positive(), "pulse exponential decay, s")
    file: str = key("", doc="load = table: CSV with columns t,p")


@dataclass
class Solver:
    cfl: float = key(0.5, positive(), "fraction of the stable time step")
    damping: float = key(0.0, nonnegative(), "viscous damping ratio at the highest frequency")
    kinematics: str = key("corotational", one_of("corotational", "small_strain"),
                          "bulk kinematics of the triangles (and frame of the cohesive edges)")
    time_step: str = key("fixed", one_of("fixed", "adaptive"),
                         "fixed: one step from the start; adaptive: re-estimated as edges break and contact starts")
    active_set: bool = key(True, boolean(),
                           "compute only the cells and edges the wave has reached (exact: same results)")
    flush_subnormals: bool = key(True, boolean(),
                                 "time loop with subnormal numbers (< 2.2e-308) flushed to zero (x86 FTZ/DAZ; speed)")
    max_steps: int = key(10_000_000, positive(),
                         "a run whose step count would exceed this stops before stepping (exit 2)")


@dataclass
class Contact:
    model: str = key("penalty", one_of("penalty", "none"), "contact between free edges (fragments, crack faces)")
    friction: float = key(0.0, nonnegative(), "Coulomb friction coefficient")
    stiffness_factor: float = key(5.0, positive(), "contact penalty kappa = stiffness_factor*E/h^2 on the overlap area")
    search_margin: float = key(0.5, positive(), "search margin as a fraction of the shortest edge")
    ghost_layers: int = key(4, between(1, 8, closed=True), "layers of ghost cells on more than one rank")


FIELDS = ("displacement", "velocity", "stress", "von_mises", "damage")


@dataclass
class Output:
    every: float = key(0.5e-6, nonnegative(), "s between field frames (0 = last only)")
    history_every: float = key(0.05e-6, nonnegative(), "s between history rows (0 = every step)")
    fields: list[str] = key(factory=lambda: list(FIELDS), check=each_one_of(*FIELDS), doc="fields written")
    checkpoint_every: float = key(0.0, nonnegative(), "s between checkpoints in OUT/checkpoint.h5, the state "
                                  "`pfdem run --restart OUT` continues from (0 = none)")


@dataclass
class Gauge:
    name: str = key("", doc="gauge name")
    position: tuple[float, float] = key((0.0, 0.0), doc="m")


def default_gauges() -> list[Gauge]:
    return [Gauge(name="r4", position=(4.0e-3, 0.0))]


@dataclass
class Scene:
    name: str = key("paper-baseline", doc="scene name")
    t_end: float = key(32e-6, positive(), "simulated time, s")
    seed: int = key(1, nonnegative(), "microstructure seed")
    geometry: Geometry = key(factory=Geometry)
    microstructure: Microstructure = key(factory=Microstructure)
    minerals: list[Mineral] = key(factory=default_minerals)
    interfaces: Interfaces = key(factory=Interfaces)
    explosive: Explosive = key(factory=Explosive)
    solver: Solver = key(factory=Solver)
    contact: Contact = key(factory=Contact)
    output: Output = key(factory=Output)
    gauges: list[Gauge] = key(factory=default_gauges)
    #: Folder that relative file paths in the scene are resolved against (not a key).
    base_dir: str = field(default=".", repr=False, compare=False, metadata={"internal": True})


def describe(cls: type = Scene, prefix: str = "") -> Iterator[tuple[str, object, str, str]]:
    """(dotted key, default, allowed values, description) for every scene key, in file order."""
    import dataclasses

    for f in dataclasses.fields(cls):
        if f.metadata.get("internal"):
            continue
        name = f"{prefix}{f.name}"
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        if dataclasses.is_dataclass(default):
            yield from describe(type(default), name + ".")
        elif isinstance(default, list) and default and dataclasses.is_dataclass(default[0]):
            yield from describe(type(default[0]), f"{name}[].")
        else:
            check = f.metadata.get("check")
            yield name, default, check.allows if check is not None else "", f.metadata.get("doc", "")
