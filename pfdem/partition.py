"""The mesh as a PETSc DMPlex, partitioned (METIS by default) and distributed with ghosts.

Rank 0 builds the serial :class:`~pfdem.mesh.Mesh` (gmsh is serial) and the DMPlex
from it; the cell dual graph goes to METIS (pymetis), whose parts enter PETSc
through the shell partitioner, and ``DMPlex.distribute(overlap=k)`` moves cells,
edges, vertices and labels to their ranks with k layers of ghost cells (layer one: all
cells that share a vertex with an owned cell, so every cohesive edge of an owned cell
has both its cells on the rank; each further layer adds the cells sharing a vertex
with the last). Contact asks for ``contact.ghost_layers`` (default 4) so that
fragments can move across the partition boundary and still meet on one rank.

Labels on the DMPlex (the solver's cohesive faces and boundaries):

* ``grain``, ``mineral`` on cells;
* ``interface`` on interior edges: 0 intragranular, 1 grain boundary;
* ``boundary`` on boundary edges: 2 borehole wall, 3 outer boundary.

Per local point, the migration star forest also carries the point's serial
number (``cell_id``/``edge_id``), so that results on any number of ranks can be
compared cell by cell and edge by edge.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pfdem.errors import SceneError
from pfdem.mesh import Mesh
from pfdem.mesh.topology import GRAIN_BOUNDARY, INTRAGRANULAR, count_bodies, dual_graph
from pfdem.parallel import PointForest, broadcast

if TYPE_CHECKING:
    from types import ModuleType

    from mpi4py import MPI
    from petsc4py import PETSc

PARTITIONERS = ("metis", "ptscotch", "simple")


def petsc() -> ModuleType:
    from petsc4py import PETSc

    return PETSc


def metis_parts(mesh: Mesh, nparts: int) -> np.ndarray:
    """METIS k-way partition of the cell dual graph (cells adjacent through an edge)."""
    import pymetis

    xadj, adjncy = dual_graph(mesh.edge_cells, len(mesh.cells))
    if hasattr(pymetis, "CSRAdjacency"):  # pymetis >= 2025
        _, parts = pymetis.part_graph(nparts, adjacency=pymetis.CSRAdjacency(xadj, adjncy))
    else:
        _, parts = pymetis.part_graph(nparts, xadj=xadj, adjncy=adjncy)
    return np.asarray(parts, dtype=np.int64)


def serial_plex(mesh: Mesh | None, comm: MPI.Comm) -> tuple:
    """The DMPlex of the whole mesh on rank 0 (empty elsewhere), with labels.

    Returns the DM and, on rank 0, the DMPlex point number of every mesh edge.
    """
    PETSc = petsc()
    if comm.rank == 0:
        cells, coords = mesh.cells.astype(PETSc.IntType), mesh.points
    else:
        cells, coords = np.zeros((0, 3), PETSc.IntType), np.zeros((0, 2))
    dm = PETSc.DMPlex().createFromCellList(2, cells, coords, interpolate=True, comm=comm)
    dm.setName("mesh")
    for name in ("grain", "mineral", "interface", "boundary"):
        dm.createLabel(name)
    edge_point = None
    if comm.rank == 0:
        # Triangle c has cone (edges v0v1, v1v2, v2v0), the order of mesh.cell_edges[c].
        edge_point = np.empty(len(mesh.edges), np.int64)
        cone = np.array([dm.getCone(c) for c in range(len(mesh.cells))], np.int64)
        edge_point[mesh.cell_edges.ravel()] = cone.ravel()
        set_label(dm, "grain", np.arange(len(mesh.cells)), mesh.cell_grain)
        set_label(dm, "mineral", np.arange(len(mesh.cells)), mesh.cell_mineral)
        inner = np.isin(mesh.edge_kind, (INTRAGRANULAR, GRAIN_BOUNDARY))
        set_label(dm, "interface", edge_point[inner], mesh.edge_kind[inner])
        set_label(dm, "boundary", edge_point[~inner], mesh.edge_kind[~inner])
    return dm, edge_point


def set_label(dm: PETSc.DMPlex, name: str, points: np.ndarray, values: np.ndarray) -> None:
    PETSc = petsc()
    label = dm.getLabel(name)
    for v in np.unique(values):
        label.setStratumIS(int(v), PETSc.IS().createGeneral(np.sort(points[values == v]).astype(PETSc.IntType),
                                                            comm=PETSc.COMM_SELF))


@dataclass
class Partition:
    """One rank's share of the distributed mesh.

    Local cells are DMPlex points ``0 .. ncells-1``. ``cell_xy[c]`` holds the three
    vertex coordinates of local cell c (per-cell nodes, the FDEM layout); ``owned``
    marks the cells this rank steps (the others are ghosts).
    """

    dm: object
    comm: object
    cell_id: np.ndarray
    cell_grain: np.ndarray
    cell_mineral: np.ndarray
    cell_xy: np.ndarray
    owned: np.ndarray
    edge_id: np.ndarray
    edge_kind: np.ndarray
    edge_cut: int
    materials: list[str]
    #: Connected bodies of the whole mesh (contact acts between bodies from the start).
    bodies: int = 1
    #: Serial vertex ids of each local cell (c, 3) and of each local edge (e, 2); the
    #: serial ids of an edge's cells (e, 2; -1 on the boundary); edge and vertex ownership.
    cell_vertices: np.ndarray = None
    edge_vertices: np.ndarray = None
    edge_cells: np.ndarray = None
    edge_owned: np.ndarray = None
    vertex_id: np.ndarray = None
    vertex_owned: np.ndarray = None
    vertex_xy: np.ndarray = None
    #: The point star forest (ghost points, their owners, and moves of per-point values).
    points: PointForest = None

    def drop_plex(self) -> None:
        """Destroy the DMPlex (collective). The solver reads it only while it builds its model
        and exchanges, which keep what they need (the point star forest holds its own
        reference); a run then drops it: about 160 bytes per cell at 200,000 cells."""
        if self.dm is not None:
            self.dm.destroy()
            self.dm = None

    @property
    def owned_cells(self) -> np.ndarray:
        return np.flatnonzero(self.owned)

    def local_cells(self, serial: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Local indices of the cells with these serial ids, and whether each is on this rank."""
        order = np.argsort(self.cell_id)
        pos = np.minimum(np.searchsorted(self.cell_id, serial, sorter=order), len(order) - 1)
        local = order[pos]
        return local, self.cell_id[local] == serial


