"""The cohesive edges of one rank: their geometry, penalties, law rows, damage state and figures.

Every interior edge of the mesh (intragranular or grain boundary) ties the nodes of its two
cells (a node per cell corner, :class:`pfdem.solver.nodes.Nodes`) through two integration
points at its end nodes (Newton-Cotes/Lobatto): point 0 at vertex p, point 1 at vertex q,
weight w = L / 2. The point k = 2 e + p acts with +T_k on node_a[e, p] (cell a) and -T_k on
node_b[e, p] (cell b); the normal n points from cell a towards cell b.

The edges held are every edge with both cells on this rank, also between two ghost cells:
those are evaluated as their owner does (their nodes are exchanged), so that the owner of a
cell knows the damage of every edge at its vertices (contact faces). Energies and figures
count owned edges only, so that a global sum counts each once.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from mpi4py import MPI

from pfdem import fracture
from pfdem.laws import cohesive as law
from pfdem.mesh.topology import GRAIN_BOUNDARY, INTRAGRANULAR
from pfdem.microstructure.specimen import specimen_radius
from pfdem.solver.kernels import cohesive as kernels
from pfdem.solver.kernels import extrinsic as xkernels
from pfdem.solver.kernels.arrays import select

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from pfdem.partition import Partition
    from pfdem.scene.schema import Geometry, Scene
    from pfdem.solver.nodes import Nodes

#: The kinds of cohesive edge, as the law table's rows and summary.json's names.
KINDS = ((INTRAGRANULAR, "intragranular"), (GRAIN_BOUNDARY, "grain_boundary"))


def cohesive_slots(node_a: np.ndarray, node_b: np.ndarray, edge_id: np.ndarray,
                   nnodes: int) -> tuple[np.ndarray, np.ndarray]:
    """The per-node table the cell pass reads its cohesive forces through.

    Point k = 2 e + p of edge e acts with +T_k on node_a[e, p] and -T_k on node_b[e, p]. A node
    (one cell's corner) carries at most two points, one on each of its cell's edges at that
    corner. ``slot[n]`` lists them (-1 for none) by increasing serial edge id, so that the sum
    has the same order on any number of ranks; ``side[n]`` is +1 (A) or -1 (B).
    """
    npts = node_a.size
    nodes = np.concatenate([node_a.ravel(), node_b.ravel()])
    points = np.concatenate([np.arange(npts), np.arange(npts)])
    sides = np.repeat(np.array([1, -1], np.int8), npts)
    order = np.lexsort((points % 2, edge_id[points // 2], nodes))
    nodes, points, sides = nodes[order], points[order], sides[order]
    first = np.searchsorted(nodes, nodes)  # nodes is sorted: the start of each node's run
    rank = np.arange(len(nodes)) - first
    if len(rank) and rank.max() > 1:
        raise RuntimeError("a node carries more than two cohesive integration points")
    slot = np.full((nnodes, 2), -1, np.int32)
    side = np.zeros((nnodes, 2), np.int8)
    slot[nodes, rank] = points
    side[nodes, rank] = sides
    return slot, side


class CohesiveEdges:
    """The cohesive edges of one rank (none for a continuous mesh); see the module docstring."""

    def __init__(self, scene: Scene, part: Partition, nodes: Nodes, youngs_modulus: np.ndarray, present: bool):
        """``nodes``: the rank's node layout; ``youngs_modulus``: of every local cell; ``present``:
        whether the mesh has cohesive edges at all (intrinsic interfaces)."""
        # Without cohesive edges (a continuous mesh) every array is empty, as the kernels take them.
        inner = np.flatnonzero(np.isin(part.edge_kind, (INTRAGRANULAR, GRAIN_BOUNDARY)) & present)
        cells, found = part.local_cells(part.edge_cells[inner])
        both_local = found.all(1)
        edges = inner[both_local]
        ca, cb = cells[both_local, 0], cells[both_local, 1]
        # Stored in the order of their first cell (then of their serial id), the order the edge
        # pass walks them in: every per-edge array is then read front to back while the nodes
        # are visited nearly in memory order. The sums at the nodes do not depend on it: each
        # node takes its points in serial-edge-id order (cohesive_slots), on any number of ranks.
        order = np.lexsort((part.edge_id[edges], np.minimum(ca, cb)))
        edges, ca, cb = edges[order], ca[order], cb[order]
        self.owned = part.edge_owned[edges]
        self.kind = part.edge_kind[edges]
        self.id = part.edge_id[edges]
        vp, vq = part.edge_vertices[edges, 0], part.edge_vertices[edges, 1]
        self.cells = np.stack([ca, cb], axis=1)
        self.vertices = np.stack([vp, vq], axis=1)
        self.node_a = np.stack([nodes.node_of(ca, vp), nodes.node_of(ca, vq)], axis=1)
        self.node_b = np.stack([nodes.node_of(cb, vp), nodes.node_of(cb, vq)], axis=1)
        xp, xq = nodes.X[self.node_a[:, 0]], nodes.X[self.node_a[:, 1]]
        self.length = np.linalg.norm(xq - xp, axis=1)
        t = (xq - xp) / self.length[:, None]
        n = np.stack([t[:, 1], -t[:, 0]], axis=1)
        towards_b = np.einsum("ij,ij->i", n, part.cell_xy[cb].mean(1) - part.cell_xy[ca].mean(1)) > 0
        n[~towards_b] *= -1
        self.tangent, self.normal = t, n
        self.mid = 0.5 * (xp + xq)
        self.X = nodes.X  # the nodes' reference positions (the zones read the edges' end points)
        self.count = len(edges)
        self._parameters(scene.interfaces, np.minimum(youngs_modulus[ca], youngs_modulus[cb]))
        #: Coulomb friction of the damaged faces (contact's coefficient: the crack's faces are contact's).
        self.friction = scene.contact.friction
        #: An edge separated at a point by more than reach * L breaks (kernels.cohesive_forces).
        self.reach = scene.interfaces.separation_limit
        # State per integration point (2 per edge: k = 2 e + p).
        self.damage = np.zeros(2 * self.count)
        self.dn = np.zeros(2 * self.count)  # separations at the last force evaluation
        self.ds = np.zeros(2 * self.count)
        self.init_mode = np.full(2 * self.count, -1, np.int8)  # per point: 0 tensile, 1 shear initiation
        self.point_force = np.zeros((2 * self.count, 2))  # force of point k on its A node (-it on B)
        self.events = np.zeros((2, self.count), np.int64)  # edges that became full / can leave, per call
        self.couple = np.zeros((self.count, 2))  # the frame's couple +Q n / 2 (see kernels.cohesive_forces)
        self.slip = np.zeros(2 * self.count)  # per point: the friction's slip p (laws.cohesive.friction_traction)
        # The per-node slots only where a node is a cell's corner (a continuous mesh has none).
        self.slot, self.side = cohesive_slots(self.node_a, self.node_b, self.id, nodes.count if present else 0)
        #: Edges still in the cohesive kernel, in storage order (their first cell's); released
        #: edges (see release) leave it.
        self.in_kernel = np.arange(self.count, dtype=np.int64)
        #: Extrinsic edges (``interfaces.model = "extrinsic"``): welded (the continuum) until cut.
        self.extrinsic = scene.interfaces.model == "extrinsic"
        self.welded = np.full(self.count, self.extrinsic)
        if self.extrinsic:
            self._extrinsic_state(scene, part, youngs_modulus[ca], youngs_modulus[cb])
        #: Each edge's position in that order while it is in the kernel, -1 once released.
        self.kernel_rank = np.full(self.count, -1, np.int32)
        self.kernel_rank[self.in_kernel] = np.arange(len(self.in_kernel))
        self.failure_time = np.full(self.count, np.nan)  # s, when the edge became fully damaged
        self.n_full = self.n_open = 0

    def _parameters(self, it, e_edge: np.ndarray) -> None:
        """Penalties (K_n, K_s) per edge, and a row of the law table (t_n0, t_s0, G_I, G_II, tan phi)
        per kind (0 intragranular, 1 grain boundary; tan phi = 0 with the MAXS criterion).

        The penalty is the kind's normal_stiffness / shear_stiffness if given, else Abaqus'
        ``interfaces.stiffness / constitutive_thickness`` if given, else K = stiffness_factor E / h
        (:func:`pfdem.laws.cohesive.penalty_stiffness`). With ``consistency = "raise"`` a
        penalty too soft for the energies is raised to t0^2 / G_min (``raised``); with
        ``"brittle"`` it stays, and such an edge fails at once at initiation."""
        self.stiffness = np.empty((self.count, 2))
        self.law = (self.kind == GRAIN_BOUNDARY).astype(np.int8)
        self.law_table = np.empty((2, 5))
        self.raised = np.zeros(self.count, bool)
        for row, p in enumerate((it.intragranular, it.grain_boundary)):
            sel = self.law == row
            if it.stiffness is not None:
                penalty = np.full(int(sel.sum()), it.stiffness / it.constitutive_thickness)
            else:
                penalty = law.penalty_stiffness(it.stiffness_factor, e_edge[sel], self.length[sel])
            base_n = p.normal_stiffness if p.normal_stiffness is not None else penalty
            base_s = p.shear_stiffness if p.shear_stiffness is not None else penalty
            kn, ks = base_n, base_s
            if it.consistency == "raise":
                gmin = min(p.mode_I_energy, p.mode_II_energy)
                kn = law.consistent_stiffness(base_n, p.tensile_strength, gmin)
                ks = law.consistent_stiffness(base_s, p.shear_strength, gmin)
            self.stiffness[sel] = np.stack(np.broadcast_arrays(kn, ks), axis=1) if sel.any() else 0.0
            self.raised[sel] = (kn > base_n) | (ks > base_s)
            tan_phi = math.tan(math.radians(p.friction_angle)) if it.criterion == "mohr-coulomb" else 0.0
            self.law_table[row] = p.tensile_strength, p.shear_strength, p.mode_I_energy, p.mode_II_energy, tan_phi

    def _extrinsic_state(self, scene: Scene, part: Partition, e_a: np.ndarray, e_b: np.ndarray) -> None:
        """The extrinsic law's per-edge parameters and state (:mod:`pfdem.laws.extrinsic`): none in
        the kernel yet; beta = t_s0 / t_n0 of the kind; the compression penalty of the faces,
        K_c = contact.stiffness_factor E / L (a shallow overlap along the edge as contact sees it,
        a spring of about stiffness_factor E; none without contact); sigma_c, d_c and t0 set at
        insertion; d_max per point."""
        self.in_kernel = np.zeros(0, np.int64)
        self.intact = np.arange(self.count, dtype=np.int64)  # welded edges, in storage order
        strengths = self.law_table[self.law]
        self.beta = strengths[:, 1] / strengths[:, 0]
        # Extrinsic edges make fragments, so contact applies whenever its model is on.
        factor = scene.contact.stiffness_factor if scene.contact.model == "penalty" else 0.0
        self.kc = factor * np.minimum(e_a, e_b) / np.maximum(self.length, 1e-300)
        # The springs the step bound sees: the compression, and with friction its stick spring.
        self.stiffness = np.stack([self.kc, self.kc if scene.contact.friction > 0 else np.zeros(self.count)], axis=1)
        self.raised[:] = False
        self.strength = np.zeros((self.count, 2))  # (sigma_c, d_c)
        self.t0 = np.zeros((self.count, 2))
        self.dmax = np.zeros(2 * self.count)
        self.inserted_time = np.full(self.count, np.nan)
        #: Edges cut since the adaptive step was last re-estimated (their springs are new).
        self.cuts_since_restep = 0
        self._found = np.empty(self.count, np.int64)
        self._traction = np.empty((self.count, 5))
        #: Per edge at insertion: the criterion's ratio r (the recovered traction's overshoot of the
        #: strength in the step it was reached) and the two cells' disagreement (docs/theory.md).
        self.overshoot = np.full(self.count, np.nan)
        self.disagreement = np.full(self.count, np.nan)

    def check_insertion(self, u: np.ndarray, stress: np.ndarray, corotational: bool, t: float) -> np.ndarray:
        """Cut the welded edges whose recovered traction reaches the strength
        (:func:`pfdem.solver.kernels.extrinsic.initiation`, from the cells' first Piola ``stress``)
        and start their law at that traction; returns them (they enter the kernel)."""
        n = xkernels.initiation(u, self.intact, self.cells, self.node_a, self.node_b, self.normal, self.tangent,
                                self.length, corotational, stress, self.law, self.law_table, self._found,
                                self._traction)
        if not n:
            return self._found[:0]
        new, traction = self._found[:n].copy(), self._traction[:n]
        xkernels.insertion_states(new, traction, self.law, self.law_table, self.beta, self.t0, self.strength)
        mode = traction[:, 3].astype(np.int8)
        self.init_mode[2 * new] = self.init_mode[2 * new + 1] = mode
        self.inserted_time[new] = t
        self.cuts_since_restep += n
        self.overshoot[new], self.disagreement[new] = traction[:, 2], traction[:, 4]
        self.welded[new] = False
        self.intact = select(self.intact, self.welded)
        self.in_kernel = np.union1d(self.in_kernel, new)
        self.kernel_rank[self.in_kernel] = np.arange(len(self.in_kernel))
        return new

    def extrinsic_figures(self, comm: MPI.Comm, dt: float) -> dict | None:
        """summary.json ``extrinsic`` (collective; None for other models): the owned edges cut, the
        overshoot of the strength at insertion (r - 1: the traction the law starts from is the
        recovered one over r), the two cells' disagreement at insertion, the cut edges that failed
        within one step of their cut (softening shorter than a step) and those whose faces never
        parted (pinned: a cut whose vertices stayed one node each)."""
        if not self.extrinsic:
            return None
        cut = self.owned & ~self.welded
        failed = cut & (self.failure_time - self.inserted_time <= 1.5 * dt)
        pinned = cut & (self.dmax.reshape(-1, 2).max(1) == 0.0)
        count = comm.allreduce(int(cut.sum()))

        def stats(x):
            n, total = comm.allreduce(len(x)), comm.allreduce(float(x.sum()))
            top = comm.allreduce(float(x.max(initial=-np.inf)), op=MPI.MAX)
            return {"mean": total / n if n else None, "max": top if n else None}

        return {"cut": count, "overshoot": stats(self.overshoot[cut] - 1.0),
                "cell_disagreement": stats(self.disagreement[cut]),
                "failed_within_one_step": comm.allreduce(int(failed.sum())),
                "pinned": comm.allreduce(int(pinned.sum()))}

    # Per-point views of the per-edge parameters (2 points per edge), for the numpy energies.
    @property
    def kn(self) -> np.ndarray:
        return np.repeat(self.stiffness[:, 0], 2)

    @property
    def ks(self) -> np.ndarray:
        return np.repeat(self.stiffness[:, 1], 2)

    @property
    def weight(self) -> np.ndarray:
        return np.repeat(self.length / 2, 2)

    # ------------------------------------------------------------------ the pass
    def forces(self, u: np.ndarray, edges: np.ndarray, corotational: bool) -> tuple[float, int, int]:
        """The edge pass over ``edges`` (of those in the kernel): damage and per-point forces at u
        (:func:`pfdem.solver.kernels.cohesive.cohesive_forces`). Returns the energy dissipated on
        owned edges, how many edges became fully damaged and how many are fully damaged and open."""
        if self.extrinsic:
            out = xkernels.extrinsic_forces(u, edges, self.node_a, self.node_b, self.normal, self.tangent,
                                            self.length, corotational, self.kc, self.beta, self.strength, self.t0,
                                            self.dmax, self.damage, self.dn, self.ds, self.owned, self.point_force,
                                            self.couple, self.events, self.reach, self.slip, self.friction)
            self.n_full, self.n_open = out[1], out[2]
            return out
        out = kernels.cohesive_forces(u, edges, self.node_a, self.node_b, self.normal, self.tangent, self.length,
                                      corotational, self.stiffness, self.law, self.law_table, self.damage, self.dn,
                                      self.ds, self.owned, self.init_mode, self.point_force, self.couple, self.events,
                                      self.slip, self.friction, self.reach)
        self.n_full, self.n_open = out[1], out[2]
        return out

    def separations(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normal and shear opening at the integration points, d = u_B - u_A in the edge frame (2 per edge)."""
        d = u[self.node_b] - u[self.node_a]
        dn = np.einsum("epi,ei->ep", d, self.normal).ravel()
        ds = np.einsum("epi,ei->ep", d, self.tangent).ravel()
        return dn, ds

    def newly_full(self, t: float) -> np.ndarray:
        """The edges that became fully damaged in the last pass; their failure time is t."""
        new = self.events[0, :self.n_full].copy()
        self.failure_time[new] = t
        return new

    def release(self) -> np.ndarray:
        """Take the fully damaged, open edges (D = 1, d_n >= 0 at both points) and those broken
        beyond their reach out of the cohesive kernel and return them: their faces are free edges
        for contact from now on. Their stored energy is zero (no tension, no shear spring left, no
        compression; a broken edge's was dissipated as it broke), so nothing is lost."""
        out = self.events[1, :self.n_open].copy()
        self.n_open = 0
        self._leave(out)
        return out

    def delete(self, edges: np.ndarray) -> float:
        """Delete these fully damaged edges (``interfaces.on_failure = "delete"``): they leave the
        kernel, open or closed, and transmit nothing from now on. Returns the energy the owned ones
        still held (a closed edge's compression), which the deletion dissipates; their state is
        zeroed, so that the energy held counts them no more."""
        if self.extrinsic:
            lost = float(xkernels.extrinsic_energy(edges, self.dn, self.ds, self.dmax, self.strength, self.beta,
                                                   self.kc, self.length, self.owned, self.damage, self.slip,
                                                   self.friction))
            self._leave(edges)
            points = np.stack([2 * edges, 2 * edges + 1], axis=1).ravel()
            self.dn[points] = self.ds[points] = self.slip[points] = 0.0
            return lost
        points = np.stack([2 * edges, 2 * edges + 1], axis=1).ravel()
        mine = np.repeat(self.owned[edges], 2)
        kn, ks = np.repeat(self.stiffness[edges, 0], 2), np.repeat(self.stiffness[edges, 1], 2)
        held = law.stored_energy(self.dn[points], self.ds[points], self.damage[points], kn, ks)
        tau = ks * (self.ds[points] - self.slip[points]) if self.friction > 0 else np.zeros(len(points))
        held = held + self.damage[points] * tau * tau / (2.0 * ks)
        lost = float(np.sum((held * np.repeat(self.length[edges] / 2, 2))[mine]))
        self._leave(edges)
        self.dn[points] = self.ds[points] = self.slip[points] = 0.0
        return lost

    def _leave(self, out: np.ndarray) -> None:
        """These edges leave the cohesive kernel; their points no longer act on the nodes (the cell
        pass still reads their slots)."""
        keep = np.ones(self.count, bool)
        keep[out] = False
        self.in_kernel = select(self.in_kernel, keep)
        self.kernel_rank[out] = -1
        self.point_force.reshape(-1, 2, 2)[out] = 0.0
        self.couple[out] = 0.0

    def spring_rows(self, springs: np.ndarray) -> None:
        """Add the Gershgorin rows of the springs of the edges in the kernel (released ones only soften)."""
        kernels.spring_rows(self.in_kernel, self.node_a, self.node_b, self.normal, self.tangent, self.length,
                            self.stiffness, springs)

    def viscous_forces(self, v: np.ndarray, fd: np.ndarray,
                       scatter: Callable[[np.ndarray, np.ndarray, np.ndarray], None]) -> None:
        """Add K v of the springs at their current damage to fd (``scatter(f, nodes, values)``)."""
        dvn, dvs = self.separations(v)
        tn, ts = law.tractions(dvn, dvs, self.damage, self.kn, self.ks)
        tn, ts = (tn * self.weight).reshape(-1, 2), (ts * self.weight).reshape(-1, 2)
        force = tn[..., None] * self.normal[:, None, :] + ts[..., None] * self.tangent[:, None, :]
        scatter(fd, self.node_a.ravel(), force.reshape(-1, 2))
        scatter(fd, self.node_b.ravel(), -force.reshape(-1, 2))

    # ---------------------------------------------------------------- figures
    def energy(self) -> float:
        """Elastic energy held by the owned edges' springs, sum w (t_n d_n + t_s d_s)/2, J/m."""
        if not self.count:
            return 0.0
        if self.extrinsic:
            return float(xkernels.extrinsic_energy(self.in_kernel, self.dn, self.ds, self.dmax, self.strength,
                                                   self.beta, self.kc, self.length, self.owned, self.damage,
                                                   self.slip, self.friction))
        return float(kernels.cohesive_energy(self.dn, self.ds, self.damage, self.stiffness, self.length, self.owned,
                                             self.slip, self.friction))

    def edge_damage(self) -> np.ndarray:
        """Damage of each cohesive edge: the mean of its two integration points."""
        return self.damage.reshape(-1, 2).mean(1)

    def edge_mode(self) -> np.ndarray:
        """Fracture mode of each edge at initiation: -1 none yet, 0 tensile, 1 shear (the mode of
        its first point to initiate; of point 0 when both start in the same step)."""
        modes = self.init_mode.reshape(-1, 2)
        return np.where(modes[:, 0] >= 0, modes[:, 0], modes[:, 1])

    def raised_count(self, comm: MPI.Comm) -> int:
        """Owned edges whose penalty was raised to t0^2 / G_min, over all ranks (collective)."""
        return comm.allreduce(int(self.raised[self.owned].sum()))

    def released_count(self) -> int:
        """Owned edges that have left the cohesive kernel (this rank); welded extrinsic edges, never
        in it, are not counted."""
        if not self.count:
            return 0
        return int((self.owned & ~self.welded).sum() - self.owned[self.in_kernel].sum())

    def fracture_figures(self, comm: MPI.Comm, center: Sequence[float] = (0.0, 0.0), crushed: float = 0.0) -> dict:
        """summary.json ``fracture`` (collective): broken edges, crack and damaged lengths by kind, the
        intergranular fraction, the mode at initiation, the first and last failure times, and the
        cracks' preference for grain boundaries outside the crushed zone of radius ``crushed``
        about ``center`` (:func:`pfdem.fracture.path_preference`)."""
        broken = {name: 0 for _, name in KINDS}
        length = {name: 0.0 for _, name in KINDS}
        damaged = {name: 0.0 for _, name in KINDS}
        # Mode at initiation and failure time of the broken edges (docs/theory.md).
        mode = {name: {"tensile": 0, "shear": 0} for _, name in KINDS}
        first, last = np.inf, -np.inf
        if self.count:
            d, edge_mode = self.edge_damage(), self.edge_mode()
            for kind, name in KINDS:
                sel = self.owned & (self.kind == kind)
                gone = sel & (d >= 1)
                broken[name] = int(gone.sum())
                length[name] = float(self.length[gone].sum())
                damaged[name] = float(self.length[sel & (d > 0) & (d < 1)].sum())
                mode[name] = {"tensile": int((edge_mode[gone] == 0).sum()), "shear": int((edge_mode[gone] == 1).sum())}
            times = self.failure_time[self.owned & ~np.isnan(self.failure_time)]
            if len(times):
                first, last = float(times.min()), float(times.max())

        def red(x, op=MPI.SUM):
            return comm.allreduce(x, op=op) if comm.size > 1 else x

        broken = {k: red(v) for k, v in broken.items()}
        length = {k: red(v) for k, v in length.items()}
        damaged = {k: red(v) for k, v in damaged.items()}
        mode = {k: {side: red(n) for side, n in v.items()} for k, v in mode.items()}
        first, last = red(first, MPI.MIN), red(last, MPI.MAX)
        total = sum(length.values())
        own = self.owned
        preference = fracture.path_preference(
            self.length[own], self.kind[own] == GRAIN_BOUNDARY, self.edge_damage()[own] >= 1,
            np.linalg.norm(self.mid[own] - np.asarray(center, float), axis=1), crushed, comm)
        return {"broken": broken, "crack_length_m": length,
                "intergranular_fraction": length["grain_boundary"] / total if total > 0 else 0.0,
                "damaged_length_m": damaged, "mode_at_initiation": mode,
                "failure_time_s": {"first": first if np.isfinite(first) else None,
                                   "last": last if np.isfinite(last) else None},
                **preference}

    def zones(self, geometry: Geometry, comm: MPI.Comm, present: bool) -> dict:
        """summary.json ``zones`` (collective): the crushed zone, radial and circumferential cracks
        (:func:`pfdem.fracture.zones`) from the owned edges; ``present``: whether the mesh has
        cohesive edges on any rank (a rank may own none)."""
        if not present:
            return fracture.no_zones()
        own = self.owned
        c = np.asarray(geometry.center, float)
        outer = specimen_radius(geometry.shape, geometry.outer_radius, geometry.size)
        ends = np.stack([self.X[self.node_a[own, 0]], self.X[self.node_a[own, 1]]], axis=1)
        return fracture.zones(np.linalg.norm(self.mid[own] - c, axis=1), self.edge_damage()[own] >= 1, ends,
                              self.vertices[own], self.length[own], c, geometry.inner_radius, outer, comm)
