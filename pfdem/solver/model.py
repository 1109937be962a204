"""One rank's share of the FDEM model: nodes, masses, bulk and cohesive kernels, borehole load.

The bulk is the co-rotational CST (``solver.kinematics = "corotational"``, the default:
exact under rigid rotation of any size, with the cohesive edges measured in their
current frame) or the small-strain CST with reference-frame cohesive edges.

Layout (``interfaces.model = "intrinsic"``): every triangle has its own three nodes
(node ``3c + k`` is vertex k of local cell c), the dofs live on the DMPlex cells
(6 per cell) and the cohesive edges tie the nodes of neighbouring cells. With
``model = "none"`` the nodes are the DMPlex vertices (2 dofs each), shared by the
cells: a continuous elastic mesh with no cohesive arrays at all.

Each rank advances the nodes of its owned cells (intrinsic) or its owned vertices
(none); ghost nodes are received every step over a star forest of node values
(pfdem.solver.exchange). Every force on an advanced node is computed by exactly one
rank: bulk forces of owned cells (intrinsic) or of all local cells (none, whose owned
vertices have their whole star locally), cohesive forces of every edge with both cells
local (edges on a partition boundary are evaluated identically on both ranks; each rank
reads only the points that act on its own nodes), and borehole pressure of edges of
local cells.
Energies sum owned cells, owned edges and advanced nodes only, so that a global sum
counts each once.
"""

from __future__ import annotations

import time

import numpy as np

from pfdem.laws import cohesive as law
from pfdem.laws.elasticity import (corotational_strain, cst_gradients, cst_strain, lame,
                                   plane_strain_stress, rotate_stress)
from pfdem.mesh.topology import BOREHOLE, GRAIN_BOUNDARY, INTRAGRANULAR
from pfdem.solver import kernels


def merged(now, now_rank, added, rank):
    """``now`` (ordered by ``rank``, whose values at ``now`` are ``now_rank``) with the distinct
    ``added`` not in it inserted in that order, those of negative rank left out; and the ranks."""
    added = added[rank[added] >= 0]
    r = rank[added]
    order = np.argsort(r, kind="stable")
    return kernels.merge_sorted(now, now_rank, added[order], r[order])


def cell_materials(scene, part):
    """Young's modulus, Poisson ratio and density of every local cell.

    ``homogeneous``: the area-fraction-weighted means of the minerals' E, nu and rho.
    """
    minerals = scene.minerals
    if scene.microstructure.kind == "homogeneous":
        f = np.array([m.area_fraction for m in minerals])
        table = np.array([[f @ [m.youngs_modulus for m in minerals], f @ [m.poisson_ratio for m in minerals],
                           f @ [m.density for m in minerals]]])
    else:
        table = np.array([[m.youngs_modulus, m.poisson_ratio, m.density] for m in minerals])
    e, nu, rho = table[part.cell_mineral].T
    return e, nu, rho


def cohesive_slots(node_a, node_b, edge_id, nnodes: int):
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


