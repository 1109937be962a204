"""Ghost-node exchange through a PETSc star forest of node values.

Intrinsic model: 6 values on every cell (its three own nodes, node 3c + k of local cell c);
model "none": 2 values on every vertex. The DMPlex point star forest says which local cells
(or vertices) are ghosts and which point of which rank owns each. From it we build, once, a
star forest whose leaves are the ghosts' values in the model's (nnodes, 2) array and whose
roots are the owners' values in theirs. Each step one broadcast over it overwrites the ghost
rows in place: only ghost values travel, owned rows are neither copied nor touched. A serial
run skips all of it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from mpi4py import MPI
    from petsc4py import PETSc

    from pfdem.parallel import PointForest
    from pfdem.partition import Partition


def value_star_forest(points: PointForest, comm: MPI.Comm, start: int, end: int,
                      per_point: int) -> tuple[PETSc.SF, np.ndarray]:
    """A star forest over per-point value arrays: the points [start, end) of a stratum carry
    ``per_point`` values each, stored point by point from index 0 (point p at (p - start) *
    per_point). Leaves: the ghost points' values; roots: their owners' (found by
    broadcasting each owned point's position in its stratum over the point star forest
    ``points``, a :class:`~pfdem.parallel.PointForest`, as strata may start at different points
    on different ranks)."""
    from petsc4py import PETSc

    root = np.full(points.size, -1, np.int64)
    root[start:end] = np.arange(end - start)
    leaf = points.broadcast(root)
    leaves, owners = points.leaves, points.owners
    mine = (leaves >= start) & (leaves < end)
    ghost = leaves[mine] - start  # position in this rank's stratum
    owner_rank = owners[mine, 0]
    owner_pos = leaf[leaves[mine]]  # position in the owner's stratum
    k = np.arange(per_point)
    local = (per_point * ghost[:, None] + k).ravel()
    remote_values = np.stack([np.repeat(owner_rank, per_point), (per_point * owner_pos[:, None] + k).ravel()], axis=1)
    sf = PETSc.SF().create(comm=comm)
    sf.setGraph(per_point * (end - start), local.astype(PETSc.IntType), remote_values.ravel().astype(PETSc.IntType))
    sf.setUp()
    return sf, local


class GhostExchange:
    """Refreshes the ghost rows of a (nnodes, 2) array of node values on ``part``: one node per
    vertex, or with ``corners`` one per cell corner (three per cell, in cell order)."""

    def __init__(self, part: Partition, corners: bool, nnodes: int, comm: MPI.Comm):
        self.comm = comm
        self.active = comm.size > 1
        if not self.active:
            return
        dm = part.dm
        if corners:
            (start, end), per_point = dm.getHeightStratum(0), 6
        else:
            (start, end), per_point = dm.getDepthStratum(0), 2
        if per_point * (end - start) != 2 * nnodes:
            raise RuntimeError("the node values do not match the mesh's points")
        self.sf, self.ghost_values = value_star_forest(part.points, comm, start, end, per_point)
        from mpi4py import MPI

        self.double, self.replace = MPI.DOUBLE, MPI.REPLACE

    def refresh(self, values: np.ndarray) -> None:
        """Overwrite the ghost rows of ``values`` (nnodes, 2, C-contiguous) with their owners' values."""
        if not self.active:
            return
        flat = values.reshape(-1)  # doubles, one star-forest leaf each: no derived type to make per step
        self.sf.bcastBegin(self.double, flat, flat, self.replace)
        self.sf.bcastEnd(self.double, flat, flat, self.replace)
