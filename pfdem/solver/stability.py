"""The stability check: a run that blows up stops with exit 3 and says when, where and why.

The run counts as unstable when a position or velocity is not finite, when the energy held
(K + U + C) exceeds ``ENERGY_GROWTH`` times the largest energy supplied so far, or when the
energy not accounted for exceeds ``BALANCE_LIMIT`` of it. Both energy tests reduce over all
ranks first, so every rank raises at once (PyFR's habit: a NaN check reduced before it is
raised). The same reduction carries contact's count of pairs acting across the partition
beyond the ghost layer, which stops the run with exit 1 (a partition error, not an
instability).

It runs every ``CHECK_EVERY`` steps, and at every step a monitor writes output, before it.
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

from pfdem.errors import InstabilityError
from pfdem.solver.contact import PartitionContactError
from pfdem.solver.kernels import integrate
from pfdem.solver.monitors import Monitor, Run, StepState

#: The run counts as unstable when K + U + C exceeds the external work by this factor (plus a floor).
ENERGY_GROWTH = 1.5
#: The run also counts as unstable when the energy not accounted for exceeds this fraction of
#: the largest energy supplied so far (external work plus initial kinetic energy; work can be
#: negative, as against a body force), from step BALANCE_FROM_STEP
#: on. A step far above the stable one can shatter the mesh within a few steps into fragments
#: whose energy then stays bounded: the paper baseline at cfl 4 shows -4.4 to -1.0 over steps
#: 3-7, while the central-difference start-up of a healthy run (the elastic ring) gives -0.72
#: at step 2, -0.23 at step 3 and below 1e-2 soon after.
BALANCE_LIMIT = 1.0
BALANCE_FROM_STEP = 3
#: Steps before the energy-growth criterion applies (the balance one and non-finite values
#: are checked from step 1).
WARMUP_STEPS = 20
#: Steps between stability checks when no monitor writes.
CHECK_EVERY = 200


class Stability(Monitor):
    """The collective stability check of a run (module docstring). Collectives: one reduction of
    two flags, then (unless a value is not finite) the energies' reduction, and on failure the
    fastest node's rank and place."""

    def __init__(self, sim: Run):
        self.sim = sim
        self.max_work = 0.0

    def due(self, step: int, t: float, dt: float, last: bool) -> bool:
        return step % CHECK_EVERY == 0

    def __call__(self, state: StepState) -> None:
        sim = self.sim
        m, comm = sim.model, sim.comm
        local_bad = not integrate.all_finite(m.advanced, state.u, state.v)
        flags = np.array([local_bad, sim.contact.unmirrored], np.int64)
        if comm.size > 1:
            local_flags, flags = flags, np.empty_like(flags)
            comm.Allreduce(local_flags, flags, op=MPI.MAX)
        if flags[1]:
            raise PartitionContactError(
                f"at step {state.step}, t = {state.t:.4g} s, contact pairs act across the partition boundary between "
                f"cells that one of their owners does not hold (fragments moved further than the ghost layer): raise "
                f"contact.ghost_layers (now {sim.scene.contact.ghost_layers}) or run on fewer ranks")
        if not flags[0]:
            e = state.energies()
            self.max_work = max(self.max_work, abs(e.external_work))
            held = e.kinetic + e.strain + e.cohesive_elastic
            scale = self.max_work + e.initial  # largest energy supplied so far
            # The first steps' energies are dominated by the start-up of central differences.
            balanced = (state.step < BALANCE_FROM_STEP or scale < 1e-12
                        or abs(e.external_work + e.initial - held - e.dissipated) <= BALANCE_LIMIT * scale)
            grown = state.step >= WARMUP_STEPS and held > ENERGY_GROWTH * scale
            if balanced and not grown:
                return
        self._raise_unstable(state)

    def _raise_unstable(self, state: StepState) -> None:
        sim = self.sim
        m, comm, v = sim.model, sim.comm, state.v
        speed = np.where(np.isfinite(v[m.advanced]).all(1),
                         np.linalg.norm(np.nan_to_num(v[m.advanced], nan=np.inf), axis=1), np.inf)
        local = (float(speed.max()) if len(speed) else -1.0, comm.rank)
        worst = comm.allreduce(local, op=MPI.MAXLOC) if comm.size > 1 else local
        where = ""
        if worst[1] == comm.rank and len(speed):
            node = m.advanced[int(np.argmax(speed))]
            cell = int(np.flatnonzero((m.cell_nodes == node).any(1))[0])
            x, y = m.X[node]
            where = f"cell {int(sim.part.cell_id[cell])} at ({x:.4g}, {y:.4g}) m"
        where = comm.bcast(where, root=worst[1]) if comm.size > 1 else where
        cfl = sim.scene.solver.cfl
        cause = (f"solver.cfl = {cfl} exceeds 1: the time step dt = {sim.dt:.3g} s is above the stable limit "
                 f"{sim.dt_stable:.3g} s set by the stiffest element or cohesive penalty"
                 if cfl > 1 else
                 f"energy grew beyond the work supplied, or its balance was lost, at dt = {sim.dt:.3g} s "
                 f"(stable estimate {sim.dt_stable:.3g} s); "
                 "lower solver.cfl or the cohesive penalty (interfaces.stiffness_factor)")
        raise InstabilityError(f"unstable at step {state.step}, t = {state.t:.4g} s, fastest node in {where}: {cause}",
                               collective=True)
