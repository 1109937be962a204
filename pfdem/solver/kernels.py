"""Compiled (numba) time-stepping kernels: one pass over the cells, one over the cohesive edges.

They compute exactly the equations of :mod:`pfdem.laws` (the co-rotational CST bulk of
``laws.elasticity``, whose numpy form the tests compare them with, and the cohesive law
itself, whose scalar ufuncs they call), fused so that each node's force is gathered,
computed and scattered without temporary arrays. Loops run in the given order
(serial-id order), so every node sums its forces in the same order on any number of
ranks.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pfdem.laws.cohesive import damage_scalar, normal_scalar, shear_scalar


@njit(cache=True)
def bulk_forces(u, X, cell_nodes, cells, grad, area, lam, mu, corotational, f):
    """f_i -= A P grad N_i for each listed cell (CST, plane-strain Hooke's law).

    Co-rotational: F = sum_i x_i (x) grad N_i with x = X + u, R(theta) its polar rotation,
    theta = atan2(F_10 - F_01, F_00 + F_11), Biot strain e = R^T F - I, s = D e and
    P = R s (the first Piola stress of e for an isotropic law): exact under any rigid
    rotation, the small-strain CST for small ones. Otherwise (``corotational`` False,
    used for damping forces K v) the linear small-strain CST of u.
    """
    for c in cells:
        if corotational:
            f00 = f01 = f10 = f11 = 0.0
            for i in range(3):
                n = cell_nodes[c, i]
                x0, x1 = X[n, 0] + u[n, 0], X[n, 1] + u[n, 1]
                f00 += x0 * grad[c, i, 0]
                f01 += x0 * grad[c, i, 1]
                f10 += x1 * grad[c, i, 0]
                f11 += x1 * grad[c, i, 1]
            theta = np.arctan2(f10 - f01, f00 + f11)
            cs, sn = np.cos(theta), np.sin(theta)
            exx = cs * f00 + sn * f10 - 1.0
            eyy = -sn * f01 + cs * f11 - 1.0
            gxy = (cs * f01 + sn * f11) + (-sn * f00 + cs * f10)
        else:
            cs, sn = 1.0, 0.0
            exx = eyy = gxy = 0.0
            for i in range(3):
                n = cell_nodes[c, i]
                exx += grad[c, i, 0] * u[n, 0]
                eyy += grad[c, i, 1] * u[n, 1]
                gxy += grad[c, i, 1] * u[n, 0] + grad[c, i, 0] * u[n, 1]
        m2 = lam[c] + 2.0 * mu[c]
        sxx = m2 * exx + lam[c] * eyy
        syy = lam[c] * exx + m2 * eyy
        sxy = mu[c] * gxy
        p00, p01 = cs * sxx - sn * sxy, cs * sxy - sn * syy
        p10, p11 = sn * sxx + cs * sxy, sn * sxy + cs * syy
        a = area[c]
        for i in range(3):
            n = cell_nodes[c, i]
            f[n, 0] -= a * (p00 * grad[c, i, 0] + p01 * grad[c, i, 1])
            f[n, 1] -= a * (p10 * grad[c, i, 0] + p11 * grad[c, i, 1])


@njit(cache=True)
def cohesive_forces(u, node_a, node_b, normal, tangent, weight, kn, ks, tn0, ts0, gI, gII,
                    damage, dn, ds, owned_point, f):
    """Damage update, tractions and forces at the two end points of every cohesive edge.

    d = u_B - u_A, d_n = d.n, d_s = d.t; f_A += w (t_n n + t_s t), f_B -= the same.
    ``dn``, ``ds`` hold the previous separations on entry and the new ones on return;
    returns the energy dissipated by owned points, sum w psi_0 dD (psi_0 at the mean
    of the old and new separations).
    """
    dissipated = 0.0
    for e in range(node_a.shape[0]):
        nx, ny = normal[e, 0], normal[e, 1]
        tx, ty = tangent[e, 0], tangent[e, 1]
        for p in range(2):
            k = 2 * e + p
            a, b = node_a[e, p], node_b[e, p]
            jx = u[b, 0] - u[a, 0]
            jy = u[b, 1] - u[a, 1]
            new_n = jx * nx + jy * ny
            new_s = jx * tx + jy * ty
            before = damage[k]
            after = damage_scalar(new_n, new_s, before, kn[k], ks[k], tn0[k], ts0[k], gI[k], gII[k])
            if after > before and owned_point[k]:
                old_n = max(dn[k], 0.0)
                cur_n = max(new_n, 0.0)
                psi0 = 0.25 * (kn[k] * (old_n * old_n + cur_n * cur_n) + ks[k] * (ds[k] * ds[k] + new_s * new_s))
                dissipated += weight[k] * psi0 * (after - before)
            damage[k] = after
            dn[k], ds[k] = new_n, new_s
            tn = normal_scalar(new_n, after, kn[k]) * weight[k]
            ts = shear_scalar(new_s, after, ks[k]) * weight[k]
            fx = tn * nx + ts * tx
            fy = tn * ny + ts * ty
            f[a, 0] += fx
            f[a, 1] += fy
            f[b, 0] -= fx
            f[b, 1] -= fy
    return dissipated


def warm_up() -> None:
    """Compile (or load from the cache) both kernels on a tiny problem."""
    u = np.zeros((6, 2))
    f = np.zeros((6, 2))
    nodes = np.arange(6).reshape(2, 3)
    grad = np.ones((2, 3, 2))
    one = np.ones(2)
    bulk_forces(u, u, nodes, np.arange(2), grad, one, one, one, True, f)
    bulk_forces(u, u, nodes, np.arange(2), grad, one, one, one, False, f)
    ab = np.array([[0, 1]])
    four = np.ones(2)
    cohesive_forces(u, ab, ab + 3, np.ones((1, 2)), np.ones((1, 2)), four, four, four, four, four, four, four,
                    np.zeros(2), np.zeros(2), np.zeros(2), np.ones(2, np.bool_), f)


@njit(cache=True)
def drift(nodes, u, v_half, du, dt):
    """du = dt v_{n+1/2},  u_{n+1} = u_n + du  on the advanced nodes."""
    for i in nodes:
        for d in range(2):
            du[i, d] = dt * v_half[i, d]
            u[i, d] += du[i, d]


@njit(cache=True)
def kick(nodes, f_int, f_ext, f_ext_old, du, inv_mass, v_half, v_now, dt):
    """a = (f_int + f_ext)/m,  v_{n+1} = v_{n+1/2} + dt/2 a,  v_{n+3/2} = v_{n+1/2} + dt a;
    returns the external work of the step, sum (f_ext_n + f_ext_{n+1})/2 . du."""
    work = 0.0
    for i in nodes:
        for d in range(2):
            work += 0.5 * (f_ext_old[i, d] + f_ext[i, d]) * du[i, d]
            a = (f_int[i, d] + f_ext[i, d]) * inv_mass[i]
            v_now[i, d] = v_half[i, d] + 0.5 * dt * a
            v_half[i, d] += dt * a
    return work


@njit(cache=True)
def hole_area_units(u, X, hole_nodes, counted, cx, cy, unit):
    """The borehole area in integer units of ``unit``: sum over counted wall edges a->b of
    round(-1/2 (x_a y_b - x_b y_a) / unit), coordinates about the centre (an exact sum)."""
    total = 0
    for e in range(hole_nodes.shape[0]):
        if not counted[e]:
            continue
        a, b = hole_nodes[e, 0], hole_nodes[e, 1]
        xa, ya = X[a, 0] + u[a, 0] - cx, X[a, 1] + u[a, 1] - cy
        xb, yb = X[b, 0] + u[b, 0] - cx, X[b, 1] + u[b, 1] - cy
        total += np.int64(np.rint(-0.5 * (xa * yb - xb * ya) / unit))
    return total


@njit(cache=True)
def wall_pressure(u, X, hole_nodes, p, f):
    """Pressure p normal to the current wall: each node of edge a->b gets -(p/2)(dy, -dx)."""
    for e in range(hole_nodes.shape[0]):
        a, b = hole_nodes[e, 0], hole_nodes[e, 1]
        dx = X[b, 0] + u[b, 0] - X[a, 0] - u[a, 0]
        dy = X[b, 1] + u[b, 1] - X[a, 1] - u[a, 1]
        fx, fy = -0.5 * p * dy, 0.5 * p * dx
        f[a, 0] += fx
        f[a, 1] += fy
        f[b, 0] += fx
        f[b, 1] += fy