def distribute(mesh: Mesh | None, comm: MPI.Comm, partitioner: str = "metis", overlap: int = 1) -> Partition:
    """Build, partition and distribute the DMPlex with ``overlap`` layers of ghost cells;
    ``mesh`` is needed on rank 0 only."""
    PETSc = petsc()
    if partitioner not in PARTITIONERS:
        raise SceneError(f"--partitioner = \"{partitioner}\": expected one of {', '.join(PARTITIONERS)}")
    dm, edge_point = serial_plex(mesh, comm)
    payload_int, payload_xy = point_payload(dm, mesh, edge_point, comm)
    if comm.size > 1:
        part = dm.getPartitioner()
        if partitioner == "metis":
            part.setType(PETSc.Partitioner.Type.SHELL)
            if comm.rank == 0:
                parts = metis_parts(mesh, comm.size)
                sizes = np.bincount(parts, minlength=comm.size).astype(PETSc.IntType)
                points = np.argsort(parts, kind="stable").astype(PETSc.IntType)
            else:
                sizes, points = np.zeros(comm.size, PETSc.IntType), np.zeros(0, PETSc.IntType)
            part.setShellPartition(comm.size, sizes, points)
        else:
            kinds = PETSc.Partitioner.Type
            part.setType(kinds.PTSCOTCH if partitioner == "ptscotch" else kinds.SIMPLE)
        migration = dm.distribute(overlap=overlap)
        payload_int, payload_xy = migrate(migration, dm, payload_int, payload_xy)
    dm.setOptionsPrefix("pfdem_")
    dm.viewFromOptions("-dm_view")  # e.g. pfdem mesh SCENE -o OUT -- -pfdem_dm_view
    cstart, cend = dm.getHeightStratum(0)
    estart, eend = dm.getHeightStratum(1)
    vstart, vend = dm.getDepthStratum(0)
    points = PointForest(dm, comm)
    owned = points.owned(cstart, cend)
    cells = slice(cstart, cend)
    edges = slice(estart, eend)
    materials = comm.bcast(mesh.materials if comm.rank == 0 else None, root=0)
    bodies = comm.bcast(count_bodies(mesh.edge_cells, len(mesh.cells)) if comm.rank == 0 else None, root=0)
    part = Partition(
        dm=dm,
        comm=comm,
        cell_id=payload_int[cells, 0].copy(),
        cell_grain=payload_int[cells, 1].copy(),
        cell_mineral=payload_int[cells, 2].copy(),
        cell_xy=payload_xy[cells].reshape(-1, 3, 2).copy(),
        owned=owned,
        edge_id=payload_int[edges, 0].copy(),
        edge_kind=payload_int[edges, 1].copy(),
        edge_cut=0,
        materials=materials,
        bodies=bodies,
        cell_vertices=payload_int[cells, 3:6].copy(),
        edge_vertices=payload_int[edges, 2:4].copy(),
        edge_cells=payload_int[edges, 4:6].copy(),
        edge_owned=points.owned(estart, eend),
        vertex_id=payload_int[vstart:vend, 0].copy(),
        vertex_owned=points.owned(vstart, vend),
        vertex_xy=dm.getCoordinatesLocal().getArray().reshape(-1, 2).copy(),
        points=points,
    )
    if comm.size > 1:
        part.edge_cut = count_edge_cut(part, comm)
    return part


