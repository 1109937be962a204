"""Vertex groups of the extrinsic model: the corners of a vertex that move as one node.

On a mesh with a node per cell corner, the cells around a vertex (its star) that are still
connected to each other through intact (welded) edges form one group: one mass, one force
sum, one acceleration, so that before any edge is cut the mesh is the continuum of
``interfaces.model = "none"``. Cutting an edge relabels the stars of its two vertices
(:func:`pfdem.solver.kernels.extrinsic.relabel`): each connected set of cells keeps or gets
its own group. The corners of a group have moved together until then, so splitting it
copies their common velocity: momentum and kinetic energy are unchanged.

An interior vertex whose fan is cut once stays one group (the cells are still connected the
other way round); it takes a second cut at the vertex to free two groups. A vertex on the
boundary (an open fan) splits at the first cut.

Each rank keeps the stars of its local vertices, their corners in the serial order of their
cells. The stars of the vertices of owned cells are complete (the ghost layer holds every cell
that shares a vertex with an owned cell), and a group's force sum reads the forces of its
ghost corners, received from their owners (:class:`pfdem.solver.exchange.GhostExchange`): the
sums, and so the accelerations, are the same to the bit on any number of ranks.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pfdem.solver.kernels import extrinsic as kernels

if TYPE_CHECKING:
    from pfdem.partition import Partition
    from pfdem.solver.edges import CohesiveEdges
    from pfdem.solver.exchange import GhostExchange
    from pfdem.solver.nodes import Nodes


class VertexGroups:
    """The stars of a rank's vertices and their groups (module docstring)."""

    def __init__(self, part: Partition, nodes: Nodes, edges: CohesiveEdges, corner_mass: np.ndarray):
        """``corner_mass``: rho A / 3 of every local corner, ghosts' too (the model's masses are
        those of the nodes it advances only)."""
        self.nodes, self.edges = nodes, edges
        self.mass = corner_mass
        #: The ghost exchange of the node values (set by the simulation once it has one).
        self.exchange: GhostExchange | None = None
        vertex = part.cell_vertices.ravel()  # the serial vertex of node 3c + k
        order = np.lexsort((np.repeat(part.cell_id, 3), vertex))
        sorted_vertex = vertex[order]
        first = np.flatnonzero(np.r_[True, sorted_vertex[1:] != sorted_vertex[:-1]])
        #: The serial ids of the local vertices, one star each.
        self.vertex = sorted_vertex[first]
        self.star_ptr = np.r_[first, len(order)].astype(np.int64)
        self.star_node = order.astype(np.int64)  # node 3c + k: the corner itself
        self.star_cell = (order // 3).astype(np.int64)
        self.label = np.zeros(len(order), np.int64)
        self.star_of_node = np.empty(len(order), np.int64)
        self.star_of_node[order] = np.repeat(np.arange(len(first)), np.diff(self.star_ptr))
        #: The stars with a node this rank advances: the only ones whose accelerations it forms.
        self.advancing = np.unique(self.star_of_node[nodes.advanced])
        # The edges at each star's vertex (both cells local: every edge of a complete star is).
        stars = np.searchsorted(self.vertex, edges.vertices.ravel())
        ids = np.repeat(np.arange(edges.count), 2)
        by_star = np.argsort(stars, kind="stable")
        self.star_edge = ids[by_star].astype(np.int64)
        self.edge_ptr = np.searchsorted(stars[by_star], np.arange(len(first) + 1)).astype(np.int64)
        self.edge_stars = stars.reshape(-1, 2)
        self.relabel(np.arange(len(first)))

    def relabel(self, stars: np.ndarray) -> None:
        """The groups of these stars anew from the edges' welded flags."""
        kernels.relabel(np.asarray(stars, np.int64), self.star_ptr, self.star_cell, self.label, self.edge_ptr,
                        self.star_edge, self.edges.cells, self.edges.welded)

    def cut(self, edges: np.ndarray) -> None:
        """These edges have been cut (no longer welded): regroup the stars at their vertices."""
        self.relabel(np.unique(self.edge_stars[edges]))

    def accelerations(self, f: np.ndarray) -> None:
        """f := the acceleration of each advanced node's group, F_g / M_g, from the forces f on
        the nodes (complete on the owners' nodes; the ghosts' are received first, over
        :attr:`exchange`, which the simulation sets)."""
        self.exchange.refresh(f)
        kernels.group_accelerations(self.advancing, self.star_ptr, self.star_node, self.label, f, self.mass,
                                    self.nodes.is_advanced)

    def group_count(self, star: int) -> int:
        """How many groups (distinct nodes) the star of local vertex index ``star`` has."""
        lo, hi = self.star_ptr[star], self.star_ptr[star + 1]
        return int(self.label[lo:hi].max()) + 1 if hi > lo else 0

    def groups_at(self, vertex: int) -> int:
        """How many nodes the serial vertex has now (its star's groups)."""
        return self.group_count(int(np.searchsorted(self.vertex, vertex)))
