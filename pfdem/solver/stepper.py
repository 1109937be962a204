"""Explicit central-difference time stepping of the FDEM model, with histories and frames.

    a_n       = M^-1 (f_ext(t_n, x_n) + f_int(u_n))        (f_int: bulk + cohesive, sign included)
    v_{n+1/2} = v_{n-1/2} + dt a_n                          (v_{1/2} = v_0 + dt/2 a_0)
    u_{n+1}   = u_n + dt v_{n+1/2}

The stable step is dt = cfl * 2 / omega_max with omega_max^2 bounded by Gershgorin
(sum_j |K_ij| / m_i over nodes and directions, bulk plus cohesive penalty), reduced
over all ranks once. Energies (J per m of thickness):

* external work W = sum over steps of (f_ext_n + f_ext_{n+1})/2 . (u_{n+1} - u_n);
* kinetic K = 1/2 sum m v^2 with v_n = v_{n-1/2} + dt/2 a_n, strain U = 1/2 sum A s:e;
* cohesive_elastic C = sum w psi, the springs' stored energy,
  psi = ((1 - D [d_n > 0]) K_n d_n^2 + (1 - D) K_s d_s^2) / 2;
* dissipated D = sum w psi_0 dD over the steps (psi_0 at the step's mid-separation),
  psi_0 = (K_n <d_n>^2 + K_s d_s^2)/2 the
  undamaged tensile energy (the rate -dpsi/dD dD of a damage model: never negative,
  and exactly G per unit area for a complete failure), plus the work of viscous damping;
* contact: the penalty energy of the acting contact springs is held in C (column
  ``contact_elastic`` shows it alone) and the friction work in D (column ``contact``);
* balance_error = (W - K - U - C - D) / max(W, tiny) (with an initial velocity, as in the
  tests, its kinetic energy K_0 joins W: (W + K_0 - K - U - C - D) / (W + K_0)).

Each step makes one ghost exchange (u) and, for the JWL load or with contact, one
reduction of three integers: the borehole area and contact's search decisions, so that
every rank rebuilds its candidate list at the same steps and the free-edge masks travel
only after one changed (Simulation.step_reduction). Until the first edge is fully damaged,
contact adds one reduction per step (whether to switch on). Energies and gauges reduce
only when a history row is due. A serial run makes no MPI call in the time loop.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

from pfdem import fracture
from pfdem.errors import InstabilityError, PfdemError
from pfdem.laws import cohesive as law
from pfdem.laws.elasticity import von_mises
from pfdem.laws.loads import make_load
from pfdem.mesh.topology import GRAIN_BOUNDARY, INTRAGRANULAR, point_in_triangles
from pfdem.microstructure.specimen import specimen_radius
from pfdem.output.fields import FieldWriter
from pfdem.solver import kernels
from pfdem.solver.active import ActiveSet
from pfdem.solver.contact import Contact, PartitionContactError
from pfdem.solver.exchange import GhostExchange
from pfdem.solver.floating import flushed_subnormals
from pfdem.solver.model import Model

TINY = 1e-30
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
#: Steps between stability checks when no history row is due.
CHECK_EVERY = 200
#: Steps between re-estimates of an adaptive step (and at the step contact starts).
RESTEP_EVERY = 100


def next_time(t: float, every: float, dt: float) -> float:
    """The first multiple of ``every`` after t (beyond round-off); inf for every = 0."""
    if every <= 0:
        return math.inf
    return (math.floor((t + 1e-9 * dt) / every) + 1) * every


class Simulation:
    """One run: model, contact, load, stable step, histories and frames.

    For programmatic use (the verification tests): ``initial_velocity(X, C) -> (n, 2)`` and
    ``body_acceleration(X, C) -> (n, 2)`` (m/s^2, e.g. gravity) are optional initial and
    body loads, given the reference node positions X and the centroids C of the nodes'
    cells (which body a node on an interface belongs to); ``monitor(sim, t, u, v)`` is
    called at every history row; after ``run`` the final state is in ``u`` and ``v``.
    """

    #: Run the cell pass fused with the kick and the drift where it applies (intrinsic mesh, no
    #: damping, no body force); False keeps the separate passes (the tests compare the two).
    fuse_cell_pass = True

    def __init__(self, scene, part, comm, say=lambda *a: None, initial_velocity=None, body_acceleration=None,
                 monitor=None):
        self.scene, self.part, self.comm, self.say = scene, part, comm, say
        self.model = Model(scene, part)
        #: Seconds per phase of the time loop, summed over the steps (summary.json "timing"); the
        #: force kernels' share is kept by the model.
        self.clock = self.model.clock
        self.clock.update({k: 0.0 for k in ("drift", "exchange", "active", "search", "contact", "load", "kick", "output")})
        self.contact = Contact(scene, self.model, part, comm)
        self.f_int = np.zeros((self.model.nnodes, 2))
        self.f_extra = np.zeros((self.model.nnodes, 2))  # contact and wall forces (Simulation.forces)
        # A body force moves every node at once: no cell is at rest to skip.
        self.active = ActiveSet(self.model, part, scene.solver.active_set and body_acceleration is None)
        self.active.sources(self.model.loaded_cells())
        self.exchange = GhostExchange(self.model, comm)
        self.load = make_load(scene.explosive, scene.base_dir)
        self.initial_velocity = initial_velocity
        self.monitor = monitor
        self.body_force = None
        if body_acceleration is not None:
            adv = self.model.advanced
            self.body_force = np.zeros((self.model.nnodes, 2))
            self.body_force[adv] = self.model.mass[adv, None] * body_acceleration(*self.model.node_places(adv))
        self.adaptive = scene.solver.time_step == "adaptive"
        # A fixed step counts contact's springs from the start; an adaptive one once contact is on.
        self.omega_max = self.bound_omega(self.contact.enabled and (self.contact.on or not self.adaptive))
        xi = scene.solver.damping
        # Stiffness-proportional damping with ratio xi at omega_max: beta = 2 xi / omega_max, and
        # the central-difference limit becomes dt <= (2 / omega_max) (sqrt(1 + xi^2) - xi).
        self.beta = 2.0 * xi / self.omega_max
        self.dt_stable = 2.0 / self.omega_max * (math.sqrt(1.0 + xi * xi) - xi)
        self.dt = scene.solver.cfl * self.dt_stable
        self.nsteps = max(1, int(math.ceil(scene.t_end / self.dt - 1e-9)))
        self.dt = scene.t_end / self.nsteps
        self.dt_range = [self.dt, self.dt]  # smallest and largest step taken
        self.step_changes = 0
        kernels.warm_up()
        if self.beta > 0 and self.model.ncoh:  # the damping's cohesive part uses the numpy laws' ufuncs
            law.tractions(*np.zeros((3, 1)), *np.ones((2, 1)))
        self._setup_gauges()
        raised = comm.allreduce(int(self.model.coh_raised[self.model.coh_owned].sum()) if self.model.ncoh else 0)
        self.raised_edges = raised
        # Running figures of the run, reported in summary.json.
        self.max_abs_balance = 0.0
        self.max_work = 0.0
        self.initial_energy = 0.0  # kinetic energy of an initial velocity (programmatic use)
        self.w_friction = 0.0  # friction work of the counted contact pairs (reset by run)
        self.ppv = {g.name: 0.0 for g in scene.gauges}
        self.flush_applied = False  # set by run

    # ----------------------------------------------------------------- gauges
    def _setup_gauges(self):
        """Each gauge lives in the owned cell that contains it (barycentric test); on a shared
        side, the containing cell with the smallest serial id, on any number of ranks."""
        m = self.model
        self.gauges = []
        cells = m.owned_cells
        xy = self.part.cell_xy[cells]
        for gauge in self.scene.gauges:
            inside, lam = point_in_triangles(xy, np.asarray(gauge.position))
            hit = np.flatnonzero(inside)
            hit = hit[np.argsort(self.part.cell_id[cells[hit]], kind="stable")]  # smallest serial id first
            serial = int(self.part.cell_id[cells[hit[0]]]) if len(hit) else 2**31
            best = self.comm.allreduce(serial, op=MPI.MIN)
            if best == 2**31:
                raise PfdemError(f"gauge '{gauge.name}' at {list(gauge.position)} lies in no cell of the mesh")
            mine = len(hit) and serial == best
            if mine:
                self.gauges.append((gauge, cells[hit[0]], lam[hit[0]]))

    def gauge_rows(self, t, u, v):
        rows = []
        cx, cy = self.scene.geometry.center
        m = self.model
        for gauge, k, lam in self.gauges:
            nodes = m.cell_nodes[k]
            uu, vv = lam @ u[nodes], lam @ v[nodes]
            s = m.bulk_state(u, np.array([k]))[2][0]
            th = math.atan2(gauge.position[1] - cy, gauge.position[0] - cx)
            c, sn = math.cos(th), math.sin(th)
            srr = s[0] * c * c + s[1] * sn * sn + 2 * s[2] * sn * c
            stt = s[0] * sn * sn + s[1] * c * c - 2 * s[2] * sn * c
            rows.append((gauge.name, gauge.position[0], gauge.position[1], *uu, *vv, *s, srr, stt))
        if self.comm.size == 1:  # no MPI call in a serial time loop
            return rows
        rows = self.comm.gather(rows, root=0)
        if self.comm.rank != 0:
            return []
        order = {g.name: i for i, g in enumerate(self.scene.gauges)}
        return sorted((r for part in rows for r in part), key=lambda r: order[r[0]])

    # ---------------------------------------------------------------- forces
    def forces(self, u, t, volume_ratio, fused=False):
        """Internal (bulk + cohesive + contact) and external (borehole pressure, body force)
        nodal forces at time t, the pressure, and the energy dissipated by the damage growth
        and the friction they caused. Releases the edges that broke open to contact.

        ``fused``: the bulk is left to the cell pass fused with the kick (Model.step_cells), which
        adds ``self.f_extra`` on the flagged cells and zeroes it there; f is not formed (None).

        The contact and wall forces are summed in ``self.f_extra`` (from zero), then added to the
        bulk and cohesive force, f = f_cells + f_extra, in both ways: the fused pass is the same
        to the last bit as this one followed by :func:`kernels.kick` and :func:`kernels.drift`."""
        m, contact, clock = self.model, self.contact, self.clock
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
        full = m.newly_full_edges(t) if became_full else ()
        if contact.enabled:
            if len(full):
                contact.mark_damaged(full)
            if released:
                contact.released(m.release_edges())
            if not contact.on:
                contact.switch_on(len(full))
        t0 = time.perf_counter()
        p = self.load(t, volume_ratio)
        wall = m.pressure_forces(u, p, extra)
        if not fused:
            f_int += extra
            extra.fill(0.0)
            if self.body_force is not None:
                f_int += self.body_force
        clock["load"] += time.perf_counter() - t0
        return f_int, wall, p, dissipated

    def update_contact(self, u, *needs) -> None:
        """Contact's candidate list, kept current; a new list's cells join the active set.
        ``needs``: the search decisions of :meth:`step_reduction` (none: this rank's own)."""
        before = self.contact.version
        self.contact.update(u, *needs)
        if self.active.on and self.contact.version != before:
            self.active.sources(np.concatenate([self.contact.pair_a, self.contact.pair_b]))

    def step_reduction(self, u, contact_needs=None):
        """The step's one reduction: the borehole's area (with a JWL load) and contact's two
        search decisions (rebuild, exchange the masks: each rank's, or-ed), in one Allreduce of
        three int64. The area is summed exactly: each wall edge's term in units of area_unit as
        an int64, so the total is the same to the last bit however the edges are partitioned.
        Returns the area (0 without a JWL load) and the decisions (None without contact). A
        serial run, or one with neither, makes no call."""
        uses_volume = self.load.uses_volume
        units = self.model.borehole_area_units(u, self.scene.geometry.center, self.area_unit) if uses_volume else 0
        if self.comm.size > 1 and (uses_volume or contact_needs is not None):
            rebuild, masks = contact_needs if contact_needs is not None else (False, False)
            buf = np.array([units, rebuild, masks], np.int64)
            self.comm.Allreduce(MPI.IN_PLACE, buf, op=MPI.SUM)
            units = int(buf[0])
            if contact_needs is not None:
                contact_needs = (bool(buf[1]), bool(buf[2]))
        return (float(units) * self.area_unit if uses_volume else 0.0), contact_needs

    def bound_omega(self, with_contact: bool) -> float:
        """omega_max over all ranks (collective): the Gershgorin bound of the bulk and the cohesive
        edges in the kernel, plus contact's springs if ``with_contact``."""
        rows = self.contact.stiffness_rows() if with_contact else None
        return math.sqrt(self.comm.allreduce(self.model.stiffness_bound(rows), op=MPI.MAX))

    def stable_step(self) -> float:
        """The stable step now (collective): 2 / omega_max (sqrt(1 + xi^2) - xi) with omega_max^2 the
        Gershgorin bound of the bulk, the cohesive edges still in the kernel and, once contact is
        on, its springs; xi = beta omega_max / 2 is the damping ratio of the fixed beta at omega_max."""
        omega = self.bound_omega(self.contact.on)
        xi = 0.5 * self.beta * omega
        return 2.0 / omega * (math.sqrt(1.0 + xi * xi) - xi)

    def _restep(self, t: float, adv, v_half, v_now):
        """Adaptive step: the step that keeps cfl of the stable step now, rounded so that whole steps
        end at t_end. The half-step velocity is rescaled to the new step, v_{n+1/2} = v_n + dt' a_n / 2.
        Returns (dt, steps left) or None when the step stays."""
        remaining = self.scene.t_end - t
        new = self.scene.solver.cfl * self.stable_step()
        steps = max(1, int(math.ceil(remaining / new - 1e-9)))
        new = remaining / steps
        if abs(new - self.dt) <= 0.01 * self.dt:  # not worth a change
            return None
        v_half[adv] = v_now[adv] + (new / self.dt) * (v_half[adv] - v_now[adv])
        self.dt = new
        self.dt_range = [min(self.dt_range[0], new), max(self.dt_range[1], new)]
        self.step_changes += 1
        return new, steps

    # ------------------------------------------------------------------- run
    def run(self, out: Path) -> dict:
        """Step from 0 to t_end writing the outputs into ``out``, with subnormal numbers flushed to
        zero if ``solver.flush_subnormals`` (pfdem.solver.floating); returns the loop's timing."""
        with flushed_subnormals(self.scene.solver.flush_subnormals) as applied:
            self.flush_applied = applied
            return self._run(out)

    def _run(self, out: Path) -> dict:
        scene, m = self.scene, self.model
        dt, nsteps = self.dt, self.nsteps
        g = scene.geometry
        # 2^-52 of the drilled area per unit: exact int64 sums up to ~2000 times that area.
        self.area_unit = math.pi * max(g.inner_radius, 1e-9) ** 2 * 2.0**-52
        self.area0, _ = self.step_reduction(np.zeros_like(m.X))  # the drilled area (JWL load)
        u = np.zeros((m.nnodes, 2))
        if self.f_int is None:  # freed by an earlier fused run
            self.f_int = np.zeros_like(u)
        # u of the previous step on every local node, and u - u_prev: friction's slip, only with friction.
        friction = self.contact.enabled and self.contact.friction > 0
        self.u_prev = u.copy() if friction else None
        self.slip = np.zeros_like(u) if friction else None
        self.w_friction = 0.0  # friction work of the counted contact pairs
        adv = m.advanced
        inv_mass = np.zeros(m.nnodes)
        inv_mass[adv] = 1.0 / m.mass[adv]
        ratio = 1.0
        v0 = np.zeros_like(u)
        if self.initial_velocity is not None:
            v0[adv] = self.initial_velocity(*m.node_places(adv))
            self.active.sources(np.flatnonzero((v0[m.cell_nodes] != 0).any((1, 2))))
        if self.contact.on:  # several bodies: contact from the first step
            self.update_contact(u)
        f, wall, p, _ = self.forces(u, 0.0, ratio)
        acc = f * inv_mass[:, None]
        v_half = v0 + 0.5 * dt * acc
        del acc
        # The fused cell pass (intrinsic mesh, no damping, no body force): bulk, kick and the next
        # drift in one pass over the cells; the contact and wall forces reach it through f_extra.
        fused = self.fuse_cell_pass and m.intrinsic and self.beta == 0 and self.body_force is None
        if fused:
            self.f_int = f = None  # not formed (memory)
            has_extra = np.zeros(len(m.cell_nodes), bool)
            has_extra[m.loaded_cells()] = True
            extra_version = 0  # no candidate list yet
            hole = np.unique(m.hole_nodes)
        drifted = False  # u already advanced to this step by the last fused pass
        w_ext = 0.0
        w_coh = 0.0  # energy dissipated by damage growth on owned edges
        w_visc = 0.0  # energy dissipated by viscous damping
        writer, hist = self._open_outputs(out)
        try:
            every = scene.output.every
            hevery = scene.output.history_every
            next_frame = every if every > 0 else math.inf
            next_hist = hevery
            self._frame(writer, 0.0, u, v0)
            self._history(hist, 0.0, 0, u, v0, w_ext, 0.0, ratio, p)
            del v0  # not needed again (memory)
            t_start = time.perf_counter()
            last_report = t_start
            du = np.zeros_like(u)
            v_now = np.zeros_like(u)
            contact = self.contact
            clock = self.clock
            # The steps come in segments of equal dt (one with a fixed step): t = t_seg + (k + 1) dt.
            t_seg, n_seg, seg_steps = 0.0, 0, nsteps
            n = 0
            while True:
                t = t_seg + (n - n_seg + 1) * dt
                was_on = contact.on
                t0 = time.perf_counter()
                if drifted:  # the wall work's du of the drift the last fused pass made, as drift makes it
                    du[hole] = dt * v_half[hole]
                else:
                    if friction:
                        self.u_prev[:] = u
                    kernels.drift(m.moving, u, v_half, du, dt)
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
                w_ext += m.wall_work(wall_old, wall, du)
                if self.body_force is not None:
                    w_ext += float(np.sum(self.body_force[adv] * du[adv]))
                last = n - n_seg == seg_steps - 1
                write_hist = t >= next_hist - 1e-12 * dt or hevery == 0 or last
                check = not write_hist and (n + 1) % CHECK_EVERY == 0
                write_frame = t >= next_frame - 1e-12 * dt or last
                restep = self.adaptive and not last and (contact.on != was_on or (n + 1) % RESTEP_EVERY == 0)
                if fused:
                    # v_{n+1} is formed only where it is read; then u stays at t for the outputs
                    # (and for a new step size) and the next iteration drifts.
                    need_v = write_hist or check or write_frame or restep
                    drifted = not need_v
                    if drifted and friction:
                        self.u_prev[:] = u
                    if contact.version != extra_version:  # a new candidate list: its cells may carry contact forces
                        extra_version = contact.version
                        has_extra[contact.pair_a] = True
                        has_extra[contact.pair_b] = True
                    clock["kick"] += time.perf_counter() - t0
                    m.step_cells(u, v_half, v_now, inv_mass, has_extra, self.f_extra, dt, need_v, drifted)
                    t1 = time.perf_counter()
                else:
                    kernels.kick(m.moving, f, inv_mass, v_half, v_now, dt)
                    t1 = time.perf_counter()
                    clock["kick"] += t1 - t0
                if write_hist:
                    next_hist = next_time(t, hevery, dt)
                    self._history(hist, t, n + 1, u, v_now, w_ext, w_coh + w_visc, ratio, p)
                elif check:
                    self._check(t, n + 1, u, v_now, w_ext, w_coh + w_visc)
                if write_frame:
                    next_frame = next_time(t, every, dt)
                    self._frame(writer, t, u, v_now)
                now = time.perf_counter()
                clock["output"] += now - t1
                if now - last_report > 2.0:
                    rate = (n + 1) / (now - t_start)
                    left = seg_steps - (n - n_seg) - 1
                    self.say(f"  t = {t * 1e6:8.3f} us ({100 * t / scene.t_end:5.1f} %), {rate:8.0f} steps/s, "
                             f"ETA {left / rate:6.1f} s")
                    last_report = now
                n += 1
                if last:
                    break
                if restep:
                    changed = self._restep(t, adv, v_half, v_now)
                    if changed is not None:
                        dt, seg_steps = changed
                        t_seg, n_seg = t, n
        except PfdemError:
            raise  # raised by collective checks, on every rank at once
        except BaseException:
            # An error on one rank only: the others would wait in the next collective (closing the
            # parallel HDF5 file is one), so stop them all. Frames are flushed as they are written.
            if self.comm.size > 1:
                import traceback

                traceback.print_exc()
                sys.stderr.flush()
                self.comm.Abort(1)
            raise
        finally:  # every frame and row written so far stays readable, also after an instability
            writer.close()
            for f in hist.values():
                f.close()
        stepping = time.perf_counter() - t_start
        self.u, self.v = u, v_now
        return {"stepping_time_s": stepping, "steps": n}

    # ---------------------------------------------------------- diagnostics
    def energies(self, u, v, w_ext, w_coh):
        """Global (K, U, C, D, W) from this rank's owned parts (one reduction); C includes the
        contact penalty energy and D the friction work, which are kept in ``contact_energies``."""
        m = self.model
        adv = m.advanced
        kinetic = 0.5 * float(np.sum(m.mass[adv, None] * v[adv] ** 2))
        cells = m.owned_cells
        strain_e = kernels.strain_energy(u, m.cell_nodes, cells, m.grad, m.area, m.lam, m.mu, m.corotational)
        coh_e = m.cohesive_energy() if m.ncoh else 0.0
        penalty = self.contact.potential if self.contact.on else 0.0
        friction = self.w_friction
        local = np.array([kinetic, strain_e, coh_e + penalty, w_coh + friction, w_ext, penalty, friction])
        total = self.comm.allreduce(local, op=MPI.SUM) if self.comm.size > 1 else local
        kinetic, strain_e, coh_e, dissipated, w_ext, penalty, friction = total
        self.contact_energies = (penalty, friction)
        return kinetic, strain_e, coh_e, dissipated, w_ext

    def _check(self, t, step, u, v, w_ext, w_coh):
        m = self.model
        local_bad = not (np.isfinite(u[m.advanced]).all() and np.isfinite(v[m.advanced]).all())
        flags = np.array([local_bad, self.contact.unmirrored], np.int64)
        if self.comm.size > 1:
            local_flags, flags = flags, np.empty_like(flags)
            self.comm.Allreduce(local_flags, flags, op=MPI.MAX)
        if flags[1]:
            raise PartitionContactError(
                f"at step {step}, t = {t:.4g} s, contact pairs act across the partition boundary between cells that "
                f"one of their owners does not hold (fragments moved further than the ghost layer): raise "
                f"contact.ghost_layers (now {self.scene.contact.ghost_layers}) or run on fewer ranks")
        any_bad = bool(flags[0])
        energies = None if any_bad else self.energies(u, v, w_ext, w_coh)
        if energies is not None:
            kinetic, strain_e, coh_e, dissipated, w_ext = energies
            self.max_work = max(self.max_work, abs(w_ext))
            held = kinetic + strain_e + coh_e
            # The first steps' energies are dominated by the start-up of central differences.
            if step == 0:
                self.initial_energy = held
            scale = self.max_work + self.initial_energy  # largest energy supplied so far
            balanced = (step < BALANCE_FROM_STEP or scale < 1e-12
                        or abs(w_ext + self.initial_energy - held - dissipated) <= BALANCE_LIMIT * scale)
            grown = step >= WARMUP_STEPS and held > ENERGY_GROWTH * scale
            if balanced and not grown:
                return energies
        self._raise_unstable(t, step, u, v)

    def _raise_unstable(self, t, step, u, v):
        m = self.model
        speed = np.where(np.isfinite(v[m.advanced]).all(1), np.linalg.norm(np.nan_to_num(v[m.advanced], nan=np.inf), axis=1), np.inf)
        local = (float(speed.max()) if len(speed) else -1.0, self.comm.rank)
        worst = self.comm.allreduce(local, op=MPI.MAXLOC) if self.comm.size > 1 else local
        where = ""
        if worst[1] == self.comm.rank and len(speed):
            node = m.advanced[int(np.argmax(speed))]
            cell = int(np.flatnonzero((m.cell_nodes == node).any(1))[0])
            x, y = m.X[node]
            where = f"cell {int(self.part.cell_id[cell])} at ({x:.4g}, {y:.4g}) m"
        where = self.comm.bcast(where, root=worst[1]) if self.comm.size > 1 else where
        cfl = self.scene.solver.cfl
        cause = (f"solver.cfl = {cfl} exceeds 1: the time step dt = {self.dt:.3g} s is above the stable limit "
                 f"{self.dt_stable:.3g} s set by the stiffest element or cohesive penalty"
                 if cfl > 1 else
                 f"energy grew beyond the work supplied, or its balance was lost, at dt = {self.dt:.3g} s "
                 f"(stable estimate {self.dt_stable:.3g} s); "
                 "lower solver.cfl or the cohesive penalty (interfaces.stiffness_factor)")
        raise InstabilityError(f"unstable at step {step}, t = {t:.4g} s, fastest node in {where}: {cause}")

    # --------------------------------------------------------------- outputs
    def _open_outputs(self, out: Path):
        m, part = self.model, self.part
        owned = m.owned_cells[np.argsort(part.cell_id[m.owned_cells])]
        self.out_cells = owned
        static = {"grain": part.cell_grain[owned].astype(np.int32), "mineral": part.cell_mineral[owned].astype(np.int32),
                  "cell_id": part.cell_id[owned].astype(np.int32)}
        edge_xy, edge_static = None, None
        if m.ncoh:
            oe = np.flatnonzero(m.coh_owned)
            oe = oe[np.argsort(m.coh_id[oe])]
            self.out_edges = oe
            edge_xy = m.X[m.nodeA[oe]]
            edge_static = {"kind": m.coh_kind[oe].astype(np.int32), "edge_id": m.coh_id[oe].astype(np.int32)}
        writer = FieldWriter(out, self.comm, part.cell_xy[owned], static, edge_xy, edge_static)
        hist = {}
        if self.comm.rank == 0:
            hist["gauges"] = open(out / "gauges.csv", "w", buffering=1)
            hist["gauges"].write("t,gauge,x,y,ux,uy,vx,vy,sxx,syy,sxy,srr,stt\n")
            hist["energy"] = open(out / "energy.csv", "w", buffering=1)
            hist["energy"].write("t,kinetic,strain,cohesive_elastic,dissipated,external_work,balance_error,"
                                 "contact_elastic,contact\n")
            hist["load"] = open(out / "load.csv", "w", buffering=1)
            hist["load"].write("t,volume_ratio,pressure\n")
        return writer, hist

    def _history(self, hist, t, step, u, v, w_ext, w_coh, ratio, p):
        energies = self._check(t, step, u, v, w_ext, w_coh)
        kinetic, strain_e, coh_e, dissipated, w_ext_total = energies
        supplied = w_ext_total + self.initial_energy
        balance = (supplied - kinetic - strain_e - coh_e - dissipated) / max(abs(supplied), TINY)
        if abs(supplied) > 1e-12:
            self.max_abs_balance = max(self.max_abs_balance, abs(balance))
        self.last_energies = energies
        if self.monitor is not None:
            self.monitor(self, t, u, v)
        rows = self.gauge_rows(t, u, v)
        self.record_ppv(rows)
        if self.comm.rank != 0:
            return
        for r in rows:
            hist["gauges"].write(f"{t!r},{r[0]}," + ",".join(repr(float(x)) for x in r[1:]) + "\n")
        row = (t, kinetic, strain_e, coh_e, dissipated, w_ext_total, balance, *self.contact_energies)
        hist["energy"].write(",".join(repr(float(x)) for x in row) + "\n")
        hist["load"].write(f"{t!r},{ratio!r},{p!r}\n")

    def record_ppv(self, rows):
        for r in rows:
            self.ppv[r[0]] = max(self.ppv[r[0]], math.hypot(r[5], r[6]))  # (vx, vy)

    def _frame(self, writer, t, u, v):
        m, fields = self.model, set(self.scene.output.fields)
        cells = self.out_cells
        nodes = m.cell_nodes[cells].ravel()
        node_f, cell_f, edge_f = {}, {}, {}
        if "displacement" in fields:
            node_f["displacement"] = u[nodes]
        if "velocity" in fields:
            node_f["velocity"] = v[nodes]
        if fields & {"stress", "von_mises"}:
            _, _, stress = m.bulk_state(u, cells)
            if "stress" in fields:
                cell_f["stress"] = stress
            if "von_mises" in fields:
                cell_f["von_mises"] = von_mises(stress, m.nu[cells])
        if m.ncoh and "damage" in fields:
            d = m.edge_damage()[self.out_edges]
            edge_f["damage"] = d
            edge_f["broken"] = (d >= 1.0).astype(np.int32)
            edge_f["mode"] = m.edge_mode()[self.out_edges].astype(np.int32)
            edge_f["failure_time"] = np.nan_to_num(m.failure_time[self.out_edges], nan=-1.0)
        writer.write(t, node_f, cell_f, edge_f)

    # --------------------------------------------------------------- summary
    def _reduce(self, x, op=MPI.SUM):
        """x reduced over the ranks (x itself on one rank)."""
        return self.comm.allreduce(x, op=op) if self.comm.size > 1 else x

    def contact_summary(self) -> dict:
        """Contact figures (collective): released edges, candidate pairs, searches and their time,
        and the pair evaluations: made, and skipped as apart (summed over the steps)."""
        c, m = self.contact, self.model
        released = int(m.coh_owned.sum() - m.coh_owned[m.coh_active].sum()) if m.ncoh else 0
        red = self._reduce
        return {"model": self.scene.contact.model if c.enabled else "none",
                "released_edges": red(released), "max_candidate_pairs": red(c.max_pairs),
                "rebuilds": red(c.rebuilds, MPI.MAX), "additions": red(c.additions, MPI.MAX),
                "search_time_s": red(c.search_time, MPI.MAX), "pair_evaluations": red(c.evaluated),
                "pairs_skipped_apart": red(c.skipped)}

    def fracture_summary(self) -> dict:
        m = self.model
        kinds = ((INTRAGRANULAR, "intragranular"), (GRAIN_BOUNDARY, "grain_boundary"))
        broken = {name: 0 for _, name in kinds}
        length = {name: 0.0 for _, name in kinds}
        damaged = {name: 0.0 for _, name in kinds}
        # Mode at initiation and failure time of the broken edges (docs/theory.md).
        mode = {name: {"tensile": 0, "shear": 0} for _, name in kinds}
        first, last = np.inf, -np.inf
        if m.ncoh:
            d, edge_mode = m.edge_damage(), m.edge_mode()
            for kind, name in kinds:
                sel = m.coh_owned & (m.coh_kind == kind)
                gone = sel & (d >= 1)
                broken[name] = int(gone.sum())
                length[name] = float(m.coh_length[gone].sum())
                damaged[name] = float(m.coh_length[sel & (d > 0) & (d < 1)].sum())
                mode[name] = {"tensile": int((edge_mode[gone] == 0).sum()), "shear": int((edge_mode[gone] == 1).sum())}
            times = m.failure_time[m.coh_owned & ~np.isnan(m.failure_time)]
            if len(times):
                first, last = float(times.min()), float(times.max())
        red = self._reduce
        broken = {k: red(v) for k, v in broken.items()}
        length = {k: red(v) for k, v in length.items()}
        damaged = {k: red(v) for k, v in damaged.items()}
        mode = {k: {side: red(n) for side, n in v.items()} for k, v in mode.items()}
        first, last = red(first, MPI.MIN), red(last, MPI.MAX)
        total = sum(length.values())
        return {"broken": broken, "crack_length_m": length,
                "intergranular_fraction": length["grain_boundary"] / total if total > 0 else 0.0,
                "damaged_length_m": damaged, "mode_at_initiation": mode,
                "failure_time_s": {"first": first if np.isfinite(first) else None,
                                   "last": last if np.isfinite(last) else None}}

    def zones(self) -> dict:
        """Crushed zone, radial and circumferential cracks (collective; pfdem.fracture, docs/theory.md)."""
        m, g = self.model, self.scene.geometry
        if not m.ncoh:
            return fracture.no_zones()
        own = m.coh_owned
        c = np.asarray(g.center, float)
        outer = specimen_radius(g.shape, g.outer_radius, g.size)
        ends = np.stack([m.X[m.nodeA[own, 0]], m.X[m.nodeA[own, 1]]], axis=1)
        return fracture.zones(np.linalg.norm(m.coh_mid[own] - c, axis=1), m.edge_damage()[own] >= 1, ends,
                              m.coh_vertices[own], m.coh_length[own], c, g.inner_radius, outer, self.comm)
