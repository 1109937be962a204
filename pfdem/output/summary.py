"""``summary.json``: the run's figures (keys may be added, none renamed).

Each part of the run reports its own reduced figures: the integrator and its components
(:meth:`pfdem.solver.stepper.Simulation.figures`: steps, fracture, zones, contact, active set),
the monitors (the histories' energies and gauges), and the mesh (its counts, from the serial
mesh on rank 0). This monitor adds the machine's figures (wall time, the loop's phases,
memory) and writes the file on rank 0, whole, under a temporary name first.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import TYPE_CHECKING

from mpi4py import MPI

from pfdem import __version__
from pfdem.resources import peak_memory_mb
from pfdem.solver.monitors import Monitor, StepState

if TYPE_CHECKING:
    from pfdem.mesh import Mesh
    from pfdem.solver.stepper import Simulation


def mesh_figures(mesh: Mesh, intrinsic: bool) -> dict:
    """summary.json's figures of the serial mesh: its cohesive edges by kind (none on a continuous
    mesh) and its grains per mineral."""
    coh = {"intragranular": mesh.count(0), "grain_boundary": mesh.count(1)} if intrinsic else \
        {"intragranular": 0, "grain_boundary": 0}
    return {"cohesive_edges": coh, "grains": mesh.grains_per_material()}


class Summary(Monitor):
    """Writes summary.json after the last step (module docstring). ``mesh`` holds
    :func:`mesh_figures` on rank 0; ``started``: the run's start on the ``time.perf_counter`` clock;
    ``sources``: the monitors whose figures it includes."""

    reads_fields = False

    def __init__(self, out: Path, sim: Simulation, mesh: dict | None, started: float, sources: list[Monitor]):
        self.out, self.sim, self.mesh, self.started, self.sources = out, sim, mesh, started, sources
        self.written = {}

    def start(self, state: StepState) -> None:
        pass

    def finish(self) -> None:
        sim = self.sim
        comm = sim.comm
        run = sim.figures()
        parts = {}
        for mon in self.sources:
            parts.update(mon.figures())
        # The time loop's split (s, the slowest rank per phase) and the peak resident memory (MB, the
        # largest rank): what `pfdem bench speed` reports.
        timing = {k: comm.allreduce(v, op=MPI.MAX) for k, v in sim.clock.items()}
        # The loop's own peak (the peak starts over at its start where the system allows), and
        # the run's: set-up's or the loop's, whichever is larger.
        loop_mb = peak_memory_mb()
        setup_mb, loop_mb, peak_mb = (comm.allreduce(v, op=MPI.MAX)
                                      for v in (sim.setup_peak_mb, loop_mb, max(loop_mb, sim.setup_peak_mb)))
        known = comm.allreduce(sim.loop_peak_known, op=MPI.LAND)
        if comm.rank != 0:
            return
        contact = run.pop("contact")
        raised = run.pop("raised_penalty_edges")
        summary = {"pfdem_version": __version__, "scene": sim.scene.name, "ranks": comm.size,
                   "cells": run.pop("cells"), "nodes": run.pop("nodes"), **self.mesh,
                   "wall_time_s": time.perf_counter() - self.started, **run, **parts,
                   "raised_penalty_edges": raised, "contact": contact,
                   "timing": {**timing, "other": max(0.0, run["stepping_time_s"] - sum(timing.values()))},
                   "peak_memory_mb": peak_mb,
                   "memory": {"setup_peak_mb": setup_mb, "loop_peak_mb": loop_mb if known else None}}
        tmp = self.out / "summary.json.tmp"
        tmp.write_text(json.dumps(summary, indent=2) + "\n")
        os.replace(tmp, self.out / "summary.json")
        self.written = summary
