"""Monitors: what a run does between steps besides stepping, one concern each.

The integrator (:class:`pfdem.solver.stepper.Simulation`) advances the state; after each
step it asks every monitor whether it is due and calls those that are with a
:class:`StepState`. A monitor declares:

- ``due(step, t, dt, last)``: from the step count and the simulated time only, so that every rank
  answers alike and the collectives of the monitors that run match across ranks (a monitor
  that makes no collective, as :class:`Progress`, may decide by the clock); a ``schedule``
  (:class:`Every`) lets the integrator ask it only from its next time on;
- ``reads_fields``: whether it reads u and v at the step (the fused cell pass then forms
  v_{n+1} and leaves u at t_{n+1}; otherwise it may already drift u to the next step);
- ``writes``: whether it writes output (the stability check runs before it at the same
  step, so that no unstable number reaches a file);
- ``start(state)`` at t = 0 (before the first step), ``__call__(state)`` when due,
  ``finish()`` after the last step, ``figures()`` its share of ``summary.json``
  (collective) and ``close()`` at the end, also after an error (files written so far stay
  readable);
- ``restartable``: whether a checkpoint (:mod:`pfdem.output.checkpoint`) saves its state, after
  ``before_checkpoint()``; a restarted run calls ``resume(state)`` at the saved step instead
  of ``start``, on the restored monitor (or on a new one if it is not restartable).

The monitors of a run in order: the stability check (:mod:`pfdem.solver.stability`), the
histories and the frames (:mod:`pfdem.output`), progress, and the summary, which asks
every other monitor and the solver's components for their figures.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from collections.abc import Callable

    import numpy as np
    from mpi4py import MPI

    from pfdem.partition import Partition
    from pfdem.scene.schema import Scene
    from pfdem.solver.contact import Contact
    from pfdem.solver.energy import Energies
    from pfdem.solver.model import Model


class Run(Protocol):
    """What a monitor may read of the run it watches: the integrator
    (:class:`pfdem.solver.stepper.Simulation`), seen from below."""

    scene: Scene
    part: Partition
    comm: MPI.Comm
    model: Model
    contact: Contact
    dt_stable: float

    @property
    def dt(self) -> float: ...

    def energies(self, state: StepState) -> Energies: ...


def next_time(t: float, every: float, dt: float) -> float:
    """The first multiple of ``every`` after t (beyond round-off); inf for every = 0."""
    if every <= 0:
        return math.inf
    return (math.floor((t + 1e-9 * dt) / every) + 1) * every


class Every:
    """A schedule in simulated time: due at t = k every (to 1e-12 of a step) and at the last step
    (t = 0 is each monitor's start); ``every = 0`` means every step (``zero_is_each_step``) or only the last."""

    def __init__(self, every: float, zero_is_each_step: bool):
        self.every = every
        self.each_step = every == 0 and zero_is_each_step
        self.next = every if every > 0 else math.inf

    def due(self, t: float, dt: float, last: bool) -> bool:
        """Whether the step to t is due; if it is, the next time is set from it."""
        hit = t >= self.next - 1e-12 * dt or self.each_step or last
        if hit:
            self.next = next_time(t, self.every, dt)
        return hit

    def threshold(self, dt: float) -> float:
        """The time from which a step is due (until the last step): -inf when every step is."""
        return -math.inf if self.each_step else self.next - 1e-12 * dt


class StepState:
    """The state after a step, as monitors see it: t_{n+1}, the step count n + 1, u and v at
    t_{n+1}, the external work and the dissipation (damage and damping) summed so far on this
    rank, the borehole's volume ratio and pressure, and the energies (reduced over all ranks
    once, when first asked for: a collective)."""

    __slots__ = ("sim", "t", "step", "dt", "last", "u", "v", "work", "dissipated", "volume_ratio", "pressure",
                 "steps_left", "_energies")

    def __init__(self, sim: Run, t: float, step: int, dt: float, last: bool, u: np.ndarray, v: np.ndarray,
                 work: float, dissipated: float, volume_ratio: float, pressure: float, steps_left: int):
        self.sim = sim
        self.t, self.step, self.dt, self.last = t, step, dt, last
        self.u, self.v = u, v
        self.work, self.dissipated = work, dissipated
        self.volume_ratio, self.pressure = volume_ratio, pressure
        self.steps_left = steps_left
        self._energies = None

    def energies(self) -> Energies:
        """The global :class:`~pfdem.solver.energy.Energies` now (collective, computed once)."""
        if self._energies is None:
            self._energies = self.sim.energies(self)
        return self._energies


class Monitor:
    """A concern of a run that the integrator calls between steps (module docstring)."""

    reads_fields = True
    writes = False
    #: Its times in simulated time; None: it is asked every step if ``asked_every_step`` (a
    #: monitor that watches the clock), else never (it runs at the start and the finish only).
    schedule: Every | None = None
    asked_every_step = False
    restartable = True
    #: Whether the integrator hands it the loop's variables after due steps (the checkpoints' ``save``).
    saves_run = False

    def start(self, state: StepState) -> None:
        """At t = 0, before the first step; by default the same as a due step."""
        self(state)

    def before_checkpoint(self) -> None:
        """Before a checkpoint saves its state (e.g. the sizes of its files)."""

    def resume(self, state: StepState) -> None:
        """On a restart, at the saved step, after its state was restored (in place of ``start``)."""

    def due(self, step: int, t: float, dt: float, last: bool) -> bool:
        """Whether it runs after the step to t (step: the steps taken; last: the run's last). The
        integrator asks a monitor with a schedule only from the schedule's threshold on."""
        return self.schedule.due(t, dt, last)

    def __call__(self, state: StepState) -> None:
        raise NotImplementedError

    def finish(self) -> None:
        """After the last step (not after an error)."""

    def figures(self) -> dict:
        """This monitor's sections of summary.json (collective)."""
        return {}

    def close(self) -> None:
        """At the end of the run, also after an error."""


class Progress(Monitor):
    """A line every ``interval`` seconds of wall time: the simulated time, the share done, steps per
    second and the time left. It makes no collective (``say`` prints on rank 0 only), so it may
    decide by the clock, which differs between ranks."""

    reads_fields = False
    asked_every_step = True
    restartable = False  # it watches the clock of this process

    def __init__(self, say: Callable[..., None], t_end: float, interval: float = 2.0):
        self.say, self.t_end, self.interval = say, t_end, interval
        self.t_start = self.last_report = time.perf_counter()
        self.first_step = 0  # the step it started from (a restart's saved one)

    def start(self, state: StepState) -> None:
        self.t_start = self.last_report = time.perf_counter()

    def resume(self, state: StepState) -> None:
        self.start(state)
        self.first_step = state.step

    def due(self, step: int, t: float, dt: float, last: bool) -> bool:
        return time.perf_counter() - self.last_report > self.interval

    def __call__(self, state: StepState) -> None:
        now = time.perf_counter()
        rate = (state.step - self.first_step) / (now - self.t_start)
        self.say(f"  t = {state.t * 1e6:8.3f} us ({100 * state.t / self.t_end:5.1f} %), {rate:8.0f} steps/s, "
                 f"ETA {state.steps_left / rate:6.1f} s")
        self.last_report = now


class Probe(Monitor):
    """``fn(state)`` at the histories' times (``output.history_every``): for programmatic use, as
    the verification tests watch a run."""

    def __init__(self, fn: Callable, every: float):
        self.fn = fn
        self.schedule = Every(every, zero_is_each_step=True)

    def __call__(self, state: StepState) -> None:
        self.fn(state)
