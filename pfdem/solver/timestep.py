"""The stable time step of central differences, fixed or adaptive.

    dt <= 2 / omega_max (sqrt(1 + xi^2) - xi),   omega_max^2 <= max_i sum_j |K_ij| / m_i

(Gershgorin, per node and direction: the bulk, the cohesive springs still in the kernel and,
once contact is on, its springs), with xi the damping ratio at omega_max of
stiffness-proportional damping, beta = 2 xi / omega_max. The step taken is ``solver.cfl``
of it, rounded so that whole steps end at t_end. A fixed step counts contact's springs from
the start, at every node; an adaptive one (``solver.time_step = "adaptive"``) re-estimates the
step every ``RESTEP_EVERY`` steps, when contact starts and when contact's candidate list changes,
with contact's springs at the nodes of the listed cells only (no other node can feel one).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from mpi4py import MPI

from pfdem.errors import SceneError

if TYPE_CHECKING:
    from pfdem.scene.schema import Scene
    from pfdem.solver.contact import Contact
    from pfdem.solver.model import Model

#: Steps between re-estimates of an adaptive step (and at the step contact starts).
RESTEP_EVERY = 100


class StableStep:
    """The step of a run: its first estimate, and its changes when adaptive."""

    def __init__(self, scene: Scene, model: Model, contact: Contact, comm: MPI.Comm):
        self.scene, self.model, self.contact, self.comm = scene, model, contact, comm
        self.adaptive = scene.solver.time_step == "adaptive"
        self.omega_max = self.bound_omega(contact.enabled and (contact.on or not self.adaptive))
        xi = scene.solver.damping
        self.beta = 2.0 * xi / self.omega_max
        self.dt_stable = 2.0 / self.omega_max * (math.sqrt(1.0 + xi * xi) - xi)
        dt = scene.solver.cfl * self.dt_stable
        #: Extrinsic edges: the stable step once every edge is cut (each corner its own node), which
        #: the step never exceeds whatever the cuts (docs/theory.md); None for the other models.
        self.dt_all_cut = None
        if model.extrinsic:
            omega = self.bound_omega(contact.enabled and (contact.on or not self.adaptive), grouped=False)
            xi_cut = 0.5 * self.beta * omega  # the fixed beta's damping ratio at that omega
            self.dt_all_cut = 2.0 / omega * (math.sqrt(1.0 + xi_cut * xi_cut) - xi_cut)
            dt = min(dt, self.dt_all_cut)
        self.nsteps = max(1, int(math.ceil(scene.t_end / dt - 1e-9)))
        self.dt = scene.t_end / self.nsteps
        self.dt_range = [self.dt, self.dt]  # smallest and largest step taken
        self.changes = 0

    def check_budget(self) -> None:
        """``solver.max_steps``: a run that would take more steps stops here, before it steps
        (a SceneError on every rank: the count is the same on all), naming what sets the step."""
        limit = self.scene.solver.max_steps
        if self.nsteps <= limit:
            return
        error = SceneError(f"solver.max_steps = {limit}: the run would take {self.nsteps:,} steps of "
                           f"{self.dt:.3g} s to t_end = {self.scene.t_end:.3g} s; {self.cause()}; shorten t_end, "
                           f"change those keys or raise solver.max_steps")
        error.collective = True
        raise error

    def cause(self) -> str:
        """What sets the step (collective): the cohesive penalty, contact's penalty or the bulk,
        by the Gershgorin bound of each added in turn, with the keys that set it."""
        comm, model, scene = self.comm, self.model, self.scene

        def steps(omega):
            return int(math.ceil(scene.t_end / (scene.solver.cfl * 2.0 / omega)))

        bulk = math.sqrt(comm.allreduce(model.stiffness_bound(None, edges=False), op=MPI.MAX))
        edges = self.bound_omega(False)
        if edges > 2.0 * bulk:
            k = comm.allreduce(float(model.edges.stiffness.max(initial=0.0)), op=MPI.MAX)
            raised = model.edges.raised_count(comm)
            text = (f"the cohesive penalty sets it (K up to {k:.3g} Pa/m; the bulk alone would take "
                    f"{steps(bulk):,} steps), from interfaces.stiffness_factor (or interfaces.stiffness, "
                    f"interfaces.<kind>.normal_stiffness, shear_stiffness)")
            if raised:
                text += (f", raised to t0^2/G_min on {raised:,} edges by interfaces.<kind>.tensile_strength, "
                         f"shear_strength over mode_I_energy, mode_II_energy")
            return text
        if self.omega_max > 2.0 * edges:
            return (f"contact's penalty sets it (contact.stiffness_factor; without it {steps(edges):,} steps)")
        return ("the bulk sets it: the smallest element (geometry.h_inner) and the fastest wave (the minerals' "
                "youngs_modulus, poisson_ratio, density)")

    def bound_omega(self, with_contact: bool, grouped: bool = True, listed_only: bool = False) -> float:
        """omega_max over all ranks (collective): the Gershgorin bound of the bulk and the cohesive
        edges in the kernel, plus contact's springs if ``with_contact`` (at every node, or with
        ``listed_only`` at the nodes of the contact candidates'cells); extrinsic edges' corners
        in their vertex groups, or each on its own if not ``grouped``."""
        rows = self.contact.stiffness_rows(listed_only) if with_contact else None
        return math.sqrt(self.comm.allreduce(self.model.stiffness_bound(rows, grouped=grouped), op=MPI.MAX))

    def stable(self) -> float:
        """The stable step now (collective): 2 / omega_max (sqrt(1 + xi^2) - xi) with omega_max^2 the
        Gershgorin bound of the bulk, the cohesive edges still in the kernel and, once contact is
        on, its springs; xi = beta omega_max / 2 is the damping ratio of the fixed beta at omega_max."""
        omega = self.bound_omega(self.contact.on, listed_only=self.adaptive)
        xi = 0.5 * self.beta * omega
        return 2.0 / omega * (math.sqrt(1.0 + xi * xi) - xi)

    def all_cut(self) -> float:
        """Extrinsic edges, adaptive step: the stable step now if every edge were cut (each corner
        its own node, contact's springs as in :meth:`stable`), which the step never exceeds."""
        omega = self.bound_omega(self.contact.on, grouped=False, listed_only=self.adaptive)
        xi = 0.5 * self.beta * omega
        return 2.0 / omega * (math.sqrt(1.0 + xi * xi) - xi)

    def restep(self, t: float, adv: np.ndarray, v_half: np.ndarray, v_now: np.ndarray) -> tuple[float, int] | None:
        """Adaptive step: the step that keeps cfl of the stable step now, rounded so that whole steps
        end at t_end. The half-step velocity is rescaled to the new step, v_{n+1/2} = v_n + dt' a_n / 2.
        Returns (dt, steps left) or None when the step stays (collective)."""
        remaining = self.scene.t_end - t
        new = self.scene.solver.cfl * self.stable()
        if self.dt_all_cut is not None:
            self.dt_all_cut = self.all_cut()
            new = min(new, self.dt_all_cut)
        steps = max(1, int(math.ceil(remaining / new - 1e-9)))
        new = remaining / steps
        if abs(new - self.dt) <= 0.01 * self.dt:  # not worth a change
            return None
        v_half[adv] = v_now[adv] + (new / self.dt) * (v_half[adv] - v_now[adv])
        self.dt = new
        self.dt_range = [min(self.dt_range[0], new), max(self.dt_range[1], new)]
        self.changes += 1
        return new, steps

    def figures(self, steps: int) -> dict:
        """summary.json's step figures: the step (the smallest one taken when adaptive), the stable
        estimate at the start, and the step's history."""
        return {"dt": self.dt_range[0] if self.adaptive else self.dt, "dt_stable_estimate": self.dt_stable,
                "time_step": {"mode": self.scene.solver.time_step, "dt_min": self.dt_range[0],
                              "dt_max": self.dt_range[1], "mean_dt": self.scene.t_end / max(steps, 1),
                              "changes": self.changes,
                              **({"dt_all_cut": self.dt_all_cut} if self.dt_all_cut is not None else {})}}
