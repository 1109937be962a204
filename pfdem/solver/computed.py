"""The cells and edges the force passes run over, and the nodes the drift and the kick move.

Every cell and edge of the rank, or those the active set has reached
(:mod:`pfdem.solver.active`): the lists grow as cells wake, merged in the order of the model's
own lists (cells: ``bulk_cells``; edges: the order they are stored in), so that a pass over
them visits memory front to back; released edges leave them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pfdem.solver.kernels.arrays import corner_nodes, merge_sorted, select

if TYPE_CHECKING:
    from pfdem.solver.edges import CohesiveEdges
    from pfdem.solver.nodes import Nodes


def merged(now: np.ndarray, now_rank: np.ndarray, added: np.ndarray, rank: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``now`` (ordered by ``rank``, whose values at ``now`` are ``now_rank``) with the distinct
    ``added`` not in it inserted in that order, those of negative rank left out; and the ranks."""
    added = added[rank[added] >= 0]
    r = rank[added]
    order = np.argsort(r, kind="stable")
    return merge_sorted(now, now_rank, added[order], r[order])


class ComputeSet:
    """The cells and edges the force passes run over, and the nodes the drift and the kick move:
    every cell and edge of the rank, or those the active set has reached. Each list keeps the
    order of the model's own (cells: ``bulk_cells``; edges: the order they are stored in)."""

    def __init__(self, nodes: Nodes, edges: CohesiveEdges):
        self.nodes, self.coh = nodes, edges
        self.only(nodes.bulk_cells, None)

    def only(self, cells: np.ndarray, edges: np.ndarray | None) -> None:
        """Restrict the force passes to these cells (of bulk_cells, in its order), these edges
        (a mask over all edges; None: all) and the drift and kick to these cells' nodes. Edges
        that have left the cohesive kernel stay out."""
        self.cells = cells
        self._cells_rank = self.nodes.cell_rank[cells]
        self._edge_mask = edges
        self.edges_left()
        self._moving = None

    def more(self, cells: np.ndarray, edges: np.ndarray) -> None:
        """Grow the lists by these cells (ghosts left out) and these edges (made to act since; their
        mask already says so; released ones left out), merged in in their orders."""
        self.cells, self._cells_rank = merged(self.cells, self._cells_rank, cells, self.nodes.cell_rank)
        if self.nodes.corners and len(edges):
            self.edges, self._edges_rank = merged(self.edges, self._edges_rank, edges, self.coh.kernel_rank)
        self._moving = None

    def edges_left(self) -> None:
        """The edge list anew from the edges still in the cohesive kernel (after a release)."""
        coh = self.coh
        self.edges = coh.in_kernel if self._edge_mask is None else select(coh.in_kernel, self._edge_mask)
        self._edges_rank = coh.kernel_rank[self.edges]

    @property
    def all_cells(self) -> bool:
        return len(self.cells) == len(self.nodes.bulk_cells)

    @property
    def moving(self) -> np.ndarray:
        """The nodes that may move: those of the computed cells (all advanced nodes when all
        are). Formed when first asked for after a change of the cells: the fused cell pass
        drifts and kicks its cells' nodes itself and needs no list."""
        if self._moving is None:
            n = self.nodes
            if self.all_cells:
                self._moving = n.advanced
            elif n.corners:
                self._moving = corner_nodes(self.cells)
            else:
                nodes = np.unique(n.cell_nodes[self.cells])
                self._moving = nodes[n.is_advanced[nodes]]
        return self._moving
