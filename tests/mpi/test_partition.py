"""Run under `mpirun -n 2`: the distributed DMPlex keeps every cell, label and coordinate.

Each check reduces over all ranks before asserting, so every rank reaches the
same verdict and a failure cannot leave the other rank waiting.
"""

import numpy as np
from mpi4py import MPI

from pfdem.mesh import build_mesh
from pfdem.partition import distribute
from pfdem.scene import load_scene

comm = MPI.COMM_WORLD


def distributed(partitioner="metis"):
    scene = load_scene("paper-baseline")
    mesh = build_mesh(scene) if comm.rank == 0 else None
    return comm.bcast(mesh, root=0), distribute(mesh if comm.rank == 0 else None, comm, partitioner)


def test_runs_on_two_ranks():
    assert comm.size == 2, "this suite is meant for mpirun -n 2"


def test_every_cell_owned_exactly_once_and_balanced():
    mesh, part = distributed()
    owned = part.cell_id[part.owned]
    counts = np.bincount(owned, minlength=len(mesh.cells))
    counts = comm.allreduce(counts, op=MPI.SUM)
    assert (counts == 1).all()
    n = comm.allgather(len(owned))
    assert max(n) <= 1.1 * len(mesh.cells) / comm.size
    assert comm.allreduce(int((~part.owned).sum()), op=MPI.MIN) > 0  # a ghost layer on every rank


def test_cells_keep_their_grain_mineral_and_coordinates():
    mesh, part = distributed()
    ids = part.cell_id
    ok = (np.array_equal(part.cell_grain, mesh.cell_grain[ids])
          and np.array_equal(part.cell_mineral, mesh.cell_mineral[ids])
          and np.array_equal(part.cell_xy, mesh.points[mesh.cells[ids]]))
    assert comm.allreduce(ok, op=MPI.LAND)


def test_edge_kinds_and_labels_travel_with_the_edges():
    mesh, part = distributed()
    ok = np.array_equal(part.edge_kind, mesh.edge_kind[part.edge_id])
    label = part.dm.getLabel("interface")
    estart, _ = part.dm.getHeightStratum(1)
    gb = np.asarray(label.getStratumIS(1).getIndices()) - estart
    ok = ok and (part.edge_kind[gb] == 1).all()
    assert comm.allreduce(bool(ok), op=MPI.LAND)


def test_every_cohesive_edge_of_an_owned_cell_has_both_cells_local():
    mesh, part = distributed()
    local = set(part.cell_id.tolist())
    owned = part.cell_id[part.owned]
    edges = np.unique(mesh.cell_edges[owned].ravel())
    pairs = mesh.edge_cells[edges]
    pairs = pairs[pairs[:, 1] >= 0]
    ok = all(int(a) in local and int(b) in local for a, b in pairs)
    assert comm.allreduce(ok, op=MPI.LAND)
