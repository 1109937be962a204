"""Zones of a blasted ring: the crushed zone, radial cracks and circumferential cracks.

Definitions (docs/theory.md, "Zones in summary.json"):

- **Crushed zone.** The edges are binned by midpoint radius, r = |x_mid - c|, into ``BINS``
  rings between the borehole wall r = a and the outer radius R. The crushed radius is the
  outer radius of the run of bins, starting at the wall, in which more than half of the edges
  are broken (0 if the first bin is not).
- **Cracks.** Outside the crushed zone each broken edge is radial-oriented (within
  ``EDGE_ANGLE`` of the radial direction at its midpoint) or circumferential-oriented. A crack
  is a connected set of same-oriented broken edges, two edges being connected when they share
  a mesh vertex. Sets of fewer than ``MIN_EDGES`` edges are microcracks and are not classified.
- **Radial crack.** A radial-oriented crack whose radial extent dr = r_max - r_min (over its
  edges' end points) and circumferential extent s = r_m (theta_max - theta_min), with
  r_m = (r_min + r_max) / 2, satisfy s <= dr tan(ANGLE): the crack as a whole runs within ANGLE
  of the radial direction. Its length is dr; its path length is the sum of its edge lengths.
- **Circumferential crack.** A circumferential-oriented crack with dr <= s tan(ANGLE) whose
  length-weighted mean radius lies in the outer third of the specimen, r > a + 2 (R - a) / 3
  (the spall zone of the reflected tensile wave).

The cracks are found across ranks without gathering edges on any rank: each rank labels its own
broken edges by local connected components, and ranks agree on a label per crack (the smallest
serial vertex id in it) through a directory that distributes vertices over the ranks by id,
``vertex % size``. Crack summaries (a few numbers per crack, not per edge) are reduced the same
way, by label.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from mpi4py import MPI
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

if TYPE_CHECKING:
    from collections.abc import Sequence

BINS = 20
MIN_EDGES = 3
ANGLE = math.radians(30.0)
EDGE_ANGLE = math.radians(45.0)

#: Edge classes of edge_zones (and of the zone map of pfdem plot).
INTACT, CRUSHED, RADIAL, CIRCUMFERENTIAL, OTHER_CRACK, MICROCRACK = range(6)
CLASS_NAMES = ("intact", "crushed", "radial", "circumferential", "other crack", "microcrack")

COUNTS = ("radial_cracks", "circumferential_cracks", "cracks", "microcrack_edges")
LENGTHS = ("crushed_radius_m", "max_radial_crack_m", "circumferential_crack_length_m",
           "radial_crack_length_m", "radial_crack_path_m", "radial_crack_tip_radius_m")


def no_zones() -> dict:
    """The zone figures of a specimen without cohesive edges."""
    return {**{k: 0.0 for k in LENGTHS}, **{k: 0 for k in COUNTS}}


@dataclass
class BrokenEdges:
    """The broken cohesive edges a rank owns (each edge on exactly one rank).

    vertices: serial vertex ids of the two end points (n, 2); xy: their reference coordinates
    (n, 2, 2), m; length: edge lengths (n,), m.
    """

    vertices: np.ndarray
    xy: np.ndarray
    length: np.ndarray


def crushed_radius(r_all: np.ndarray, r_broken: np.ndarray, inner: float, outer: float, comm: MPI.Comm,
                   bins: int = BINS) -> float:
    """Outer radius of the run of radial bins from the wall in which more than half the edges are broken.

    r_all, r_broken: midpoint radii of this rank's edges, all and broken, m.
    """
    limits = np.linspace(inner, outer, bins + 1)
    n_all = np.histogram(r_all, limits)[0]
    n_broken = np.histogram(r_broken, limits)[0]
    if comm.size > 1:
        n_all, n_broken = comm.allreduce(n_all), comm.allreduce(n_broken)
    crushed = n_broken > 0.5 * n_all
    k = len(crushed) if crushed.all() else int(np.argmin(crushed))
    return float(limits[k]) if k > 0 else 0.0


def path_preference(length: np.ndarray, grain_boundary: np.ndarray, broken: np.ndarray, radius: np.ndarray,
                    crushed: float, comm: MPI.Comm) -> dict:
    """How much the cracks outside the crushed zone prefer grain boundaries (collective).

    Over this rank's edges whose midpoint radius is at least ``crushed`` (all of them without a
    crushed zone), with L the edge lengths summed by kind (gb, in) and broken (b):

    - ``intergranular_fraction_outside_crushed`` = L_b,gb / (L_b,gb + L_b,in);
    - ``grain_boundary_debonded_fraction`` = L_b,gb / L_gb, the share of the boundaries broken;
    - ``intragranular_broken_fraction`` = L_b,in / L_in;
    - ``gb_preference``, the odds ratio of the broken length's grain-boundary share against the
      share of the length available: (L_b,gb / L_b,in) / (L_gb / L_in), which is the ratio of the
      two broken fractions above; 1 = no preference.

    Each is None where it is undefined: no broken edge outside the crushed zone (a shattered
    specimen), no grain boundary (a homogeneous material), no intragranular edge broken.

    The sums run over every rank's owned edges, reduced once.
    """
    out = radius >= crushed
    gb = np.asarray(grain_boundary, bool)
    sums = np.array([length[out & gb & broken].sum(), length[out & ~gb & broken].sum(),
                     length[out & gb].sum(), length[out & ~gb].sum()], float)
    if comm.size > 1:
        sums = comm.allreduce(sums, op=MPI.SUM)
    broken_gb, broken_in, all_gb, all_in = (float(x) for x in sums)

    def share(a, b):
        return a / b if b > 0 else None

    debonded, cut = share(broken_gb, all_gb), share(broken_in, all_in)
    return {"intergranular_fraction_outside_crushed": share(broken_gb, broken_gb + broken_in),
            "grain_boundary_debonded_fraction": debonded, "intragranular_broken_fraction": cut,
            "gb_preference": debonded / cut if debonded is not None and cut else None}


def _send_to_owners(comm, keys: np.ndarray, *columns: np.ndarray):
    """Send each row (key, columns...) to rank ``key % size``; returns what this rank received, by source."""
    size = comm.size
    dest = keys % size
    order = np.argsort(dest, kind="stable")
    cuts = np.searchsorted(dest[order], np.arange(1, size))
    parts = np.split(order, cuts)
    return comm.alltoall([(keys[p], *(c[p] for c in columns)) for p in parts])


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angle in (-pi, pi]."""
    return np.pi - np.mod(np.pi - angle, 2 * np.pi)


