"""Run under `mpirun -n 2`: contact's search decisions are taken together.

Each step the ranks reduce three flags with the borehole area (Simulation.step_reduction):
whether any rank's candidate list must be rebuilt, whether any rank's free-edge masks
changed, and whether any rank searches fast cells again. So every rank rebuilds at the
same steps, and a face that breaks on one rank reaches the ghost copies of its cell on the
other, while steps with no change anywhere send no masks.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from pfdem.mesh import build_mesh  # noqa: E402
from pfdem.partition import distribute  # noqa: E402
from pfdem.scene import load_scene  # noqa: E402
from pfdem.solver.contact import Contact  # noqa: E402
from pfdem.solver.stepper import Simulation  # noqa: E402
from tests.fragments import simulate  # noqa: E402

comm = MPI.COMM_WORLD
COARSE = ["geometry.h_outer=1.2e-3", "output.every=0"]


def search_step(sim, u):
    """One step's search as the time loop makes it: local needs, the reduction, the update."""
    needs = sim.contact.local_needs(u)
    _, needs = sim.step_reduction(u, needs)
    sim.update_contact(u, *needs)
    return needs


def masks_by_cell(contact, part):
    """{serial cell id: free-edge mask} of this rank's local cells, gathered on every rank."""
    mine = dict(zip(part.cell_id.tolist(), contact.mask.tolist()))
    return comm.allgather(mine)


def test_a_face_broken_on_one_rank_reaches_the_ghost_copies_on_the_other():
    assert comm.size == 2
    scene = load_scene("paper-baseline", [*COARSE, "explosive.load='none'"])
    mesh = build_mesh(scene) if comm.rank == 0 else None
    part = distribute(mesh, comm, overlap=scene.contact.ghost_layers)
    sim = Simulation(scene, part, comm)
    contact, m = sim.contact, sim.model
    u = np.zeros((m.nnodes, 2))
    assert search_step(sim, u) == (True, True, False)  # the first list, and the first exchange
    assert search_step(sim, u) == (False, False, False)  # nothing changed anywhere: no masks sent
    # Rank 0 alone breaks an edge between two of its own cells that rank 1 holds as ghosts.
    chosen = -1
    if comm.rank == 0:
        both_owned = part.owned[m.edges.cells].all(1)
        on_rank_1 = ((contact.holders[m.edges.cells] >> 1) & 1).astype(bool).all(1)
        chosen = int(np.flatnonzero(both_owned & on_rank_1)[0])
        cells = part.cell_id[m.edges.cells[chosen]].tolist()
        contact.mark_damaged(np.array([chosen]))
    cells = comm.bcast(cells if comm.rank == 0 else None)
    before = masks_by_cell(contact, part)
    assert before[0][cells[0]] != before[1][cells[0]]  # rank 1's ghost copy is stale
    assert search_step(sim, u) == (False, True, False)
    after = masks_by_cell(contact, part)
    shared = set(after[0]) & set(after[1])
    assert set(cells) <= shared
    assert all(after[0][c] == after[1][c] for c in shared)
    assert after[1][cells[0]] == before[0][cells[0]] != before[1][cells[0]]


def test_every_rank_rebuilds_its_candidate_list_at_the_same_steps(monkeypatch):
    """The shattering ring to 4 us: each rank's list goes stale at its own steps; the reduced
    decision rebuilds both lists whenever either is stale."""
    assert comm.size == 2
    calls, rebuilt = [0], []
    update, rebuild = Contact.update, Contact._rebuild

    def counted_update(self, *args):
        calls[0] += 1
        return update(self, *args)

    def recorded_rebuild(self, u):
        rebuilt.append(calls[0])
        return rebuild(self, u)

    monkeypatch.setattr(Contact, "update", counted_update)
    monkeypatch.setattr(Contact, "_rebuild", recorded_rebuild)
    scene = load_scene("paper-baseline", ["t_end=4e-6", *COARSE])
    mesh = build_mesh(scene) if comm.rank == 0 else None
    out = Path(comm.bcast(tempfile.mkdtemp() if comm.rank == 0 else None))
    sim = simulate(mesh, scene, out)
    assert sim.contact.on and len(rebuilt) > 5
    steps = comm.allgather(rebuilt)
    assert steps[0] == steps[1]
