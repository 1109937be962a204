"""Contact candidate search: a uniform grid of bins (cell lists, NBS-style), linear in the
number of free nodes and contact cells.

Every contact cell (a triangle with a free edge) is entered into the bins its bounding
box, grown by the search margin, overlaps; each free node then looks only at the cells
of its own bin. The bin size is the mean grown box (a box covers a few bins; the bins
stay about one cell each on a graded mesh). A pair (node, cell) is a candidate when the
node lies in the grown box of a cell other than its own. The list stays complete while no node has
moved more than half the margin since it was found (two objects approach by at most twice
that): a cell that moves further is searched again on its own
(:meth:`pfdem.solver.contact.Contact.update`), and the whole list is rebuilt when too many
have been.
"""

from __future__ import annotations

import numpy as np
from numba import njit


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
def _box_bins(lo, hi, ids):
    """A uniform grid over boxes [lo, hi] (one row per box), bins of the mean box's size, and
    the CSR table of the boxes each bin meets (count, prefix sum, fill), listed by ``ids``:
    (x0, y0, size, nx, ny, start, members). At least one box."""
    nc = len(lo)
    size = 0.0
    for j in range(nc):
        size += max(hi[j, 0] - lo[j, 0], hi[j, 1] - lo[j, 1])
    size /= nc
    x0, y0 = lo[:, 0].min(), lo[:, 1].min()
    nx = int((hi[:, 0].max() - x0) / size) + 1
    ny = int((hi[:, 1].max() - y0) / size) + 1
    start = np.zeros(nx * ny + 1, np.int64)
    for j in range(nc):
        for by in range(int((lo[j, 1] - y0) / size), int((hi[j, 1] - y0) / size) + 1):
            for bx in range(int((lo[j, 0] - x0) / size), int((hi[j, 0] - x0) / size) + 1):
                start[by * nx + bx + 1] += 1
    for b in range(nx * ny):
        start[b + 1] += start[b]
    fill = start[:-1].copy()
    members = np.empty(start[-1], ids.dtype)  # a layer's cells are int32: 4 bytes a bin entry
    for j in range(nc):
        for by in range(int((lo[j, 1] - y0) / size), int((hi[j, 1] - y0) / size) + 1):
            for bx in range(int((lo[j, 0] - x0) / size), int((hi[j, 0] - x0) / size) + 1):
                members[fill[by * nx + bx]] = ids[j]
                fill[by * nx + bx] += 1
    return x0, y0, size, nx, ny, start, members


@njit(cache=True)
def pair_key(ca: int, cb: int, cell_id: np.ndarray, owned: np.ndarray, span: int) -> int:
    """The key of the unordered pair of local cells (ca, cb): i_lo span + i_hi of their serial
    ids, the lower first (a list sorted by keys is in serial order, alike on every rank), or -1
    when this rank owns neither cell."""
    if not (owned[ca] or owned[cb]):
        return -1
    ia, ib = np.int64(cell_id[ca]), np.int64(cell_id[cb])
    return min(ia, ib) * span + max(ia, ib)


@njit(cache=True)
def _search(x, node_list, node_cell, cell_list, cell_nodes, margin, cells, cell_id, owned, span):
    """The bins' walk of :func:`candidate_pairs`; with ``span`` > 0 it writes the pairs' keys
    instead (:func:`candidate_keys`)."""
    nc, nn = len(cell_list), len(node_list)
    first = np.empty(0, np.int64)
    second = np.empty(0, np.int64)
    if nc == 0 or nn == 0:
        return first, second
    lo, hi = _boxes(x, cell_list, cell_nodes, margin)
    x0, y0, size, nx, ny, start, members = _box_bins(lo, hi, np.arange(nc))
    # Two passes over the nodes: count the pairs, then write them.
    total = 0
    for write in range(2):
        if write:
            first = np.empty(total, np.int64)
            second = np.empty(0 if span else total, np.int64)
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
                    if span:
                        key = pair_key(cells[node_cell[i]], cells[cell_list[j]], cell_id, owned, span)
                        if key < 0:
                            continue
                        if write:
                            first[total] = key
                    elif write:
                        first[total] = i
                        second[total] = j
                    total += 1
    return first, second