#: Columns of the integer payload per DMPlex point. Cells: (id, grain, mineral, v0, v1, v2, -1);
#: edges: (id, kind, va, vb, c0, c1 (-1 on the boundary), -1); vertices: (id, -1, ...). Ids are serial.
PAYLOAD_COLUMNS = 7


def point_payload(dm: PETSc.DMPlex, mesh: Mesh | None, edge_point: np.ndarray | None,
                  comm: MPI.Comm) -> tuple[np.ndarray, np.ndarray]:
    """Per DMPlex point on rank 0: the integer payload above and each cell's 3 vertex coordinates."""
    pstart, pend = dm.getChart()
    ints = np.full((pend - pstart, PAYLOAD_COLUMNS), -1, np.int32)
    xy = np.zeros((pend - pstart, 6))
    if comm.rank == 0:
        n = len(mesh.cells)
        vstart, _ = dm.getDepthStratum(0)
        ints[:n, 0] = np.arange(n)
        ints[:n, 1] = mesh.cell_grain
        ints[:n, 2] = mesh.cell_mineral
        ints[:n, 3:6] = mesh.cells
        xy[:n] = mesh.points[mesh.cells].reshape(n, 6)
        ints[edge_point, 0] = np.arange(len(mesh.edges))
        ints[edge_point, 1] = mesh.edge_kind
        ints[edge_point, 2:4] = mesh.edges
        ints[edge_point, 4:6] = mesh.edge_cells
        ints[vstart : vstart + len(mesh.points), 0] = np.arange(len(mesh.points))
    return ints, xy


def migrate(sf: PETSc.SF, dm: PETSc.DMPlex, ints: np.ndarray, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Move per-point data along the migration star forest (roots: serial points on rank 0)."""
    pstart, pend = dm.getChart()
    new_ints = np.full((pend - pstart, ints.shape[1]), -1, np.int32)
    new_xy = np.zeros((pend - pstart, xy.shape[1]))
    broadcast(sf, ints, new_ints)
    broadcast(sf, xy, new_xy)
    return new_ints, new_xy


def count_edge_cut(part: Partition, comm: MPI.Comm) -> int:
    """Interior edges whose two cells are owned by different ranks (each counted once, by the
    edge's owner; both cells of an owned edge are local through the overlap)."""
    from mpi4py import MPI

    sel = part.edge_owned & (part.edge_cells[:, 1] >= 0)
    cells, found = part.local_cells(part.edge_cells[sel])
    if not found.all():
        raise RuntimeError("an owned edge has a cell outside the ghost layer")
    local = int((part.owned[cells[:, 0]] != part.owned[cells[:, 1]]).sum())
    return comm.allreduce(local, op=MPI.SUM)
