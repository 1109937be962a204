"""Checks that involve more than one key, run before any work starts."""

from __future__ import annotations

import math
from pathlib import Path

from pfdem.errors import SceneError
from pfdem.scene.schema import Scene

#: A mesh this large would not fit the memory budget of one node (about 2 KB per cell).
MAX_ESTIMATED_CELLS = 5_000_000


def fail(key: str, value: object, allowed: str) -> None:
    shown = f'"{value}"' if isinstance(value, str) else repr(list(value) if isinstance(value, tuple) else value)
    raise SceneError(f"{key} = {shown}: {allowed}")


def specimen_area(scene: Scene) -> float:
    g = scene.geometry
    hole = math.pi * g.inner_radius**2
    if g.shape == "ring":
        return math.pi * g.outer_radius**2 - hole
    return g.size[0] * g.size[1] - hole


def specimen_width(scene: Scene) -> float:
    """The smallest extent of solid material across the specimen, m."""
    g = scene.geometry
    if g.shape == "ring":
        return g.outer_radius - g.inner_radius
    return min(g.size) / 2 - g.inner_radius


def validate(scene: Scene) -> None:
    """Raise :class:`SceneError` on the first inconsistency between keys."""
    g, m = scene.geometry, scene.microstructure
    if g.shape == "ring":
        if g.inner_radius <= 0:
            fail("geometry.inner_radius", g.inner_radius, "a ring needs a borehole radius > 0")
        if g.inner_radius >= g.outer_radius:
            fail("geometry.inner_radius", g.inner_radius,
                 f"must be smaller than geometry.outer_radius ({g.outer_radius})")
    elif g.inner_radius >= min(g.size) / 2:
        fail("geometry.inner_radius", g.inner_radius,
             f"the borehole must fit inside the rectangle (< {min(g.size) / 2})")
    if g.h_inner > g.h_outer:
        fail("geometry.h_inner", g.h_inner, f"must not exceed geometry.h_outer ({g.h_outer})")
    width = specimen_width(scene)
    if g.h_outer > width:
        fail("geometry.h_outer", g.h_outer, f"must not exceed the specimen's width of material ({width:.6g} m)")
    cells = 2.3 * specimen_area(scene) / (math.sqrt(3) / 4 * g.h_inner * g.h_outer)
    if cells > MAX_ESTIMATED_CELLS:
        fail("geometry.h_inner", g.h_inner,
             f"gives about {cells:.3g} cells; at most {MAX_ESTIMATED_CELLS:.3g} are allowed")

    names = [x.name for x in scene.minerals]
    if not names:
        fail("minerals", [], "at least one [[minerals]] entry is needed")
    if len(set(names)) != len(names):
        fail("minerals", names, "mineral names must be unique")
    total = sum(x.area_fraction for x in scene.minerals)
    if abs(total - 1.0) > 1e-6:
        fail("minerals.area_fraction", [x.area_fraction for x in scene.minerals],
             f"must sum to 1 within 1e-6 (sum = {total:.9g})")

    if m.kind == "voronoi":
        half = (m.box[0] / 2, m.box[1] / 2)
        need = (g.outer_radius, g.outer_radius) if g.shape == "ring" else (g.size[0] / 2, g.size[1] / 2)
        if half[0] < need[0] * (1 - 1e-12) or half[1] < need[1] * (1 - 1e-12):
            fail("microstructure.box", m.box, f"must cover the specimen ({2 * need[0]:.6g} x {2 * need[1]:.6g} m)")
        for i, x in enumerate(scene.minerals):
            if x.grain_size > min(m.box):
                fail(f"minerals.{i}.grain_size", x.grain_size,
                     f"must be smaller than the tessellated box ({min(m.box)} m)")
    if m.kind == "file":
        path = resolve_path(scene, m.file)
        if not m.file or not path.is_file():
            fail("microstructure.file", m.file, "must name an existing Neper .tess or gmsh .msh file")
        if path.suffix not in (".tess", ".msh"):
            fail("microstructure.file", m.file, "must end in .tess (Neper) or .msh (gmsh)")

    e = scene.explosive
    if e.load == "jwl":
        from pfdem.laws.jwl import isentrope
        from pfdem.laws.loads import explosion_pressure

        p1 = explosion_pressure(e)
        if e.initial_pressure >= p1:
            fail("explosive.initial_pressure", e.initial_pressure,
                 f"must be below the constant-volume explosion pressure p(1, E0) = {p1:.4g} Pa of these JWL constants")
        products = isentrope(e.A, e.B, e.R1, e.R2, e.omega, e.E0)
        if e.initial_pressure < products.lowest_pressure:
            fail("explosive.initial_pressure", e.initial_pressure,
                 f"must be at least {products.lowest_pressure:.4g} Pa, the products' pressure at the largest "
                 f"relative volume of the isentrope ({products.largest_volume:.3g}) for these JWL constants")
    if e.load == "table":
        path = resolve_path(scene, e.file)
        if not e.file or not path.is_file():
            fail("explosive.file", e.file, "load = \"table\" needs an existing CSV file with columns t,p")

    gauge_names = [x.name for x in scene.gauges]
    if len(set(gauge_names)) != len(gauge_names):
        fail("gauges", gauge_names, "gauge names must be unique")
    for i, x in enumerate(scene.gauges):
        if not inside_specimen(scene, x.position):
            fail(f"gauges.{i}.position", x.position, f"gauge '{x.name}' must lie inside the specimen")


