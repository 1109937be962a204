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
def clip(ax, ay, bx, by, c0x, c0y, c1x, c1y, c2x, c2y, second):
    """The parameter range [s0, s1] of segment a->b inside the ccw triangle (c0, c1, c2)
    (Cyrus-Beck against its three sides); s0 >= s1 when the segment misses it. Points on a side
    count as inside. A segment lying along one of the triangle's sides is inside only if it
    runs the same way (both triangles on the same side of that line) and it belongs to the
    first triangle (``second`` False): where two sides coincide, the overlap's boundary takes
    the segment once, and two triangles that only touch along it take it from neither."""
    s0, s1 = 0.0, 1.0
    for k in range(3):
        if k == 0:
            px, py, qx, qy = c0x, c0y, c1x, c1y
        elif k == 1:
            px, py, qx, qy = c1x, c1y, c2x, c2y
        else:
            px, py, qx, qy = c2x, c2y, c0x, c0y
        # inside: cross(q - p, x - p) >= 0, with x = a + s (b - a)
        ex, ey = qx - px, qy - py
        fa = ex * (ay - py) - ey * (ax - px)
        fb = ex * (by - py) - ey * (bx - px)
        if fa == 0.0 and fb == 0.0:  # along this side
            if second or ex * (bx - ax) + ey * (by - ay) <= 0.0:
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
def separating_gap(x, cn_a, cn_b):
    """The separating-axis test on the six side normals of two ccw triangles, with its margin.

    A side p->q of one triangle separates when the whole other triangle lies on or outside
    its line: cross(q - p, v - p) <= 0 for its three vertices v. The first such side found
    gives the gap g = min_v -cross(q - p, v - p) / |q - p| >= 0, the distance from that line
    to the other triangle, and so a lower bound on the distance between the two (the first
    triangle lies inside its own side's line). Returns -1 when no side separates: then the
    triangles overlap with a positive area, or touch. A side of zero length "separates" with
    gap 0 (every cross product is 0), as the plain test says."""
    for side in range(2):
        me = cn_a if side == 0 else cn_b
        other = cn_b if side == 0 else cn_a
        for k in range(3):
            p, q = me[k], me[(k + 1) % 3]
            ex, ey = x[q, 0] - x[p, 0], x[q, 1] - x[p, 1]
            outside = True
            least = math.inf
            for j in range(3):
                v = other[j]
                cross = ex * (x[v, 1] - x[p, 1]) - ey * (x[v, 0] - x[p, 0])
                if cross > 0.0:
                    outside = False
                    break
                least = min(least, -cross)
            if outside:
                length = math.sqrt(ex * ex + ey * ey)
                return least / length if length > 0.0 else 0.0
    return -1.0


@njit(cache=True, inline="always")
def counterclockwise(x, cn):
    """Whether the triangle (nodes cn in x) has a positive signed area: the separating gap
    bounds the distance only from the side of a ccw triangle (an inverted cell's does not)."""
    a, b, c = cn[0], cn[1], cn[2]
    return (x[b, 0] - x[a, 0]) * (x[c, 1] - x[a, 1]) - (x[b, 1] - x[a, 1]) * (x[c, 0] - x[a, 0]) > 0.0


@njit(cache=True)
def overlap(x, cn_a, cn_b, grad, cen):
    """Overlap area A of two ccw triangles (node indices cn_a, cn_b in x), its gradient
    with respect to their six nodes (grad: rows 0-2 triangle a, 3-5 triangle b), and the
    overlap's centroid (cen). The overlap boundary is the parts of each triangle's sides
    inside the other, so A = 1/2 sum (x0 y1 - x1 y0) over those parts, and moving a node
    changes A by the normal motion of its sides' parts: dA/dx_p = n L int (1 - s) ds,
    dA/dx_q = n L int s ds over the part [s0, s1] of side p->q (n its outward normal)."""
    area = 0.0
    cx = cy = 0.0
    for i in range(6):
        grad[i, 0] = 0.0
        grad[i, 1] = 0.0
    for side in range(2):
        me = cn_a if side == 0 else cn_b
        other = cn_b if side == 0 else cn_a
        o0, o1, o2 = other[0], other[1], other[2]
        for k in range(3):
            p, q = me[k], me[(k + 1) % 3]
            ax, ay, bx, by = x[p, 0], x[p, 1], x[q, 0], x[q, 1]
            s0, s1 = clip(ax, ay, bx, by, x[o0, 0], x[o0, 1], x[o1, 0], x[o1, 1], x[o2, 0], x[o2, 1], side == 1)
            if s1 <= s0:
                continue
            ex, ey = bx - ax, by - ay
            x0, y0 = ax + s0 * ex, ay + s0 * ey
            x1, y1 = ax + s1 * ex, ay + s1 * ey
            w = x0 * y1 - x1 * y0
            area += 0.5 * w
            cx += (x0 + x1) * w
            cy += (y0 + y1) * w
            # outward normal times length: (ey, -ex) for a ccw triangle
            i_s = 0.5 * (s1 * s1 - s0 * s0)  # int s ds
            i_q = (s1 - s0) - i_s  # int (1 - s) ds
            r = 3 * side
            grad[r + k, 0] += ey * i_q
            grad[r + k, 1] += -ex * i_q
            grad[r + (k + 1) % 3, 0] += ey * i_s
            grad[r + (k + 1) % 3, 1] += -ex * i_s
    if area > 0.0:
        cen[0] = cx / (6.0 * area)
        cen[1] = cy / (6.0 * area)
    return area



@njit(cache=True, inline="always")
def barycentric(x0, y0, x1, y1, x2, y2, px, py):
    """Barycentric coordinates of p in the triangle, clipped to the triangle."""
    det = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    l1 = ((px - x0) * (y2 - y0) - (x2 - x0) * (py - y0)) / det
    l2 = ((x1 - x0) * (py - y0) - (px - x0) * (y1 - y0)) / det
    l1 = min(max(l1, 0.0), 1.0)
    l2 = min(max(l2, 0.0), 1.0 - l1)
    return np.array([1.0 - l1 - l2, l1, l2])


@njit(cache=True, inline="always")
def friction_force(normal_force, slip_rate, mu, m_eff, dt):
    """F = sign(s) min(mu f_n, m_eff |s| / dt): Coulomb, capped so as not to reverse the slip rate s."""
    force = min(mu * normal_force, m_eff * abs(slip_rate) / dt)
    return force if slip_rate > 0 else -force