def crack_labels(vertices: np.ndarray, xy: np.ndarray, center: Sequence[float],
                 comm: MPI.Comm) -> tuple[np.ndarray, np.ndarray]:
    """Label each edge by its crack: the smallest serial vertex id of the connected set it belongs to.

    Returns (label per edge, reference angle per edge): the reference angle is the polar angle
    of the label vertex, the same for every edge of a crack on every rank (used to measure the
    crack's angular extent without wrap-around at +-pi).
    """
    n = len(vertices)
    uniq, inverse = np.unique(np.asarray(vertices, np.int64).ravel(), return_inverse=True)
    inverse = inverse.reshape(-1, 2)
    if len(uniq):
        graph = coo_matrix((np.ones(n), (inverse[:, 0], inverse[:, 1])), shape=(len(uniq), len(uniq)))
        ncomp, comp = connected_components(graph, directed=False)
    else:
        ncomp, comp = 0, np.zeros(0, np.int64)
    # Polar angle of every vertex (from any edge that has it).
    vertex_xy = np.empty((len(uniq), 2))
    vertex_xy[inverse.ravel()] = xy.reshape(-1, 2)
    vertex_angle = np.arctan2(vertex_xy[:, 1] - center[1], vertex_xy[:, 0] - center[0])
    label = np.full(ncomp, np.iinfo(np.int64).max, np.int64)
    np.minimum.at(label, comp, uniq)
    ref = np.zeros(ncomp)
    is_min = uniq == label[comp]
    ref[comp[is_min]] = vertex_angle[is_min]
    if comm.size > 1:
        label, ref = _agree_on_labels(comm, uniq, comp, label, ref)
    edge_comp = comp[inverse[:, 0]]
    return label[edge_comp], ref[edge_comp]


