"""The bulk: the constant-strain triangle (CST) in plane strain, small-strain or co-rotational.

The kernels compute exactly the equations of :mod:`pfdem.laws.elasticity` (whose numpy form
the tests compare them with): the displacement gradient H = sum_i u_i (x) grad N_i of a cell,
its Biot strain and rotation, Hooke's law, and the nodal forces -A P grad N_i.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pfdem.solver.kernels.arrays import FAST


@njit(inline="always", **FAST)
def biot_strain(h00: float, h01: float, h10: float, h11: float,
                corotational: bool) -> tuple[float, float, float, float, float]:
    """The strain of a CST and its rotation (cos, sin) from its displacement gradient
    H = sum_i u_i (x) grad N_i, as [e_xx, e_yy, g_xy].

    Co-rotational: F = I + H, R(theta) its polar rotation with cos theta = a / r,
    sin theta = b / r (a = F_00 + F_11, b = F_10 - F_01, r = sqrt(a^2 + b^2)), Biot strain
    e = R^T F - I: zero under any rigid rotation, the small strain for small ones. Written in
    H, with cos theta - 1 = -b^2 / ((a + r) r), so that no reference position enters and
    H = 0 gives e = 0 exactly (a cell at rest is at rest to the last bit, which the active
    set relies on); past a quarter turn (a <= 0) cos theta - 1 is formed directly, where it
    does not cancel. Otherwise the small strain e = sym(H) and no rotation.
    """
    if corotational:
        a = 2.0 + h00 + h11
        b = h10 - h01
        r = math.sqrt(a * a + b * b)
        cs, sn = a / r, b / r
        cm1 = -b * b / ((a + r) * r) if a > 0.0 else cs - 1.0
        return cs, sn, cm1 + cs * h00 + sn * h10, cm1 + cs * h11 - sn * h01, cs * (h01 + h10) + sn * (h11 - h00)
    return 1.0, 0.0, h00, h11, h01 + h10


@njit(inline="always", **FAST)
def hooke(exx: float, eyy: float, gxy: float, lam: float, mu: float) -> tuple[float, float, float]:
    """Plane-strain stress [s_xx, s_yy, s_xy] of the strain [e_xx, e_yy, g_xy]."""
    m2 = lam + 2.0 * mu
    return m2 * exx + lam * eyy, lam * exx + m2 * eyy, mu * gxy


@njit(inline="always", **FAST)
def first_piola(h00: float, h01: float, h10: float, h11: float, lam: float, mu: float,
                corotational: bool) -> tuple[float, float, float, float]:
    """First Piola stress P = R s of a CST, s = D e of its :func:`biot_strain` (the stress
    whose work is the strain energy of e for an isotropic law)."""
    cs, sn, exx, eyy, gxy = biot_strain(h00, h01, h10, h11, corotational)
    sxx, syy, sxy = hooke(exx, eyy, gxy, lam, mu)
    return cs * sxx - sn * sxy, cs * sxy - sn * syy, sn * sxx + cs * sxy, sn * sxy + cs * syy


@njit(**FAST)
def strain_energy(u: np.ndarray, cell_nodes: np.ndarray, cells: np.ndarray, grad: np.ndarray, area: np.ndarray,
                  lam: np.ndarray, mu: np.ndarray, corotational: bool) -> float:
    """U = sum over the listed cells of A s:e / 2, with the strain of :func:`biot_strain`."""
    total = 0.0
    for c in cells:
        h00, h01, h10, h11 = gradient(u, cell_nodes[c, 0], cell_nodes[c, 1], cell_nodes[c, 2], grad[c])
        _, _, exx, eyy, gxy = biot_strain(h00, h01, h10, h11, corotational)
        sxx, syy, sxy = hooke(exx, eyy, gxy, lam[c], mu[c])
        total += 0.5 * area[c] * (sxx * exx + syy * eyy + sxy * gxy)
    return total


@njit(inline="always", **FAST)
def gradient(u: np.ndarray, n0: int, n1: int, n2: int, g: np.ndarray) -> tuple[float, float, float, float]:
    """H = sum_i u_i (x) grad N_i of one cell with nodes n0, n1, n2 and (3, 2) gradients g."""
    h00 = h01 = h10 = h11 = 0.0
    for i, n in enumerate((n0, n1, n2)):
        h00 += u[n, 0] * g[i, 0]
        h01 += u[n, 0] * g[i, 1]
        h10 += u[n, 1] * g[i, 0]
        h11 += u[n, 1] * g[i, 1]
    return h00, h01, h10, h11


@njit(inline="always", **FAST)
def resisting(a: float, p00: float, p01: float, p10: float, p11: float, g: np.ndarray, i: int) -> tuple[float, float]:
    """A P grad N_i: the force a cell of area a and first Piola stress P exerts against node i."""
    return a * (p00 * g[i, 0] + p01 * g[i, 1]), a * (p10 * g[i, 0] + p11 * g[i, 1])


@njit(**FAST)
def xy_stresses(u: np.ndarray, cell_nodes: np.ndarray, cells: np.ndarray, grad: np.ndarray, lam: np.ndarray,
                  mu: np.ndarray, corotational: bool) -> np.ndarray:
    """The x-y Cauchy stress [s_xx, s_yy, s_xy] of each listed cell, (n, 3): Hooke's law of the
    strain of :func:`biot_strain` in the element's frame, turned to x-y, s = R s' R^T (the
    stress the forces of :func:`bulk_forces` come from; for the gauges and the frames)."""
    out = np.empty((len(cells), 3))
    for k in range(len(cells)):
        c = cells[k]
        h00, h01, h10, h11 = gradient(u, cell_nodes[c, 0], cell_nodes[c, 1], cell_nodes[c, 2], grad[c])
        cs, sn, exx, eyy, gxy = biot_strain(h00, h01, h10, h11, corotational)
        sxx, syy, sxy = hooke(exx, eyy, gxy, lam[c], mu[c])
        out[k, 0] = cs * cs * sxx - 2.0 * cs * sn * sxy + sn * sn * syy
        out[k, 1] = sn * sn * sxx + 2.0 * cs * sn * sxy + cs * cs * syy
        out[k, 2] = cs * sn * (sxx - syy) + (cs * cs - sn * sn) * sxy
    return out


@njit(**FAST)
def bulk_forces(u: np.ndarray, cell_nodes: np.ndarray, cells: np.ndarray, grad: np.ndarray, area: np.ndarray,
                lam: np.ndarray, mu: np.ndarray, corotational: bool, f: np.ndarray) -> None:
    """f_i -= A P grad N_i for each listed cell (CST, plane strain, P from :func:`first_piola`),
    scattered into f: the kernel of a mesh whose cells share nodes (``interfaces.model = "none"``)
    and of the damping forces K v (``corotational`` False)."""
    for c in cells:
        h00, h01, h10, h11 = gradient(u, cell_nodes[c, 0], cell_nodes[c, 1], cell_nodes[c, 2], grad[c])
        p00, p01, p10, p11 = first_piola(h00, h01, h10, h11, lam[c], mu[c], corotational)
        for i in range(3):
            n = cell_nodes[c, i]
            rx, ry = resisting(area[c], p00, p01, p10, p11, grad[c], i)
            f[n, 0] -= rx
            f[n, 1] -= ry


@njit(**FAST)
def stiffness_rows(cells: np.ndarray, cell_nodes: np.ndarray, grad: np.ndarray, area: np.ndarray, lam: np.ndarray,
                   mu: np.ndarray, rows: np.ndarray) -> None:
    """The Gershgorin row sums sum_j |K_ij| of each listed cell's CST stiffness K_e = A B^T D B
    (plane strain), per node and direction, added to ``rows`` (nnodes, 2) in the given order of
    the cells, without temporary per-cell matrices."""
    bm = np.zeros((3, 6))
    for c in cells:
        for i in range(3):
            bm[0, 2 * i] = grad[c, i, 0]
            bm[1, 2 * i + 1] = grad[c, i, 1]
            bm[2, 2 * i] = grad[c, i, 1]
            bm[2, 2 * i + 1] = grad[c, i, 0]
        m2 = lam[c] + 2.0 * mu[c]
        for r in range(6):
            # (D B)[:, r] for the plane-strain D
            d0 = m2 * bm[0, r] + lam[c] * bm[1, r]
            d1 = lam[c] * bm[0, r] + m2 * bm[1, r]
            d2 = mu[c] * bm[2, r]
            total = 0.0
            for q in range(6):
                total += abs(area[c] * (bm[0, q] * d0 + bm[1, q] * d1 + bm[2, q] * d2))
            rows[cell_nodes[c, r // 2], r % 2] += total
