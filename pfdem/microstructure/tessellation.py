"""Polycrystals as Laguerre tessellations with prescribed grain sizes.

Plain Poisson-Voronoi cells are too irregular for granite. Like Neper's
grain-growth morphology, the grains here have a lognormal spread of
equivalent-circle diameters (coefficient of variation ``DIAMETER_CV``) and are
near-equiaxed: the Laguerre weights are driven until every cell has its target
area while the seeds follow the cell centroids (Lloyd relaxation).

The minerals' fractions f_m are read one of two ways (``microstructure.fractions_by``):

* ``"area"``: f_m is mineral m's share of the box's area A. With mean equivalent-circle
  diameter d_m its number of grains is

      N_m = round( f_m A / (pi/4 * d_m^2 * (1 + cv^2)) ),

  since E[d^2] = d_m^2 (1 + cv^2) for a lognormal diameter, and the target areas of a
  mineral are rescaled to sum to f_m A, so the area fractions hold by construction;
* ``"count"``: f_m is mineral m's share of the grains, as a grain-growth generator such as
  Neper sizes a tessellation: N = round( A / (pi/4 * dbar^2) ) grains of the count-weighted
  mean diameter dbar = sum f_m d_m, N_m = f_m N by largest remainder. Each grain's target
  area is pi/4 d^2 of its mineral's lognormal sample, all rescaled together to fill A, so the
  minerals keep their sizes' ratio. The seed study's box (50 mm, 65 % feldspar of 4 mm, 35 %
  quartz of 5 mm): dbar = 4.35 mm, N = 168, 109 feldspar and 59 quartz, as the study reports.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.special import ndtri

from pfdem.errors import MeshError
from pfdem.microstructure.laguerre import power_diagram

if TYPE_CHECKING:
    from collections.abc import Sequence

#: Spread of the grain diameters (Neper's grain-growth morphology uses about 0.35).
DIAMETER_CV = 0.35
#: Area mismatch (relative, per grain) at which the weight iteration stops.
AREA_TOLERANCE = 2e-3
#: Newton iterations for the weights, and Lloyd steps for the seeds (each at most).
MAX_ITERATIONS = 50
LLOYD_ITERATIONS = 30


@dataclass
class Tessellation:
    """Grains of a box: shared ``vertices`` (V, 2), ccw vertex indices per grain, mineral per grain."""

    vertices: np.ndarray
    grains: list[np.ndarray]
    mineral: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    def areas(self) -> np.ndarray:
        return np.array([polygon_area(self.vertices[g]) for g in self.grains])

    def equivalent_diameters(self) -> np.ndarray:
        return np.sqrt(4 * self.areas() / np.pi)


def polygon_area(xy: np.ndarray) -> float:
    """Shoelace formula, A = 1/2 sum(x_i y_{i+1} - x_{i+1} y_i) (positive for ccw)."""
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def grain_counts(fractions: Sequence[float], diameters: Sequence[float], box_area: float) -> np.ndarray:
    """Grains per mineral when the fractions are area fractions (module docstring)."""
    mean_area = np.pi / 4 * np.asarray(diameters) ** 2 * (1 + DIAMETER_CV**2)
    return np.maximum(1, np.rint(np.asarray(fractions) * box_area / mean_area)).astype(int)


def grain_counts_by_number(fractions: Sequence[float], diameters: Sequence[float], box_area: float) -> np.ndarray:
    """Grains per mineral when the fractions are shares of the grains (module docstring):
    N = round(A / (pi/4 dbar^2)), dbar = sum f_m d_m, split as f_m N by largest remainder."""
    f = np.asarray(fractions, float)
    mean_d = float(f @ np.asarray(diameters, float))
    total = max(len(f), int(round(box_area / (np.pi / 4 * mean_d**2))))
    return split_by_largest_remainder(f, total)


def split_by_largest_remainder(fractions: np.ndarray, total: int) -> np.ndarray:
    """Whole numbers n_m summing to ``total`` with n_m close to f_m total (each at least 1 when
    possible): the floors, then one more for the largest remainders."""
    share = np.asarray(fractions, float) / np.sum(fractions) * total
    counts = np.floor(share).astype(int)
    for m in np.argsort(-(share - counts), kind="stable")[: total - counts.sum()]:
        counts[m] += 1
    return counts


def lognormal_diameters(n: int, mean: float, rng: np.random.Generator) -> np.ndarray:
    """A stratified lognormal sample of n diameters with exactly the given mean."""
    s = np.sqrt(np.log(1 + DIAMETER_CV**2))
    z = np.exp(s * ndtri((np.arange(n) + 0.5) / n))  # the standard normal quantiles
    rng.shuffle(z)
    return mean * z / z.mean()


def voronoi_polycrystal(fractions: Sequence[float], diameters: Sequence[float], lo: Sequence[float],
                        hi: Sequence[float], seed: int, min_edge: float = 0.0, by_count: bool = False) -> Tessellation:
    """Grains of the box [lo, hi] for minerals with the given area fractions and mean diameters.

    ``min_edge`` (m): grain-boundary segments shorter than this are collapsed
    (Neper's regularisation), so the mesh needs no elements smaller than it. ``by_count``:
    the fractions are shares of the grains, not of the area (module docstring).
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    box_area = float(np.prod(hi - lo))
    rng = np.random.default_rng(seed)
    counts = (grain_counts_by_number if by_count else grain_counts)(fractions, diameters, box_area)
    mineral = np.repeat(np.arange(len(counts)), counts)
    target = np.empty(len(mineral))
    for m, (n, d) in enumerate(zip(counts, diameters)):
        a = np.pi / 4 * lognormal_diameters(n, d, rng) ** 2
        target[mineral == m] = a if by_count else a * fractions[m] * box_area / a.sum()
    if by_count:
        target *= box_area / target.sum()
    order = rng.permutation(len(mineral))
    mineral, target = mineral[order], target[order]
    points = lo + rng.random((len(mineral), 2)) * (hi - lo)
    weights = np.zeros(len(mineral))
    for _ in range(LLOYD_ITERATIONS // 3):  # plain Lloyd first: equiaxed, evenly spread seeds
        points = power_diagram(points, weights, lo, hi).centroids
    # Centroidal power diagram with prescribed areas (capacity-constrained Lloyd):
    # Lloyd steps on the seeds, each followed by a Newton solve for the weights. A
    # step whose solve fails to give every grain its area is undone, and ends the loop.
    weights, d = fit_areas(points, weights, target, lo, hi)
    for _ in range(LLOYD_ITERATIONS):
        trial_weights, trial = fit_areas(d.centroids, weights, target, lo, hi)
        if not fits(trial, target):
            break
        moved = np.max(np.linalg.norm(d.centroids - points, axis=1))
        points, weights, d = d.centroids, trial_weights, trial
        if moved < 1e-3 * np.sqrt(target.min()):
            break
    if not fits(d, target):
        raise MeshError(f"the Laguerre tessellation did not reach the grain areas (seed {seed}); try another seed")
    grains = list(d.cells)
    vertices, grains = collapse_short_edges(d.vertices, grains, lo, hi, min_edge)
    return Tessellation(vertices, grains, mineral, lo, hi)


def fits(d: np.ndarray, target: np.ndarray) -> bool:
    return bool(d.areas.min() > 0 and np.max(np.abs(target - d.areas) / target) < 5 * AREA_TOLERANCE)


def fit_areas(points: np.ndarray, weights: np.ndarray, target: np.ndarray, lo: Sequence[float],
              hi: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Weights that give every power cell its target area, for fixed seeds.

    Damped Newton on J dw = A_target - A with J = dA/dw (a graph Laplacian: the
    areas are the gradient of a concave function of the weights, so the halving line
    search on the residual norm converges). J is singular along dw = const (a common
    shift changes nothing); a small diagonal shift picks the least-norm solution.
    """
    from scipy.sparse import diags
    from scipy.sparse.linalg import spsolve

    d = power_diagram(points, weights, lo, hi)
    for _ in range(MAX_ITERATIONS):
        error = target - d.areas
        if np.max(np.abs(error) / target) < AREA_TOLERANCE:
            break
        jac = d.area_jacobian()
        diagonal = jac.diagonal()
        # A seed that lost its cell gets a round cell's dA/dw = pi/2, so its weight grows back.
        shift = 1e-9 * diagonal.max() + np.where(diagonal > 0, 0.0, np.pi / 2)
        step = spsolve((jac + diags(shift)).tocsc(), error)
        step -= step.mean()
        norm = np.linalg.norm(error)
        for _ in range(30):
            trial = power_diagram(points, weights + step, lo, hi)
            if (trial.areas > 0).sum() >= (d.areas > 0).sum() and np.linalg.norm(target - trial.areas) < norm:
                break
            step /= 2
        else:
            break
        weights, d = weights + step, trial
    return weights, d


def collapse_short_edges(vertices: np.ndarray, grains: list[np.ndarray], lo: Sequence[float], hi: Sequence[float],
                         min_edge: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """Merge the two ends of every grain-boundary segment shorter than ``min_edge``.

    Vertices on the box keep to it: a wall vertex absorbs an interior one, and
    corners never move. A grain keeps at least three vertices.
    """
    vertices = vertices.copy()
    tol = 1e-9 * float(np.max(hi - lo))
    on_wall = np.column_stack([np.abs(vertices - lo) < tol, np.abs(vertices - hi) < tol])
    pin = on_wall.sum(1)
    grains = [list(g) for g in grains]
    while min_edge > 0:
        edges = {}
        for gi, g in enumerate(grains):
            for a, b in zip(g, g[1:] + g[:1]):
                edges.setdefault((min(a, b), max(a, b)), []).append(gi)
        best = None
        for (a, b), owners in edges.items():
            length = np.linalg.norm(vertices[a] - vertices[b])
            if length >= min_edge or any(len(grains[o]) <= 3 for o in owners):
                continue
            if pin[a] == 2 and pin[b] == 2 or (pin[a] == pin[b] == 1 and not (on_wall[a] & on_wall[b]).any()):
                continue
            if best is None or length < best[0]:
                best = (length, a, b)
        if best is None:
            break
        _, a, b = best
        if pin[b] > pin[a]:
            a, b = b, a
        if pin[a] == pin[b]:
            vertices[a] = (vertices[a] + vertices[b]) / 2
        for g in grains:
            g[:] = [a if v == b else v for v in g]
            g[:] = [v for i, v in enumerate(g) if v != g[i - 1]] if len(g) > 1 else g
    used = np.unique(np.concatenate([np.asarray(g) for g in grains]))
    renumber = -np.ones(len(vertices), int)
    renumber[used] = np.arange(len(used))
    return vertices[used], [renumber[np.asarray(g)] for g in grains]
