"""Run under `mpirun -n 2`: the work the loop saves changes no bit on two ranks either.

The fused cell pass against the separate passes: the ghost exchange follows the drift the
fused pass makes, and the deferred drift of an output step is decided from global
quantities, so both ranks take the same path. Contact's skipping of pairs known to be
apart against evaluating every candidate: each rank decides from its own copy of the
pair's two cells, which the ghost exchange keeps equal. Contact's fast cells searched again
against full rebuilds: each rank searches its own.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from pfdem.mesh import build_mesh  # noqa: E402
from pfdem.scene import load_scene  # noqa: E402
from pfdem.solver.contact import Contact  # noqa: E402
from pfdem.solver.stepper import Simulation  # noqa: E402
from tests.fragments import twin_runs  # noqa: E402

comm = MPI.COMM_WORLD


def same_both_ways(monkeypatch, owner, switch, t_end, mesh_keys=("geometry.h_outer=1.2e-3",)):
    """Run a breaking ring (coarse unless ``mesh_keys`` say otherwise) with ``owner.switch`` on and
    off; assert every output and field agrees to the last bit on every rank, and return the two
    simulations (on, off)."""
    assert comm.size == 2
    work = Path(comm.bcast(tempfile.mkdtemp() if comm.rank == 0 else None))
    scene = load_scene("paper-baseline", [f"t_end={t_end}", *mesh_keys, "output.every=0.5e-6"])
    mesh = build_mesh(scene) if comm.rank == 0 else None
    runs = twin_runs(work, mesh, scene, lambda on: monkeypatch.setattr(owner, switch, on))
    (a, on), (b, off) = runs[True], runs[False]
    same = np.array_equal(on.u, off.u) and np.array_equal(on.v, off.v)
    same = same and np.array_equal(on.model.edges.damage, off.model.edges.damage)
    assert comm.allreduce(int(same), op=MPI.MIN) == 1
    broke = comm.allreduce(int((on.model.edges.damage >= 1).sum()))
    assert broke > 50 and comm.allreduce(int(on.contact.on), op=MPI.MIN) == 1
    if comm.rank == 0:
        for name in ("energy.csv", "gauges.csv", "load.csv"):
            assert (a / name).read_bytes() == (b / name).read_bytes(), name
    return on, off


def test_the_fused_cell_pass_changes_no_bit_on_two_ranks(monkeypatch):
    fused, separate = same_both_ways(monkeypatch, Simulation, "fuse_cell_pass", 1.5e-6)
    assert fused.f_int is None and separate.f_int is not None


def test_skipping_contact_pairs_apart_changes_no_bit_on_two_ranks(monkeypatch):
    skipping, every = same_both_ways(monkeypatch, Contact, "skip_apart", 3e-6)
    assert comm.allreduce(skipping.contact.skipped) > 0 and comm.allreduce(every.contact.skipped) == 0


def test_searching_fast_cells_again_changes_no_bit_on_two_ranks(monkeypatch):
    """The paper baseline's mesh to 8 us, where a few cells outrun half the search margin."""
    again, rebuilt = same_both_ways(monkeypatch, Contact, "refresh_fast_cells", 8e-6, mesh_keys=())
    assert comm.allreduce(again.contact.refreshes) > 0 and comm.allreduce(rebuilt.contact.refreshes) == 0
