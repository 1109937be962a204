"""The borehole wall of one rank: where the explosive's pressure acts, and the gas volume's area.

The wall edges are the borehole edges of local cells, each as (node a, node b) in its cell's
counter-clockwise order, so that they run clockwise around the hole. A node per cell corner
(intrinsic) advances only on its owned cell, so only owned cells' edges load it; on a
continuous mesh every local edge may load an owned vertex. Each rank counts the work on the
nodes it advances and the area of its owned cells' edges: global sums count each once.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pfdem.mesh.topology import BOREHOLE
from pfdem.solver.kernels import borehole as kernels

if TYPE_CHECKING:
    from collections.abc import Sequence

    from pfdem.partition import Partition
    from pfdem.solver.nodes import Nodes


class BoreholeWall:
    """The wall edges of one rank and their pressure, work and area (module docstring)."""

    def __init__(self, part: Partition, nodes: Nodes):
        hole = np.flatnonzero(part.edge_kind == BOREHOLE)
        cells, here = part.local_cells(part.edge_cells[hole, 0])
        hole, cells = hole[here], cells[here]
        order = np.argsort(part.edge_id[hole], kind="stable")
        hole, cells = hole[order], cells[order]
        ka = nodes.local_vertex(cells, part.edge_vertices[hole, 0])
        kb = nodes.local_vertex(cells, part.edge_vertices[hole, 1])
        ccw = (kb - ka) % 3 == 1
        first = np.where(ccw, ka, kb)
        second = np.where(ccw, kb, ka)
        wall = np.stack([nodes.cell_nodes[cells, first], nodes.cell_nodes[cells, second]], axis=1)
        counted = part.owned[cells]
        loads = counted if nodes.corners else np.ones(len(cells), bool)
        self.X = nodes.X
        self.cell_nodes = nodes.cell_nodes
        self.nodes = wall[loads]
        self.counted = nodes.is_advanced[self.nodes]  # whose work this rank counts
        # The gas volume is the polygon through the wall nodes: the wall edges a->b and, once the
        # wall has cracked, the gaps from each edge's b to the next edge's a (of zero length while
        # the wall is intact). The next edge is the one whose a sits at b's vertex; its cell shares
        # that vertex, so it is local (the overlap holds every cell sharing a vertex).
        first_v = part.cell_vertices[cells, first]
        second_v = part.cell_vertices[cells, second]
        nxt = np.zeros(0, np.int64)
        if counted.any():
            by_first = np.argsort(first_v)
            pos = np.minimum(np.searchsorted(first_v, second_v[counted], sorter=by_first), len(by_first) - 1)
            nxt = by_first[pos]
            if not (first_v[nxt] == second_v[counted]).all():
                raise RuntimeError("a borehole wall edge has no local neighbour along the wall")
        gaps = np.stack([wall[counted, 1], wall[nxt, 0]], axis=1)
        self.area_nodes = np.concatenate([wall[counted], gaps]).astype(np.int64)
        self.area_counted = np.ones(len(self.area_nodes), bool)

    def loaded_cells(self) -> np.ndarray:
        """The local cells with a node on the loaded wall."""
        return np.flatnonzero(np.isin(self.cell_nodes, self.nodes).any(1))

    def area_units(self, u: np.ndarray, centre: Sequence[float], unit: float) -> tuple[int, int]:
        """This rank's share of the hole's area from the current wall, in integer units of ``unit``,
        as the (high, low) int64 sums of :func:`pfdem.solver.kernels.borehole.hole_area_units`:
        the area is (high 2^32 + low) unit.

        The wall edges run clockwise around the hole, so the area is -1/2 sum (x_a y_b - x_b y_a)
        with coordinates about the centre.
        """
        hi, lo = kernels.hole_area_units(u, self.X, self.area_nodes, self.area_counted, centre[0], centre[1], unit)
        return int(hi), int(lo)

    def pressure_forces(self, u: np.ndarray, p: float, f: np.ndarray) -> np.ndarray:
        """Add the pressure p on the current wall to f: each edge node gets -p (L/2) n_out =
        -(p/2) (dy, -dx). Returns those forces per (wall edge, node), (n, 2, 2), for the work."""
        ext = np.zeros((len(self.nodes), 2, 2))
        if len(self.nodes) and p != 0.0:
            kernels.wall_pressure(u, self.X, self.nodes, p, f, ext)
        return ext

    def work(self, ext_old: np.ndarray, ext: np.ndarray, du: np.ndarray) -> float:
        """External work of a step on the wall nodes this rank advances, sum (F_n + F_{n+1})/2 . du."""
        return kernels.wall_work(self.nodes, self.counted, ext_old, ext, du)
