"""Meshing the grain pieces with gmsh: linear triangles conforming to every grain boundary.

The pieces become one planar straight-line graph (shared points and lines, so
neighbouring grains share their boundary nodes). Chords of the circles are meshed
with their two end points only, so every boundary node lies on its circle. The
element size is graded linearly with the distance r from the borehole centre,

    h(r) = h_inner + (h_outer - h_inner) * clamp((r - a) / (R - a), 0, 1),

with a the borehole radius and R the outer radius (a rectangle: half its smaller side).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pfdem.errors import MeshError
from pfdem.microstructure.specimen import Circle, Piece, specimen_radius

if TYPE_CHECKING:
    from pfdem.scene.schema import Geometry


def size_formula(geometry: Geometry) -> str:
    cx, cy = geometry.center
    a = geometry.inner_radius
    big = specimen_radius(geometry.shape, geometry.outer_radius, geometry.size)
    r = f"sqrt((x-({cx!r}))^2+(y-({cy!r}))^2)"
    return f"{geometry.h_inner!r}+({geometry.h_outer - geometry.h_inner!r})*min(max(({r}-{a!r})/{big - a!r},0),1)"


class Graph:
    """Points and segments shared between pieces, deduplicated by position."""

    def __init__(self, scale: float):
        self.tol = 1e-10 * scale
        self.index: dict[tuple[int, int], int] = {}
        self.xy: list[tuple[float, float]] = []
        self.segments: dict[tuple[int, int], int] = {}  # (lo, hi) -> use count

    def point(self, x: float, y: float) -> int:
        k = (round(x / self.tol), round(y / self.tol))
        if k not in self.index:
            self.index[k] = len(self.xy)
            self.xy.append((x, y))
        return self.index[k]

    def ring(self, coords: np.ndarray) -> list[int]:
        ids = [self.point(x, y) for x, y in list(coords)[:-1]]
        ids = [v for i, v in enumerate(ids) if v != ids[i - 1]]
        for a, b in zip(ids, ids[1:] + ids[:1]):
            key = (min(a, b), max(a, b))
            self.segments[key] = self.segments.get(key, 0) + 1
        return ids


def mesh_pieces(pieces: list[Piece], geometry: Geometry, circles: list[Circle],
                algorithm: int = 6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Triangulate the pieces; returns points (n, 2), ccw cells (c, 3) and the piece of each cell."""
    import gmsh

    scale = max(geometry.outer_radius, max(geometry.size))
    graph = Graph(scale)
    rings = []
    for piece in pieces:
        shape = piece.shape
        outer = graph.ring(shape.exterior.coords if shape.exterior.is_ccw else list(shape.exterior.coords)[::-1])
        holes = [graph.ring(h.coords if not h.is_ccw else list(h.coords)[::-1]) for h in shape.interiors]
        rings.append([outer] + holes)
    xy = np.array(graph.xy)
    on_boundary = np.zeros(len(xy), bool)
    boundary_segments = [k for k, n in graph.segments.items() if n == 1]
    for a, b in boundary_segments:
        on_boundary[[a, b]] = True
    # Snap boundary points onto their circle (they are on it up to the cut's round-off).
    circle_of = -np.ones(len(xy), int)
    for ci, c in enumerate(circles):
        r = np.linalg.norm(xy - np.asarray(c.centre), axis=1)
        near = on_boundary & (np.abs(r - c.radius) < 0.05 * c.spacing)
        xy[near] = c.project(xy[near])
        circle_of[near] = ci

    drop_close_circle_points(graph, rings, circle_of, circles)
    boundary_segments = [k for k, n in graph.segments.items() if n == 1]

    gmsh.initialize([], False)  # no user configuration files: the same mesh everywhere
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("pfdem")
        geo = gmsh.model.geo
        ptag = [geo.addPoint(x, y, 0.0) for x, y in xy]
        ltag = {}
        for a, b in graph.segments:
            ltag[(a, b)] = geo.addLine(ptag[a], ptag[b])
        surfaces = []
        for loops in rings:
            loop_tags = []
            for ids in loops:
                signed = []
                for a, b in zip(ids, ids[1:] + ids[:1]):
                    signed.append(ltag[(a, b)] if a < b else -ltag[(b, a)])
                loop_tags.append(geo.addCurveLoop(signed))
            surfaces.append(geo.addPlaneSurface(loop_tags))
        for a, b in boundary_segments:
            if circle_of[a] >= 0 and circle_of[a] == circle_of[b]:
                geo.mesh.setTransfiniteCurve(ltag[(a, b)], 2)
        geo.synchronize()
        field = gmsh.model.mesh.field.add("MathEval")
        gmsh.model.mesh.field.setString(field, "F", size_formula(geometry))
        gmsh.model.mesh.field.setAsBackgroundMesh(field)
        for name in ("Mesh.MeshSizeFromPoints", "Mesh.MeshSizeExtendFromBoundary", "Mesh.MeshSizeFromCurvature"):
            gmsh.option.setNumber(name, 0)
        gmsh.option.setNumber("Mesh.Algorithm", algorithm)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        lookup = np.full(int(tags.max()) + 1, -1, np.int64)
        lookup[tags.astype(np.int64)] = np.arange(len(tags))
        points = coords.reshape(-1, 3)[:, :2].copy()
        cells, owner = [], []
        for k, s in enumerate(surfaces):
            types, _, nodes = gmsh.model.mesh.getElements(2, s)
            for t, n in zip(types, nodes):
                if t != 2:
                    raise MeshError(f"gmsh returned element type {t}; expected linear triangles")
                tri = lookup[n.astype(np.int64)].reshape(-1, 3)
                cells.append(tri)
                owner.append(np.full(len(tri), k))
    finally:
        gmsh.finalize()
    cells = np.concatenate(cells)
    owner = np.concatenate(owner)
    used, cells = np.unique(cells, return_inverse=True)
    cells = cells.reshape(-1, 3).astype(np.int32)
    points = points[used]
    return points, cells_ccw(points, cells), owner


