"""The active set: only the cells and edges that the stress wave has reached are computed.

A node at rest (u = 0 and v = 0 to the last bit) feels no force unless a neighbour moves:
the bulk force of a cell is zero when all its nodes are at rest (``kernels.first_piola``
gives exactly zero stress for a zero displacement gradient) and a cohesive edge's force is
zero when all its four nodes are. One step of central differences therefore moves the
boundary of the moving region by at most one cell. Call a cell *live* when one of its nodes
moves. Then, exactly:

* intrinsic mesh (a node per cell corner): an edge can act only if one of its two cells is
  live, and a cell can have a nonzero nodal force only if it, or a neighbour across an edge,
  is live. The edge pass runs over the edges of live cells, the cell pass over the live
  cells and their neighbours (the *active* cells);
* continuous mesh (``interfaces.model = "none"``, shared vertices): a cell can act only if it
  is live, and a vertex starts moving only through the cells around it. The cell pass runs
  over the live cells.

Every step, the cells that could have started moving are tested: the active cells not yet
live (intrinsic), the neighbours of live cells (continuous), and every ghost cell not yet
live (the other rank moves those). The sources start live: the cells on the borehole wall
(the load), cells with an initial velocity; contact activates every cell of a candidate pair
when the list is rebuilt. A body force moves everything, so the set is then not used.
Skipped work is exactly zero work: the results are identical to the last bit with the set on
or off (tests/test_active_set.py), and once every local cell is live the set switches itself
off. This is in effect an exact active set grown each step by the wave's reach, where the
reach is that of the discrete scheme, not the physical wave front.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from pfdem.mesh.topology import dual_graph
from pfdem.solver.kernels.arrays import FAST, select

if TYPE_CHECKING:
    from mpi4py import MPI

    from pfdem.partition import Partition
    from pfdem.solver.model import Model


@njit(**FAST)
def wake(test: np.ndarray, cell_nodes: np.ndarray, u: np.ndarray, v: np.ndarray, live: np.ndarray, active: np.ndarray,
         tested: np.ndarray, nbr_ptr: np.ndarray, nbr: np.ndarray, edge_ptr: np.ndarray, edge_of: np.ndarray,
         edge_on: np.ndarray, intrinsic: bool, is_ghost: np.ndarray, grown: np.ndarray, count: np.ndarray) -> int:
    """Mark live every tested cell with a moving node and grow the sets around it; returns how
    many cells became live."""
    woke = 0
    for c in test:
        if live[c]:
            continue
        moving = False
        for i in range(cell_nodes.shape[1]):
            n = cell_nodes[c, i]
            if u[n, 0] != 0.0 or u[n, 1] != 0.0 or v[n, 0] != 0.0 or v[n, 1] != 0.0:
                moving = True
        if moving:
            woke += 1
            mark_live(c, live, active, tested, nbr_ptr, nbr, edge_ptr, edge_of, edge_on, intrinsic, is_ghost, grown,
                      count)
    return woke


@njit(inline="always", **FAST)
def _record(flag, x, grown, count, row):
    """Set flag[x], and if it was not set, append x to row ``row`` of ``grown``."""
    if not flag[x]:
        flag[x] = True
        grown[row, count[row]] = x
        count[row] += 1


@njit(**FAST)
def mark_live(c: int, live: np.ndarray, active: np.ndarray, tested: np.ndarray, nbr_ptr: np.ndarray, nbr: np.ndarray,
              edge_ptr: np.ndarray, edge_of: np.ndarray, edge_on: np.ndarray, intrinsic: bool, is_ghost: np.ndarray,
              grown: np.ndarray, count: np.ndarray) -> None:
    """Cell c is live: it and (intrinsic) its neighbours become active, its edges act, and the
    neighbours are tested from now on. What changed is appended to ``grown`` (rows: cells
    made active, cells to test, edges made to act; ``count`` how many of each), each cell
    and edge at most once over the run."""
    live[c] = True
    _record(active, c, grown, count, 0)
    for j in range(edge_ptr[c], edge_ptr[c + 1]):
        _record(edge_on, edge_of[j], grown, count, 2)
    for j in range(nbr_ptr[c], nbr_ptr[c + 1]):
        d = nbr[j]
        if intrinsic:
            _record(active, d, grown, count, 0)
        if not live[d]:
            if is_ghost[d]:  # ghosts are tested until live anyway: not listed
                tested[d] = True
            else:
                _record(tested, d, grown, count, 1)


@njit(**FAST)
def mark_all_live(cells: np.ndarray, live: np.ndarray, active: np.ndarray, tested: np.ndarray, nbr_ptr: np.ndarray,
                  nbr: np.ndarray, edge_ptr: np.ndarray, edge_of: np.ndarray, edge_on: np.ndarray, intrinsic: bool,
                  is_ghost: np.ndarray, grown: np.ndarray, count: np.ndarray) -> int:
    """mark_live for each of these cells not yet live; returns how many became live."""
    woke = 0
    for c in cells:
        if not live[c]:
            woke += 1
            mark_live(c, live, active, tested, nbr_ptr, nbr, edge_ptr, edge_of, edge_on, intrinsic, is_ghost, grown,
                      count)
    return woke


@njit(**FAST)
def waiting_cells(tested: np.ndarray, live: np.ndarray, is_ghost: np.ndarray) -> tuple[np.ndarray, int]:
    """The cells to test next step: tested (or ghost) and not yet live; and how many are live."""
    out = np.empty(len(live), np.int64)
    k = 0
    nlive = 0
    for c in range(len(live)):
        if live[c]:
            nlive += 1
        elif tested[c] or is_ghost[c]:
            out[k] = c
            k += 1
    return out[:k], nlive


@njit(inline="always", **FAST)
def _keep_not_live(cells, live, out, k):
    """Append the cells not yet live to out[k:]; returns the new length."""
    for c in cells:
        if not live[c]:
            out[k] = c
            k += 1
    return k


@njit(**FAST)
def still_waiting(test: np.ndarray, added: np.ndarray, live: np.ndarray) -> np.ndarray:
    """The cells of ``test`` and then of ``added`` not yet live."""
    out = np.empty(len(test) + len(added), np.int64)
    k = _keep_not_live(test, live, out, 0)
    return out[:_keep_not_live(added, live, out, k)]


class ActiveSet:
    """The live and active cells of one rank, and the model's force passes restricted to them."""

    def __init__(self, model: Model, part: Partition, enabled: bool):
        m = self.model = model
        ncell = len(part.cell_id)
        self.on = enabled and ncell > 0
        self.skipped_cell_steps = 0  # cell passes not computed (owned cells), for summary.json
        if not self.on:
            return
        self.intrinsic = m.corners
        if m.corners:
            coh = m.edges
            cells_edges = np.concatenate([coh.cells[:, 0], coh.cells[:, 1]])
            edge_ids = np.concatenate([np.arange(coh.count), np.arange(coh.count)])
            order = np.argsort(cells_edges, kind="stable")
            self.edge_ptr = np.zeros(ncell + 1, np.int64)
            np.cumsum(np.bincount(cells_edges, minlength=ncell), out=self.edge_ptr[1:])
            self.edge_of = edge_ids[order].astype(np.int32)
            # Cells across a cohesive edge: the dual graph of the local cells.
            self.nbr_ptr, nbr = dual_graph(coh.cells, ncell)
            self.nbr = nbr.astype(np.int32)
        else:
            # Cells sharing a vertex: the pattern of C C^T, C the cell-vertex incidence.
            from scipy.sparse import csr_matrix

            nodes = m.cell_nodes
            inc = csr_matrix((np.ones(nodes.size), (np.repeat(np.arange(ncell), 3), nodes.ravel())),
                             shape=(ncell, m.nnodes))
            adj = (inc @ inc.T).tocsr()
            adj.sort_indices()
            self.nbr_ptr, self.nbr = adj.indptr.astype(np.int64), adj.indices.astype(np.int32)
            self.edge_ptr = np.zeros(ncell + 1, np.int64)
            self.edge_of = np.zeros(0, np.int32)
        self.live = np.zeros(ncell, bool)
        self.active = np.zeros(ncell, bool)
        self.tested = np.zeros(ncell, bool)
        self.edge_on = np.zeros(m.edges.count, bool)
        self.is_ghost = ~part.owned
        self.ncell = ncell
        # What the last marks changed (cells made active, cells to test, edges made to act).
        self.grown = np.empty((3, max(ncell, m.edges.count, 1)), np.int32)
        self.count = np.zeros(3, np.int64)
        self.nlive = 0
        self.test = None
        self._apply()

    def _marks(self):
        return (self.live, self.active, self.tested, self.nbr_ptr, self.nbr, self.edge_ptr, self.edge_of,
                self.edge_on, self.intrinsic, self.is_ghost, self.grown, self.count)

    def sources(self, cells: np.ndarray) -> None:
        """These cells move from the start (or may at any moment: contact candidates)."""
        if not self.on:
            return
        cells = np.asarray(cells, np.int64)
        woke = mark_all_live(cells, *self._marks())
        if woke:
            self.nlive += woke
            self._apply()

    def update(self, u: np.ndarray, v: np.ndarray) -> None:
        """Wake the tested cells that started moving (after the drift and the ghost exchange)."""
        if not self.on:
            return
        woke = wake(self.test, self.model.cell_nodes, u, v, *self._marks())
        if woke:
            self.nlive += woke
            self._apply()

    def count_skipped(self) -> None:
        if self.on:
            self.skipped_cell_steps += len(self.model.bulk_cells) - len(self.model.computed.cells)

    def figures(self, comm: MPI.Comm, cells: int, steps: int) -> dict:
        """summary.json ``active_set`` (collective): whether it was asked for, and the cell passes it
        skipped (cells at rest) as a share of cells x (steps + 1) force evaluations."""
        skipped = comm.allreduce(self.skipped_cell_steps)
        return {"enabled": self.model.scene.solver.active_set, "skipped_cell_steps_fraction":
                skipped / max(cells * (steps + 1), 1)}

    def _apply(self) -> None:
        """Hand the model its cells, edges and nodes, and list the cells to test next step: the
        first time from the masks, then by merging in what the marks since have added."""
        m = self.model
        if self.nlive == self.ncell:  # every local cell moves: compute everything from now on
            m.computed.only(m.bulk_cells, None)
            self.on = False
            return
        n_cells, n_tested, n_edges = self.count
        self.count[:] = 0
        if self.test is None:
            # The other rank may move any ghost: ghosts are tested until live.
            self.test, self.nlive = waiting_cells(self.tested, self.live, self.is_ghost)
            keep = self.active if self.intrinsic else self.live
            m.computed.only(select(m.bulk_cells, keep), self.edge_on if self.intrinsic else None)
            return
        self.test = still_waiting(self.test, self.grown[1, :n_tested], self.live)
        # Continuous mesh: a cell is made active only as it becomes live, so the added cells
        # are the computed ones in both kinds of mesh.
        m.computed.more(self.grown[0, :n_cells], self.grown[2, :n_edges])
