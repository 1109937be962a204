"""Cutting a tessellation to the specimen: a ring, or a rectangle with an optional borehole.

Circles are polygons whose vertices lie on the true circle: every point where a
grain boundary crosses the circle, plus regular points spaced by the local element
size. Each boundary chord later becomes exactly one mesh edge, so every boundary
node lies on its circle to round-off.

Three repairs, made on the tessellation before the cut, keep the mesh free of
degenerate triangles (D = ``CLEARANCE * h``, h the element size at the circle):

* a grain corner (triple junction) closer than D to a circle moves radially away
  from it, on its own side, to distance D; a grain boundary with both
  ends in the specimen that passes closer than D/2 (or dips less than D into the borehole) gets
  a corner there that moves likewise: no sliver narrower than D is left between a
  grain boundary and the circle;
* a grain boundary that crosses a circle at less than ``MIN_CROSSING_ANGLE`` is
  rerouted: it runs as before down to depth D, then radially across the circle
  (at 90 degrees), then back to its old end outside; the thin wedge it leaves
  passes to the grain on the other side;
* after the cut, a piece smaller than ``(SLIVER_FRACTION * h_inner)^2`` joins the
  neighbouring piece it shares most boundary with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from shapely.geometry import Polygon
from shapely.ops import unary_union

from pfdem.errors import MeshError

if TYPE_CHECKING:
    from collections.abc import Sequence

    from pfdem.scene.schema import Geometry

SLIVER_FRACTION = 0.5
CLEARANCE = 0.3
MIN_CROSSING_ANGLE = 30.0  # degrees


@dataclass
class Circle:
    centre: tuple[float, float]
    radius: float
    spacing: float  # wanted chord length, m

    def crossings(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Angles where segments a-b cross the circle: |a + t (b - a) - c|^2 = R^2, 0 <= t <= 1."""
        c = np.asarray(self.centre)
        d, f = b - a, a - c
        qa = (d * d).sum(1)
        qb = 2 * (f * d).sum(1)
        qc = (f * f).sum(1) - self.radius**2
        disc = qb * qb - 4 * qa * qc
        ok = (disc > 0) & (qa > 0)
        out = []
        for sign in (-1.0, 1.0):
            t = np.where(ok, (-qb + sign * np.sqrt(np.where(ok, disc, 0))) / (2 * np.where(ok, qa, 1)), -1)
            hit = ok & (t >= 0) & (t <= 1)
            p = a[hit] + t[hit, None] * d[hit] - c
            out.append(np.arctan2(p[:, 1], p[:, 0]))
        return np.concatenate(out)

    def polygon(self, crossings: np.ndarray) -> np.ndarray:
        """Vertices (ccw) on the circle: the crossings plus regular points not closer than spacing/2 to one."""
        n = max(8, int(math.ceil(2 * math.pi * self.radius / self.spacing)))
        regular = np.linspace(-math.pi, math.pi, n, endpoint=False)
        if len(crossings):
            gap = np.abs(np.angle(np.exp(1j * (regular[:, None] - crossings[None, :]))))
            regular = regular[gap.min(1) * self.radius > 0.5 * self.spacing]
        angles = np.unique(np.concatenate([regular, crossings]))
        return np.column_stack([self.centre[0] + self.radius * np.cos(angles),
                                self.centre[1] + self.radius * np.sin(angles)])

    def signed_depth(self, p: np.ndarray, inside: bool) -> np.ndarray:
        """Distance from the circle into the specimen (the specimen is inside the circle if ``inside``)."""
        r = np.linalg.norm(p - np.asarray(self.centre), axis=-1)
        return self.radius - r if inside else r - self.radius

    def push(self, p: np.ndarray, depth: float, inside: bool) -> np.ndarray:
        """Move points radially to ``depth`` inside the specimen."""
        radius = self.radius - depth if inside else self.radius + depth
        c = np.asarray(self.centre)
        d = p - c
        return c + radius * d / np.linalg.norm(d, axis=-1, keepdims=True)

    def project(self, p: np.ndarray) -> np.ndarray:
        c = np.asarray(self.centre)
        d = p - c
        return c + self.radius * d / np.linalg.norm(d, axis=-1, keepdims=True)


@dataclass
class Piece:
    """A connected part of one grain inside the specimen."""

    grain: int
    shape: Polygon


