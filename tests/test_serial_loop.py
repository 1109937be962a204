"""Skip what a scene does not need: a serial run makes no MPI call inside its time loop."""

from mpi4py import MPI

from pfdem.mesh import build_mesh
from pfdem.partition import distribute
from pfdem.scene import load_scene
from pfdem.solver.stepper import Simulation
from tests.fragments import run

COLLECTIVES = ("allreduce", "Allreduce", "reduce", "Reduce", "bcast", "Bcast", "gather", "allgather", "Allgather",
               "alltoall", "Alltoall", "barrier", "Barrier", "scatter", "Iallreduce", "send", "recv", "Abort")


class CountingComm:
    """MPI.COMM_WORLD, counting the collective calls made while ``armed``."""

    def __init__(self, comm):
        self._comm, self.armed, self.calls = comm, False, []

    def __getattr__(self, name):
        attr = getattr(self._comm, name)
        if name in COLLECTIVES:
            def counted(*args, **kwargs):
                if self.armed:
                    self.calls.append(name)
                return attr(*args, **kwargs)
            return counted
        return attr


def test_a_serial_run_makes_no_mpi_call_in_the_time_loop(tmp_path):
    """The paper baseline for 1.5 us on a coarse mesh: the JWL load's borehole area, damage,
    the switch to contact, its search and forces, the checks and the histories all run, and
    none of them reaches MPI on one rank."""
    scene = load_scene("paper-baseline", ["t_end=1.5e-6", "geometry.h_outer=1.2e-3", "output.every=0.5e-6"])
    comm = CountingComm(MPI.COMM_WORLD)
    assert comm.size == 1
    part = distribute(build_mesh(scene), MPI.COMM_WORLD, overlap=scene.contact.ghost_layers)

    def arm(state):
        comm.armed = state.t > 0  # the t = 0 history row is written before the loop starts

    sim = Simulation(scene, part, comm)
    run(sim, tmp_path, probe=arm)
    assert sim.contact.on and sim.contact.rebuilds > 0  # contact did run in the loop
    assert comm.calls == [], sorted(set(comm.calls))
