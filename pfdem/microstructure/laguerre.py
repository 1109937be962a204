"""Laguerre (power) tessellation of a rectangle, vectorised over cells.

The power cell of seed ``i`` with weight ``w_i`` is

    L_i = { x : |x - p_i|^2 - w_i <= |x - p_j|^2 - w_j  for all j },

bounded by the straight lines ``2 x.(p_j - p_i) = |p_j|^2 - w_j - |p_i|^2 + w_i``.
Its dual is the regular triangulation: the lower convex hull of the lifted points
``(x, y, x^2 + y^2 - w)``. Mirroring every seed (same weight) across the four box
sides makes the box sides power bisectors, so the cells of the original seeds tile
the box exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import ConvexHull

if TYPE_CHECKING:
    from collections.abc import Sequence


@dataclass
class PowerDiagram:
    """Cells of a power diagram: ``vertices`` (V, 2) and per seed a ccw vertex-index array."""

    vertices: np.ndarray
    cells: list[np.ndarray]
    areas: np.ndarray
    centroids: np.ndarray
    #: Pairs (i, j) of seeds whose cells share a side, that side's length and |p_i - p_j|.
    neighbours: np.ndarray
    side_length: np.ndarray
    seed_distance: np.ndarray

    def area_jacobian(self) -> np.ndarray:
        """dA_i/dw_j: -l_ij / (2 |p_i - p_j|) for neighbours, the negated row sum on the diagonal.

        Moving the weight of a seed shifts the side it shares with j by dw / (2 |p_i - p_j|).
        """
        from scipy.sparse import coo_matrix

        n = len(self.areas)
        i, j = self.neighbours.T
        c = self.side_length / (2 * self.seed_distance)
        off = coo_matrix((np.concatenate([-c, -c]), (np.concatenate([i, j]), np.concatenate([j, i]))), shape=(n, n))
        diag = -np.asarray(off.sum(1)).ravel()
        return (off + coo_matrix((diag, (np.arange(n), np.arange(n))), shape=(n, n))).tocsr()


def mirror(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The seeds and their reflections across x = lo, x = hi, y = lo, y = hi (5N points)."""
    out = [points]
    for axis in (0, 1):
        for wall in (lo[axis], hi[axis]):
            m = points.copy()
            m[:, axis] = 2 * wall - m[:, axis]
            out.append(m)
    return np.concatenate(out)


def power_diagram(points: np.ndarray, weights: np.ndarray, lo: Sequence[float], hi: Sequence[float]) -> PowerDiagram:
    """The power diagram of ``points`` with ``weights`` clipped to the box [lo, hi].

    A seed whose weight is too small to own any area gets an empty cell.
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    n = len(points)
    pts = mirror(points, lo, hi)
    w = np.tile(weights, 5)
    lifted = np.column_stack([pts, (pts**2).sum(1) - w])
    hull = ConvexHull(lifted)
    lower = hull.equations[:, 2] < 0
    tris = hull.simplices[lower]
    tris = tris[(tris < n).any(1)]
    # Power centre of each triangle: 2 x.(p_j - p_i) = |p_j|^2 - w_j - |p_i|^2 + w_i for j, k.
    p0, p1, p2 = pts[tris[:, 0]], pts[tris[:, 1]], pts[tris[:, 2]]
    q = (pts**2).sum(1) - w
    a = 2 * np.stack([p1 - p0, p2 - p0], axis=1)
    b = np.stack([q[tris[:, 1]] - q[tris[:, 0]], q[tris[:, 2]] - q[tris[:, 0]]], axis=1)
    centres = np.linalg.solve(a, b[..., None])[..., 0]
    centres = np.clip(centres, lo, hi)
    # Merge power centres that coincide (cocircular seeds, mirror pairs on the walls).
    scale = float(np.max(hi - lo))
    key = np.round((centres - lo) / (scale * 1e-10)).astype(np.int64)
    _, first, vid = np.unique(key, axis=0, return_index=True, return_inverse=True)
    vid = vid.ravel()
    vertices = centres[first]
    # Incidences (cell, vertex) for the original seeds, ordered by angle about the cell's mean vertex.
    cell = tris.ravel()
    vert = np.repeat(vid, 3)
    keep = cell < n
    cell, vert = cell[keep], vert[keep]
    pairs = np.unique(np.column_stack([cell, vert]), axis=0)
    cell, vert = pairs[:, 0], pairs[:, 1]
    count = np.bincount(cell, minlength=n)
    mean = np.zeros((n, 2))
    np.add.at(mean, cell, vertices[vert])
    mean /= np.maximum(count, 1)[:, None]
    d = vertices[vert] - mean[cell]
    order = np.lexsort([np.arctan2(d[:, 1], d[:, 0]), cell])
    cell, vert = cell[order], vert[order]
    start = np.concatenate([[0], np.cumsum(count)])
    # Shoelace area and centroid, each cell closed onto its first vertex.
    nxt = np.arange(len(cell)) + 1
    nxt[start[1:][count > 0] - 1] = start[:-1][count > 0]
    x0, x1 = vertices[vert], vertices[vert[nxt]]
    cross = x0[:, 0] * x1[:, 1] - x1[:, 0] * x0[:, 1]
    areas = np.bincount(cell, cross, minlength=n) / 2
    cx = np.bincount(cell, cross * (x0[:, 0] + x1[:, 0]), minlength=n)
    cy = np.bincount(cell, cross * (x0[:, 1] + x1[:, 1]), minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        centroids = np.column_stack([cx, cy]) / (6 * areas[:, None])
    empty = count < 3
    areas[empty] = 0.0
    centroids[empty] = points[empty]
    cells = [vert[start[i] : start[i + 1]] if not empty[i] else vert[:0] for i in range(n)]
    # Sides between two original seeds: the power centres of the two triangles on a shared edge.
    e = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    t = np.tile(np.arange(len(tris)), 3)
    inner = (e < n).all(1)
    e, t = e[inner], t[inner]
    order = np.lexsort([e[:, 1], e[:, 0]])
    e, t = e[order], t[order]
    twin = (e[1:] == e[:-1]).all(1)
    pairs = e[:-1][twin]
    length = np.linalg.norm(centres[t[:-1][twin]] - centres[t[1:][twin]], axis=1)
    distance = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1)
    return PowerDiagram(vertices, cells, areas, centroids, pairs, length, distance)