def clear_circles(vertices: np.ndarray, grains: list[np.ndarray],
                  geometry: Geometry) -> tuple[np.ndarray, list[np.ndarray]]:
    """Keep grain corners and grain boundaries at least CLEARANCE * h away from the circles."""
    vertices = vertices.copy()
    grains = [np.asarray(g) for g in grains]
    for c, inside in zip(boundary_circles(geometry), circle_sides(geometry)):
        depth = CLEARANCE * c.spacing
        d = c.signed_depth(vertices, inside)
        for side in (1.0, -1.0):  # each corner moves away from the circle on its own side
            near = (np.abs(d) < depth) & (np.sign(d) == side)
            vertices[near] = c.push(vertices[near], side * depth, inside)
        # Grain boundaries whose two ends are in the specimen but which approach the borehole
        # (or dip into it): a corner at the point closest to its centre, moved to depth D.
        # (Inside a convex outer circle a side is never closer to it than its ends.)
        for _ in range(0 if inside else 8):
            pairs = np.unique(np.sort(np.concatenate([np.column_stack([g, np.roll(g, -1)]) for g in grains]), axis=1),
                              axis=0)
            a, b = vertices[pairs[:, 0]], vertices[pairs[:, 1]]
            da, db = c.signed_depth(a, inside), c.signed_depth(b, inside)
            seg = b - a
            t = np.clip(((np.asarray(c.centre) - a) * seg).sum(1) / (seg * seg).sum(1), 0, 1)
            closest = a + t[:, None] * seg
            dc = c.signed_depth(closest, inside)
            graze = (da > 0) & (db > 0) & (dc > -depth) & (dc < 0.5 * depth) & (t > 0) & (t < 1)
            if not graze.any():
                break
            for (i, j), p in zip(pairs[graze], closest[graze]):
                k = len(vertices)
                vertices = np.vstack([vertices, c.push(p[None], depth, inside)])
                grains = [insert_chain(g, i, j, [k]) for g in grains]
        vertices, grains = reroute_shallow_crossings(vertices, grains, c, inside, depth)
    return vertices, grains


