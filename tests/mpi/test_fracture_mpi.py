"""Run under `mpirun -n 2`: cracks split between ranks are found as on one rank, without gathering edges.

Each check reduces over all ranks before asserting, so every rank reaches the same verdict.
"""

import sys
from pathlib import Path

import numpy as np
import pytest
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from pfdem import fracture  # noqa: E402
from tests.cracks import INNER, OUTER, synthetic_cracks  # noqa: E402

comm = MPI.COMM_WORLD


def zones(comm_, mine):
    r_mid, broken, ends, vertices, lengths = synthetic_cracks().arrays()
    return fracture.zones(r_mid[mine], broken[mine], ends[mine], vertices[mine], lengths[mine],
                          np.zeros(2), INNER, OUTER, comm_)


def same_on_every_rank(z):
    return all(comm.allreduce(v == comm.bcast(v, root=0), op=MPI.LAND) for v in z.values())


@pytest.mark.parametrize("split", ["by the sign of y", "edge by edge"])
def test_cracks_across_the_partition_match_one_rank(split):
    r_mid, broken, ends, *_ = synthetic_cracks().arrays()
    rank_of = (ends.mean(1)[:, 1] < 0).astype(int) if split == "by the sign of y" else np.arange(len(r_mid)) % 2
    assert comm.size == 2
    serial = zones(MPI.COMM_SELF, np.ones(len(r_mid), bool))
    parallel = zones(comm, rank_of == comm.rank)
    assert same_on_every_rank(parallel)
    for key, value in serial.items():
        assert parallel[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key
    assert serial["radial_cracks"] == 6 and serial["circumferential_cracks"] == 1


def test_a_rank_without_broken_edges_takes_part():
    r_mid, *_ = synthetic_cracks().arrays()
    mine = np.ones(len(r_mid), bool) if comm.rank == 0 else np.zeros(len(r_mid), bool)
    serial = zones(MPI.COMM_SELF, np.ones(len(r_mid), bool))
    parallel = zones(comm, mine)
    assert all(parallel[k] == pytest.approx(v, rel=1e-12, abs=1e-15) for k, v in serial.items())
