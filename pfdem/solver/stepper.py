"""Explicit central-difference time stepping of the FDEM model: the integrator.

    a_n       = M^-1 (f_ext(t_n, x_n) + f_int(u_n))        (f_int: bulk + cohesive + contact, sign included)
    v_{n+1/2} = v_{n-1/2} + dt a_n                          (v_{1/2} = v_0 + dt/2 a_0)
    u_{n+1}   = u_n + dt v_{n+1/2}

The stable step is dt = cfl * 2 / omega_max with omega_max^2 bounded by Gershgorin
(sum_j |K_ij| / m_i over nodes and directions, bulk plus cohesive penalty), reduced over
all ranks once (:mod:`pfdem.solver.timestep`). The energies (:mod:`pfdem.solver.energy`)
sum the external work on the borehole wall, the dissipation of damage, damping and friction.

Each step makes one ghost exchange (u) and, for the JWL load or with contact, one
reduction of five integers: the borehole area and contact's search decisions, so that
every rank rebuilds its candidate list at the same steps and the free-edge masks travel
only after one changed (:meth:`Simulation.step_reduction`). Until the first edge is fully
damaged, contact adds one reduction per step (whether to switch on). A serial run makes no
MPI call in the time loop. Everything else a run does between steps is a monitor's
(:mod:`pfdem.solver.monitors`): the stability check (always first), and what the caller
passes, the histories, frames, progress and summary of :mod:`pfdem.output`.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np
from mpi4py import MPI

from pfdem.errors import PfdemError
from pfdem.laws import cohesive as law
from pfdem.laws.loads import make_load
from pfdem.parallel import stop_all_if_alone
from pfdem.resources import peak_memory_mb, restart_peak_memory, return_free_memory
from pfdem.solver import kernels, timestep
from pfdem.solver.active import ActiveSet
from pfdem.solver.contact import Contact
from pfdem.solver.energy import Energies, reduce_energies
from pfdem.solver.exchange import GhostExchange
from pfdem.solver.floating import flushed_subnormals
from pfdem.solver.kernels.integrate import drift, kick
from pfdem.solver.model import Model
from pfdem.solver.monitors import Monitor, StepState
from pfdem.solver.stability import Stability

if TYPE_CHECKING:
    from collections.abc import Callable

    from pfdem.partition import Partition
    from pfdem.scene.schema import Scene


class Simulation:
    """One run: the model, contact, load and stable step, advanced from 0 to t_end.

    For programmatic use (the verification tests): ``initial_velocity(X, C) -> (n, 2)`` and
    ``body_acceleration(X, C) -> (n, 2)`` (m/s^2, e.g. gravity) are optional initial and
    body loads, given the reference node positions X and the centroids C of the nodes'
    cells (which body a node on an interface belongs to); a
    :class:`~pfdem.solver.monitors.Probe` watches the run; after :meth:`run` the final state
    is in ``u`` and ``v``.
    """

    #: Run the cell pass fused with the kick and the drift where it applies (intrinsic mesh, no
    #: damping, no body force); False keeps the separate passes (the tests compare the two).
    fuse_cell_pass = True

    def __init__(self, scene: Scene, part: Partition, comm: MPI.Comm, initial_velocity: Callable | None = None,
                 body_acceleration: Callable | None = None):
        self.scene, self.part, self.comm = scene, part, comm
        self.model = Model(scene, part)
        #: Seconds per phase of the time loop, summed over the steps (summary.json "timing"); the
        #: force kernels' share is kept by the model.
        self.clock = self.model.clock
        self.clock.update({k: 0.0 for k in ("drift", "exchange", "active", "search", "contact", "load", "kick",
                                             "output", "checkpoint")})
        self.contact = Contact(scene, self.model, part, comm)
        self.setup_peak_mb, self.loop_peak_known = 0.0, False  # the peak memory before the loop (_start)
        #: interfaces.on_failure = "delete": a fully damaged edge is deleted, not handed to contact.
        self.deletes = scene.interfaces.on_failure == "delete"
        self.f_int = np.zeros((self.model.nnodes, 2))
        self.f_extra = np.zeros((self.model.nnodes, 2))  # contact and wall forces (Simulation.forces)
        # A body force moves every node at once: no cell is at rest to skip.
        # (Extrinsic edges: a group's corners may sit on cells at rest and on moving ones alike.)
        self.active = ActiveSet(self.model, part, scene.solver.active_set and body_acceleration is None
                                and not self.model.extrinsic)
        self.active.sources(self.model.wall.loaded_cells())
        self.exchange = GhostExchange(part, self.model.corners, self.model.nnodes, comm)
        if self.model.groups is not None:
            self.model.groups.exchange = self.exchange
        self.load = make_load(scene.explosive, scene.base_dir)
        self.initial_velocity = initial_velocity
        self.body_force = None
        if body_acceleration is not None:
            adv = self.model.advanced
            self.body_force = np.zeros((self.model.nnodes, 2))
            self.body_force[adv] = self.model.mass[adv, None] * body_acceleration(*self.model.node_places(adv))
        self.step = timestep.StableStep(scene, self.model, self.contact, comm)
        self.step.check_budget()  # before the kernels compile, before anything is written
        self.beta, self.dt_stable, self.nsteps = self.step.beta, self.step.dt_stable, self.step.nsteps
        kernels.warm_up()
        if self.contact.enabled:
            self.contact.warm_up()
        if self.beta > 0 and self.model.edges.count:  # the damping's cohesive part uses the numpy laws' ufuncs
            law.tractions(*np.zeros((3, 1)), *np.ones((2, 1)))
        self.raised_edges = self.model.edges.raised_count(comm)
        self.stability = Stability(self)
        self.w_friction = 0.0  # friction work of the counted contact pairs (reset by run)
        self.initial_energy = None  # K_0, set at t = 0 (energies)
        self.flush_applied = False  # set by run
        self.steps_taken = 0
        self.stepping_time = 0.0
        #: The time loop's variables of a checkpoint to continue from (pfdem.output.checkpoint.resume), or None.
        self.resume_loop = None

    # ---------------------------------------------------------------- forces
    def forces(self, u: np.ndarray, t: float, volume_ratio: float,
               fused: bool = False) -> tuple[np.ndarray | None, np.ndarray, float, float]:
        """Internal (bulk + cohesive + contact) and external (borehole pressure, body force)
        nodal forces at time t, the pressure, and the energy dissipated by the damage growth
        and the friction they caused. Releases the edges that broke open to contact.

        ``fused``: the bulk is left to the cell pass fused with the kick (Model.step_cells), which
        adds ``self.f_extra`` on the flagged cells and zeroes it there; f is not formed (None).

        The contact and wall forces are summed in ``self.f_extra`` (from zero), then added to the
        bulk and cohesive force, f = f_cells + f_extra, in both ways: the fused pass is the same
        to the last bit as this one followed by :func:`kick` and :func:`drift`."""
        m, contact, clock = self.model, self.contact, self.clock
        m.time = t
        extra = self.f_extra
        self.active.count_skipped()
        if fused:
            f_int = None
            dissipated, became_full, released = m.edge_pass(u)
        else:
            f_int = self.f_int  # set anew on every node the model computes; rows at rest stay zero
            dissipated, became_full, released = m.internal_forces(u, f_int)
        if contact.on:
            t0 = time.perf_counter()
            slip = u  # read only with friction
            if self.slip is not None:  # friction: the last step's displacement of every local node (ghosts too)
                slip = np.subtract(u, self.u_prev, out=self.slip)
            self.w_friction += contact.forces(u, slip, self.dt, extra)
            clock["contact"] += time.perf_counter() - t0
        full = m.edges.newly_full(t) if became_full else ()
        if self.deletes:
            if len(full):  # deleted at full damage: no faces for contact, no bond released to it
                dissipated += m.delete_edges(full)
        elif contact.enabled:
            if len(full):
                contact.mark_damaged(full)
            if released:
                contact.released(m.release_edges())
            if not contact.on:
                contact.switch_on(len(full))
        t0 = time.perf_counter()
        p = self.load(t, volume_ratio)
        wall = m.wall.pressure_forces(u, p, extra)
        if not fused:
            f_int += extra
            extra.fill(0.0)
            if self.body_force is not None:
                f_int += self.body_force
        clock["load"] += time.perf_counter() - t0
        return f_int, wall, p, dissipated

    def update_contact(self, u: np.ndarray, *needs) -> None:
        """Contact's candidate list, kept current; the cells of the pairs a change added (of every
        pair after a rebuild) join the active set. ``needs``: the search decisions of
        :meth:`step_reduction` (none: this rank's own)."""
        before = self.contact.version
        self.contact.update(u, *needs[:2])
        if self.active.on and self.contact.version != before:
            self.active.sources(np.concatenate(self.contact.pairs_added_since(before)))

    def step_reduction(self, u: np.ndarray, contact_needs: tuple[bool, bool, bool] | None = None
                       ) -> tuple[float, tuple[bool, bool, bool] | None]:
        """The step's one reduction: the borehole's area (with a JWL load) and contact's three
        search decisions (rebuild, exchange the masks, search fast cells again: each rank's,
        or-ed), in one Allreduce of five int64. The area is summed exactly: each wall edge's
        term in units of area_unit, as the high and low parts of int64 sums, so the total is
        the same to the last bit however the edges are partitioned. Returns the area (0
        without a JWL load) and the decisions (None without contact). A serial run, or one
        with neither, makes no call."""
        uses_volume = self.load.uses_volume
        hi, lo = self.model.wall.area_units(u, self.scene.geometry.center, self.area_unit) if uses_volume else (0, 0)
        if self.comm.size > 1 and (uses_volume or contact_needs is not None):
            flags = contact_needs if contact_needs is not None else (False, False, False)
            buf = np.array([hi, lo, *flags], np.int64)
            self.comm.Allreduce(MPI.IN_PLACE, buf, op=MPI.SUM)
            hi, lo = int(buf[0]), int(buf[1])
            if contact_needs is not None:
                contact_needs = tuple(bool(b) for b in buf[2:])
        return (float(hi * 2**32 + lo) * self.area_unit if uses_volume else 0.0), contact_needs

    def energies(self, state: StepState) -> Energies:
        """The global energies at ``state`` (collective); the first call, at t = 0, sets K_0."""
        e = reduce_energies(self.model, self.contact, self.comm, state.u, state.v, state.work, state.dissipated,
                            self.w_friction, self.initial_energy)
        self.initial_energy = e.initial
        return e

    # ------------------------------------------------------------------- run
    def run(self, monitors: list[Monitor] = ()) -> dict:
        """Step from 0 to t_end, calling the stability check and ``monitors`` between steps, with
        subnormal numbers flushed to zero if ``solver.flush_subnormals`` (pfdem.solver.floating);
        returns the loop's timing. Each monitor's ``finish`` runs after the last step and its
        ``close`` at the end, also after an error (output written so far stays readable)."""
        monitors = list(monitors)
        try:
            with flushed_subnormals(self.scene.solver.flush_subnormals) as applied:
                self.flush_applied = applied
                self._run([self.stability, *monitors])
            for mon in monitors:
                mon.finish()
        except BaseException as exc:
            # Raised on this rank alone: the others would wait in the next collective (closing the
            # parallel HDF5 file is one), so all stop here. Frames are flushed as they are written.
            if not isinstance(exc, PfdemError) or not exc.collective:
                stop_all_if_alone(exc, self.comm)
            raise
        finally:
            for mon in monitors:
                mon.close()
        return {"stepping_time_s": self.stepping_time, "steps": self.steps_taken}

    def _run(self, monitors: list[Monitor]) -> None:
        m = self.model
        # u of the previous step on every local node, and u - u_prev: friction's slip, only with friction.
        friction = self.contact.enabled and self.contact.friction > 0
        adv = m.advanced
        inv_mass = np.zeros(m.nnodes)
        inv_mass[adv] = 1.0 / m.mass[adv]
        groups = m.groups  # extrinsic edges: the kick takes each node's group acceleration
        if groups is not None:
            inv_mass[adv] = 1.0
        # The fused cell pass (intrinsic mesh, no damping, no body force): bulk, kick and the next
        # drift in one pass over the cells; the contact and wall forces reach it through f_extra.
        fused = self.fuse_cell_pass and m.corners and not m.extrinsic and self.beta == 0 and self.body_force is None
        if fused:
            hole = np.unique(m.wall.nodes)
        stability, others = monitors[0], monitors[1:]
        # The monitors with a schedule are asked only from the earliest of their next times on.
        timed = [mon for mon in others if mon.schedule is not None]
        asked = [mon for mon in others if mon.schedule is None and mon.asked_every_step]
        saver = next((mon for mon in others if mon.saves_run), None)  # the checkpoints
        # On a continuous mesh an owned cell may have a ghost vertex, whose v the kick does not form.
        ghost_velocities = not m.corners
        if self.resume_loop is None:
            loop = self._start(monitors, friction, inv_mass, fused)
        else:  # a restart: the state restored (pfdem.output.checkpoint), the loop's variables saved with it
            loop, self.resume_loop = self.resume_loop, None
            state = StepState(self, loop["t"], loop["n"], loop["dt"], False, loop["u"], loop["v_now"], loop["w_ext"],
                              loop["w_coh"] + loop["w_visc"], loop["ratio"], loop["p"],
                              loop["seg_steps"] - (loop["n"] - loop["n_seg"]))
            for mon in monitors:
                mon.resume(state)
            del state
        u, v_half, du, v_now, wall, p, ratio = (loop[k] for k in ("u", "v_half", "du", "v_now", "wall", "p", "ratio"))
        w_ext, w_coh, w_visc = loop["w_ext"], loop["w_coh"], loop["w_visc"]
        dt, t_seg, n_seg, seg_steps, n, drifted = (loop[k] for k in ("dt", "t_seg", "n_seg", "seg_steps", "n",
                                                                      "drifted"))
        if fused:
            has_extra, extra_version = loop["has_extra"], loop["extra_version"]
        elapsed = loop["elapsed"]  # stepping time before this process (a restart's)
        del loop
        upcoming = min((mon.schedule.threshold(dt) for mon in timed), default=math.inf)
        t_start = time.perf_counter()
        contact = self.contact
        clock = self.clock
        # The steps come in segments of equal dt (one with a fixed step): t = t_seg + (k + 1) dt.
        while True:
            t = t_seg + (n - n_seg + 1) * dt
            was_on = contact.on
            t0 = time.perf_counter()
            if drifted:  # the wall work's du of the drift the last fused pass made, as drift makes it
                du[hole] = dt * v_half[hole]
            else:
                if friction:
                    self.u_prev[:] = u
                drift(m.computed.moving, u, v_half, du, dt)
            t1 = time.perf_counter()
            self.exchange.refresh(u)
            t_x = time.perf_counter()
            self.active.update(u, v_half)
            t2 = time.perf_counter()
            clock["active"] += t2 - t_x
            needs = contact.local_needs(u) if contact.on else None
            t3 = time.perf_counter()
            area, needs = self.step_reduction(u, needs)
            ratio = area / self.area0 if self.load.uses_volume else 1.0
            t4 = time.perf_counter()
            if contact.on:
                self.update_contact(u, *needs)
            clock["drift"] += t1 - t0
            clock["exchange"] += t_x - t1
            clock["search"] += t3 - t2 + time.perf_counter() - t4
            clock["load"] += t4 - t3
            wall_old = wall
            f, wall, p, dissipated = self.forces(u, t, ratio, fused)
            t0 = time.perf_counter()
            w_coh += dissipated
            if self.beta > 0:
                # Damping at the half-step velocity; its work on du is dissipated.
                f_visc = np.zeros_like(f)
                m.viscous_forces(v_half, self.beta, f_visc)
                w_visc -= float(np.sum(f_visc[adv] * du[adv]))
                f += f_visc
            w_ext += m.wall.work(wall_old, wall, du)
            if self.body_force is not None:
                w_ext += float(np.sum(self.body_force[adv] * du[adv]))
            last = n - n_seg == seg_steps - 1
            due = []
            if t >= upcoming or last:
                due = [mon for mon in timed if mon.due(n + 1, t, dt, last)]
                upcoming = min((mon.schedule.threshold(dt) for mon in timed), default=math.inf)
            for mon in asked:
                if mon.due(n + 1, t, dt, last):
                    due.append(mon)
            check = stability.due(n + 1, t, dt, last) or (len(due) > 0 and any(mon.writes for mon in due))
            # An adaptive step is re-estimated when contact starts, when its candidate list changes
            # (its springs are counted at the listed cells' nodes only; the decisions are global)
            # and every RESTEP_EVERY steps.
            listed_changed = needs is not None and any(needs)
            restep = self.adaptive and not last and (contact.on != was_on or listed_changed
                                                     or (n + 1) % timestep.RESTEP_EVERY == 0
                                                     or self.cut_anywhere())
            if fused:
                # v_{n+1} is formed only where it is read; then u stays at t for the monitors (and
                # for a new step size) and the next iteration drifts.
                need_v = check or restep or (len(due) > 0 and any(mon.reads_fields for mon in due))
                drifted = not need_v
                if drifted and friction:
                    self.u_prev[:] = u
                if contact.version != extra_version:  # a new candidate list: its cells may carry contact forces
                    a, b = contact.pairs_added_since(extra_version)
                    extra_version = contact.version
                    has_extra[a] = True
                    has_extra[b] = True
                clock["kick"] += time.perf_counter() - t0
                m.step_cells(u, v_half, v_now, inv_mass, has_extra, self.f_extra, dt, need_v, drifted)
                t1 = time.perf_counter()
            else:
                if groups is not None:
                    groups.accelerations(f)
                kick(m.computed.moving, f, inv_mass, v_half, v_now, dt)
                if ghost_velocities and (check or any(mon.reads_fields for mon in due)):
                    self.exchange.refresh(v_now)  # the monitors read v on the owned cells' ghost vertices
                t1 = time.perf_counter()
                clock["kick"] += t1 - t0
            if check or due:
                state = StepState(self, t, n + 1, dt, last, u, v_now, w_ext, w_coh + w_visc, ratio, p,
                                  seg_steps - (n - n_seg) - 1)
                if check:
                    stability(state)
                for mon in due:
                    mon(state)
            clock["output"] += time.perf_counter() - t1
            n += 1
            if last:
                break
            if restep:
                if m.extrinsic:
                    m.edges.cuts_since_restep = 0
                changed = self.step.restep(t, adv, v_half, v_now)
                if changed is not None:
                    dt, seg_steps = changed
                    t_seg, n_seg = t, n
                    upcoming = min((mon.schedule.threshold(dt) for mon in timed), default=math.inf)
            if saver is not None and saver.pending:  # after the step is complete, its size re-estimated too
                t0 = time.perf_counter()
                loop = {"u": u, "v_half": v_half, "du": du, "v_now": v_now, "wall": wall, "p": p, "ratio": ratio,
                        "w_ext": w_ext, "w_coh": w_coh, "w_visc": w_visc, "dt": dt, "t_seg": t_seg, "n_seg": n_seg,
                        "seg_steps": seg_steps, "n": n, "t": t, "drifted": drifted,
                        "elapsed": elapsed + t0 - t_start}
                if fused:
                    loop.update(has_extra=has_extra, extra_version=extra_version)
                saver.save(self, loop)
                del loop
                clock["checkpoint"] += time.perf_counter() - t0
        self.stepping_time = elapsed + time.perf_counter() - t_start
        self.steps_taken = n
        self.u, self.v = u, v_now

    def _start(self, monitors: list[Monitor], friction: bool, inv_mass: np.ndarray, fused: bool) -> dict:
        """The state at t = 0 and the first half step, v_{1/2} = v_0 + dt/2 a_0; the monitors
        started. Returns the time loop's variables."""
        scene, m = self.scene, self.model
        dt, g = self.dt, scene.geometry
        # 2^-52 of the drilled area per unit: exact integer sums far beyond any hole (kernels.borehole).
        self.area_unit = math.pi * max(g.inner_radius, 1e-9) ** 2 * 2.0**-52
        self.area0, _ = self.step_reduction(np.zeros_like(m.X))  # the drilled area (JWL load)
        u = np.zeros((m.nnodes, 2))
        if self.f_int is None:  # freed by an earlier fused run
            self.f_int = np.zeros_like(u)
        self.u_prev = u.copy() if friction else None
        self.slip = np.zeros_like(u) if friction else None
        self.w_friction = 0.0  # friction work of the counted contact pairs
        self.initial_energy = None
        adv, groups = m.advanced, m.groups
        ratio = 1.0
        v0 = np.zeros_like(u)
        if self.initial_velocity is not None:
            v0[adv] = self.initial_velocity(*m.node_places(adv))
            if groups is not None:  # a group moves as one: its momentum's velocity
                v0 *= m.mass[:, None]
                groups.accelerations(v0)
                self.exchange.refresh(v0)  # the ghost rows held momenta
            self.active.sources(np.flatnonzero((v0[m.cell_nodes] != 0).any((1, 2))))
        if self.contact.on:  # several bodies: contact from the first step
            self.update_contact(u)
        f, wall, p, _ = self.forces(u, 0.0, ratio)
        if groups is not None:
            groups.accelerations(f)
        v_half = v0 + 0.5 * dt * (f * inv_mass[:, None])
        loop = {"u": u, "v_half": v_half, "du": np.zeros_like(u), "v_now": np.zeros_like(u), "wall": wall, "p": p,
                "ratio": ratio, "w_ext": 0.0, "w_coh": 0.0, "w_visc": 0.0, "dt": dt, "t_seg": 0.0, "n_seg": 0,
                "seg_steps": self.nsteps, "n": 0, "t": 0.0, "drifted": False, "elapsed": 0.0}
        if fused:
            self.f_int = None  # not formed (memory)
            has_extra = np.zeros(len(m.cell_nodes), bool)
            has_extra[m.wall.loaded_cells()] = True
            loop.update(has_extra=has_extra, extra_version=0)  # no candidate list yet
        start = StepState(self, 0.0, 0, dt, False, u, v0, 0.0, 0.0, ratio, p, self.nsteps)
        for mon in monitors:
            mon.start(start)
        # The phases count the time loop only, as the stepping time does: the forces at t = 0
        # above (the bulk and edge passes' timers) are set-up.
        self.clock.update(dict.fromkeys(self.clock, 0.0))
        # And so does the loop's peak memory: the set-up's is kept, the free heap it leaves goes
        # back to the system, and the peak starts over.
        self.setup_peak_mb = peak_memory_mb()
        return_free_memory()
        self.loop_peak_known = restart_peak_memory()
        return loop

    def cut_anywhere(self) -> bool:
        """Extrinsic edges: whether any rank cut an edge since the step was last re-estimated (a
        cut's compression spring and its split nodes stiffen the mesh; collective on several
        ranks: one reduction of one integer per step, adaptive runs only)."""
        if not self.model.extrinsic:
            return False
        cut = int(self.model.edges.cuts_since_restep > 0)
        return bool(self.comm.allreduce(cut, op=MPI.MAX)) if self.comm.size > 1 else bool(cut)

    @property
    def adaptive(self) -> bool:
        return self.step.adaptive

    @property
    def dt(self) -> float:
        """The step now, s."""
        return self.step.dt

    # ---------------------------------------------------------------- figures
    def figures(self) -> dict:
        """summary.json's figures of the run itself: the mesh counts, the steps taken, the cohesive
        edges (their fracture and zones), contact and the active set (collective)."""
        m, comm, scene = self.model, self.comm, self.scene
        cells = comm.allreduce(len(m.owned_cells))
        steps = self.steps_taken
        present = comm.allreduce(m.edges.count) > 0
        zones = m.edges.zones(scene.geometry, comm, present)
        return {
            "cells": cells,
            "nodes": comm.allreduce(len(m.advanced)),
            **self.step.figures(steps),
            "steps": steps,
            "t_end": scene.t_end,
            "stepping_time_s": self.stepping_time,
            "cell_steps_per_s": cells * steps / max(self.stepping_time, 1e-12),
            "active_set": self.active.figures(comm, cells, steps),
            "flush_subnormals": self.flush_applied,
            "fracture": m.edges.fracture_figures(comm, scene.geometry.center, zones["crushed_radius_m"]),
            "zones": zones,
            "raised_penalty_edges": self.raised_edges,
            "contact": self.contact.figures(m.edges.released_count()),
            **({"extrinsic": m.edges.extrinsic_figures(comm, self.step.dt_range[1])} if m.extrinsic else {}),
        }