def _agree_on_labels(comm, uniq, comp, label, ref):
    """Merge local components that share vertices with other ranks' components (min-label propagation).

    Each round, every rank sends (vertex, label of its component) for its candidate shared
    vertices to the vertex's directory rank, which answers with the smallest label any rank
    holds for it; a component takes the smallest answer over its vertices. The first round
    finds the vertices present on more than one rank; later rounds send only those. It ends
    when no label changed on any rank.
    """
    shared = np.ones(len(uniq), bool)
    while True:
        idx = np.flatnonzero(shared)
        received = _send_to_owners(comm, uniq[idx], label[comp[idx]], ref[comp[idx]])
        keys = np.concatenate([r[0] for r in received])
        labs = np.concatenate([r[1] for r in received])
        refs = np.concatenate([r[2] for r in received])
        # Directory: the smallest label (and its angle) per vertex, and how many ranks hold it.
        dir_keys, dir_index, holders = np.unique(keys, return_inverse=True, return_counts=True)
        order = np.lexsort((labs, dir_index))  # by vertex, then by label
        first = order[np.r_[0, np.flatnonzero(np.diff(dir_index[order])) + 1]] if len(order) else order
        best_lab, best_ref = labs[first], refs[first]
        replies, start = [], 0
        for r in received:
            k = dir_index[start:start + len(r[0])]
            replies.append((best_lab[k], best_ref[k], holders[k] > 1))
            start += len(r[0])
        answer = comm.alltoall(replies)
        # Back on the holders of the vertices: rows come back in the order they were sent.
        dest = uniq[idx] % comm.size
        order = np.argsort(dest, kind="stable")
        got_lab = np.concatenate([a[0] for a in answer])
        got_ref = np.concatenate([a[1] for a in answer])
        got_shared = np.concatenate([a[2] for a in answer])
        vid = idx[order]
        new_label = label.copy()
        np.minimum.at(new_label, comp[vid], got_lab)
        changed = new_label != label
        # The angle goes with the winning label.
        wins = got_lab == new_label[comp[vid]]
        new_ref = ref.copy()
        new_ref[comp[vid[wins]]] = got_ref[wins]
        label, ref = new_label, new_ref
        shared = np.zeros(len(uniq), bool)
        shared[vid[got_shared]] = True
        if not comm.allreduce(bool(changed.any()), op=MPI.LOR):
            return label, ref


def crack_summaries(edges: BrokenEdges, center: Sequence[float], comm: MPI.Comm) -> tuple:
    """Per crack (connected set of the given edges): edge count, path length, length-weighted radius sum,
    r_min, r_max over its end points and its angular extent, as arrays over the cracks this rank
    holds the label of (each crack on exactly one rank)."""
    label, ref = crack_labels(edges.vertices, edges.xy, center, comm)
    d = edges.xy - center
    r_end = np.hypot(d[..., 0], d[..., 1])  # (n, 2)
    dev = _wrap(np.arctan2(d[..., 1], d[..., 0]) - ref[:, None])
    r_mid = np.hypot(*(edges.xy.mean(1) - center).T)
    cols = [label, np.ones(len(label)), edges.length, edges.length * r_mid,
            r_end.min(1), r_end.max(1), dev.min(1), dev.max(1)]
    if comm.size > 1:  # each crack's partial sums travel to its label's directory rank
        received = _send_to_owners(comm, *cols)
        cols = [np.concatenate([r[i] for r in received]) for i in range(len(cols))]
    keys, inv = np.unique(cols[0], return_inverse=True)
    m = len(keys)
    count, path, r_weighted = (np.bincount(inv, c, minlength=m) for c in cols[1:4])
    r_min, a_min = np.full(m, np.inf), np.full(m, np.inf)
    r_max, a_max = np.full(m, -np.inf), np.full(m, -np.inf)
    np.minimum.at(r_min, inv, cols[4])
    np.maximum.at(r_max, inv, cols[5])
    np.minimum.at(a_min, inv, cols[6])
    np.maximum.at(a_max, inv, cols[7])
    return count, path, r_weighted / np.maximum(path, 1e-300), r_min, r_max, a_max - a_min, inv


def radial_oriented(xy: np.ndarray, center: Sequence[float]) -> np.ndarray:
    """Edges within EDGE_ANGLE of the radial direction at their midpoint: |t . e_r| >= cos(EDGE_ANGLE)."""
    t = xy[:, 1] - xy[:, 0]
    e_r = xy.mean(1) - center
    cos = np.abs(np.einsum("ij,ij->i", t, e_r)) / np.maximum(np.linalg.norm(t, axis=1) * np.linalg.norm(e_r, axis=1),
                                                             1e-300)
    return cos >= math.cos(EDGE_ANGLE)