def reroute_shallow_crossings(vertices: np.ndarray, grains: list[np.ndarray], c: Circle, inside: bool,
                              depth: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """Make grain boundaries cross the circle at 90 degrees where they would cross at a shallow angle.

    Side a-b with a inside and b outside, crossing once at X with angle theta (between
    the side and the circle's tangent) below MIN_CROSSING_ANGLE: replaced by
    a -> m -> m' -> b, where m is the point of a-X at depth D and m' its radial mirror
    at depth -D outside. Skipped when m' -> b would re-enter the specimen.
    """
    pairs = np.unique(np.sort(np.concatenate([np.column_stack([g, np.roll(g, -1)]) for g in grains]), axis=1), axis=0)
    centre = np.asarray(c.centre)
    for i, j in pairs:
        di, dj = c.signed_depth(vertices[[i, j]], inside)
        if di * dj >= 0:
            continue
        a, b = (i, j) if di > 0 else (j, i)
        pa, pb = vertices[a], vertices[b]
        u = (pb - pa) / np.linalg.norm(pb - pa)
        ts = np.linspace(0.0, 1.0, 65)
        dep = c.signed_depth(pa + ts[:, None] * (pb - pa), inside)
        if (np.diff(np.sign(dep)) != 0).sum() != 1:
            continue
        k = int(np.argmax(dep < 0))
        t0, t1 = ts[k - 1], ts[k]
        for _ in range(50):  # bisection for the crossing X
            tm = (t0 + t1) / 2
            if c.signed_depth(pa + tm * (pb - pa), inside) > 0:
                t0 = tm
            else:
                t1 = tm
        x = pa + t0 * (pb - pa)
        radial = (x - centre) / np.linalg.norm(x - centre)
        theta = np.degrees(np.arcsin(min(1.0, abs(float(np.dot(u, radial))))))
        if theta >= MIN_CROSSING_ANGLE:
            continue
        lo, hi = 0.0, t0
        for _ in range(50):  # bisection for depth D on a-X
            tm = (lo + hi) / 2
            if c.signed_depth(pa + tm * (pb - pa), inside) > depth:
                lo = tm
            else:
                hi = tm
        m = pa + lo * (pb - pa)
        mirror = c.push(m[None], -depth, inside)[0]
        tail = np.linspace(0.0, 1.0, 33)[1:-1, None] * (pb - mirror) + mirror
        if (c.signed_depth(tail, inside) >= 0).any():
            continue
        others = np.array([k for k in range(len(pairs)) if not {pairs[k][0], pairs[k][1]} & {a, b}], int)
        sa, sb = vertices[pairs[others, 0]], vertices[pairs[others, 1]]
        if segments_cross(m, mirror, sa, sb).any() or segments_cross(mirror, pb, sa, sb).any():
            continue
        km, kmm = len(vertices), len(vertices) + 1
        vertices = np.vstack([vertices, m, mirror])
        grains = [insert_chain(g, a, b, [km, kmm]) for g in grains]
    return vertices, grains


def segments_cross(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Does segment p-q properly cross each segment a-b? (strict orientation tests)"""

    def orient(u, v, w):
        return np.sign((v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[...,
                                                                                                        0] - u[..., 0]))

    return (orient(p, q, a) * orient(p, q, b) < 0) & (orient(a, b, p) * orient(a, b, q) < 0)


def insert_chain(grain: np.ndarray, a: int, b: int, chain: list[int]) -> np.ndarray:
    """Vertices ``chain`` (ordered from a to b) inserted into the side a-b of a grain polygon."""
    nxt = np.roll(grain, -1)
    fwd = np.where((grain == a) & (nxt == b))[0]
    if len(fwd):
        return np.insert(grain, fwd[0] + 1, chain)
    back = np.where((grain == b) & (nxt == a))[0]
    if len(back):
        return np.insert(grain, back[0] + 1, chain[::-1])
    return grain


def circle_sides(geometry: Geometry) -> list[bool]:
    """For each boundary circle: is the specimen inside it?"""
    sides = [False] if geometry.inner_radius > 0 else []
    return sides + ([True] if geometry.shape == "ring" else [])


def specimen_radius(shape: str, outer_radius: float, size: Sequence[float]) -> float:
    """How far the specimen reaches from its centre: the ring's outer radius, or half the
    block's smaller side (the mesh size grading and the crack zones both run to it)."""
    return float(outer_radius) if shape == "ring" else float(min(size)) / 2


def boundary_circles(geometry: Geometry) -> list[Circle]:
    circles = []
    if geometry.inner_radius > 0:
        circles.append(Circle(tuple(geometry.center), geometry.inner_radius, geometry.h_inner))
    if geometry.shape == "ring":
        circles.append(Circle(tuple(geometry.center), geometry.outer_radius, geometry.h_outer))
    return circles


def tessellation_segments(vertices: np.ndarray, grains: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    pairs = np.concatenate([np.column_stack([g, np.roll(g, -1)]) for g in grains])
    pairs = np.unique(np.sort(pairs, axis=1), axis=0)
    return vertices[pairs[:, 0]], vertices[pairs[:, 1]]


def specimen_shape(geometry: Geometry, circles: list[Circle], crossings: list[np.ndarray]) -> Polygon:
    cx, cy = geometry.center
    holes = []
    if geometry.inner_radius > 0:
        holes.append(circles[0].polygon(crossings[0]))
    if geometry.shape == "ring":
        outer = circles[-1].polygon(crossings[-1])
    else:
        w, h = geometry.size
        outer = np.array([[cx - w / 2, cy - h / 2], [cx + w / 2, cy - h / 2], [cx + w / 2, cy + h / 2], [cx - w / 2,
                                                                                                         cy + h / 2]])
    return Polygon(outer, holes)


def cut(vertices: np.ndarray, grains: list[np.ndarray], geometry: Geometry) -> list[Piece]:
    """The pieces of the grains inside the specimen, repaired as described above."""
    circles = boundary_circles(geometry)
    vertices, grains = clear_circles(vertices, grains, geometry)
    a, b = tessellation_segments(vertices, grains)
    crossings = [c.crossings(a, b) for c in circles]
    specimen = specimen_shape(geometry, circles, crossings)
    parts = {}
    for gi, g in enumerate(grains):
        if len(g) < 3:
            continue
        grain = Polygon(vertices[g])
        if not grain.is_valid:  # a repair folded a short side: take the polygon's valid area
            grain = grain.buffer(0)
        parts[gi] = grain.intersection(specimen)
    if sum(p.area for p in parts.values()) > (1 + 1e-9) * specimen.area:
        # Grains overlap: moving vertices off the circles (or a repair) folded a grain over its
        # neighbour. Each grain then keeps only what the grains before it do not cover, so that
        # no point of the specimen belongs to two grains. (Only then: other meshes stay as they were.)
        claimed = Polygon()
        for gi, part in parts.items():
            if part.intersection(claimed).area > 0:
                parts[gi] = part.difference(claimed)
            claimed = claimed.union(parts[gi])
    pieces = [Piece(gi, poly) for gi, part in parts.items() for poly in getattr(part, "geoms", [part])
              if isinstance(poly, Polygon) and poly.area > 0]
    h_min = geometry.h_inner
    pieces = merge_slivers(pieces, (SLIVER_FRACTION * h_min) ** 2)
    total = sum(p.shape.area for p in pieces)
    if abs(total - specimen.area) > 1e-9 * specimen.area:
        raise MeshError(f"cutting the grains lost area: {total} of {specimen.area} m^2")
    return pieces


def merge_slivers(pieces: list[Piece], min_area: float) -> list[Piece]:
    """Join each piece smaller than ``min_area`` to the neighbour it shares the longest boundary with."""
    while True:
        small = [i for i, p in enumerate(pieces) if p.shape.area < min_area]
        if not small:
            return pieces
        i = min(small, key=lambda k: pieces[k].shape.area)
        sliver = pieces[i].shape
        shared = [(sliver.boundary.intersection(p.shape.boundary).length, j) for j, p in enumerate(pieces) if j != i]
        length, j = max(shared)
        if length <= 0:
            raise MeshError(f"a grain piece of {sliver.area:.3g} m^2 touches no other grain; refine the mesh or "
                            "change the seed")
        merged = unary_union([pieces[j].shape, sliver])
        if not isinstance(merged, Polygon):
            raise MeshError("merging a sliver left a disconnected grain piece")
        pieces[j] = Piece(pieces[j].grain, merged)
        del pieces[i]
