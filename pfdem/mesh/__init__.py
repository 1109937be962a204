"""The mesh: grains cut to the specimen, triangulated by gmsh, edges classified.

:func:`build_mesh` runs on one rank and returns a :class:`Mesh` of plain numpy
arrays; :mod:`pfdem.partition` turns it into a distributed PETSc DMPlex.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pfdem.mesh import topology
from pfdem.mesh.topology import BOREHOLE, GRAIN_BOUNDARY, INTRAGRANULAR, OUTER

if TYPE_CHECKING:
    from pfdem.scene.schema import Scene


@dataclass
class Mesh:
    """A conforming triangle mesh of a polycrystalline specimen (SI units).

    ``cells`` are ccw vertex triples; ``edges`` sorted vertex pairs with their one or
    two cells in ``edge_cells`` (-1 for none) and their kind in ``edge_kind``
    (:data:`~pfdem.mesh.topology.INTRAGRANULAR`, ``GRAIN_BOUNDARY``, ``BOREHOLE``,
    ``OUTER``). ``grain_mineral[g]`` indexes ``materials``.
    """

    points: np.ndarray
    cells: np.ndarray
    cell_grain: np.ndarray
    grain_mineral: np.ndarray
    materials: list[str]
    edges: np.ndarray
    cell_edges: np.ndarray
    edge_cells: np.ndarray
    edge_kind: np.ndarray
    #: Grains per material of the whole tessellated box, before the cut to the specimen.
    box_grains: dict | None = None

    @property
    def cell_mineral(self) -> np.ndarray:
        return self.grain_mineral[self.cell_grain]

    def edge_lengths(self) -> np.ndarray:
        return np.linalg.norm(self.points[self.edges[:, 0]] - self.points[self.edges[:, 1]], axis=1)

    def cell_areas(self) -> np.ndarray:
        from pfdem.mesh.gmsh_mesh import signed_areas

        return signed_areas(self.points, self.cells)

    def count(self, kind: int) -> int:
        return int((self.edge_kind == kind).sum())

    def grains_per_material(self) -> dict[str, int]:
        present = np.unique(self.cell_grain)
        counts = np.bincount(self.grain_mineral[present], minlength=len(self.materials))
        return {name: int(n) for name, n in zip(self.materials, counts)}


def build_mesh(scene: Scene) -> Mesh:
    """Scene -> grains -> pieces inside the specimen -> triangles -> classified edges."""
    from pfdem.mesh.gmsh_mesh import mesh_pieces
    from pfdem.microstructure import make_microstructure
    from pfdem.microstructure.specimen import boundary_circles, cut

    tess = make_microstructure(scene)
    g = scene.geometry
    pieces = cut(tess.vertices, tess.grains, g)
    points, cells, owner = mesh_pieces(pieces, g, boundary_circles(g))
    order, points, cells = topology.spatial_order(points, cells)
    owner = owner[order]
    piece_grain = np.array([p.grain for p in pieces])
    # Renumber grains to those present in the specimen, in order of first appearance.
    present, cell_grain = np.unique(piece_grain[owner], return_inverse=True)
    grain_mineral = tess.mineral[present].astype(np.int32)
    if scene.microstructure.kind == "homogeneous":
        materials = ["homogeneous"]
    else:
        materials = [m.name for m in scene.minerals]
    edges, cell_edges, edge_cells = topology.edges_of(cells)
    kind = topology.classify_edges(points, edges, edge_cells, cell_grain, g.center, g.inner_radius, 1e-6 * g.h_inner)
    box = np.bincount(tess.mineral, minlength=len(materials))
    return Mesh(points, cells, cell_grain.astype(np.int32), grain_mineral, materials, edges, cell_edges, edge_cells,
                kind, box_grains={name: int(n) for name, n in zip(materials, box)})


__all__ = ["Mesh", "build_mesh", "INTRAGRANULAR", "GRAIN_BOUNDARY", "BOREHOLE", "OUTER"]