def classify_cracks(edges: BrokenEdges, center: Sequence[float], inner: float, outer: float, comm: MPI.Comm,
                    per_edge: bool = False) -> dict | tuple[dict, np.ndarray]:
    """Radial and circumferential cracks among the broken edges outside the crushed zone (module docstring).

    Returns the zone figures; with ``per_edge`` (one rank only) also each edge's class:
    RADIAL, CIRCUMFERENTIAL, OTHER_CRACK or MICROCRACK.
    """
    center = np.asarray(center, float)
    radial_edges = radial_oriented(edges.xy, center)

    def part(sel):
        return BrokenEdges(edges.vertices[sel], edges.xy[sel], edges.length[sel])

    count_r, path_r, _, rmin_r, rmax_r, da_r, inv_r = crack_summaries(part(radial_edges), center, comm)
    count_c, path_c, rmean_c, rmin_c, rmax_c, da_c, inv_c = crack_summaries(part(~radial_edges), center, comm)
    dr = rmax_r - rmin_r
    radial = (count_r >= MIN_EDGES) & (0.5 * (rmin_r + rmax_r) * da_r <= dr * math.tan(ANGLE))
    s = 0.5 * (rmin_c + rmax_c) * da_c
    circumferential = ((count_c >= MIN_EDGES) & (rmax_c - rmin_c <= s * math.tan(ANGLE))
                       & (rmean_c > inner + 2 * (outer - inner) / 3))
    local = {
        "radial_cracks": int(radial.sum()),
        "radial_crack_length_m": float(dr[radial].sum()),
        "radial_crack_path_m": float(path_r[radial].sum()),
        "max_radial_crack_m": float(dr[radial].max()) if radial.any() else 0.0,
        "radial_crack_tip_radius_m": float(rmax_r[radial].max()) if radial.any() else 0.0,
        "circumferential_cracks": int(circumferential.sum()),
        "circumferential_crack_length_m": float(path_c[circumferential].sum()),
        "cracks": int((count_r >= MIN_EDGES).sum() + (count_c >= MIN_EDGES).sum()),
        "microcrack_edges": int(count_r[count_r < MIN_EDGES].sum() + count_c[count_c < MIN_EDGES].sum()),
    }
    if per_edge:
        assert comm.size == 1, "per-edge classes are a one-rank (post-processing) view"
        cls = np.empty(len(edges.length), np.int8)
        for sel, inv, count, kind in ((radial_edges, inv_r, count_r, radial), (~radial_edges, inv_c, count_c,
                                                                               circumferential)):
            named = RADIAL if kind is radial else CIRCUMFERENTIAL
            cls[sel] = np.where(count[inv] < MIN_EDGES, MICROCRACK, np.where(kind[inv], named, OTHER_CRACK))
        return local, cls
    if comm.size == 1:
        return local
    peak = ("max_radial_crack_m", "radial_crack_tip_radius_m")
    return {k: comm.allreduce(v, op=MPI.MAX if k in peak else MPI.SUM) for k, v in local.items()}


def zones(r_all: np.ndarray, broken: np.ndarray, edges_xy: np.ndarray, vertices: np.ndarray, lengths: np.ndarray,
          center: Sequence[float], inner: float, outer: float, comm: MPI.Comm) -> dict:
    """All zone figures for summary.json from this rank's owned edges (module docstring).

    r_all: midpoint radius of every owned edge; broken: which are broken; edges_xy (n, 2, 2),
    vertices (n, 2), lengths (n,): the same edges' end points, serial vertex ids and lengths.
    """
    return _zones(r_all, broken, edges_xy, vertices, lengths, center, inner, outer, comm, False)


def edge_zones(r_all: np.ndarray, broken: np.ndarray, edges_xy: np.ndarray, vertices: np.ndarray, lengths: np.ndarray,
               center: Sequence[float], inner: float, outer: float) -> tuple[dict, np.ndarray]:
    """zones() on one rank, with each edge's class (INTACT, CRUSHED, RADIAL, ...): for figures."""
    return _zones(r_all, broken, edges_xy, vertices, lengths, center, inner, outer, MPI.COMM_SELF, True)


def _zones(r_all, broken, edges_xy, vertices, lengths, center, inner, outer, comm, per_edge):
    crushed = crushed_radius(r_all, r_all[broken], inner, outer, comm)
    outside = broken & (r_all >= crushed)
    cracks = classify_cracks(BrokenEdges(vertices[outside], edges_xy[outside], lengths[outside]),
                             center, inner, outer, comm, per_edge)
    if not per_edge:
        return {"crushed_radius_m": crushed, **cracks}
    classes = np.where(broken, CRUSHED, INTACT).astype(np.int8)
    classes[outside] = cracks[1]
    return {"crushed_radius_m": crushed, **cracks[0]}, classes
