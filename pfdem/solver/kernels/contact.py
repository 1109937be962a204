"""Overlap-area penalty contact between triangles, with Coulomb friction: the pair evaluation of
the candidate list (the law is :mod:`pfdem.laws.contact`, whose functions are inlined)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pfdem.laws.contact import barycentric, counterclockwise, friction_force, pair_geometry, pair_geometry_open
from pfdem.solver.kernels.arrays import FAST, vectorised

#: The pairs whose boxes overlap are gathered in blocks of this many (their twelve corner
#: coordinates, about 100 kB a block with the results: in the core's second-level cache), the
#: geometry of a block computed in one loop over SIMD lanes, then its forces added in list order.
BLOCK = 512

_F2 = "float64[:, ::1]"


@vectorised(f"void({_F2}, int64, float64[::1], float64[::1], {_F2}, {_F2}, boolean[::1])", many_arrays=True)
def block_geometry(corners: np.ndarray, n: int, gap: np.ndarray, area: np.ndarray, grad: np.ndarray,
                   cen: np.ndarray, plain: np.ndarray) -> None:
    """:func:`pfdem.laws.contact.pair_geometry_open` of the pairs 0..n-1 of a block (corner
    coordinates in the rows of ``corners``: a0x, a0y, a1x, ... b2y): whether each is plain, its
    gap, overlap area, centroid (rows of ``cen``) and area gradient (rows of ``grad``). Without
    a branch in the loop, LLVM runs it in SIMD lanes (vectorised: 8 pairs at a time with
    AVX-512), 12-19 ns a pair against 60-150 ns for :func:`pair_geometry`'s branches."""
    for i in range(n):
        ok, g, a, cx, cy, d = pair_geometry_open(corners[0, i], corners[1, i], corners[2, i], corners[3, i],
                                                 corners[4, i], corners[5, i], corners[6, i], corners[7, i],
                                                 corners[8, i], corners[9, i], corners[10, i], corners[11, i])
        plain[i] = ok
        gap[i] = g
        area[i] = a
        cen[0, i] = cx
        cen[1, i] = cy
        grad[0, i] = d[0]
        grad[1, i] = d[1]
        grad[2, i] = d[2]
        grad[3, i] = d[3]
        grad[4, i] = d[4]
        grad[5, i] = d[5]
        grad[6, i] = d[6]
        grad[7, i] = d[7]
        grad[8, i] = d[8]
        grad[9, i] = d[9]
        grad[10, i] = d[10]
        grad[11, i] = d[11]


@njit(inline="always", **FAST)
def _deadline(gap, reach, slack):
    """The clearance of a pair found apart by ``gap`` when its cells' paths summed ``reach``:
    r + g - slack, the summed path at which they may first touch; raised to 0 when they had
    not moved at all (r = 0), so that the pair waits while they still have not."""
    c = reach + (gap - slack)
    return max(c, 0.0) if reach == 0.0 else c


