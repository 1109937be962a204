"""Contact between fragments: contact faces, the candidate list and the contact forces of one rank.

The law is :mod:`pfdem.laws.contact`: every two cells of different pieces that overlap
store kappa A^2 / 2 of their overlap area A. "Different pieces" means not joined by a
cohesive edge still in the cohesive kernel: such an edge's compression penalty holds its
two cells, until it leaves the kernel fully damaged and open, with zero stored energy
(see :meth:`pfdem.solver.model.Model.release_edges`).

Contact faces are the boundary edges (borehole wall, outer boundary) and both sides of
every fully damaged cohesive edge (D = 1 at both points: its shear spring is gone and
its faces slide freely). Each local cell keeps a 3-bit mask of its faces (side k joins
corners k and k+1). The candidates are the cells of the surface layer: the cells with a
face and every cell sharing a vertex with one, since a corner sliding along a broken
edge meets the cells around its end.

Nothing is searched until the first cohesive edge is fully damaged anywhere: before
that the free edges are the specimen's own boundary, which cannot touch itself (a mesh
of several bodies searches from the start). Then, each step:

1. on more than one rank, the owners' masks reach the ghost cells over the DMPlex
   point star forest (the owner of a cell holds every cell around its vertices and
   evaluates every edge between them, so it decides its mask alone; the new faces act
   the step after the damage completes, on every rank at once);
2. the candidate list of cell pairs (:mod:`pfdem.solver.search`, a node of one cell in
   the other's box grown by the margin) is extended by the pairs of the cells that join
   the layer when the masks change, and by the pairs of the cells that moved more than
   half the search margin since they were last searched (the fast ones: each is searched
   again from where it is now). Both searches read the bins of the last build's layer
   (:class:`pfdem.solver.search.LayerBins`) and test directly the few cells added or
   searched again since. The list is rebuilt when those exceed a share of the layer
   (:attr:`Contact.DIRECT_SHARE`): one fragment flying through the layer no longer
   rebuilds the whole list every few steps;
3. the compiled kernel evaluates every candidate pair, except those it has found apart
   by more than their cells have travelled since (each cell's path length is a
   by-product of step 2's staleness check; see :func:`kernels.contact_forces`).

Parallel: a pair is kept by the ranks that hold both its cells and own one of them;
it is evaluated identically there and each rank applies only the forces on its own
nodes; its energy is counted by the owner of its lower-serial cell. Pairs are sorted
by serial ids, so every node sums its contact forces in the same order on any number
of ranks. A pair whose other owner does not hold both cells
(fragments that moved further than the ghost layer across the partition boundary)
would lose its reaction there: the kernel counts such pairs when they act, and the
stepper's next collective check stops the run with a message.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np

from pfdem.errors import PfdemError
from pfdem.mesh.topology import BOREHOLE, LOCAL_EDGES, OUTER
from pfdem.parallel import broadcast
from pfdem.solver import search
from pfdem.solver.exchange import value_star_forest
from pfdem.solver.kernels.arrays import distinct_sorted, splice
from pfdem.solver.kernels.contact import contact_forces

if TYPE_CHECKING:
    from mpi4py import MPI

    from pfdem.partition import Partition
    from pfdem.scene.schema import Scene
    from pfdem.solver.model import Model


class PartitionContactError(PfdemError):
    """A contact pair acts across the partition boundary beyond the ghost layer (exit status 1)."""


def ranges(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The concatenated integer ranges lo[k] .. hi[k] - 1."""
    n = hi - lo
    if n.sum() == 0:
        return np.zeros(0, np.int64)
    start = np.repeat(lo - np.concatenate([[0], np.cumsum(n)[:-1]]), n)
    return start + np.arange(n.sum())


#: The candidate list's arrays, one entry per pair (:meth:`Contact._pair_data` and the sort keys).
PAIR_LIST = ("pair_a", "pair_b", "counted", "pair_bond", "pair_kappa", "trusted", "clearance", "pair_key")