@njit(cache=True)
def candidate_pairs(x: np.ndarray, node_list: np.ndarray, node_cell: np.ndarray, cell_list: np.ndarray,
                    cell_nodes: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Candidate (node, cell) pairs as two arrays of entries into node_list and cell_list."""
    none = np.zeros(0, np.int64)
    return _search(x, node_list, node_cell, cell_list, cell_nodes, margin, none, none, np.zeros(0, np.bool_), 0)


@njit(cache=True)
def candidate_keys(x: np.ndarray, node_list: np.ndarray, node_cell: np.ndarray, cell_list: np.ndarray,
                   cell_nodes: np.ndarray, margin: float, cells: np.ndarray, cell_id: np.ndarray, owned: np.ndarray,
                   span: int) -> np.ndarray:
    """The candidates of :func:`candidate_pairs` as the :func:`pair_key` of their two local cells
    (``cells[node_cell[i]]`` and ``cells[cell_list[j]]``), with a cell this rank owns, one key
    per (node, cell) found (repeats included, unsorted): one array of 8 bytes per candidate
    rather than the pairs' two and the temporaries of keying them (a rebuild's peak memory)."""
    return _search(x, node_list, node_cell, cell_list, cell_nodes, margin, cells, cell_id, owned, span)[0]


@njit(cache=True)
def pair_keys(a: np.ndarray, b: np.ndarray, cell_id: np.ndarray, owned: np.ndarray, span: int) -> np.ndarray:
    """The :func:`pair_key` of each pair of local cells (a[k], b[k]) with a cell this rank owns."""
    keys = np.empty(len(a), np.int64)
    n = 0
    for k in range(len(a)):
        key = pair_key(a[k], b[k], cell_id, owned, span)
        if key >= 0:
            keys[n] = key
            n += 1
    return keys[:n].copy()


@njit(cache=True)
def cells_of_keys(key: np.ndarray, span: int, sorted_id: np.ndarray,
                  order: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two local cells of each :func:`pair_key` (``key`` ascending): those with the serial ids
    key // span and key % span, found in ``sorted_id`` (the local cells' serial ids, ascending;
    ``order[k]``: the local cell of ``sorted_id[k]``). The first ids ascend with the keys and are
    met in one pass; the second are found by binary search. Every id must be a local cell's."""
    a = np.empty(len(key), np.int32)
    b = np.empty(len(key), np.int32)
    p = 0
    for k in range(len(key)):
        ia, ib = key[k] // span, key[k] % span
        while sorted_id[p] < ia:
            p += 1
        a[k] = order[p]
        b[k] = order[np.searchsorted(sorted_id, ib)]
    return a, b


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
def track_moves(u: np.ndarray, u_built: np.ndarray, u_last: np.ndarray, nodes: np.ndarray, limit: float,
                moved: np.ndarray, path: np.ndarray) -> tuple[float, np.ndarray]:
    """The step's account of the layer's moves. For each cell c of the layer (``nodes`` holds
    its three nodes 3c + i in turn; ``u_built`` their u when c was last searched, ``u_last``
    at the last call):

    - d_c = max_i |u[3c + i] - u_built[3c + i]|, its move since it was searched, left in
      ``moved[c]``;
    - path[c] += max(s_c, 2^-50 path[c]) with s_c = max_i |u[3c + i] - u_last[3c + i]| when a
      node's u changed (a move too small to square counts 1e-150): a bound on the length of
      the path any point of the triangle has travelled, which grows whenever it moves; then
      ``u_last`` takes u.

    Returns the largest d_c of the cells with d_c <= ``limit``, and the cells with d_c >
    ``limit`` (the fast ones)."""
    ncell = len(nodes) // 3
    fast = np.empty(ncell, np.int64)
    nfast = 0
    worst = 0.0
    for j in range(ncell):
        most = 0.0
        step = 0.0
        changed = False
        for k in range(3 * j, 3 * j + 3):
            i = nodes[k]
            ux, uy = u[i, 0], u[i, 1]
            dx, dy = ux - u_built[k, 0], uy - u_built[k, 1]
            most = max(most, dx * dx + dy * dy)
            sx, sy = ux - u_last[k, 0], uy - u_last[k, 1]
            if sx != 0.0 or sy != 0.0:
                changed = True
                step = max(step, sx * sx + sy * sy)
                u_last[k, 0], u_last[k, 1] = ux, uy
        c = nodes[3 * j] // 3
        d = np.sqrt(most)
        moved[c] = d
        if changed:
            path[c] += max(np.sqrt(max(step, 1e-300)), path[c] * 2.0 ** -50)
        if d > limit:
            fast[nfast] = c
            nfast += 1
        else:
            worst = max(worst, d)
    return worst, fast[:nfast]


