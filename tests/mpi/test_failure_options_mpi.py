"""Run under `mpirun -n 2`: every failure option gives the serial run's results on two ranks.

A coarse paper ring for 2 us breaking under each option (friction on closed cracks, the
Mohr-Coulomb criterion, deletion at full damage, Abaqus' penalty with brittle edges, the
fractions read by area, edges broken beyond a short reach, extrinsic edges): the gauges and every field of
every frame equal the serial run's in serial order, the energy totals to round-off
(pfdem.output.compare --other-ranks).
"""

import sys
import tempfile
from pathlib import Path

import pytest
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from pfdem.mesh import build_mesh  # noqa: E402
from pfdem.output.compare import field_differences, history_differences  # noqa: E402
from pfdem.scene import load_scene  # noqa: E402
from tests.fragments import simulate  # noqa: E402

comm = MPI.COMM_WORLD
COARSE = ["t_end=2e-6", "geometry.h_outer=1.2e-3", "output.every=0.5e-6"]
OPTIONS = {
    "friction": ["contact.friction=0.5"],
    "mohr-coulomb": ["interfaces.criterion='mohr-coulomb'", "interfaces.intragranular.friction_angle=35",
                     "contact.friction=0.4"],
    "delete": ["interfaces.on_failure='delete'"],
    "abaqus-brittle": ["interfaces.stiffness=3e10", "interfaces.constitutive_thickness=1e-3",
                       "interfaces.consistency='brittle'"],
    "by-area": ["microstructure.fractions_by='area'"],
    # edges broken outright as their faces part by 2 um (0.2 % of a 1 mm edge)
    "reach": ["interfaces.separation_limit=0.002"],
    # edges cut where the traction reaches the strength: nodes split across the partition's boundary
    "extrinsic": ["interfaces.model='extrinsic'"],
    "extrinsic-delete": ["interfaces.model='extrinsic'", "interfaces.on_failure='delete'", "contact.friction=0.3"],
}


@pytest.mark.parametrize("option", list(OPTIONS))
def test_each_failure_option_on_two_ranks_equals_serial(option):
    assert comm.size == 2
    scene = load_scene("paper-baseline", COARSE + OPTIONS[option])
    work = Path(comm.bcast(tempfile.mkdtemp() if comm.rank == 0 else None))
    mesh = build_mesh(scene) if comm.rank == 0 else None
    (work / "2").mkdir(exist_ok=True)
    sim = simulate(mesh, scene, work / "2")
    figures = sim.figures()
    broke = sum(figures["fracture"]["broken"].values())
    problems = None
    if comm.rank == 0:  # the serial run on rank 0 alone; its verdict is shared, so no rank waits on a failure
        (work / "1").mkdir()
        alone = simulate(mesh, scene, work / "1", comm=MPI.COMM_SELF)
        serial = alone.figures()
        problems = history_differences(work / "1", work / "2", other_ranks=True)
        problems += field_differences(work / "1", work / "2", other_ranks=True)
        if figures["fracture"]["broken"] != serial["fracture"]["broken"]:
            problems.append(f"broken {figures['fracture']['broken']} != {serial['fracture']['broken']}")
        problems += [f"zones.{k}: {v} != {serial['zones'][k]}" for k, v in figures["zones"].items()
                     if v != pytest.approx(serial["zones"][k], rel=1e-12, abs=1e-15)]
    assert comm.bcast(problems, root=0) == [] and broke > 50