def inside_specimen(scene: Scene, point: tuple[float, float]) -> bool:
    g = scene.geometry
    dx, dy = point[0] - g.center[0], point[1] - g.center[1]
    r = math.hypot(dx, dy)
    if r < g.inner_radius:
        return False
    if g.shape == "ring":
        return r <= g.outer_radius
    return abs(dx) <= g.size[0] / 2 and abs(dy) <= g.size[1] / 2


def resolve_path(scene: Scene, name: str) -> Path:
    path = Path(name)
    return path if path.is_absolute() else Path(scene.base_dir) / path


def warnings(scene: Scene) -> list[str]:
    """Scene checks that do not stop a run, each one line.

    Cohesive consistency: a bilinear law can soften only when the fracture energy
    exceeds the elastic energy stored at peak traction, ``G > t0**2 / (2 K)``. With the
    default penalty (:func:`pfdem.laws.cohesive.penalty_stiffness`, ``K = stiffness_factor
    * E / h``) the smallest K on the mesh comes from the softest mineral and the largest
    element size (``h_outer``).

    Reach: an edge breaks outright once its faces part by more than ``separation_limit`` times
    its length. A law whose separation at initiation, t0 / K, or at full damage, 2 G / t0,
    passes that on the shortest edges (about ``h_inner / 2``: 0.26 mm on the paper baseline's
    mesh at h_inner = 0.5 mm) is cut short there: warned of.
    """
    from pfdem.laws.cohesive import penalty_stiffness

    if scene.interfaces.model == "extrinsic":
        return extrinsic_warnings(scene)
    if scene.interfaces.model != "intrinsic":
        return []
    out = []
    moduli = [x.youngs_modulus for x in scene.minerals]
    if scene.microstructure.kind == "homogeneous":
        moduli = [sum(x.youngs_modulus * x.area_fraction for x in scene.minerals)]
    kinds = ["intragranular"] + ([] if scene.microstructure.kind == "homogeneous" else ["grain_boundary"])
    e_min, h_max = min(moduli), scene.geometry.h_outer
    it = scene.interfaces
    for kind in kinds:
        p = getattr(it, kind)
        modes = (("I", "tensile", p.tensile_strength, p.mode_I_energy, p.normal_stiffness),
                 ("II", "shear", p.shear_strength, p.mode_II_energy, p.shear_stiffness))
        for mode, what, t0, energy, given in modes:
            if given is not None:
                stiffness, where, remedy_key = given, "", None
            elif it.stiffness is not None:
                stiffness = it.stiffness / it.constitutive_thickness
                where, remedy_key = " from interfaces.stiffness / constitutive_thickness", None
            else:
                stiffness = penalty_stiffness(it.stiffness_factor, e_min, h_max)
                where, remedy_key = f" at E = {e_min:.3g} Pa, h = {h_max:.3g} m", "stiffness_factor"
            stored = t0**2 / (2 * stiffness)
            used = max(stiffness, t0**2 / min(p.mode_I_energy, p.mode_II_energy)) if (
                it.consistency == "raise") else stiffness
            completes = t0 / used if energy <= stored and it.consistency == "brittle" else max(t0 / used,
                                                                                            2 * energy / t0)
            reach = it.separation_limit * 0.5 * scene.geometry.h_inner
            if completes > reach:
                out.append(
                    f"interfaces.{kind} mode {mode} ({what}): the law completes at a separation of {completes:.3g} m, "
                    f"beyond interfaces.separation_limit x the shortest edges (about geometry.h_inner / 2) = "
                    f"{reach:.3g} m: such edges break outright before their law has run its course (docs/theory.md)")
            if energy > stored:
                continue
            needed = t0**2 / (2 * energy)
            remedy = (f"K >= {needed:.3g} Pa/m" if remedy_key is None
                      else f"K >= {needed:.3g} Pa/m, i.e. interfaces.stiffness_factor >= {needed * h_max / e_min:.3g}")
            if it.consistency == "raise":
                treatment = (f"the solver raises their penalty to t0^2/G_min = "
                             f"{t0**2 / min(p.mode_I_energy, p.mode_II_energy):.3g} Pa/m")
            else:
                treatment = "such edges fail at once at initiation (interfaces.consistency = \"brittle\")"
            out.append(
                f"interfaces.{kind} mode {mode} ({what}): G = {energy:g} J/m^2 <= t0^2/(2K) = {stored:.3g} J/m^2 "
                f"(t0 = {t0:.3g} Pa, K = {stiffness:.3g} Pa/m{where}): "
                f"linear softening is impossible on such edges; consistent from {remedy}; {treatment} (docs/theory.md)"
            )
    return out


