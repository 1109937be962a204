"""Edges of a triangle mesh and their classification: the cohesive faces and the boundary.

Pure numpy, no PETSc: each function states the rule it applies.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Sequence

#: Edge kinds. The first two are the cohesive faces (values of the `kind` output field).
INTRAGRANULAR, GRAIN_BOUNDARY, BOREHOLE, OUTER = 0, 1, 2, 3

#: Local edge k of a triangle joins local vertices LOCAL_EDGES[k].
LOCAL_EDGES = np.array([[0, 1], [1, 2], [2, 0]])


def hilbert_index(xy: np.ndarray, bits: int = 16) -> np.ndarray:
    """Position of each point along a Hilbert curve over the points' bounding square, its side
    cut into 2^bits cells: points close on the curve are close in the plane."""
    lo = xy.min(0)
    span = max(float((xy.max(0) - lo).max()), 1e-300)
    q = np.minimum(((xy - lo) / span * 2**bits).astype(np.int64), 2**bits - 1)
    x, y = q[:, 0].copy(), q[:, 1].copy()
    d = np.zeros(len(xy), np.int64)
    s = 1 << (bits - 1)
    while s > 0:
        rx = (x & s) > 0
        ry = (y & s) > 0
        d += s * s * ((3 * rx) ^ ry)
        # Rotate the quadrant so that the curve inside it starts and ends where its parent's does.
        flip = ~ry & rx
        x = np.where(flip, s - 1 - x, x)
        y = np.where(flip, s - 1 - y, y)
        swap = ~ry
        x, y = np.where(swap, y, x), np.where(swap, x, y)
        s >>= 1
    return d


def spatial_order(points: np.ndarray, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cells sorted along a Hilbert curve through their centroids, and the points renumbered
    in the order the sorted cells first use them: (the cells' order, new points, new cells). Neighbouring cells
    then sit close in memory, and so do their nodes and edges, which is what the time loop's
    gathers need (a mesh generator numbers by its own fronts)."""
    order = np.argsort(hilbert_index(points[cells].mean(1)), kind="stable")
    cells = cells[order]
    _, first = np.unique(cells.ravel(), return_index=True)
    used = cells.ravel()[np.sort(first)]  # old point ids in order of first use
    new_id = np.full(len(points), -1, np.int64)
    new_id[used] = np.arange(len(used))
    return order, points[used], new_id[cells]


def edges_of(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unique edges (sorted vertex pairs), each cell's three edge ids, and each edge's cells.

    ``edge_cells[e] = (c0, c1)`` with ``c1 = -1`` on the boundary; ``c0 < c1`` otherwise.
    """
    local = cells[:, LOCAL_EDGES].reshape(-1, 2)
    edges, inverse = np.unique(np.sort(local, axis=1), axis=0, return_inverse=True)
    inverse = inverse.ravel()
    cell_edges = inverse.reshape(-1, 3)
    count = np.bincount(inverse, minlength=len(edges))
    if count.max() > 2:
        raise ValueError("an edge is shared by more than two triangles: the mesh is not a manifold")
    order = np.argsort(inverse, kind="stable")
    owner = order // 3
    start = np.concatenate([[0], np.cumsum(count)])
    edge_cells = np.full((len(edges), 2), -1, np.int64)
    edge_cells[:, 0] = owner[start[:-1]]
    two = count == 2
    edge_cells[two, 1] = owner[start[:-1][two] + 1]
    return edges, cell_edges, edge_cells


def classify_edges(points: np.ndarray, edges: np.ndarray, edge_cells: np.ndarray, cell_grain: np.ndarray,
                   centre: Sequence[float], inner_radius: float, tol: float) -> np.ndarray:
    """Kind of each edge.

    Interior edges: GRAIN_BOUNDARY when the two cells belong to different grains,
    else INTRAGRANULAR. Boundary edges: BOREHOLE when both ends lie on the borehole
    circle (|r - a| < tol), else OUTER.
    """
    kind = np.empty(len(edges), np.int8)
    inner = edge_cells[:, 1] >= 0
    c0, c1 = edge_cells[inner, 0], edge_cells[inner, 1]
    kind[inner] = np.where(cell_grain[c0] != cell_grain[c1], GRAIN_BOUNDARY, INTRAGRANULAR)
    r = np.linalg.norm(points[edges[~inner]] - np.asarray(centre), axis=2)
    on_hole = (np.abs(r - inner_radius) < tol).all(1) if inner_radius > 0 else np.zeros(len(r), bool)
    kind[~inner] = np.where(on_hole, BOREHOLE, OUTER)
    return kind


def angles(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """The three interior angles of every triangle, degrees (c, 3)."""
    xy = points[cells]
    out = np.empty(cells.shape)
    for k in range(3):
        u = xy[:, (k + 1) % 3] - xy[:, k]
        v = xy[:, (k + 2) % 3] - xy[:, k]
        cos = (u * v).sum(1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
        out[:, k] = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    return out


def dual_graph(edge_cells: np.ndarray, ncells: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR adjacency (xadj, adjncy) of cells sharing an edge: the graph METIS partitions."""
    inner = edge_cells[edge_cells[:, 1] >= 0]
    a = np.concatenate([inner[:, 0], inner[:, 1]])
    b = np.concatenate([inner[:, 1], inner[:, 0]])
    order = np.lexsort([b, a])
    a, b = a[order], b[order]
    xadj = np.concatenate([[0], np.cumsum(np.bincount(a, minlength=ncells))])
    return xadj.astype(np.int64), b.astype(np.int64)


def count_bodies(edge_cells: np.ndarray, ncells: int) -> int:
    """Connected bodies of the mesh: components of the cell graph joined through shared edges."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    inner = edge_cells[edge_cells[:, 1] >= 0]
    graph = coo_matrix((np.ones(len(inner)), (inner[:, 0], inner[:, 1])), shape=(ncells, ncells))
    return int(connected_components(graph, directed=False)[0])


def point_in_triangles(tri: np.ndarray, p: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Which triangles (n, 3, 2) contain the point p, boundary included (to 1e-12), and p's
    barycentric coordinates in each (n, 3): p = sum_i lam_i x_i, lam = (1 - l1 - l2, l1, l2)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    l1 = ((p[0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (p[1] - a[:, 1])) / det
    l2 = ((b[:, 0] - a[:, 0]) * (p[1] - a[:, 1]) - (p[0] - a[:, 0]) * (b[:, 1] - a[:, 1])) / det
    inside = (l1 >= -1e-12) & (l2 >= -1e-12) & (l1 + l2 <= 1 + 1e-12)
    return inside, np.stack([1 - l1 - l2, l1, l2], axis=1)
