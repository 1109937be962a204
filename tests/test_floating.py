"""Subnormal numbers flushed to zero in the time loop (pfdem.solver.floating): the numerical
precursor ahead of the wave underflows to an exact zero instead of crawling through the
subnormal range, and nothing of physical size changes by a bit."""

import numpy as np
import pytest
from mpi4py import MPI

from pfdem.mesh import build_mesh
from pfdem.partition import distribute
from pfdem.scene import load_scene
from pfdem.solver import floating
from pfdem.solver.stepper import Simulation
from tests.fragments import run

TINY = np.finfo(float).tiny  # 2.2e-308, the smallest normal number
x86 = pytest.mark.skipif(not floating.X86, reason="FTZ/DAZ are x86-64 register bits")


@x86
def test_the_flush_applies_inside_the_block_and_is_undone_after():
    assert not floating.flushing()
    small = np.array([1e-300])
    with floating.flushed_subnormals() as applied:
        assert applied and floating.flushing()
        assert (small * 1e-10)[0] == 0.0  # would be the subnormal 1e-310
        assert (np.array([5e-324]) * 1e300)[0] == 0.0  # a subnormal input reads as zero
    assert not floating.flushing()
    assert (small * 1e-10)[0] == pytest.approx(1e-310)
    with floating.flushed_subnormals(enabled=False) as applied:
        assert not applied and not floating.flushing()


def subnormals(a):
    a = np.abs(a)
    return int(((a > 0) & (a < TINY)).sum())


@x86
def test_the_wave_precursor_underflows_to_zero_and_the_outputs_keep_every_bit(tmp_path):
    """The paper baseline for 0.6 us, every cell computed: without the flush, the
    displacements and velocities ahead of the wave include subnormal numbers; with it none,
    and the histories and damage are the same to the last bit but where a written value was
    itself subnormal (a gauge ahead of the wave), which the flush writes as zero."""
    scene_args = ["t_end=0.6e-6", "geometry.h_outer=1.2e-3", "output.every=0.2e-6", "output.history_every=0.02e-6",
                  "solver.active_set=false"]
    runs = {}
    for flush in (True, False):
        scene = load_scene("paper-baseline", scene_args + [f"solver.flush_subnormals={str(flush).lower()}"])
        seen = []
        out = tmp_path / str(flush)
        out.mkdir()
        sim = Simulation(scene, distribute(build_mesh(scene), MPI.COMM_WORLD, overlap=scene.contact.ghost_layers),
                         MPI.COMM_WORLD)
        run(sim, out, probe=lambda state, seen=seen: seen.append(subnormals(state.u) + subnormals(state.v)))
        assert sim.flush_applied == flush
        runs[flush] = (out, sim, max(seen))
    (a, on, worst_on), (b, off, worst_off) = runs[True], runs[False]
    assert worst_off > 10 and worst_on == 0
    for name in ("energy.csv", "gauges.csv", "load.csv"):
        with_flush, without = (np.genfromtxt(d / name, delimiter=",", skip_header=1) for d in (a, b))
        without[np.abs(without) < TINY] = 0.0  # the flush's only change: a subnormal is zero
        assert np.array_equal(with_flush, without, equal_nan=True), name
    assert np.array_equal(on.model.edges.damage, off.model.edges.damage)
    assert np.array_equal(on.u, off.u)
    assert not floating.flushing()
