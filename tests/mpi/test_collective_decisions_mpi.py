"""Run under `mpirun -n 2`: what every rank must decide alike is decided from global values.

Two elastic blocks meet head-on, bonded inside by cohesive edges; apart from them lies a
lone triangle at rest, a body without interior edges. The partition gives rank 1 the lone
triangle only: it owns no cohesive edge, holds no ghost and has no contact pair. Whether
contact runs, whether the frames have a cohesive grid, whether the zones are counted:
each is a collective path, and a rank deciding from its own empty share would leave the
other waiting in a reduction (or a parallel HDF5 call) for ever. The run must finish, and
give the serial run's results.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from pfdem import partition  # noqa: E402
from pfdem.mesh import Mesh  # noqa: E402
from pfdem.mesh.topology import classify_edges, edges_of  # noqa: E402
from pfdem.output.compare import field_differences, history_differences  # noqa: E402
from tests.fragments import block_mesh, block_scene, simulate  # noqa: E402

comm = MPI.COMM_WORLD
H = 0.25e-3


def blocks_and_a_lone_triangle():
    """The two blocks of the contact tests and a lone triangle 2 mm above them (the last cell)."""
    m = block_mesh([(0, 0, 2e-3, 1e-3, 0), (2.05e-3, 0, 2e-3, 1e-3, 0)], H)
    points = np.vstack([m.points, [[1e-3, 3e-3], [1.25e-3, 3e-3], [1e-3, 3.25e-3]]])
    n = len(m.points)
    cells = np.vstack([m.cells, [[n, n + 1, n + 2]]])
    grain = np.append(m.cell_grain, 0)
    edges, cell_edges, edge_cells = edges_of(cells)
    kind = classify_edges(points, edges, edge_cells, grain, (0.0, 0.0), 0.0, 1e-12)
    return Mesh(points, cells, grain, m.grain_mineral, m.materials, edges, cell_edges, edge_cells, kind)


def test_a_rank_that_owns_no_cohesive_edge_takes_every_collective_path_with_the_others(monkeypatch):
    assert comm.size == 2
    mesh = blocks_and_a_lone_triangle() if comm.rank == 0 else None
    lone = len(mesh.cells) - 1 if comm.rank == 0 else None
    monkeypatch.setattr(partition, "metis_parts", lambda mesh, n: (np.arange(len(mesh.cells)) == lone).astype(np.int64))
    scene = block_scene((1e-3, 0.5e-3), 6e-6, ["output.every=3e-6"])
    work = Path(comm.bcast(tempfile.mkdtemp() if comm.rank == 0 else None))
    (work / "2").mkdir(exist_ok=True)

    def approach(X, C):
        return np.where(X[:, :1] < 2.025e-3, 5.0, -5.0) * [1.0, 0.0] * (C[:, 1:] < 2e-3)

    sim = simulate(mesh, scene, work / "2", initial_velocity=approach)
    assert sim.model.edges.count == 0 if comm.rank == 1 else sim.model.edges.count > 0
    assert sim.contact.on and sim.contact.enabled  # on both ranks
    figures = sim.figures()  # the fracture and zone figures: collective
    problems = None
    if comm.rank == 0:  # the serial run on rank 0 alone; its verdict is shared, so no rank waits on a failure
        (work / "1").mkdir()
        alone = simulate(mesh, scene, work / "1", comm=MPI.COMM_SELF, initial_velocity=approach)
        problems = history_differences(work / "1", work / "2", other_ranks=True)
        problems += field_differences(work / "1", work / "2", other_ranks=True)
        serial = alone.figures()
        if figures["zones"] != serial["zones"] or figures["fracture"]["broken"] != serial["fracture"]["broken"]:
            problems.append("the fracture figures differ")
        if not figures["contact"]["max_candidate_pairs"] > 0:
            problems.append("no contact pair")
    assert comm.bcast(problems, root=0) == []
