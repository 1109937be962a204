"""The nodes of one rank: where they are, which cells they belong to, who advances them.

Cohesive edges (``interfaces.model = "intrinsic"`` or ``"extrinsic"``): every triangle has its
own three nodes, node ``3c + k`` at vertex k of local cell c, and a rank advances the nodes of
its owned cells. A continuous mesh (``"none"``): the nodes are the mesh's vertices, shared by
their cells, and a rank advances its owned vertices; its cells are computed in serial order,
so that each vertex sums its cells' forces in the same order on any number of ranks.
The lumped mass of a node is sum rho A / 3 over the computed cells that hold it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from pfdem.partition import Partition


class Nodes:
    """The node layout of one rank (module docstring)."""

    def __init__(self, part: Partition, corners: bool, density: np.ndarray, area: np.ndarray):
        """``corners``: a node per cell corner (cohesive edges), else per vertex; ``density`` and
        ``area``: of every local cell."""
        #: Whether the nodes are the cells' corners (a mesh with cohesive edges).
        self.corners = corners
        self.cell_vertices = part.cell_vertices
        ncell = len(part.cell_id)
        owned_cells = np.flatnonzero(part.owned)
        if corners:
            self.cell_nodes = np.arange(3 * ncell).reshape(ncell, 3)
            self.X = part.cell_xy.reshape(-1, 2)  # the partition's corners themselves (read only)
            #: The cells whose forces this rank computes, in the order it computes them.
            self.bulk_cells = owned_cells
            self.advanced = self.cell_nodes[owned_cells].ravel()
        else:
            order = np.argsort(part.vertex_id)
            self.cell_nodes = order[np.searchsorted(part.vertex_id, part.cell_vertices, sorter=order)]
            self.X = part.vertex_xy.copy()
            self.bulk_cells = np.argsort(part.cell_id, kind="stable")  # serial order: rank-independent sums
            self.advanced = np.flatnonzero(part.vertex_owned)
        #: Whether each local node is one this rank advances.
        self.is_advanced = np.zeros(len(self.X), bool)
        self.is_advanced[self.advanced] = True
        self.count = len(self.X)
        cells = self.bulk_cells
        self.mass = np.bincount(self.cell_nodes[cells].ravel(), np.repeat(density[cells] * area[cells] / 3, 3),
                                minlength=self.count)
        #: Each cell's position in bulk_cells (-1: not computed here, a ghost).
        self.cell_rank = np.full(ncell, -1, np.int32)
        self.cell_rank[cells] = np.arange(len(cells))

    def local_vertex(self, cells: np.ndarray, vertex: np.ndarray) -> np.ndarray:
        """Which of its three vertices (0, 1, 2) each cell has at the given serial vertex."""
        return np.argmax(self.cell_vertices[cells] == vertex[:, None], axis=1)

    def node_of(self, cells: np.ndarray, vertex: np.ndarray) -> np.ndarray:
        """The node of each cell at the given serial vertex."""
        return self.cell_nodes[cells, self.local_vertex(cells, vertex)]