def drop_close_circle_points(graph: Graph, rings: list, circle_of: np.ndarray, circles: list[Circle]) -> None:
    """Remove circle points that only one piece uses and that sit closer than spacing/2 to a neighbour.

    Such points are left where a sliver between two nearby crossings was merged away;
    kept, their short chord would force a needle triangle. The removed point's two
    chords become one chord of the same circle.
    """
    xy = np.asarray(graph.xy)
    while True:
        degree = np.zeros(len(xy), int)
        for a, b in graph.segments:
            degree[[a, b]] += 1
        done = True
        for loops in rings:
            for ids in loops:
                for k, v in enumerate(ids):
                    u, w = ids[k - 1], ids[(k + 1) % len(ids)]
                    c = circle_of[v]
                    if c < 0 or degree[v] != 2 or circle_of[u] != c or circle_of[w] != c or len(ids) <= 3:
                        continue
                    seg_u, seg_w = (min(u, v), max(u, v)), (min(v, w), max(v, w))
                    if graph.segments.get(seg_u) != 1 or graph.segments.get(seg_w) != 1:
                        continue
                    short = min(np.linalg.norm(xy[u] - xy[v]), np.linalg.norm(xy[w] - xy[v]))
                    if short >= 0.5 * circles[c].spacing or np.linalg.norm(xy[u] - xy[w]) > 1.6 * circles[c].spacing:
                        continue
                    del graph.segments[seg_u], graph.segments[seg_w]
                    graph.segments[(min(u, w), max(u, w))] = 1
                    del ids[k]
                    done = False
                    break
        if done:
            return


def signed_areas(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """A = 1/2 ((x1 - x0)(y2 - y0) - (x2 - x0)(y1 - y0)) per triangle."""
    p0, p1, p2 = points[cells[:, 0]], points[cells[:, 1]], points[cells[:, 2]]
    return 0.5 * ((p1[:, 0] - p0[:, 0]) * (p2[:, 1] - p0[:, 1]) - (p2[:, 0] - p0[:, 0]) * (p1[:, 1] - p0[:, 1]))


def cells_ccw(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    flip = signed_areas(points, cells) < 0
    cells = cells.copy()
    cells[flip] = cells[flip][:, [0, 2, 1]]
    return cells
