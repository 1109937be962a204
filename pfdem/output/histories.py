"""The histories of a run: ``gauges.csv``, ``energy.csv`` and ``load.csv``, a row at each history time.

Rank 0 writes them, line-buffered, so that a killed run keeps every row written; a restarted
run cuts them back to the rows of its checkpoint and appends from there. The gauges'
rows are gathered to rank 0 (a few numbers per gauge); the energies are one reduction
(:mod:`pfdem.solver.energy`). The monitor also keeps the figures summary.json reports of
them: the last energies, the largest balance error and each gauge's peak particle velocity.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

from pfdem.solver.gauges import Gauges
from pfdem.solver.monitors import Every, Monitor, StepState

if TYPE_CHECKING:
    from pfdem.solver.stepper import Simulation

HEADERS = {
    "gauges": "t,gauge,x,y,ux,uy,vx,vy,sxx,syy,sxy,srr,stt",
    "energy": "t,kinetic,strain,cohesive_elastic,dissipated,external_work,balance_error,contact_elastic,contact",
    "load": "t,volume_ratio,pressure",
}


class Histories(Monitor):
    """The CSV histories (module docstring). Collectives: the energies' reduction and the gauges'
    gather at each history time (``output.history_every``; 0: every step)."""

    writes = True
    not_checkpointed = ("files",)  # open on rank 0: opened again by resume

    def __init__(self, out: Path, sim: Simulation):
        scene, self.comm = sim.scene, sim.comm
        self.gauges = Gauges(scene, sim.model, sim.part, sim.comm)
        self.schedule = Every(scene.output.history_every, zero_is_each_step=True)
        self.out = out
        self.files = {}
        self.sizes = {}  # rank 0: each file's bytes at the last checkpoint
        self.max_abs_balance = 0.0
        self.last = None  # the energies of the last row
        self.ppv = {g.name: 0.0 for g in scene.gauges}

    def start(self, state: StepState) -> None:
        if self.comm.rank == 0:
            for name, header in HEADERS.items():
                self.files[name] = open(self.out / f"{name}.csv", "w", buffering=1)
                self.files[name].write(header + "\n")
        self(state)

    def before_checkpoint(self) -> None:
        self.sizes = {name: f.tell() for name, f in self.files.items()}

    def resume(self, state: StepState) -> None:
        """The rows after the checkpoint (a killed run may have written some) cut off; appends."""
        if self.comm.rank == 0:
            for name, size in self.sizes.items():
                path = self.out / f"{name}.csv"
                os.truncate(path, size)
                self.files[name] = open(path, "a", buffering=1)

    def __call__(self, state: StepState) -> None:
        e = state.energies()
        balance = e.balance_error
        if abs(e.supplied) > 1e-12:
            self.max_abs_balance = max(self.max_abs_balance, abs(balance))
        self.last = e
        rows = self.gauges.rows(state.u, state.v)
        for r in rows:
            self.ppv[r[0]] = max(self.ppv[r[0]], math.hypot(r[5], r[6]))  # (vx, vy)
        if self.comm.rank != 0:
            return
        t = state.t
        for r in rows:
            self.files["gauges"].write(f"{t!r},{r[0]}," + ",".join(repr(float(x)) for x in r[1:]) + "\n")
        row = (t, e.kinetic, e.strain, e.cohesive_elastic, e.dissipated, e.external_work, balance, e.contact_elastic,
               e.contact)
        self.files["energy"].write(",".join(repr(float(x)) for x in row) + "\n")
        self.files["load"].write(f"{t!r},{state.volume_ratio!r},{state.pressure!r}\n")

    def figures(self) -> dict:
        """summary.json ``energy`` (the last row's, and the largest |balance error|) and ``gauges``
        (each one's peak particle velocity), as rank 0 has them."""
        e = self.last
        return {"energy": {"external_work": e.external_work, "dissipated": e.dissipated, "kinetic": e.kinetic,
                           "strain": e.strain, "cohesive_elastic": e.cohesive_elastic,
                           "contact_elastic": e.contact_elastic, "contact": e.contact,
                           "max_abs_balance_error": self.max_abs_balance},
                "gauges": {name: {"ppv_m_s": v} for name, v in self.ppv.items()}}

    def close(self) -> None:
        for f in self.files.values():
            f.close()