@njit(**FAST)
def contact_forces(u: np.ndarray, X: np.ndarray, du: np.ndarray, pair_a: np.ndarray, pair_b: np.ndarray,
                   pair_bond: np.ndarray, bond_active: np.ndarray, pair_kappa: np.ndarray, cell_nodes: np.ndarray,
                   advanced: np.ndarray, counted: np.ndarray, trusted: np.ndarray, mass: np.ndarray, mu: float,
                   dt: float, path: np.ndarray, clearance: np.ndarray, slack: float,
                   f: np.ndarray) -> tuple[float, float, int, int, int]:
    """Overlap-area penalty contact between triangles (the equations of
    :mod:`pfdem.laws.contact`): each candidate pair of cells not joined by a cohesive edge
    still in the cohesive kernel (``pair_bond``) has the energy W = kappa A^2 / 2 of its
    overlap area A, and its nodes get the exact gradient f_i = -kappa A dA/dx_i (the six
    forces sum to zero with zero moment about any point, to round-off). Friction opposes
    the two triangles' relative slip at the overlap's centroid, along the tangent of the
    normal force. Forces go to advanced nodes only.

    Pairs known to be apart are skipped. ``path[c]`` bounds the length of the path any point
    of cell c has travelled (it only grows, and grows whenever a node of c moves:
    :func:`pfdem.solver.search.track_moves`). A pair found apart by a gap g (a lower bound on
    the distance between its triangles: the boxes' gap, or the separating side's,
    :func:`pfdem.laws.contact.pair_geometry`) when its paths summed r = path[a] + path[b]
    keeps ``clearance[q] = r + g - slack``. Since then the two triangles have closed the
    distance by at most path[a] + path[b] - r, so while path[a] + path[b] < clearance[q]
    they are still more than ``slack`` apart: the pair would be rejected again, and it is not
    evaluated (the results are the same to the last bit). ``slack`` covers the rounding of
    the positions and the paths. A pair rejected while neither cell had moved (r = 0: cells
    at rest, or touching at a shared corner) keeps a clearance of at least 0, and is skipped
    while they still have not moved: its nodes are where they were, and the test would give
    the same answer (:func:`_deadline`).

    Returns the penalty energy and the friction dissipation of the counted pairs, how many
    overlapping pairs are not ``trusted`` (their other owner does not hold both cells: a
    partition error), how many pairs were tested (not joined by a bond still in the kernel,
    and not skipped) and how many were skipped as apart."""
    potential = 0.0
    dissipated = 0.0
    untrusted = 0
    tested = 0
    skipped = 0
    corners = np.empty((12, BLOCK))
    index = np.empty(BLOCK, np.int64)
    reaches = np.empty(BLOCK)
    gaps = np.empty(BLOCK)
    areas = np.empty(BLOCK)
    grads = np.empty((12, BLOCK))
    cens = np.empty((2, BLOCK))
    plain = np.empty(BLOCK, np.bool_)
    grad = np.empty((6, 2))
    cen = np.zeros(2)
    acc = np.empty(3)
    fx = np.empty(6)  # the pair's forces on its six nodes, set in full for every overlapping pair
    fy = np.empty(6)
    nodes = np.empty(6, np.uint64)  # unsigned: no negative-index wrap-around in the accesses
    m = 0
    last = pair_a.shape[0] - 1
    for q in range(pair_a.shape[0]):
        if not (pair_bond[q] >= 0 and bond_active[pair_bond[q]]):
            ca, cb = np.uint64(pair_a[q]), np.uint64(pair_b[q])
            reach = path[ca] + path[cb]
            if reach < clearance[q] or (reach == 0.0 and clearance[q] == 0.0):
                skipped += 1
            else:
                tested += 1
                for i in range(3):
                    nodes[i] = cell_nodes[ca, i]
                    nodes[3 + i] = cell_nodes[cb, i]
                n0, n1, n2, n3, n4, n5 = nodes[0], nodes[1], nodes[2], nodes[3], nodes[4], nodes[5]
                a0x, a0y = X[n0, 0] + u[n0, 0], X[n0, 1] + u[n0, 1]
                a1x, a1y = X[n1, 0] + u[n1, 0], X[n1, 1] + u[n1, 1]
                a2x, a2y = X[n2, 0] + u[n2, 0], X[n2, 1] + u[n2, 1]
                b0x, b0y = X[n3, 0] + u[n3, 0], X[n3, 1] + u[n3, 1]
                b1x, b1y = X[n4, 0] + u[n4, 0], X[n4, 1] + u[n4, 1]
                b2x, b2y = X[n5, 0] + u[n5, 0], X[n5, 1] + u[n5, 1]
                ax0, ax1 = min(a0x, a1x, a2x), max(a0x, a1x, a2x)
                ay0, ay1 = min(a0y, a1y, a2y), max(a0y, a1y, a2y)
                bx0, bx1 = min(b0x, b1x, b2x), max(b0x, b1x, b2x)
                by0, by1 = min(b0y, b1y, b2y), max(b0y, b1y, b2y)
                if ax1 <= bx0 or bx1 <= ax0 or ay1 <= by0 or by1 <= ay0:
                    clearance[q] = _deadline(max(bx0 - ax1, ax0 - bx1, by0 - ay1, ay0 - by1), reach, slack)
                else:
                    corners[0, m], corners[1, m], corners[2, m], corners[3, m] = a0x, a0y, a1x, a1y
                    corners[4, m], corners[5, m], corners[6, m], corners[7, m] = a2x, a2y, b0x, b0y
                    corners[8, m], corners[9, m], corners[10, m], corners[11, m] = b1x, b1y, b2x, b2y
                    index[m] = q
                    reaches[m] = reach
                    m += 1
        if m == BLOCK or (q == last and m > 0):
            # The block's geometry in SIMD lanes, then its pairs in list order (the forces' sums
            # in the same order as pair by pair).
            block_geometry(corners, m, gaps, areas, grads, cens, plain)
            for j in range(m):
                q_j = index[j]
                a0x, a0y, a1x, a1y = corners[0, j], corners[1, j], corners[2, j], corners[3, j]
                a2x, a2y, b0x, b0y = corners[4, j], corners[5, j], corners[6, j], corners[7, j]
                b1x, b1y, b2x, b2y = corners[8, j], corners[9, j], corners[10, j], corners[11, j]
                if not plain[j]:  # a cross exactly 0, or non-finite: the clipping that treats them
                    gaps[j], areas[j] = pair_geometry(a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y,
                                                      grad, cen, acc)
                    for i in range(6):
                        grads[2 * i, j] = grad[i, 0]
                        grads[2 * i + 1, j] = grad[i, 1]
                    cens[0, j] = cen[0]
                    cens[1, j] = cen[1]
                gap, area = gaps[j], areas[j]
                if gap >= 0.0:
                    # The side's gap bounds the distance only if both cells are ccw (not inverted).
                    ccw = (counterclockwise(a0x, a0y, a1x, a1y, a2x, a2y)
                           and counterclockwise(b0x, b0y, b1x, b1y, b2x, b2y))
                    clearance[q_j] = _deadline(gap, reaches[j], slack) if ccw else -np.inf
                    continue
                if area <= 0.0:
                    clearance[q_j] = _deadline(0.0, reaches[j], slack)
                    continue
                if not trusted[q_j]:
                    untrusted += 1
                    continue
                ca, cb = np.uint64(pair_a[q_j]), np.uint64(pair_b[q_j])
                for i in range(3):
                    nodes[i] = cell_nodes[ca, i]
                    nodes[3 + i] = cell_nodes[cb, i]
                kappa = pair_kappa[q_j]
                scale = -kappa * area
                fnx = fny = 0.0  # normal force on triangle a
                for i in range(3):
                    fnx += scale * grads[2 * i, j]
                    fny += scale * grads[2 * i + 1, j]
                for i in range(6):
                    fx[i] = scale * grads[2 * i, j]
                    fy[i] = scale * grads[2 * i + 1, j]
                if mu > 0.0:
                    fn = math.sqrt(fnx * fnx + fny * fny)
                    if fn > 0.0:
                        tx, ty = -fny / fn, fnx / fn
                        wa = barycentric(a0x, a0y, a1x, a1y, a2x, a2y, cens[0, j], cens[1, j])
                        wb = barycentric(b0x, b0y, b1x, b1y, b2x, b2y, cens[0, j], cens[1, j])
                        slip = 0.0
                        inv = 0.0
                        for i in range(3):
                            slip += wa[i] * (tx * du[nodes[i], 0] + ty * du[nodes[i], 1])
                            slip -= wb[i] * (tx * du[nodes[3 + i], 0] + ty * du[nodes[3 + i], 1])
                            inv += wa[i] * wa[i] / mass[nodes[i]] + wb[i] * wb[i] / mass[nodes[3 + i]]
                        force = friction_force(fn, slip / dt, mu, 1.0 / inv, dt)
                        for i in range(3):
                            fx[i] -= wa[i] * force * tx
                            fy[i] -= wa[i] * force * ty
                            fx[3 + i] += wb[i] * force * tx
                            fy[3 + i] += wb[i] * force * ty
                        if counted[q_j]:
                            dissipated += force * slip
                for i in range(6):
                    if advanced[nodes[i]]:
                        f[nodes[i], 0] += fx[i]
                        f[nodes[i], 1] += fy[i]
                if counted[q_j]:
                    potential += 0.5 * kappa * area * area
            m = 0
    return potential, dissipated, untrusted, tested, skipped
