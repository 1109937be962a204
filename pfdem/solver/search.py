"""Contact candidate search: a uniform grid of bins (cell lists, NBS-style), linear in the
number of free nodes and contact cells.

Every contact cell (a triangle with a free edge) is entered into the bins its bounding
box, grown by the search margin, overlaps; each free node then looks only at the cells
of its own bin. The bin size is the mean grown box (a box covers a few bins; the bins
stay about one cell each on a graded mesh). A pair (node, cell) is a candidate when the
node lies in the grown box of a cell other than its own. The list stays complete while no node has
moved more than half the
margin since it was built (two objects approach by at most twice that), so it is
rebuilt only then, or when the set of free edges changes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from collections.abc import Sequence


@njit(cache=True)
def _boxes(x, cell_list, cell_nodes, margin):
    lo = np.empty((len(cell_list), 2))
    hi = np.empty((len(cell_list), 2))
    for j in range(len(cell_list)):
        c = cell_list[j]
        for d in range(2):
            a, b, e = x[cell_nodes[c, 0], d], x[cell_nodes[c, 1], d], x[cell_nodes[c, 2], d]
            lo[j, d] = min(a, b, e) - margin
            hi[j, d] = max(a, b, e) + margin
    return lo, hi


@njit(cache=True)
def candidate_pairs(x: np.ndarray, node_list: np.ndarray, node_cell: np.ndarray, cell_list: np.ndarray,
                    cell_nodes: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Candidate (node, cell) pairs as two arrays of entries into node_list and cell_list."""
    nc, nn = len(cell_list), len(node_list)
    if nc == 0 or nn == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    lo, hi = _boxes(x, cell_list, cell_nodes, margin)
    size = 0.0
    for j in range(nc):
        size += max(hi[j, 0] - lo[j, 0], hi[j, 1] - lo[j, 1])
    size /= nc
    x0, y0 = lo[:, 0].min(), lo[:, 1].min()
    nx = int((hi[:, 0].max() - x0) / size) + 1
    ny = int((hi[:, 1].max() - y0) / size) + 1
    # Bins as a CSR table: count, prefix sum, fill.
    start = np.zeros(nx * ny + 1, np.int64)
    for j in range(nc):
        for by in range(int((lo[j, 1] - y0) / size), int((hi[j, 1] - y0) / size) + 1):
            for bx in range(int((lo[j, 0] - x0) / size), int((hi[j, 0] - x0) / size) + 1):
                start[by * nx + bx + 1] += 1
    for b in range(nx * ny):
        start[b + 1] += start[b]
    fill = start[:-1].copy()
    members = np.empty(start[-1], np.int64)
    for j in range(nc):
        for by in range(int((lo[j, 1] - y0) / size), int((hi[j, 1] - y0) / size) + 1):
            for bx in range(int((lo[j, 0] - x0) / size), int((hi[j, 0] - x0) / size) + 1):
                members[fill[by * nx + bx]] = j
                fill[by * nx + bx] += 1
    # Two passes over the nodes: count the pairs, then write them.
    total = 0
    first = np.empty(0, np.int64)
    second = np.empty(0, np.int64)
    for write in range(2):
        if write:
            first = np.empty(total, np.int64)
            second = np.empty(total, np.int64)
            total = 0
        for i in range(nn):
            px, py = x[node_list[i], 0], x[node_list[i], 1]
            bx, by = int((px - x0) / size), int((py - y0) / size)
            if px < x0 or py < y0 or bx >= nx or by >= ny:
                continue
            b = by * nx + bx
            for m in range(start[b], start[b + 1]):
                j = members[m]
                if (cell_list[j] != node_cell[i] and lo[j, 0] <= px <= hi[j, 0] and lo[j, 1] <= py <= hi[j, 1]):
                    if write:
                        first[total] = i
                        second[total] = j
                    total += 1
    return first, second


@njit(cache=True)
def reaching(x: np.ndarray, cell_nodes: np.ndarray, lo: Sequence[float], hi: Sequence[float],
             margin: float) -> tuple[np.ndarray, np.ndarray]:
    """For the points of the box [lo, hi]: the cells (rows of cell_nodes) whose box grown by
    ``margin`` meets it, and the nodes (rows of x) inside it grown by ``margin``. The cells'
    boxes are :func:`candidate_pairs`' own (:func:`_boxes`), so that no candidate of a point
    of the box, or of a cell inside it, is left out."""
    box_lo, box_hi = _boxes(x, np.arange(len(cell_nodes)), cell_nodes, margin)
    cells = np.empty(len(cell_nodes), np.int64)
    nc = 0
    for c in range(len(cell_nodes)):
        if not (box_hi[c, 0] < lo[0] or box_lo[c, 0] > hi[0] or box_hi[c, 1] < lo[1] or box_lo[c, 1] > hi[1]):
            cells[nc] = c
            nc += 1
    glo0, glo1, ghi0, ghi1 = lo[0] - margin, lo[1] - margin, hi[0] + margin, hi[1] + margin
    nodes = np.empty(len(x), np.int64)
    nn = 0
    for i in range(len(x)):
        if glo0 <= x[i, 0] <= ghi0 and glo1 <= x[i, 1] <= ghi1:
            nodes[nn] = i
            nn += 1
    return cells[:nc], nodes[:nn]


@njit(cache=True)
def positions(X: np.ndarray, u: np.ndarray, cell_nodes: np.ndarray, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nodes of these cells, in order, and their current positions X + u."""
    nodes = np.empty(3 * len(cells), np.int64)
    x = np.empty((3 * len(cells), 2))
    for j in range(len(cells)):
        for i in range(3):
            n = cell_nodes[cells[j], i]
            nodes[3 * j + i] = n
            x[3 * j + i, 0] = X[n, 0] + u[n, 0]
            x[3 * j + i, 1] = X[n, 1] + u[n, 1]
    return nodes, x


@njit(cache=True)
def largest_move(u: np.ndarray, u_built: np.ndarray, nodes: np.ndarray, moved: np.ndarray) -> float:
    """max |u[nodes[k]] - u_built[k]|: how far any of the nodes moved since the last build.
    ``nodes`` holds the three nodes of each cell in turn (node 3c + i of cell c, a mesh with a
    node per cell corner); each cell's own largest move is left in ``moved[c]``, which is 0
    only if none of its nodes' u changed at all (a move too small to square is raised to
    1e-150 there)."""
    worst = 0.0
    for j in range(len(nodes) // 3):
        most = 0.0
        changed = False
        for k in range(3 * j, 3 * j + 3):
            i = nodes[k]
            dx, dy = u[i, 0] - u_built[k, 0], u[i, 1] - u_built[k, 1]
            most = max(most, dx * dx + dy * dy)
            changed = changed or dx != 0.0 or dy != 0.0
        worst = max(worst, most)
        moved[nodes[3 * j] // 3] = np.sqrt(max(most, 1e-300)) if changed else 0.0
    return np.sqrt(worst)


def brute_force_pairs(x: np.ndarray, node_list: np.ndarray, node_cell: np.ndarray, cell_list: np.ndarray,
                      cell_nodes: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The same candidate set by testing every pair (numpy; the reference the tests compare with)."""
    xy = x[cell_nodes[cell_list]]
    lo, hi = xy.min(1) - margin, xy.max(1) + margin
    p = x[node_list]
    inside = ((p[:, None, :] >= lo[None]) & (p[:, None, :] <= hi[None])).all(2)
    inside &= node_cell[:, None] != cell_list[None, :]
    return np.nonzero(inside)
