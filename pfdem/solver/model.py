"""One rank's share of the FDEM model: nodes, masses, the bulk, and the force passes.

The bulk is the co-rotational CST (``solver.kinematics = "corotational"``, the default:
exact under rigid rotation of any size, with the cohesive edges measured in their
current frame) or the small-strain CST with reference-frame cohesive edges.

Layout (``interfaces.model = "intrinsic"`` or ``"extrinsic"``): every triangle has its own
three nodes (node ``3c + k`` is vertex k of local cell c), the dofs live on the DMPlex cells
(6 per cell) and the cohesive edges (:class:`~pfdem.solver.edges.CohesiveEdges`) tie the
nodes of neighbouring cells. Extrinsic edges are welded until cut: the corners of a vertex
connected through welded edges move as one node (:mod:`pfdem.solver.groups`). With
``model = "none"`` the nodes are the DMPlex vertices (2 dofs each), shared by the cells: a
continuous elastic mesh with no cohesive edges.

Each rank advances the nodes of its owned cells (intrinsic) or its owned vertices
(none); ghost nodes are received every step over a star forest of node values
(pfdem.solver.exchange). Every force on an advanced node is computed by exactly one
rank: bulk forces of owned cells (intrinsic) or of all local cells (none, whose owned
vertices have their whole star locally), cohesive forces of every edge with both cells
local (edges on a partition boundary are evaluated identically on both ranks; each rank
reads only the points that act on its own nodes), and borehole pressure
(:class:`~pfdem.solver.borehole.BoreholeWall`). Energies sum owned cells, owned edges and
advanced nodes only, so that a global sum counts each once. The passes run over the
cells and edges of :attr:`Model.computed` (all, or the active set's).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from pfdem.laws.elasticity import cst_gradients, lame
from pfdem.solver.borehole import BoreholeWall
from pfdem.solver.computed import ComputeSet
from pfdem.solver.edges import CohesiveEdges
from pfdem.solver.groups import VertexGroups
from pfdem.solver.kernels import bulk, extrinsic, integrate
from pfdem.solver.nodes import Nodes

if TYPE_CHECKING:
    from pfdem.partition import Partition
    from pfdem.scene.schema import Scene


def cell_materials(scene: Scene, part: Partition) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def has_corner_nodes(scene: Scene) -> bool:
    """A node per cell corner: the mesh has cohesive edges (intrinsic or extrinsic)."""
    return scene.interfaces.model != "none"


class Model:
    """Arrays and force passes of one rank; see the module docstring for the layout."""

    def __init__(self, scene: Scene, part: Partition):
        self.scene, self.part = scene, part
        #: Seconds spent in the force kernels (the speed benchmark's split of a step).
        self.clock = {"bulk": 0.0, "cohesive": 0.0}
        self.corners = has_corner_nodes(scene)
        #: Extrinsic edges: the corners of a vertex are one node until an edge there is cut.
        self.extrinsic = scene.interfaces.model == "extrinsic"
        self.corotational = scene.solver.kinematics == "corotational"
        self.owned_cells = np.flatnonzero(part.owned)
        self.E, self.nu, self.rho = cell_materials(scene, part)
        self.lam, self.mu = lame(self.E, self.nu)
        self.area, self.grad = cst_gradients(part.cell_xy)
        self.nodes = nodes = Nodes(part, self.corners, self.rho, self.area)
        # The node layout's arrays, as the passes and the other components read them.
        self.cell_nodes, self.X, self.mass, self.nnodes = nodes.cell_nodes, nodes.X, nodes.mass, nodes.count
        self.bulk_cells, self.advanced, self.is_advanced = nodes.bulk_cells, nodes.advanced, nodes.is_advanced
        self.edges = CohesiveEdges(scene, part, nodes, self.E, self.corners)
        self.wall = BoreholeWall(part, nodes)
        self.computed = ComputeSet(nodes, self.edges)
        self.groups = VertexGroups(part, nodes, self.edges, np.repeat(self.rho * self.area / 3, 3)) if (
            self.extrinsic) else None
        #: Every local cell's first Piola stress (the extrinsic initiation check reads ghosts' too).
        self._stress = np.zeros((len(part.cell_id), 4)) if self.extrinsic else None
        self._local_cells = np.arange(len(part.cell_id))
        #: The time of the force evaluation (the extrinsic edges' insertion time).
        self.time = 0.0

    # ------------------------------------------------------------------ passes
    def internal_forces(self, u: np.ndarray, f: np.ndarray) -> tuple[float, int, int]:
        """Set f to the bulk and cohesive forces at displacements u on the nodes this rank advances
        (compiled kernels) and update the damage; only the computed cells and edges are, the others
        being at rest (their forces are zero). Returns the energy dissipated by this step's damage
        growth on owned edges, the number of edges that became fully damaged and the number now
        fully damaged and open."""
        t0 = time.perf_counter()
        cells = self.computed.cells
        if not self.corners:
            f.fill(0.0)
            bulk.bulk_forces(u, self.cell_nodes, cells, self.grad, self.area, self.lam, self.mu, self.corotational, f)
            self.clock["bulk"] += time.perf_counter() - t0
            return 0.0, 0, 0
        out = self.edge_pass(u)
        t1 = time.perf_counter()
        coh = self.edges
        integrate.cell_forces(u, cells, self.grad, self.area, self.lam, self.mu, self.corotational, coh.slot,
                              coh.side, coh.point_force, coh.couple, f)
        self.clock["bulk"] += time.perf_counter() - t1
        return out

    def edge_pass(self, u: np.ndarray) -> tuple[float, int, int]:
        """The cohesive edge pass alone (intrinsic mesh): damage and per-point forces at u; returns
        what :meth:`internal_forces` returns."""
        t0 = time.perf_counter()
        if self.extrinsic:
            self.insert_failing(u)
        out = self.edges.forces(u, self.computed.edges, self.corotational)
        self.clock["cohesive"] += time.perf_counter() - t0
        return out

    def insert_failing(self, u: np.ndarray) -> np.ndarray:
        """Extrinsic edges: cut the welded edges whose traction, recovered from their two cells'
        stresses at u, reaches the strength; regroup the nodes at their vertices. Returns them."""
        extrinsic.cell_stresses(u, self._local_cells, self.grad, self.lam, self.mu, self.corotational, self._stress)
        new = self.edges.check_insertion(u, self._stress, self.corotational, self.time)
        if len(new):
            self.groups.cut(new)
            self.computed.edges_left()
        return new

    def step_cells(self, u: np.ndarray, v_half: np.ndarray, v_now: np.ndarray, inv_mass: np.ndarray,
                   has_extra: np.ndarray, extra: np.ndarray, dt: float, write_v: bool, drift: bool) -> None:
        """After :meth:`edge_pass`: the cell pass fused with the kick and (if ``drift``) the next
        drift of the computed cells' nodes (:func:`pfdem.solver.kernels.integrate.cell_step`);
        ``extra`` holds the contact and wall forces of the cells flagged in ``has_extra`` and is
        zeroed there."""
        t0 = time.perf_counter()
        coh = self.edges
        integrate.cell_step(u, v_half, v_now, inv_mass, self.computed.cells, self.grad, self.area, self.lam, self.mu,
                            self.corotational, coh.slot, coh.side, coh.point_force, coh.couple, has_extra, extra,
                            dt, write_v, drift)
        self.clock["bulk"] += time.perf_counter() - t0

    def release_edges(self) -> np.ndarray:
        """The fully damaged, open edges leave the cohesive kernel (and the passes); returns them."""
        out = self.edges.release()
        self.computed.edges_left()
        return out

    def delete_edges(self, edges: np.ndarray) -> float:
        """These fully damaged edges are deleted (they leave the kernel and the passes); returns the
        energy their owned ones held, now dissipated."""
        lost = self.edges.delete(edges)
        self.computed.edges_left()
        return lost

    def viscous_forces(self, v: np.ndarray, beta: float, f: np.ndarray) -> None:
        """Add stiffness-proportional damping, f -= beta K v: the bulk stiffness and the cohesive
        springs at their current damage, applied to the velocities (beta = 2 xi / omega_max)."""
        fd = np.zeros_like(f)
        bulk.bulk_forces(v, self.cell_nodes, self.bulk_cells, self.grad, self.area, self.lam, self.mu, False, fd)
        if self.edges.count and not self.extrinsic:  # the extrinsic law has no elastic branch to damp
            self.edges.viscous_forces(v, fd, self._scatter)
        f += beta * fd

    def _scatter(self, f, nodes, values) -> None:
        f[:, 0] += np.bincount(nodes, values[:, 0], minlength=self.nnodes)
        f[:, 1] += np.bincount(nodes, values[:, 1], minlength=self.nnodes)

    # ----------------------------------------------------------------- figures
    def strain_energy(self, u: np.ndarray) -> float:
        """U = sum over the owned cells of A s:e / 2, J/m."""
        return bulk.strain_energy(u, self.cell_nodes, self.owned_cells, self.grad, self.area, self.lam, self.mu,
                                  self.corotational)

    def kinetic_energy(self, v: np.ndarray) -> float:
        """K = 1/2 sum m v^2 over the advanced nodes, J/m."""
        return integrate.kinetic_energy(self.advanced, self.mass, v)

    def cell_stress(self, u: np.ndarray, cells: np.ndarray) -> np.ndarray:
        """The x-y stress [s_xx, s_yy, s_xy] of the given cells (the gauges', the frames'), as
        the cell pass has it (:func:`pfdem.solver.kernels.bulk.xy_stresses`)."""
        return bulk.xy_stresses(u, self.cell_nodes, np.asarray(cells, np.int64), self.grad, self.lam, self.mu,
                                  self.corotational)

    def node_places(self, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reference positions of the nodes and the centroids of their cells (for a vertex node
        of the continuous mesh, the node itself)."""
        if not self.corners:
            return self.X[nodes], self.X[nodes]
        return self.X[nodes], self.part.cell_xy[nodes // 3].mean(1)

    # -------------------------------------------------------------- stable step
    def stiffness_bound(self, contact_rows: np.ndarray | None = None, edges: bool = True,
                        grouped: bool = True) -> float:
        """Largest omega^2 <= max_i sum_j |K_ij| / m_i (Gershgorin, per node and direction) on this
        rank: the bulk, the cohesive springs of the edges still in the kernel (released ones only
        soften; left out if not ``edges``) and ``contact_rows`` (per node), the contact springs
        that may act on a node. With extrinsic edges a vertex group is one node (its row at most
        the sum of its corners', over its mass: docs/theory.md); not ``grouped``: every corner on
        its own, the bound once every edge is cut."""
        rows = np.zeros((self.nnodes, 2))
        if contact_rows is not None:
            rows += contact_rows[:, None]
        springs = np.zeros((self.nnodes, 2))
        bulk.stiffness_rows(self.bulk_cells, self.cell_nodes, self.grad, self.area, self.lam, self.mu, rows)
        if edges:
            self.edges.spring_rows(springs)
        rows += springs
        adv = self.advanced
        if len(adv) == 0:
            return 0.0
        if self.extrinsic and grouped:
            # Welded corners are one node: its row is at most the sum of theirs, over its mass.
            self.groups.accelerations(rows)
            return float(np.max(rows[adv]))
        return float(np.max(rows[adv] / self.mass[adv, None]))