class Model:
    """Arrays and kernels of one rank; see the module docstring for the layout."""

    def __init__(self, scene, part):
        g = scene.geometry
        self.scene, self.part = scene, part
        #: Seconds spent in the force kernels (the speed benchmark's split of a step).
        self.clock = {"bulk": 0.0, "cohesive": 0.0}
        self.intrinsic = scene.interfaces.model == "intrinsic"
        self.corotational = scene.solver.kinematics == "corotational"
        ncell = len(part.cell_id)
        self.owned_cells = np.flatnonzero(part.owned)
        self.E, self.nu, self.rho = cell_materials(scene, part)
        self.lam, self.mu = lame(self.E, self.nu)
        self.area, self.grad = cst_gradients(part.cell_xy)
        if self.intrinsic:
            self.cell_nodes = np.arange(3 * ncell).reshape(ncell, 3)
            self.X = part.cell_xy.reshape(-1, 2).copy()
            self.bulk_cells = self.owned_cells
            self.advanced = self.cell_nodes[self.owned_cells].ravel()
        else:
            order = np.argsort(part.vertex_id)
            self.cell_nodes = order[np.searchsorted(part.vertex_id, part.cell_vertices, sorter=order)]
            self.X = part.vertex_xy.copy()
            self.bulk_cells = np.argsort(part.cell_id, kind="stable")  # serial order: rank-independent sums
            self.advanced = np.flatnonzero(part.vertex_owned)
        #: The same as a mask over the local nodes.
        self.is_advanced = np.zeros(len(self.X), bool)
        self.is_advanced[self.advanced] = True
        self.nnodes = len(self.X)
        self.mass = np.bincount(self.cell_nodes[self.bulk_cells].ravel(),
                                np.repeat(self.rho[self.bulk_cells] * self.area[self.bulk_cells] / 3, 3), minlength=self.nnodes)
        #: Each cell's position in bulk_cells (-1: not computed here, a ghost).
        self.cell_rank = np.full(ncell, -1, np.int32)
        self.cell_rank[self.bulk_cells] = np.arange(len(self.bulk_cells))
        self._setup_cohesive(scene, part)
        self._setup_borehole(part, g)
        self._edge_mask = None
        self.compute_only(self.bulk_cells, None)

    # ------------------------------------------------------------ cohesive edges
    def _setup_cohesive(self, scene, part):
        self.ncoh = 0
        self.coh_active = np.zeros(0, np.int64)
        self.edge_rank = np.zeros(0, np.int32)
        self.n_full = self.n_open = 0
        if not self.intrinsic:  # no cohesive edges: empty arrays where the kernels take them
            self.nodeA = self.nodeB = np.zeros((0, 2), np.int64)
            self.coh_n = self.coh_t = self.coh_stiffness = np.zeros((0, 2))
            self.coh_length = np.zeros(0)
            return
        inner = np.flatnonzero(np.isin(part.edge_kind, (INTRAGRANULAR, GRAIN_BOUNDARY)))
        cells, found = part.local_cells(part.edge_cells[inner])
        # Every edge with both cells here, also between two ghost cells: those are evaluated as
        # their owner does (their nodes are exchanged), so that the owner of a cell knows the
        # damage of every edge at its vertices (contact faces, pfdem.solver.contact).
        both_local = found.all(1)
        edges = inner[both_local]
        ca, cb = cells[both_local, 0], cells[both_local, 1]
        # Stored in the order of their first cell (then of their serial id), the order the edge
        # pass walks them in: every per-edge array is then read front to back while the nodes
        # are visited nearly in memory order. The sums at the nodes do not depend on it: each
        # node takes its points in serial-edge-id order (cohesive_slots), on any number of ranks.
        order = np.lexsort((part.edge_id[edges], np.minimum(ca, cb)))
        edges, ca, cb = edges[order], ca[order], cb[order]
        self.coh_owned = part.edge_owned[edges]
        self.coh_kind = part.edge_kind[edges]
        self.coh_id = part.edge_id[edges]
        vp, vq = part.edge_vertices[edges, 0], part.edge_vertices[edges, 1]
        self.coh_cells = np.stack([ca, cb], axis=1)
        self.coh_vertices = np.stack([vp, vq], axis=1)

        # Integration points at the two end nodes (Newton-Cotes/Lobatto): point 0 at p, 1 at q.
        self.nodeA = np.stack([self._node_of(ca, vp), self._node_of(ca, vq)], axis=1)
        self.nodeB = np.stack([self._node_of(cb, vp), self._node_of(cb, vq)], axis=1)
        xp, xq = self.X[self.nodeA[:, 0]], self.X[self.nodeA[:, 1]]
        self.coh_length = np.linalg.norm(xq - xp, axis=1)
        t = (xq - xp) / self.coh_length[:, None]
        n = np.stack([t[:, 1], -t[:, 0]], axis=1)
        towards_b = np.einsum("ij,ij->i", n, part.cell_xy[cb].mean(1) - part.cell_xy[ca].mean(1)) > 0
        n[~towards_b] *= -1
        self.coh_t, self.coh_n = t, n
        self.coh_mid = 0.5 * (xp + xq)
        self.ncoh = len(edges)
        # Parameters per edge: penalties (K_n, K_s), and a row of the law table (t_n0, t_s0, G_I, G_II)
        # per kind (0 intragranular, 1 grain boundary).
        it = scene.interfaces
        e_edge = np.minimum(self.E[ca], self.E[cb])
        self.coh_stiffness = np.empty((self.ncoh, 2))
        self.coh_law = (self.coh_kind == GRAIN_BOUNDARY).astype(np.int8)
        self.law_table = np.empty((2, 4))
        self.coh_raised = np.zeros(self.ncoh, bool)
        for row, p in enumerate((it.intragranular, it.grain_boundary)):
            sel = self.coh_law == row
            penalty = it.stiffness_factor * e_edge[sel] / self.coh_length[sel]
            base_n = p.normal_stiffness if p.normal_stiffness is not None else penalty
            base_s = p.shear_stiffness if p.shear_stiffness is not None else penalty
            gmin = min(p.mode_I_energy, p.mode_II_energy)
            kn = law.consistent_stiffness(base_n, p.tensile_strength, gmin)
            ks = law.consistent_stiffness(base_s, p.shear_strength, gmin)
            self.coh_stiffness[sel] = np.stack(np.broadcast_arrays(kn, ks), axis=1) if sel.any() else 0.0
            self.coh_raised[sel] = (kn > base_n) | (ks > base_s)
            self.law_table[row] = p.tensile_strength, p.shear_strength, p.mode_I_energy, p.mode_II_energy
        # State per integration point (2 per edge: k = 2 e + p).
        self.damage = np.zeros(2 * self.ncoh)
        self.dn = np.zeros(2 * self.ncoh)  # separations at the last force evaluation
        self.ds = np.zeros(2 * self.ncoh)
        self.init_mode = np.full(2 * self.ncoh, -1, np.int8)  # per point: 0 tensile, 1 shear initiation
        self.point_force = np.zeros((2 * self.ncoh, 2))  # force of point k on its A node (-it on B)
        self.events = np.zeros((2, self.ncoh), np.int64)  # edges that became full / can leave, per call
        self.couple = np.zeros((self.ncoh, 2))  # the frame's couple +Q n / 2 (see kernels.cohesive_forces)
        self.slot, self.side = cohesive_slots(self.nodeA, self.nodeB, self.coh_id, self.nnodes)
        #: Edges still in the cohesive kernel, in storage order (their first cell's); released
        #: edges (see release_edges) leave it.
        self.coh_active = np.arange(self.ncoh, dtype=np.int64)
        #: Each edge's position in that order while it is in the kernel, -1 once released.
        self.edge_rank = np.empty(self.ncoh, np.int32)
        self.edge_rank[self.coh_active] = np.arange(self.ncoh)
        self.failure_time = np.full(self.ncoh, np.nan)  # s, when the edge became fully damaged

    # Per-point views of the per-edge parameters (2 points per edge), for the numpy energies.
    @property
    def kn(self):
        return np.repeat(self.coh_stiffness[:, 0], 2)

    @property
    def ks(self):
        return np.repeat(self.coh_stiffness[:, 1], 2)

    @property
    def weight(self):
        return np.repeat(self.coh_length / 2, 2)

    def _local_vertex(self, cells, vertex):
        """Which of its three vertices (0, 1, 2) each cell has at the given serial vertex."""
        return np.argmax(self.part.cell_vertices[cells] == vertex[:, None], axis=1)

    def _node_of(self, cells, vertex):
        """The node of each cell at the given serial vertex."""
        return self.cell_nodes[cells, self._local_vertex(cells, vertex)]

    def separations(self, u):
        """Normal and shear opening at the integration points, d = u_B - u_A in the edge frame (2 per edge)."""
        d = u[self.nodeB] - u[self.nodeA]
        dn = np.einsum("epi,ei->ep", d, self.coh_n).ravel()
        ds = np.einsum("epi,ei->ep", d, self.coh_t).ravel()
        return dn, ds

    def internal_forces(self, u, f):
        """Set f to the bulk and cohesive forces at displacements u on the nodes this rank advances
        (compiled kernels) and update the damage; with an active set (pfdem.solver.active) only
        its cells and edges are computed, the others being at rest (their forces are zero).
        Returns the energy dissipated by this step's damage growth on owned edges, the number of
        edges that became fully damaged and the number now fully damaged and open."""
        t0 = time.perf_counter()
        if not self.intrinsic:
            f.fill(0.0)
            kernels.bulk_forces(u, self.cell_nodes, self.cells_now, self.grad, self.area, self.lam, self.mu,
                                self.corotational, f)
            self.clock["bulk"] += time.perf_counter() - t0
            return 0.0, 0, 0
        out = self.edge_pass(u)
        t1 = time.perf_counter()
        kernels.cell_forces(u, self.cells_now, self.grad, self.area, self.lam, self.mu, self.corotational,
                            self.slot, self.side, self.point_force, self.couple, f)
        self.clock["bulk"] += time.perf_counter() - t1
        return out

    def edge_pass(self, u):
        """The cohesive edge pass alone (intrinsic mesh): damage and per-point forces at u; returns
        what :meth:`internal_forces` returns."""
        t0 = time.perf_counter()
        out = kernels.cohesive_forces(u, self.edges_now, self.nodeA, self.nodeB, self.coh_n, self.coh_t,
                                      self.coh_length, self.corotational, self.coh_stiffness, self.coh_law,
                                      self.law_table, self.damage, self.dn, self.ds, self.coh_owned, self.init_mode,
                                      self.point_force, self.couple, self.events)
        self.n_full, self.n_open = out[1], out[2]
        self.clock["cohesive"] += time.perf_counter() - t0
        return out

    def step_cells(self, u, v_half, v_now, inv_mass, has_extra, extra, dt: float, write_v: bool, drift: bool):
        """After :meth:`edge_pass`: the cell pass fused with the kick and (if ``drift``) the next
        drift of the computed cells' nodes (:func:`kernels.cell_step`); ``extra`` holds the contact
        and wall forces of the cells flagged in ``has_extra`` and is zeroed there."""
        t0 = time.perf_counter()
        kernels.cell_step(u, v_half, v_now, inv_mass, self.cells_now, self.grad, self.area, self.lam, self.mu,
                          self.corotational, self.slot, self.side, self.point_force, self.couple, has_extra, extra,
                          dt, write_v, drift)
        self.clock["bulk"] += time.perf_counter() - t0

    def compute_only(self, cells, edges) -> None:
        """Restrict the force passes to these cells (of bulk_cells, in its order), these edges
        (a mask over all edges) and the drift and kick to these cells' nodes: the active set.
        Edges leaving the kernel stay out."""
        self.cells_now = cells
        self._cells_rank = self.cell_rank[cells]
        self._edge_mask = edges
        self._select_edges()
        self._moving = None

    def compute_more(self, cells, edges) -> None:
        """Grow the restriction of :meth:`compute_only` by these cells (ghosts left out) and these
        edges (made to act since; their mask already says so; released ones left out), merged
        into the lists in their orders."""
        self.cells_now, self._cells_rank = merged(self.cells_now, self._cells_rank, cells, self.cell_rank)
        if self.intrinsic and len(edges):
            self.edges_now, self._edges_rank = merged(self.edges_now, self._edges_rank, edges, self.edge_rank)
        self._moving = None

    @property
    def moving(self) -> np.ndarray:
        """The nodes that may move: those of the computed cells (all advanced nodes when all
        are). Formed when first asked for after a change of the cells: the fused cell pass
        drifts and kicks its cells' nodes itself and needs no list."""
        if self._moving is None:
            cells = self.cells_now
            if len(cells) == len(self.bulk_cells):
                self._moving = self.advanced
            elif self.intrinsic:
                self._moving = kernels.corner_nodes(cells)
            else:
                nodes = np.unique(self.cell_nodes[cells])
                self._moving = nodes[self.part.vertex_owned[nodes]]
        return self._moving

    def _select_edges(self):
        act = self.coh_active
        self.edges_now = act if self._edge_mask is None else kernels.select(act, self._edge_mask)
        self._edges_rank = self.edge_rank[self.edges_now]

    def newly_full_edges(self, t: float) -> np.ndarray:
        """The edges that became fully damaged in the last force evaluation; their failure time is t."""
        new = self.events[0, :self.n_full].copy()
        self.failure_time[new] = t
        return new

    def edge_mode(self) -> np.ndarray:
        """Fracture mode of each edge at initiation: -1 none yet, 0 tensile, 1 shear (the mode of
        its first point to initiate; of point 0 when both start in the same step)."""
        modes = self.init_mode.reshape(-1, 2)
        return np.where(modes[:, 0] >= 0, modes[:, 0], modes[:, 1])

    def release_edges(self) -> np.ndarray:
        """Take the fully damaged, open edges (D = 1, d_n >= 0 at both points) out of the cohesive
        kernel and return them: their faces are free edges for contact from now on. Their stored
        energy is zero (no tension, no shear spring left, no compression), so nothing is lost."""
        out = self.events[1, :self.n_open].copy()
        keep = np.ones(self.ncoh, bool)
        keep[out] = False
        self.coh_active = kernels.select(self.coh_active, keep)
        self.edge_rank[out] = -1
        self.n_open = 0
        # Their points no longer act on the nodes (the gather still reads their slots).
        self.point_force.reshape(-1, 2, 2)[out] = 0.0
        self.couple[out] = 0.0
        self._select_edges()
        return out

    def viscous_forces(self, v, beta: float, f) -> None:
        """Add stiffness-proportional damping, f -= beta K v: the bulk stiffness and the cohesive
        springs at their current damage, applied to the velocities (beta = 2 xi / omega_max)."""
        fd = np.zeros_like(f)
        kernels.bulk_forces(v, self.cell_nodes, self.bulk_cells, self.grad, self.area, self.lam, self.mu, False, fd)
        if self.ncoh:
            dvn, dvs = self.separations(v)
            tn, ts = law.tractions(dvn, dvs, self.damage, self.kn, self.ks)
            tn, ts = (tn * self.weight).reshape(-1, 2), (ts * self.weight).reshape(-1, 2)
            force = tn[..., None] * self.coh_n[:, None, :] + ts[..., None] * self.coh_t[:, None, :]
            self._scatter(fd, self.nodeA.ravel(), force.reshape(-1, 2))
            self._scatter(fd, self.nodeB.ravel(), -force.reshape(-1, 2))
        f += beta * fd

    def cohesive_energy(self) -> float:
        """Elastic energy held by the owned edges' springs, sum w (t_n d_n + t_s d_s)/2, J/m."""
        return float(kernels.cohesive_energy(self.dn, self.ds, self.damage, self.coh_stiffness, self.coh_length,
                                             self.coh_owned))

    def edge_damage(self) -> np.ndarray:
        """Damage of each cohesive edge: the mean of its two integration points."""
        return self.damage.reshape(-1, 2).mean(1)

    # ------------------------------------------------------------------- borehole
    def _setup_borehole(self, part, g):
        """Borehole edges of local cells, as (node a, node b) in the cell's ccw order, and the
        polygon of the gas volume."""
        hole = np.flatnonzero(part.edge_kind == BOREHOLE)
        cells, here = part.local_cells(part.edge_cells[hole, 0])
        hole, cells = hole[here], cells[here]
        order = np.argsort(part.edge_id[hole], kind="stable")
        hole, cells = hole[order], cells[order]
        ka = self._local_vertex(cells, part.edge_vertices[hole, 0])
        kb = self._local_vertex(cells, part.edge_vertices[hole, 1])
        ccw = (kb - ka) % 3 == 1
        first = np.where(ccw, ka, kb)
        second = np.where(ccw, kb, ka)
        wall = np.stack([self.cell_nodes[cells, first], self.cell_nodes[cells, second]], axis=1)
        counted = part.owned[cells]
        # Intrinsic: only owned cells' nodes advance here. None: every local edge may load an owned vertex.
        loads = counted if self.intrinsic else np.ones(len(cells), bool)
        self.hole_nodes = wall[loads]
        self.hole_counted = self.is_advanced[self.hole_nodes]  # whose work this rank counts
        # The gas volume is the polygon through the wall nodes: the wall edges a->b and, once the
        # wall has cracked, the gaps from each edge's b to the next edge's a (of zero length while
        # the wall is intact). The next edge is the one whose a sits at b's vertex; its cell shares
        # that vertex, so it is local (the overlap holds every cell sharing a vertex).
        first_v = part.cell_vertices[cells, first]
        second_v = part.cell_vertices[cells, second]
        nxt = np.zeros(0, np.int64)
        if counted.any():
            by_first = np.argsort(first_v)
            pos = np.minimum(np.searchsorted(first_v, second_v[counted], sorter=by_first), len(by_first) - 1)
            nxt = by_first[pos]
            if not (first_v[nxt] == second_v[counted]).all():
                raise RuntimeError("a borehole wall edge has no local neighbour along the wall")
        gaps = np.stack([wall[counted, 1], wall[nxt, 0]], axis=1)
        self.area_nodes = np.concatenate([wall[counted], gaps]).astype(np.int64)
        self.area_counted = np.ones(len(self.area_nodes), bool)

    def loaded_cells(self) -> np.ndarray:
        """The local cells with a node on the loaded borehole wall."""
        return np.flatnonzero(np.isin(self.cell_nodes, self.hole_nodes).any(1))

    def borehole_area_units(self, u, centre, unit: float) -> int:
        """This rank's share of the hole's area from the current wall, in integer units of ``unit``.

        The wall edges run clockwise around the hole when taken in their cells' ccw order, so
        the area is -1/2 sum (x_a y_b - x_b y_a) with coordinates about the centre.
        """
        return int(kernels.hole_area_units(u, self.X, self.area_nodes, self.area_counted, centre[0], centre[1], unit))

    def pressure_forces(self, u, p: float, f) -> np.ndarray:
        """Add the pressure p on the current wall to f: each edge node gets -p (L/2) n_out =
        -(p/2) (dy, -dx). Returns those forces per (wall edge, node), (n, 2, 2), for the work."""
        ext = np.zeros((len(self.hole_nodes), 2, 2))
        if len(self.hole_nodes) and p != 0.0:
            kernels.wall_pressure(u, self.X, self.hole_nodes, p, f, ext)
        return ext

    def wall_work(self, ext_old, ext, du) -> float:
        """External work of a step on the wall nodes this rank advances."""
        return kernels.wall_work(self.hole_nodes, self.hole_counted, ext_old, ext, du)

    # ----------------------------------------------------------------------- bulk
    def bulk_state(self, u, cells):
        """Strain, stress in the element frame and stress in x-y of the given cells
        (numpy: for energies, gauges and frames when due)."""
        nodes = self.cell_nodes[cells]
        if not self.corotational:
            strain = cst_strain(self.grad[cells], u[nodes])
            stress = plane_strain_stress(strain, self.lam[cells], self.mu[cells])
            return strain, stress, stress
        strain, theta = corotational_strain(self.grad[cells], self.X[nodes] + u[nodes])
        local = plane_strain_stress(strain, self.lam[cells], self.mu[cells])
        return strain, local, rotate_stress(local, theta)

    def node_places(self, nodes):
        """Reference positions of the nodes and the centroids of their cells (for a vertex node
        of the continuous mesh, the node itself)."""
        if not self.intrinsic:
            return self.X[nodes], self.X[nodes]
        return self.X[nodes], self.part.cell_xy[nodes // 3].mean(1)

    def _scatter(self, f, nodes, values):
        f[:, 0] += np.bincount(nodes, values[:, 0], minlength=self.nnodes)
        f[:, 1] += np.bincount(nodes, values[:, 1], minlength=self.nnodes)

    # -------------------------------------------------------------- stable step
    def stiffness_bound(self, contact_rows=None) -> float:
        """Largest omega^2 <= max_i sum_j |K_ij| / m_i (Gershgorin, per node and direction) on this
        rank: the bulk, the cohesive springs of the edges still in the kernel (released ones only
        soften) and ``contact_rows`` (per node), the contact springs that may act on a node."""
        rows = np.zeros((self.nnodes, 2))
        if contact_rows is not None:
            rows += contact_rows[:, None]
        springs = np.zeros((self.nnodes, 2))
        kernels.stiffness_rows(self.bulk_cells, self.cell_nodes, self.grad, self.area, self.lam, self.mu,
                               self.coh_active, self.nodeA, self.nodeB, self.coh_n, self.coh_t, self.coh_length,
                               self.coh_stiffness, rows, springs)
        rows += springs
        adv = self.advanced
        if len(adv) == 0:
            return 0.0
        return float(np.max(rows[adv] / self.mass[adv, None]))