def brute_force_pairs(x: np.ndarray, node_list: np.ndarray, node_cell: np.ndarray, cell_list: np.ndarray,
                      cell_nodes: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The same candidate set by testing every pair (numpy; the reference the tests compare with)."""
    xy = x[cell_nodes[cell_list]]
    lo, hi = xy.min(1) - margin, xy.max(1) + margin
    p = x[node_list]
    inside = ((p[:, None, :] >= lo[None]) & (p[:, None, :] <= hi[None])).all(2)
    inside &= node_cell[:, None] != cell_list[None, :]
    return np.nonzero(inside)


class LayerBins:
    """The surface layer of the last build, binned once for the searches that extend its list.

    Each cell of the layer is entered into the bins its box at the build, grown by ``grow``,
    overlaps; each of its nodes into the bin of its position at the build. Until the next
    build no node of the layer moves more than half the search margin m from there (the list
    is rebuilt first), so with ``grow`` = 3 m a cell whose box now, grown by a margin up to
    2 m, contains a point is found in that point's bin, and a node now inside a box grown by
    M was at the build inside that box grown by M plus its move: :func:`layer_pairs` looks
    up only the bins of the cells that join the layer, not the whole layer.
    """

    def __init__(self, X: np.ndarray, u: np.ndarray, cell_nodes: np.ndarray, layer: np.ndarray, grow: float):
        (self.origin, self.size, self.shape, self.cell_start, self.cell_members, self.node_start,
         self.node_members) = _bin_layer(X, u, cell_nodes, layer, grow)

    def pairs(self, X: np.ndarray, u: np.ndarray, cell_nodes: np.ndarray, cells: np.ndarray, margin: float,
              move: float) -> tuple[np.ndarray, np.ndarray]:
        """The candidate (node's cell, cell) pairs between these cells (not in the binned layer)
        and the binned layer at the margin ``margin``, in both directions (a node of one of these
        in a binned cell's grown box, a binned node in one of these' grown box); ``move``: how
        far a binned node has moved at most since the build."""
        return layer_pairs(X, u, cell_nodes, cells, margin, move, self.origin, self.size, self.shape,
                           self.cell_start, self.cell_members, self.node_start, self.node_members)


@njit(cache=True)
def _bin_layer(X, u, cell_nodes, layer, grow):
    """The CSR bin tables of :class:`LayerBins` (:func:`_box_bins` over the layer's grown boxes):
    cells listed by their local number, nodes as 3 c + i (corner i of cell c) in the bin of
    their place."""
    if len(layer) == 0:
        empty = np.zeros(0, layer.dtype)
        return np.zeros(2), 1.0, np.ones(2, np.int64), np.zeros(2, np.int64), empty, np.zeros(2, np.int64), empty
    lo = np.empty((len(layer), 2))
    hi = np.empty((len(layer), 2))
    for j in range(len(layer)):
        lo[j, 0], lo[j, 1], hi[j, 0], hi[j, 1] = _grown_box(X, u, cell_nodes, layer[j], grow)
    x0, y0, size, nx, ny, cell_start, cell_members = _box_bins(lo, hi, layer)
    # Each node in the bin of its place (inside its cell's grown box, so inside the grid).
    node_bin = np.empty(3 * len(layer), np.int64)
    for j in range(len(layer)):
        for i in range(3):
            n = cell_nodes[layer[j], i]
            bx = min(nx - 1, int((X[n, 0] + u[n, 0] - x0) / size))
            by = min(ny - 1, int((X[n, 1] + u[n, 1] - y0) / size))
            node_bin[3 * j + i] = by * nx + bx
    node_start = np.zeros(nx * ny + 1, np.int64)
    for b in node_bin:
        node_start[b + 1] += 1
    for b in range(nx * ny):
        node_start[b + 1] += node_start[b]
    fill = node_start[:-1].copy()
    node_members = np.empty(3 * len(layer), layer.dtype)
    for k in range(3 * len(layer)):
        b = node_bin[k]
        node_members[fill[b]] = 3 * layer[k // 3] + k % 3
        fill[b] += 1
    return np.array([x0, y0]), size, np.array([nx, ny]), cell_start, cell_members, node_start, node_members


@njit(cache=True)
def _grown_box(X, u, cell_nodes, c, margin):
    """Cell c's box at X + u grown by ``margin``: (x_lo, y_lo, x_hi, y_hi)."""
    n0, n1, n2 = cell_nodes[c, 0], cell_nodes[c, 1], cell_nodes[c, 2]
    ax, bx, cx = X[n0, 0] + u[n0, 0], X[n1, 0] + u[n1, 0], X[n2, 0] + u[n2, 0]
    ay, by, cy = X[n0, 1] + u[n0, 1], X[n1, 1] + u[n1, 1], X[n2, 1] + u[n2, 1]
    return min(ax, bx, cx) - margin, min(ay, by, cy) - margin, max(ax, bx, cx) + margin, max(ay, by, cy) + margin


@njit(cache=True)
def layer_pairs(X: np.ndarray, u: np.ndarray, cell_nodes: np.ndarray, cells: np.ndarray, margin: float, move: float,
                origin: np.ndarray, size: float, shape: np.ndarray, cell_start: np.ndarray, cell_members: np.ndarray,
                node_start: np.ndarray, node_members: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`LayerBins.pairs`: for each of ``cells``, its nodes looked up in the bins of the
    binned cells, and the binned nodes of the bins its box grown by margin + move overlaps; the
    same test as :func:`candidate_pairs` (a node inside a cell's box grown by ``margin``, at
    the current positions X + u, of a cell other than its own). Pairs as (node's cell, cell)."""
    x0, y0, nx, ny = origin[0], origin[1], shape[0], shape[1]
    first = np.empty(0, np.int64)
    second = np.empty(0, np.int64)
    total = 0
    for write in range(2):
        if write:
            first = np.empty(total, np.int64)
            second = np.empty(total, np.int64)
            total = 0
        for c in cells:
            # Its nodes in the binned cells' grown boxes.
            for i in range(3):
                n = cell_nodes[c, i]
                px, py = X[n, 0] + u[n, 0], X[n, 1] + u[n, 1]
                if not (px >= x0 and py >= y0):
                    continue
                bx, by = int((px - x0) / size), int((py - y0) / size)
                if bx >= nx or by >= ny:
                    continue
                b = by * nx + bx
                for m in range(cell_start[b], cell_start[b + 1]):
                    j = cell_members[m]
                    if j == c:
                        continue
                    lo_x, lo_y, hi_x, hi_y = _grown_box(X, u, cell_nodes, j, margin)
                    if lo_x <= px <= hi_x and lo_y <= py <= hi_y:
                        if write:
                            first[total] = c
                            second[total] = j
                        total += 1
            # The binned nodes in its grown box: where they were at the build, within ``move`` of it.
            lo_x, lo_y, hi_x, hi_y = _grown_box(X, u, cell_nodes, c, margin)
            reach = move + 1e-9 * size
            bx0 = int((lo_x - reach - x0) / size) if lo_x - reach > x0 else 0
            by0 = int((lo_y - reach - y0) / size) if lo_y - reach > y0 else 0
            if not (hi_x + reach >= x0 and hi_y + reach >= y0):
                continue
            bx1 = min(nx - 1, int((hi_x + reach - x0) / size))
            by1 = min(ny - 1, int((hi_y + reach - y0) / size))
            for by in range(by0, by1 + 1):
                for bx in range(bx0, bx1 + 1):
                    b = by * nx + bx
                    for m in range(node_start[b], node_start[b + 1]):
                        k = node_members[m]
                        j = k // 3
                        if j == c:
                            continue
                        n = cell_nodes[j, k - 3 * j]
                        px, py = X[n, 0] + u[n, 0], X[n, 1] + u[n, 1]
                        if lo_x <= px <= hi_x and lo_y <= py <= hi_y:
                            if write:
                                first[total] = j
                                second[total] = c
                            total += 1
    return first, second
