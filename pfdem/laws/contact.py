"""Contact between triangles: an overlap-area penalty, with Coulomb friction.

Two triangles a, b of different pieces (not joined by a cohesive edge still in the
cohesive kernel) that overlap store the energy

    W = kappa A^2 / 2,   kappa = factor E / h^2   (E the smaller modulus, h^2 = A_a + A_b),

with A the area of their intersection. For a shallow penetration d along a side of
length L, A = L d and W = kappa L^2 d^2 / 2: a spring of about factor E. A is continuous
and zero at first touch, so contact switches on smoothly at any side, corner or junction
between the triangles of a surface.

The forces are the exact gradient, f_i = -kappa A dA/dx_i. The boundary of the
intersection of two convex ccw triangles consists of the parts of each one's sides that
lie inside the other:

* A = 1/2 sum (x0 y1 - x1 y0) over those parts (each oriented as its own triangle);
* moving a node changes A only by the normal motion of those parts of its sides. For a
  side p->q with the part [s0, s1] inside the other triangle, and n L = (dy, -dx) its
  outward normal times its length:
  dA/dx_p = n L int (1 - s) ds,  dA/dx_q = n L int s ds.

The six forces sum to zero, and A is unchanged by a rigid motion of both triangles, so
linear and angular momentum are kept.

Both the separating-axis test that rejects most pairs and the clipping read the same
18 numbers: the cross products cross(q - p, v - p) of each triangle's sides p->q with the
other's vertices v. :func:`pair_geometry` computes them once, side by side as far as the
test goes, and clips with them.

Friction (Coulomb, coefficient mu) acts at the intersection's centroid, along the
tangent t of the normal force F_n on a. It opposes the slip rate of a against b there,
s = t . (du_a(c) - du_b(c)) / dt (barycentric interpolation):
F = sign(s) min(mu |F_n|, m_eff |s| / dt), with m_eff = 1 / sum_i (w_i^2 / m_i). This
is the Coulomb force while sliding, and never more than what stops the slip within one
step. The energy dissipated over the step is F s dt >= 0.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def side_crosses(px: float, py: float, qx: float, qy: float, v0x: float, v0y: float, v1x: float, v1y: float, v2x: float,
                 v2y: float) -> tuple[float, float, float]:
    """cross(q - p, v - p) for the three vertices v of the other triangle: > 0 strictly inside
    the line of side p->q of a ccw triangle, 0 on it, < 0 outside. Both the separating-axis
    test and the clipping read these 18 numbers of a pair (each triangle's 3 sides against
    the other's 3 vertices), so each is computed once."""
    ex, ey = qx - px, qy - py
    return (ex * (v0y - py) - ey * (v0x - px), ex * (v1y - py) - ey * (v1x - px),
            ex * (v2y - py) - ey * (v2x - px))


@njit(cache=True, inline="always")
def side_gap(c: float, px: float, py: float, qx: float, qy: float) -> float:
    """A side p->q separates when no vertex of the other triangle lies strictly inside its line
    (every cross c <= 0); its gap is then g = min_v -c_v / |q - p| >= 0, the distance from
    that line to the other triangle. Returns -1 when the side does not separate. A side of
    zero length "separates" with gap 0 (every cross product is 0)."""
    if c[0] > 0.0 or c[1] > 0.0 or c[2] > 0.0:
        return -1.0
    return _gap_of(c, px, py, qx, qy)


@njit(cache=True, inline="always")
def _gap_of(c: tuple, px: float, py: float, qx: float, qy: float) -> float:
    """The gap of :func:`side_gap` without its test: min_v -c_v / |q - p| (0 for a side of zero
    length)."""
    least = min(math.inf, -c[0])
    least = min(least, -c[1])
    least = min(least, -c[2])
    ex, ey = qx - px, qy - py
    length = math.sqrt(ex * ex + ey * ey)
    return least / length if length > 0.0 else 0.0


@njit(cache=True, inline="always")
def clip(fa0: float, fb0: float, fa1: float, fb1: float, fa2: float, fb2: float, e: float, sx: float, sy: float,
         second: bool) -> tuple:
    """The parameter range [s0, s1] of a segment a->b (direction (sx, sy)) inside a ccw
    triangle (Cyrus-Beck against its three sides k, with side vectors e = (e_0x, e_0y, e_1x,
    ...) and the crosses fa_k, fb_k of a and b against them); s0 >= s1 when the segment misses it. Points on a
    side count as inside. A segment lying along one of the triangle's sides is inside only if
    it runs the same way (both triangles on the same side of that line) and it belongs to the
    first triangle (``second`` False): where two sides coincide, the overlap's boundary takes
    the segment once, and two triangles that only touch along it take it from neither."""
    s0, s1 = 0.0, 1.0
    for k in range(3):
        if k == 0:
            fa, fb, ex, ey = fa0, fb0, e[0], e[1]
        elif k == 1:
            fa, fb, ex, ey = fa1, fb1, e[2], e[3]
        else:
            fa, fb, ex, ey = fa2, fb2, e[4], e[5]
        if fa == 0.0 and fb == 0.0:  # along this side
            if second or ex * sx + ey * sy <= 0.0:
                return 1.0, 0.0
            continue
        if fa < 0.0 and fb < 0.0:
            return 1.0, 0.0
        if fa < 0.0:
            s0 = max(s0, fa / (fa - fb))
        elif fb < 0.0:
            s1 = min(s1, fa / (fa - fb))
    return s0, s1


@njit(cache=True, inline="always")
def _boundary_part(ax, ay, bx, by, s0, s1, row, k, grad, acc):
    """Add the part [s0, s1] of side k (a->b) of the triangle at ``row`` of grad to the
    overlap's boundary: 1/2 (x0 y1 - x1 y0) to the area (acc[0]), the centroid's moments
    (acc[1:3]), and n L int (1 - s) ds, n L int s ds to the gradient of its two nodes."""
    ex, ey = bx - ax, by - ay
    x0, y0 = ax + s0 * ex, ay + s0 * ey
    x1, y1 = ax + s1 * ex, ay + s1 * ey
    w = x0 * y1 - x1 * y0
    acc[0] += 0.5 * w
    acc[1] += (x0 + x1) * w
    acc[2] += (y0 + y1) * w
    # outward normal times length: (ey, -ex) for a ccw triangle
    i_s = 0.5 * (s1 * s1 - s0 * s0)  # int s ds
    i_q = (s1 - s0) - i_s  # int (1 - s) ds
    grad[row + k, 0] += ey * i_q
    grad[row + k, 1] += -ex * i_q
    grad[row + (k + 1) % 3, 0] += ey * i_s
    grad[row + (k + 1) % 3, 1] += -ex * i_s


@njit(cache=True, inline="always")
def _clipped_area(a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, ca0, ca1, ca2, cb0, cb1, cb2,
                  grad, cen, acc):
    """The overlap area of triangles a and b from their crosses (ca_k: b's vertices against a's
    side k, cb_k: a's against b's), its gradient (grad rows 0-2 a, 3-5 b) and centroid (cen):
    the parts of each triangle's sides inside the other, a's first. Side a_k -> a_k+1 against
    b's side m has the crosses cb_m[k], cb_m[k + 1]."""
    for i in range(6):
        grad[i, 0] = 0.0
        grad[i, 1] = 0.0
    acc[0] = acc[1] = acc[2] = 0.0
    e = (b1x - b0x, b1y - b0y, b2x - b1x, b2y - b1y, b0x - b2x, b0y - b2y)  # b's sides
    s0, s1 = clip(cb0[0], cb0[1], cb1[0], cb1[1], cb2[0], cb2[1], e, a1x - a0x, a1y - a0y, False)
    if s1 > s0:
        _boundary_part(a0x, a0y, a1x, a1y, s0, s1, 0, 0, grad, acc)
    s0, s1 = clip(cb0[1], cb0[2], cb1[1], cb1[2], cb2[1], cb2[2], e, a2x - a1x, a2y - a1y, False)
    if s1 > s0:
        _boundary_part(a1x, a1y, a2x, a2y, s0, s1, 0, 1, grad, acc)
    s0, s1 = clip(cb0[2], cb0[0], cb1[2], cb1[0], cb2[2], cb2[0], e, a0x - a2x, a0y - a2y, False)
    if s1 > s0:
        _boundary_part(a2x, a2y, a0x, a0y, s0, s1, 0, 2, grad, acc)
    e = (a1x - a0x, a1y - a0y, a2x - a1x, a2y - a1y, a0x - a2x, a0y - a2y)  # a's sides
    s0, s1 = clip(ca0[0], ca0[1], ca1[0], ca1[1], ca2[0], ca2[1], e, b1x - b0x, b1y - b0y, True)
    if s1 > s0:
        _boundary_part(b0x, b0y, b1x, b1y, s0, s1, 3, 0, grad, acc)
    s0, s1 = clip(ca0[1], ca0[2], ca1[1], ca1[2], ca2[1], ca2[2], e, b2x - b1x, b2y - b1y, True)
    if s1 > s0:
        _boundary_part(b1x, b1y, b2x, b2y, s0, s1, 3, 1, grad, acc)
    s0, s1 = clip(ca0[2], ca0[0], ca1[2], ca1[0], ca2[2], ca2[0], e, b0x - b2x, b0y - b2y, True)
    if s1 > s0:
        _boundary_part(b2x, b2y, b0x, b0y, s0, s1, 3, 2, grad, acc)
    area = acc[0]
    if area > 0.0:
        cen[0] = acc[1] / (6.0 * area)
        cen[1] = acc[2] / (6.0 * area)
    return area


@njit(cache=True, inline="always")
def _separated(gap, a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, acc):
    """The answer of :func:`pair_geometry` at the first side the sign test calls separating:
    (gap, 0) for its gap g >= 0; for a NaN gap (non-finite coordinates), the gap and the
    clipping of all six sides, as the test followed by :func:`overlap` gives."""
    if gap >= 0.0:
        return gap, 0.0
    return gap, _overlap_of(a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, acc)


@njit(cache=True, inline="always")
def pair_geometry(a0x: float, a0y: float, a1x: float, a1y: float, a2x: float, a2y: float, b0x: float, b0y: float,
                  b1x: float, b1y: float, b2x: float, b2y: float, grad: np.ndarray, cen: np.ndarray,
                  acc: np.ndarray) -> tuple[float, float]:
    """The separating-axis test on the six sides of two ccw triangles a and b (vertex
    coordinates), then, if no side separates, their overlap: (gap, area).

    The first separating side, a's sides before b's, gives gap = :func:`side_gap` >= 0 (a lower
    bound on the distance between the triangles: the first lies inside its own side's line)
    and area 0. Otherwise gap = -1 and area is the overlap area, with its gradient in grad
    (rows 0-2 a, 3-5 b) and its centroid in cen (acc: 3 floats of scratch). The clipping reads
    the crosses the test computed. No side separates exactly when the triangles overlap with
    a positive area or touch. A side that separates with a NaN gap (non-finite coordinates)
    returns that gap and the clipping of all six sides, as the test followed by
    :func:`overlap` gives."""
    # The six sides written out rather than looped over a table: the crosses stay in registers
    # for the clipping, and the test stops at the first side that separates (a table of all 18,
    # filled first, was slower: most pairs tested are rejected by their first sides).
    ca0 = side_crosses(a0x, a0y, a1x, a1y, b0x, b0y, b1x, b1y, b2x, b2y)
    gap = side_gap(ca0, a0x, a0y, a1x, a1y)
    if gap != -1.0:
        return _separated(gap, a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, acc)
    ca1 = side_crosses(a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y)
    gap = side_gap(ca1, a1x, a1y, a2x, a2y)
    if gap != -1.0:
        return _separated(gap, a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, acc)
    ca2 = side_crosses(a2x, a2y, a0x, a0y, b0x, b0y, b1x, b1y, b2x, b2y)
    gap = side_gap(ca2, a2x, a2y, a0x, a0y)
    if gap != -1.0:
        return _separated(gap, a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, acc)
    cb0 = side_crosses(b0x, b0y, b1x, b1y, a0x, a0y, a1x, a1y, a2x, a2y)
    gap = side_gap(cb0, b0x, b0y, b1x, b1y)
    if gap != -1.0:
        return _separated(gap, a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, acc)
    cb1 = side_crosses(b1x, b1y, b2x, b2y, a0x, a0y, a1x, a1y, a2x, a2y)
    gap = side_gap(cb1, b1x, b1y, b2x, b2y)
    if gap != -1.0:
        return _separated(gap, a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, acc)
    cb2 = side_crosses(b2x, b2y, b0x, b0y, a0x, a0y, a1x, a1y, a2x, a2y)
    gap = side_gap(cb2, b2x, b2y, b0x, b0y)
    if gap != -1.0:
        return _separated(gap, a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, acc)
    return -1.0, _clipped_area(a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, ca0, ca1, ca2, cb0,
                               cb1, cb2, grad, cen, acc)


@njit(cache=True, inline="always")
def _all_crosses(a0x: float, a0y: float, a1x: float, a1y: float, a2x: float, a2y: float, b0x: float, b0y: float,
                 b1x: float, b1y: float, b2x: float, b2y: float) -> tuple:
    """All 18 crosses of a pair (:func:`side_crosses`): b's vertices against a's sides 0, 1, 2,
    then a's against b's."""
    return (side_crosses(a0x, a0y, a1x, a1y, b0x, b0y, b1x, b1y, b2x, b2y),
            side_crosses(a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y),
            side_crosses(a2x, a2y, a0x, a0y, b0x, b0y, b1x, b1y, b2x, b2y),
            side_crosses(b0x, b0y, b1x, b1y, a0x, a0y, a1x, a1y, a2x, a2y),
            side_crosses(b1x, b1y, b2x, b2y, a0x, a0y, a1x, a1y, a2x, a2y),
            side_crosses(b2x, b2y, b0x, b0y, a0x, a0y, a1x, a1y, a2x, a2y))


@njit(cache=True, inline="always")
def _clip_open(fa0: float, fb0: float, fa1: float, fb1: float, fa2: float, fb2: float) -> tuple[float, float]:
    """:func:`clip` for a segment whose crosses are all nonzero and finite, without a branch
    (each choice a select, so that a loop over many pairs runs in SIMD lanes): the same s0, s1
    when the segment enters the triangle, and (0, 0) when it misses it (a part of zero length
    adds exactly nothing). Every cross nonzero excludes the case of a segment along a side."""
    out = ((fa0 < 0.0) & (fb0 < 0.0)) | ((fa1 < 0.0) & (fb1 < 0.0)) | ((fa2 < 0.0) & (fb2 < 0.0))
    t0 = fa0 / (fa0 - fb0)  # used only where the signs differ: the denominator is then nonzero
    t1 = fa1 / (fa1 - fb1)
    t2 = fa2 / (fa2 - fb2)
    s0 = max(max(max(0.0, t0 if fa0 < 0.0 else 0.0), t1 if fa1 < 0.0 else 0.0), t2 if fa2 < 0.0 else 0.0)
    s1 = min(min(min(1.0, t0 if fb0 < 0.0 else 1.0), t1 if fb1 < 0.0 else 1.0), t2 if fb2 < 0.0 else 1.0)
    keep = (not out) & (s1 > s0)
    return (s0 if keep else 0.0), (s1 if keep else 0.0)


@njit(cache=True, inline="always")
def _part_terms(ax: float, ay: float, bx: float, by: float, s0: float, s1: float) -> tuple:
    """The terms :func:`_boundary_part` adds for the part [s0, s1] of side a->b: 1/2 (x0 y1 - x1
    y0) to the area, (x0 + x1) w and (y0 + y1) w to the centroid's moments, and n L int (1 - s)
    ds, n L int s ds to its two nodes (x and y each)."""
    ex, ey = bx - ax, by - ay
    x0, y0 = ax + s0 * ex, ay + s0 * ey
    x1, y1 = ax + s1 * ex, ay + s1 * ey
    w = x0 * y1 - x1 * y0
    i_s = 0.5 * (s1 * s1 - s0 * s0)
    i_q = (s1 - s0) - i_s
    return 0.5 * w, (x0 + x1) * w, (y0 + y1) * w, ey * i_q, -ex * i_q, ey * i_s, -ex * i_s


@njit(cache=True, inline="always")
def _separates(c: tuple) -> bool:
    """No vertex strictly inside the side's line (the test of :func:`side_gap`, for finite c)."""
    return (c[0] <= 0.0) & (c[1] <= 0.0) & (c[2] <= 0.0)


@njit(cache=True, inline="always")
def _plain(c: tuple) -> bool:
    """Three crosses nonzero (their sum's finiteness is checked by the caller)."""
    return (c[0] != 0.0) & (c[1] != 0.0) & (c[2] != 0.0)


@njit(cache=True, inline="always")
def pair_geometry_open(a0x: float, a0y: float, a1x: float, a1y: float, a2x: float, a2y: float, b0x: float,
                       b0y: float, b1x: float, b1y: float, b2x: float, b2y: float) -> tuple:
    """:func:`pair_geometry` without a branch, for a loop over many pairs in SIMD lanes: all 18
    crosses, the six sides' tests, and the clipping of all six sides whatever the test says.

    Returns (plain, gap, area, cx, cy, grad): ``plain`` when every cross is nonzero and finite,
    and then gap, area, the centroid (meaningful for area > 0) and the gradient (12 numbers,
    x and y of a0, a1, a2, b0, b1, b2) are those of :func:`pair_geometry` to the last bit (the
    same operations in the same order; a part of zero length adds exactly 0). The first
    separating side, a's before b's, gives the gap, and -1 when none separates. A pair that is
    not plain (a cross exactly 0: a vertex on the other's side line, as at a shared corner; or
    non-finite coordinates) must be computed by :func:`pair_geometry`, whose clipping treats a
    segment along a side."""
    ca0, ca1, ca2, cb0, cb1, cb2 = _all_crosses(a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y)
    total = (sum(ca0) + sum(ca1) + sum(ca2)) + (sum(cb0) + sum(cb1) + sum(cb2))
    plain = (_plain(ca0) & _plain(ca1) & _plain(ca2) & _plain(cb0) & _plain(cb1) & _plain(cb2)
             & (total - total == 0.0))
    gap = -1.0  # the first separating side's gap: the sides taken last to first
    gap = _gap_of(cb2, b2x, b2y, b0x, b0y) if _separates(cb2) else gap
    gap = _gap_of(cb1, b1x, b1y, b2x, b2y) if _separates(cb1) else gap
    gap = _gap_of(cb0, b0x, b0y, b1x, b1y) if _separates(cb0) else gap
    gap = _gap_of(ca2, a2x, a2y, a0x, a0y) if _separates(ca2) else gap
    gap = _gap_of(ca1, a1x, a1y, a2x, a2y) if _separates(ca1) else gap
    gap = _gap_of(ca0, a0x, a0y, a1x, a1y) if _separates(ca0) else gap
    # a's side k -> k + 1 against b's side m has the crosses cb_m[k], cb_m[k + 1] (and b's alike)
    s0, s1 = _clip_open(cb0[0], cb0[1], cb1[0], cb1[1], cb2[0], cb2[1])
    p0 = _part_terms(a0x, a0y, a1x, a1y, s0, s1)
    s0, s1 = _clip_open(cb0[1], cb0[2], cb1[1], cb1[2], cb2[1], cb2[2])
    p1 = _part_terms(a1x, a1y, a2x, a2y, s0, s1)
    s0, s1 = _clip_open(cb0[2], cb0[0], cb1[2], cb1[0], cb2[2], cb2[0])
    p2 = _part_terms(a2x, a2y, a0x, a0y, s0, s1)
    s0, s1 = _clip_open(ca0[0], ca0[1], ca1[0], ca1[1], ca2[0], ca2[1])
    p3 = _part_terms(b0x, b0y, b1x, b1y, s0, s1)
    s0, s1 = _clip_open(ca0[1], ca0[2], ca1[1], ca1[2], ca2[1], ca2[2])
    p4 = _part_terms(b1x, b1y, b2x, b2y, s0, s1)
    s0, s1 = _clip_open(ca0[2], ca0[0], ca1[2], ca1[0], ca2[2], ca2[0])
    p5 = _part_terms(b2x, b2y, b0x, b0y, s0, s1)
    # summed in the order _clipped_area adds them (0 + x = x exactly)
    area = ((((p0[0] + p1[0]) + p2[0]) + p3[0]) + p4[0]) + p5[0]
    mx = ((((p0[1] + p1[1]) + p2[1]) + p3[1]) + p4[1]) + p5[1]
    my = ((((p0[2] + p1[2]) + p2[2]) + p3[2]) + p4[2]) + p5[2]
    # each node's two terms in the order _clipped_area adds them: node 0 side 0's then side 2's, node 1 side 0's
    # then side 1's, node 2 side 1's then side 2's
    grad = (p0[3] + p2[5], p0[4] + p2[6], p0[5] + p1[3], p0[6] + p1[4], p1[5] + p2[3], p1[6] + p2[4],
            p3[3] + p5[5], p3[4] + p5[6], p3[5] + p4[3], p3[6] + p4[4], p4[5] + p5[3], p4[6] + p5[4])
    return plain, gap, area, mx / (6.0 * area), my / (6.0 * area), grad


@njit(cache=True, inline="always")
def _corners(x, cn_a, cn_b):
    """The twelve vertex coordinates of triangles cn_a, cn_b (node indices into x)."""
    return (x[cn_a[0], 0], x[cn_a[0], 1], x[cn_a[1], 0], x[cn_a[1], 1], x[cn_a[2], 0], x[cn_a[2], 1],
            x[cn_b[0], 0], x[cn_b[0], 1], x[cn_b[1], 0], x[cn_b[1], 1], x[cn_b[2], 0], x[cn_b[2], 1])


@njit(cache=True)
def separating_gap(x: np.ndarray, cn_a: np.ndarray, cn_b: np.ndarray) -> float:
    """The separating-axis test of :func:`pair_geometry` alone, for two ccw triangles (node
    indices cn_a, cn_b in x): the first separating side's gap, or -1 when no side separates
    (the triangles overlap with a positive area, or touch)."""
    a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y = _corners(x, cn_a, cn_b)
    grad, cen, acc = np.empty((6, 2)), np.empty(2), np.empty(3)
    return pair_geometry(a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, acc)[0]


@njit(cache=True)
def _overlap_of(a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, acc):
    """The overlap area of :func:`overlap` from the twelve vertex coordinates: all 18 crosses,
    then the clipping (a call of its own: :func:`pair_geometry` needs it only for NaN gaps)."""
    ca0, ca1, ca2, cb0, cb1, cb2 = _all_crosses(a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y)
    return _clipped_area(a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, ca0, ca1, ca2, cb0, cb1, cb2,
                         grad, cen, acc)


@njit(cache=True)
def overlap(x: np.ndarray, cn_a: np.ndarray, cn_b: np.ndarray, grad: np.ndarray, cen: np.ndarray) -> float:
    """Overlap area A of two ccw triangles (node indices cn_a, cn_b in x), its gradient
    with respect to their six nodes (grad: rows 0-2 triangle a, 3-5 triangle b), and the
    overlap's centroid (cen), by clipping whether or not a side separates them. The overlap
    boundary is the parts of each triangle's sides inside the other, so A = 1/2 sum (x0 y1 -
    x1 y0) over those parts, and moving a node changes A by the normal motion of its sides'
    parts: dA/dx_p = n L int (1 - s) ds, dA/dx_q = n L int s ds over the part [s0, s1] of
    side p->q (n its outward normal)."""
    a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y = _corners(x, cn_a, cn_b)
    return _overlap_of(a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, np.empty(3))


@njit(cache=True, inline="always")
def counterclockwise(x0: float, y0: float, x1: float, y1: float, x2: float, y2: float) -> bool:
    """Whether the triangle has a positive signed area: the separating gap bounds the distance
    only from the side of a ccw triangle (an inverted cell's does not)."""
    return (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0) > 0.0


@njit(cache=True, inline="always")
def barycentric(x0: float, y0: float, x1: float, y1: float, x2: float, y2: float, px: float,
                py: float) -> tuple[float, float, float]:
    """Barycentric coordinates of p in the triangle, clipped to the triangle."""
    det = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    l1 = ((px - x0) * (y2 - y0) - (x2 - x0) * (py - y0)) / det
    l2 = ((x1 - x0) * (py - y0) - (px - x0) * (y1 - y0)) / det
    l1 = min(max(l1, 0.0), 1.0)
    l2 = min(max(l2, 0.0), 1.0 - l1)
    return np.array([1.0 - l1 - l2, l1, l2])


@njit(cache=True, inline="always")
def friction_force(normal_force: float, slip_rate: float, mu: float, m_eff: float, dt: float) -> float:
    """F = sign(s) min(mu f_n, m_eff |s| / dt): Coulomb, capped so as not to reverse the slip rate s."""
    force = min(mu * normal_force, m_eff * abs(slip_rate) / dt)
    return force if slip_rate > 0 else -force
