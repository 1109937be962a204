"""Run under `mpirun -n 2`: the fused cell pass is the separate passes on two ranks too.

The ghost exchange follows the drift the fused pass makes, and the deferred drift of an
output step is decided from global quantities, so both ranks take the same path.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from pfdem.mesh import build_mesh  # noqa: E402
from pfdem.scene import load_scene  # noqa: E402
from pfdem.solver.stepper import Simulation  # noqa: E402
from tests.fragments import twin_runs  # noqa: E402

comm = MPI.COMM_WORLD


def test_the_fused_cell_pass_changes_no_bit_on_two_ranks(monkeypatch):
    assert comm.size == 2
    work = Path(comm.bcast(tempfile.mkdtemp() if comm.rank == 0 else None))
    scene = load_scene("paper-baseline", ["t_end=1.5e-6", "geometry.h_outer=1.2e-3", "output.every=0.5e-6"])
    mesh = build_mesh(scene) if comm.rank == 0 else None
    runs = twin_runs(work, mesh, scene, lambda fused: monkeypatch.setattr(Simulation, "fuse_cell_pass", fused))
    (a, fused), (b, separate) = runs[True], runs[False]
    assert fused.f_int is None and separate.f_int is not None
    same = np.array_equal(fused.u, separate.u) and np.array_equal(fused.v, separate.v)
    same = same and np.array_equal(fused.model.damage, separate.model.damage)
    assert comm.allreduce(int(same), op=MPI.MIN) == 1
    broke = comm.allreduce(int((fused.model.damage >= 1).sum()))
    assert broke > 50 and comm.allreduce(int(fused.contact.on), op=MPI.MIN) == 1
    if comm.rank == 0:
        for name in ("energy.csv", "gauges.csv", "load.csv"):
            assert (a / name).read_bytes() == (b / name).read_bytes(), name