def sorted_member(table: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Whether each of ``values`` is in the sorted array ``table`` (a binary search each)."""
    if len(table) == 0:
        return np.zeros(len(values), bool)
    pos = np.minimum(np.searchsorted(table, values), len(table) - 1)
    return table[pos] == values


def contact_applies(scene: Scene) -> bool:
    """Contact needs fragments: the penalty model on a mesh with cohesive edges."""
    return scene.contact.model == "penalty" and scene.interfaces.model in ("intrinsic", "extrinsic")


def ghost_layers(scene: Scene) -> int:
    """Ghost layers to distribute with: ``contact.ghost_layers`` when contact applies, else one."""
    return scene.contact.ghost_layers if contact_applies(scene) else 1


def local_edge_index(cell_vertices: np.ndarray, vp: np.ndarray, vq: np.ndarray) -> np.ndarray:
    """Which local edge k (vertices k, k+1 mod 3) of each cell joins serial vertices vp and vq."""
    a = cell_vertices[:, LOCAL_EDGES[:, 0]]
    b = cell_vertices[:, LOCAL_EDGES[:, 1]]
    match = ((a == vp[:, None]) & (b == vq[:, None])) | ((a == vq[:, None]) & (b == vp[:, None]))
    if not match.any(1).all():
        raise RuntimeError("an edge is not a side of its cell")
    return np.argmax(match, axis=1)


class Contact:
    """Free-edge masks, the candidate list and the contact forces of one rank."""

    #: New faces extend the candidate list (False: they trigger a full rebuild, as the tests compare).
    extend_on_new_faces = True
    #: Pairs found apart are skipped until their cells may have closed the gap (False: every
    #: candidate is evaluated every step, as the tests compare).
    skip_apart = True
    #: Cells that move more than half the margin are searched again alone (False: the whole list
    #: is rebuilt, as the tests compare).
    refresh_fast_cells = True
    #: The list is rebuilt once the cells tested directly by each search (added to the layer or
    #: searched again since the build) would exceed this share of the layer: each extension
    #: costs in proportion to them, a rebuild in proportion to the layer.
    DIRECT_SHARE = 1.0 / 16.0
    #: When a cell has moved half the margin, every cell of the layer that has moved this share
    #: of it is searched again with it (searched one by one, they would each cost a search).
    BATCH = 0.25

    def __init__(self, scene: Scene, model: Model, part: Partition, comm: MPI.Comm):
        c = scene.contact
        # Whether any rank has cohesive edges: a decision every rank must take alike (one rank may
        # own none, and contact's collectives would then not match).
        self.enabled = contact_applies(scene) and comm.allreduce(model.edges.count) > 0
        self.name = c.model if self.enabled else "none"
        self.model, self.part, self.comm = model, part, comm
        self.friction = c.friction
        self.factor = c.stiffness_factor
        # On (on every rank at once) from the start when the mesh has several bodies, else at the
        # first fully damaged edge.
        self.on = self.enabled and part.bodies > 1
        self.rebuilds = 0
        self.additions = 0  # searches that only added the pairs of new surface cells
        self.refreshes = 0  # searches again of the cells that had moved half the margin (no rebuild)
        self.version = 0  # changes of the candidate list (rebuilds and additions)
        # The pairs the last extension added (it removes none) to the list of version fresh_from:
        # what that list lacks (pairs_added_since).
        self.fresh_from = -1
        self.fresh_a = self.fresh_b = np.zeros(0, np.int64)
        self.max_pairs = 0
        self.search_time = 0.0
        self.potential = 0.0
        self.npairs = 0
        self.unmirrored = 0  # acting pairs whose reaction the other owner cannot apply
        # Over the run, summed over the ranks' lists (a pair two ranks hold counts on each):
        self.evaluated = 0  # candidate pairs the kernel tested (not bonded, not skipped)
        self.skipped = 0  # candidate pairs it skipped as apart
        if not self.enabled:
            return
        m = model
        ncell = len(part.cell_id)
        self.mask = np.zeros(ncell, np.int64)
        bnd = np.flatnonzero(np.isin(part.edge_kind, (BOREHOLE, OUTER)))
        cells, here = part.local_cells(part.edge_cells[bnd, 0])
        bnd, cells = bnd[here], cells[here]
        k = local_edge_index(part.cell_vertices[cells], part.edge_vertices[bnd, 0], part.edge_vertices[bnd, 1])
        np.bitwise_or.at(self.mask, cells, np.left_shift(1, k))
        # Each cohesive edge's side in its two cells: its faces once it is fully damaged.
        coh = m.edges
        ca, cb = coh.cells[:, 0], coh.cells[:, 1]
        vp, vq = coh.vertices[:, 0], coh.vertices[:, 1]
        self.coh_sides = np.stack([local_edge_index(part.cell_vertices[ca], vp, vq),
                                   local_edge_index(part.cell_vertices[cb], vp, vq)], axis=1).astype(np.int8)
        # Cohesive edges by the pair of cells they join, and whether each is still in the kernel.
        key = self._cell_pair_key(ca, cb)
        self.bond_order = np.argsort(key)
        self.bond_key = key[self.bond_order]  # sorted; bond_order maps back to edges
        self.bond_active = np.ones(coh.count, bool)
        self.cell_E = m.E.copy()
        self.mass = np.repeat(m.rho * m.area / 3, 3)  # every local node, ghosts included
        lengths = np.linalg.norm(np.diff(part.cell_xy[:, [0, 1, 2, 0]], axis=1), axis=2)
        self.margin = c.search_margin * float(lengths.min()) if ncell else 0.0
        # Rounding allowance of a pair's clearance: the positions' and the gaps' rounding errors
        # are a few ulps of the coordinates, the moves' a few ulps of the margin.
        extent = float(np.abs(model.X).max()) if len(model.X) else 0.0
        self.slack = max(1e-6 * self.margin, 64.0 * np.finfo(float).eps * extent)
        self.moved = np.zeros(ncell)  # each layer cell's largest move since it was searched
        self.path = np.zeros(ncell)  # a bound on the path each layer cell has travelled (never reset)
        self._setup_parallel(part, comm)
        self.id_span = int(part.cell_id.max(initial=0)) + 1  # pair keys: id_a * span + id_b
        self.id_order = np.argsort(part.cell_id)  # local cells by serial id: a pair key's cells
        self.sorted_id = part.cell_id[self.id_order]
        self.u_built = None  # the layer's nodes' u when their cells were searched
        self.u_last = None  # and at the last step's check
        self.layer = None  # the surface layer of the last build (sorted local cells)
        self.bins = None  # that layer binned at the build (search.LayerBins)
        self.added_since_build = np.zeros(0, np.int64)  # the cells the extensions added since
        self.refreshed = np.zeros(0, np.int64)  # the layer's cells searched again since (sorted)
        self.fast = np.zeros(0, np.int64)  # the cells this step's check found more than margin / 2 on
        self.new_faces = []  # cells whose free-edge mask changed since the last search
        self.masks_changed = True  # a mask here changed since the last exchange (the first is due)
        self.move = 0.0  # how far a layer node has moved since it was searched, at the last check (fast ones aside)
        # The cells around each vertex (CSR), for the surface layer of a rebuild.
        verts = part.cell_vertices.ravel()
        order = np.argsort(verts, kind="stable")
        self.star_vertex = verts[order]
        self.star_cell = (order // 3).astype(np.int32)
        # No candidate pair yet: an empty list with the dtypes of every list a search makes (its
        # cells are the stars' int32), which warm_up compiles the pair kernel for.
        none = np.zeros(0, self.star_cell.dtype)
        a, b, self.pair_key = self._canonical_pairs(none, none)
        for name, value in self._pair_data(a, b).items():
            setattr(self, name, value)

    def _cell_pair_key(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """One integer per unordered pair of local cells (the bond lookup's key)."""
        return np.minimum(a, b).astype(np.int64) * len(self.mask) + np.maximum(a, b)

    # --------------------------------------------------------------- parallel
    def _setup_parallel(self, part, comm):
        """Owner rank and holder ranks (bit r: rank r has the cell) of every local cell."""
        ncell = len(part.cell_id)
        self.owner = np.full(ncell, comm.rank, np.int64)
        self.holders = np.full(ncell, 1 << comm.rank, np.int64)
        self.points = None
        self.ghost_cells = np.flatnonzero(~part.owned)
        if comm.size == 1:
            return
        if comm.size > 62:
            raise RuntimeError("contact supports at most 62 ranks (holder bit masks)")
        from mpi4py import MPI

        points = self.points = part.points
        leaves, owners = points.leaves, points.owners
        is_cell = leaves < ncell
        self.owner[leaves[is_cell]] = owners[is_cell, 0]
        # Ghost holders report to the owner (bitwise or), and the owner tells every holder.
        leafdata = np.zeros(points.size, np.int64)
        leafdata[leaves] = 1 << comm.rank
        rootdata = np.zeros(points.size, np.int64)
        rootdata[:ncell] = np.where(part.owned, 1 << comm.rank, 0)
        points.reduce(leafdata, rootdata, MPI.BOR)
        self.holders = points.broadcast(rootdata)[:ncell].copy()
        # The masks travel over a star forest of the cells alone: a ghost cell's mask is its leaf
        # (not one value per point of the chart, edges and vertices included).
        self.cell_forest, _ = value_star_forest(points, comm, 0, ncell, 1)

    def _exchange_masks(self):
        """Ghost cells take their owners' free-edge masks (in place: only the ghosts' rows change)."""
        broadcast(self.cell_forest, self.mask, self.mask)

    # ---------------------------------------------------------------- release
    def mark_damaged(self, edges: np.ndarray) -> None:
        """Both sides of these fully damaged edges become contact faces."""
        coh = self.model.edges
        cells = coh.cells[edges].ravel()
        before = self.mask[cells].copy()
        for side in range(2):
            np.bitwise_or.at(self.mask, coh.cells[edges, side], np.left_shift(1, self.coh_sides[edges,
                                                                                                side].astype(np.int64)))
        changed = cells[self.mask[cells] != before]
        self.new_faces.append(changed)
        self.masks_changed |= len(changed) > 0

    def released(self, edges: np.ndarray) -> None:
        """These edges left the cohesive kernel: contact now holds their two cells apart."""
        self.bond_active[edges] = False

    def switch_on(self, damaged_here: int) -> None:
        """Contact starts on every rank at the first fully damaged edge anywhere (one
        reduction per step until then, none in serial)."""
        total = self.comm.allreduce(damaged_here) if self.comm.size > 1 else damaged_here
        self.on = total > 0

    # ----------------------------------------------------------------- search
    def local_needs(self, u: np.ndarray) -> tuple[bool, bool, bool]:
        """This rank's share of the step's search decisions, with no communication: whether its
        list must be rebuilt, whether one of its free-edge masks changed since the last
        exchange, and whether some of its cells moved more than half the margin since they
        were last searched (kept in ``fast``, with every cell past :attr:`BATCH` of the margin).
        Each cell's path grows by its move since the last step (``path``, which the force
        kernel's skipping of pairs found apart reads). The list is rebuilt when there is none
        yet, or when searching the fast cells again would make the cells tested directly more
        than :attr:`DIRECT_SHARE` of the layer."""
        if self.layer is None:
            return True, self.masks_changed, False
        self.move, self.fast = search.track_moves(u, self.u_built, self.u_last, self.contact_nodes, 0.5 * self.margin,
                                                  self.moved, self.path)
        if not len(self.fast):
            return False, self.masks_changed, False
        # With them, every cell past a quarter of the margin: they would be next, one by one.
        moves = self.moved[self.layer]
        soon = moves > self.BATCH * self.margin
        self.fast, self.move = self.layer[soon].astype(np.int64), float(moves[~soon].max(initial=0.0))
        direct = len(self.added_since_build) + len(self.refreshed) + len(self.fast)
        rebuild = not self.refresh_fast_cells or direct > self.DIRECT_SHARE * len(self.layer)
        return rebuild, self.masks_changed, not rebuild

    def update(self, u: np.ndarray, rebuild: bool | None = None, masks_changed: bool | None = None) -> None:
        """Keep the candidate list complete: rebuilt when ``rebuild``, else extended by the pairs
        of the cells that join the surface layer when new faces appear and by those of the fast
        cells of :meth:`local_needs`, searched again; ghost cells first take their owners'
        masks when ``masks_changed``.

        Called with the first two decisions reduced over the ranks (any rank's, see
        :meth:`local_needs`), every rank rebuilds at the same steps and the masks travel only on
        steps after one changed somewhere; each rank searches its own fast cells again. Called
        with u alone, it decides from this rank's needs and exchanges the masks. Any rebuild or
        extension gives the same forces: a complete list gives the same forces whatever else
        it holds (pairs apart add nothing, and every node sums its contact forces in pair-key
        order)."""
        if rebuild is None:
            rebuild, _, _ = self.local_needs(u)
            masks_changed = True
        if self.points is not None and masks_changed:
            ghosts = self.ghost_cells
            before = self.mask[ghosts].copy()
            self._exchange_masks()
            self.new_faces.append(ghosts[self.mask[ghosts] != before])
        self.masks_changed = False
        new_faces = any(len(c) for c in self.new_faces)
        if rebuild or (new_faces and not self.extend_on_new_faces):
            self._rebuild(u)
        elif new_faces or len(self.fast):
            self._extend(u, self.move)
        self.new_faces = []
        self.fast = self.fast[:0]

    def _surface_layer(self, faces: np.ndarray) -> np.ndarray:
        """The cells sharing a vertex with these cells (sorted)."""
        verts = np.unique(self.part.cell_vertices[faces])
        lo, hi = np.searchsorted(self.star_vertex, verts), np.searchsorted(self.star_vertex, verts, side="right")
        return np.unique(self.star_cell[ranges(lo, hi)])

    def _layer_positions(self, layer: np.ndarray, u):
        """The layer's nodes, their current positions only, and their numbers 0.. in the
        layer's order as a (cells, 3) table: the search works on these compact arrays."""
        nodes, x = search.positions(self.model.X, u, self.model.cell_nodes, layer)
        return nodes, x, np.arange(len(nodes)).reshape(-1, 3)

    def _canonical_pairs(self, a, b):
        """Unordered pairs of local cells with an owned one, each once, the lower serial id first,
        sorted by their serial ids; and those sort keys."""
        key = search.pair_keys(a, b, self.part.cell_id, self.part.owned, self.id_span)
        key.sort()
        return self._pairs_of_keys(distinct_sorted(key))

    def _pairs_of_keys(self, key):
        """The pairs (a, b, key) of these keys (:func:`pfdem.solver.search.pair_key`, distinct and
        ascending), as :meth:`_canonical_pairs` gives them."""
        a, b = search.cells_of_keys(key, self.id_span, self.sorted_id, self.id_order)
        return a, b, key

    def _pair_data(self, a, c):
        """Per pair: counted here, the cohesive edge joining it (-1 if none), kappa, trusted."""
        m = self.model
        key = self._cell_pair_key(a, c)
        bond = np.full(len(key), -1, np.int32)  # an edge's index: 4 bytes a pair
        if len(self.bond_key):  # a rank may have no cohesive edge
            pos = np.minimum(np.searchsorted(self.bond_key, key), len(self.bond_key) - 1)
            bond = np.where(self.bond_key[pos] == key, self.bond_order[pos], bond).astype(np.int32)
        # kappa = factor E / h^2 with h^2 the two cells' areas together (h^2 for two legs-h halves).
        kappa = self.factor * np.minimum(self.cell_E[a], self.cell_E[c]) / (m.area[a] + m.area[c])
        # Each pair is decided on its own, so it only needs both owners to hold both cells.
        trusted = (((self.holders[a] >> self.owner[c]) & 1) & ((self.holders[c] >> self.owner[a]) & 1)).astype(bool)
        # Clearance -inf: evaluated at the next step (see kernels.contact_forces).
        return {"pair_a": a, "pair_b": c, "counted": self.part.owned[a], "pair_bond": bond, "pair_kappa": kappa,
                "trusted": trusted, "clearance": np.full(len(a), -np.inf)}

    def _rebuild(self, u) -> None:
        start = time.perf_counter()
        # The surface layer: cells with a contact face and every cell sharing a vertex with one.
        layer = self._surface_layer(np.flatnonzero(self.mask))
        # Nothing of the old list is kept: it goes before the search, which would otherwise find
        # the new one with the old one still held (and so do the old layer's bins and moves).
        for name in (*PAIR_LIST, "bins", "contact_nodes", "u_built", "u_last"):
            setattr(self, name, None)
        nodes, x, local = self._layer_positions(layer, u)
        key = search.candidate_keys(x, local.ravel(), local.ravel() // 3, np.arange(len(layer)), local, self.margin,
                                    layer, self.part.cell_id, self.part.owned, self.id_span)
        del x, local
        key.sort()
        key = distinct_sorted(key)  # the hits' keys go: 8 bytes a hit, a few a pair, the rebuild's largest array
        a, b, self.pair_key = self._pairs_of_keys(key)
        for name, value in self._pair_data(a, b).items():
            setattr(self, name, value)
        self.layer = layer
        self.contact_nodes = nodes
        self.u_built = u[nodes]
        self.u_last = self.u_built.copy()
        self.moved[layer] = 0.0  # the moves count from this build
        # The layer binned at its build, and the cells added since (none yet): what an extension
        # searches against (_extend).
        self.bins = search.LayerBins(self.model.X, u, self.model.cell_nodes, layer, 3.0 * self.margin)
        self.added_since_build = np.zeros(0, np.int64)
        self.refreshed = np.zeros(0, np.int64)
        self.new_faces = []
        self.rebuilds += 1
        self._counted_pairs(start)

    def _extend(self, u, move: float) -> None:
        """Add the pairs of the cells that join the surface layer with the new faces, and of the
        fast cells, searched again from where they are now. A pair found now stays complete
        while its nodes move less than half its margin from now; the other cells of the layer
        may already have moved ``move`` since they were searched, and the staleness check
        allows them margin / 2 from there, so these pairs are searched with margin + 2 move.

        The cells searched are looked up in the bins of the build's layer
        (:class:`pfdem.solver.search.LayerBins`: only the bins around them are read; a cell of
        the layer has moved at most ``move`` from its place there, unless it was searched
        again since), and tested directly against the cells added or searched again since the
        build, which are few: the same pairs as a search of the whole layer, at a cost that
        grows with the cells searched."""
        start = time.perf_counter()
        m = self.model
        faces = [c for c in self.new_faces if len(c)]
        added = self.layer[:0]
        if faces:
            grown = self._surface_layer(np.unique(np.concatenate(faces)))
            added = grown[~sorted_member(self.layer, grown)]
            self.additions += 1
        fast = self.fast
        if len(fast):  # their moves count from here
            rows = self._node_rows(fast)
            self.u_built[rows] = u[self.contact_nodes[rows]]
            self.moved[fast] = 0.0
            self.refreshes += 1
        searched = np.concatenate([added, fast])
        self.fresh_from = self.version
        self.fresh_a = self.fresh_b = self.layer[:0]
        if len(searched):
            margin = self.margin + 2.0 * move
            X, cn = m.X, m.cell_nodes
            # Against the layer of the build, both ways.
            a1, b1 = self.bins.pairs(X, u, cn, searched, margin, move)
            # Among the cells tested directly and these: nodes of these against all of them, nodes
            # of all of them against these.
            direct = np.union1d(self.added_since_build, self.refreshed)
            recent = np.concatenate([direct[~np.isin(direct, searched)], searched])
            _, x, local = self._layer_positions(recent, u)
            new = np.arange(len(recent) - len(searched), len(recent))
            new_nodes = local[new].ravel()
            every = local.ravel()
            i2, j2 = search.candidate_pairs(x, new_nodes, new_nodes // 3, np.arange(len(recent)), local, margin)
            i3, j3 = search.candidate_pairs(x, every, every // 3, new, local, margin)
            a = np.concatenate([a1, recent[new_nodes[i2] // 3], recent[every[i3] // 3]])
            b = np.concatenate([b1, recent[j2], recent[new[j3]]])
            a, b, key = self._canonical_pairs(a, b)
            fresh = ~sorted_member(self.pair_key, key)
            if fresh.any():
                a, b, key = a[fresh], b[fresh], key[fresh]
                pos = np.searchsorted(self.pair_key, key)
                for name, value in self._pair_data(a, b).items():
                    setattr(self, name, splice(getattr(self, name), pos, value))
                self.pair_key = splice(self.pair_key, pos, key)
                self.fresh_a, self.fresh_b = a, b
        if len(added):
            self.layer = splice(self.layer, np.searchsorted(self.layer, added), added)
            self.added_since_build = np.concatenate([self.added_since_build, added])
            new_layer_nodes = m.cell_nodes[added].ravel()
            self.contact_nodes = np.concatenate([self.contact_nodes, new_layer_nodes])
            self.u_built = np.concatenate([self.u_built, u[new_layer_nodes]])
            self.u_last = np.concatenate([self.u_last, u[new_layer_nodes]])
            self.moved[added] = 0.0  # their moves count from now (the others' reference stays)
        if len(fast):
            self.refreshed = np.union1d(self.refreshed, fast)
        self._counted_pairs(start)

    def pairs_added_since(self, version: int) -> tuple[np.ndarray, np.ndarray]:
        """The cells (a, b) of the pairs listed now that the list of ``version`` may lack: the
        pairs the last extension added when it was the one change since (an extension removes no
        pair), else every listed pair."""
        if version == self.fresh_from == self.version - 1:
            return self.fresh_a, self.fresh_b
        return self.pair_a, self.pair_b

    def _node_rows(self, cells) -> np.ndarray:
        """Where these layer cells' nodes are in ``contact_nodes`` (three each: the build's layer
        in its sorted order, then the cells added since in the order they came)."""
        nbuilt = len(self.contact_nodes) - 3 * len(self.added_since_build)
        built = self.contact_nodes[0:nbuilt:3] // 3  # node 3c is cell c's first
        first = np.empty(len(cells), np.int64)
        in_build = sorted_member(built, cells)
        first[in_build] = 3 * np.searchsorted(built, cells[in_build])
        order = np.argsort(self.added_since_build)
        later = np.searchsorted(self.added_since_build, cells[~in_build], sorter=order)
        first[~in_build] = nbuilt + 3 * order[later]
        return (first[:, None] + np.arange(3)).ravel()

    def _counted_pairs(self, start: float) -> None:
        self.version += 1
        self.npairs = len(self.pair_a)
        self.max_pairs = max(self.max_pairs, self.npairs)
        self.search_time += time.perf_counter() - start

    # ----------------------------------------------------------------- forces
    def forces(self, u: np.ndarray, du: np.ndarray, dt: float, f: np.ndarray) -> float:
        """Add the contact forces at u to f (du: the last step's displacement of every local
        node, for friction); keep the penalty energy; return the friction dissipation."""
        m = self.model
        if not self.skip_apart:
            self.clearance.fill(-np.inf)
        potential, dissipated, unmirrored, tested, skipped = contact_forces(
            u, m.X, du, self.pair_a, self.pair_b, self.pair_bond, self.bond_active, self.pair_kappa, m.cell_nodes,
            m.is_advanced, self.counted, self.trusted, self.mass, self.friction, dt, self.path, self.clearance,
            self.slack, f)
        self.unmirrored += unmirrored  # checked collectively by the stepper
        self.evaluated += tested
        self.skipped += skipped
        self.potential = potential
        return dissipated

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) the pair kernel for the very array types the run
        passes it, on the empty list: at the first contact it then starts at once."""
        u = np.zeros_like(self.model.X)
        self.forces(u, u, 1.0, np.zeros_like(u))

    def figures(self, released: int) -> dict:
        """summary.json ``contact`` (collective): the edges released to contact (``released`` of them
        owned here), the largest candidate list, the searches and their time, and the pair
        evaluations: made, and skipped as apart (each rank's lists summed over the steps)."""
        from mpi4py import MPI

        comm = self.comm

        def red(x, op=MPI.SUM):
            return comm.allreduce(x, op=op) if comm.size > 1 else x

        return {"model": self.name, "released_edges": red(released), "max_candidate_pairs": red(self.max_pairs),
                "rebuilds": red(self.rebuilds, MPI.MAX), "additions": red(self.additions, MPI.MAX),
                "refreshes": red(self.refreshes, MPI.MAX),
                "search_time_s": red(self.search_time, MPI.MAX), "pair_evaluations": red(self.evaluated),
                "pairs_skipped_apart": red(self.skipped)}

    def stiffness_rows(self, listed_only: bool = False) -> np.ndarray:
        """Gershgorin row bound, per node, of the contact springs that may act on it: a shallow
        overlap along a side is a spring of about factor E between the two triangles' nodes;
        three such pairs per node, each row summing to at most 2 sqrt 2 times that. With
        ``listed_only``, only at the nodes of the cells in the candidate list (no contact spring
        acts on any other node until the list changes; none before there is a list)."""
        rows = np.repeat(6.0 * math.sqrt(2.0) * self.factor * self.cell_E, 3)
        if listed_only:
            listed = np.zeros(len(self.cell_E), bool)
            if self.layer is not None:
                listed[self.pair_a] = listed[self.pair_b] = True
            rows *= np.repeat(listed, 3)
        return rows