def extrinsic_warnings(scene: Scene) -> list[str]:
    """Extrinsic edges: cut faces resist compression through contact's penalty only, so without
    contact they pass through each other; and a law whose critical opening 2 G / t0 passes the
    reach of the shortest edges is cut short there (as :func:`warnings` says for intrinsic ones)."""
    out = []
    if scene.contact.model == "none":
        out.append("interfaces.model = \"extrinsic\" with contact.model = \"none\": cut faces carry no compression "
                   "(their compression is contact's penalty), so closed cracks may pass through each other; set "
                   "contact.model = \"penalty\" (docs/theory.md)")
    kinds = ["intragranular"] + ([] if scene.microstructure.kind == "homogeneous" else ["grain_boundary"])
    reach = scene.interfaces.separation_limit * 0.5 * scene.geometry.h_inner
    for kind in kinds:
        p = getattr(scene.interfaces, kind)
        for mode, what, t0, energy in (("I", "tensile", p.tensile_strength, p.mode_I_energy),
                                       ("II", "shear", p.shear_strength, p.mode_II_energy)):
            if 2 * energy / t0 > reach:
                out.append(f"interfaces.{kind} mode {mode} ({what}): the extrinsic law completes at a separation of "
                           f"{2 * energy / t0:.3g} m, beyond interfaces.separation_limit x the shortest edges (about "
                           f"geometry.h_inner / 2) = {reach:.3g} m: such edges break outright before their law has "
                           f"run its course (docs/theory.md)")
    return out
