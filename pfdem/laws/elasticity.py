"""Isotropic linear elasticity in plane strain on linear triangles (CST).

Strains are engineering Voigt vectors ``[e_xx, e_yy, g_xy]``; stresses ``[s_xx, s_yy, s_xy]``.
"""

from __future__ import annotations

import numpy as np


def lame(youngs_modulus: np.ndarray | float, poisson_ratio: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """lambda = E nu / ((1 + nu)(1 - 2 nu)),  mu = E / (2 (1 + nu))."""
    e, nu = np.asarray(youngs_modulus, float), np.asarray(poisson_ratio, float)
    return e * nu / ((1 + nu) * (1 - 2 * nu)), e / (2 * (1 + nu))


def p_wave_speed(youngs_modulus: np.ndarray | float, poisson_ratio: np.ndarray | float,
                 density: np.ndarray | float) -> np.ndarray:
    """c_p = sqrt((lambda + 2 mu) / rho), m/s."""
    lam, mu = lame(youngs_modulus, poisson_ratio)
    return np.sqrt((lam + 2 * mu) / np.asarray(density, float))


def cst_gradients(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Areas (c,) and shape-function gradients (c, 3, 2) of triangles with vertices ``xy`` (c, 3, 2).

    dN_i/dx = (y_j - y_k) / 2A,  dN_i/dy = (x_k - x_j) / 2A  for (i, j, k) cyclic.
    """
    x, y = xy[..., 0], xy[..., 1]
    j, k = [1, 2, 0], [2, 0, 1]
    b = y[:, j] - y[:, k]
    c = x[:, k] - x[:, j]
    twice_area = x[:, 0] * b[:, 0] + x[:, 1] * b[:, 1] + x[:, 2] * b[:, 2]
    grad = np.stack([b, c], axis=-1) / twice_area[:, None, None]
    return twice_area / 2, grad


def cst_strain(grad: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Small strain of each triangle from nodal displacements ``u`` (c, 3, 2):

    e_xx = sum_i dN_i/dx u_i,  e_yy = sum_i dN_i/dy v_i,  g_xy = sum_i (dN_i/dy u_i + dN_i/dx v_i).
    """
    exx = np.einsum("ci,ci->c", grad[..., 0], u[..., 0])
    eyy = np.einsum("ci,ci->c", grad[..., 1], u[..., 1])
    gxy = np.einsum("ci,ci->c", grad[..., 1], u[..., 0]) + np.einsum("ci,ci->c", grad[..., 0], u[..., 1])
    return np.stack([exx, eyy, gxy], axis=-1)


def corotational_strain(grad: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Co-rotational (Biot) strain of each triangle and its rotation angle, from current nodes x (c, 3, 2).

    F = sum_i x_i (x) grad N_i (reference gradients); the rotation of its polar decomposition
    F = R U is theta = atan2(F_10 - F_01, F_00 + F_11), and U = R^T F is symmetric; the strain
    is e = U - I as [e_xx, e_yy, 2 e_xy]. A rigid motion gives zero strain at any rotation, and
    for small rotations e is the small strain.
    """
    f = np.einsum("cia,cib->cab", x, grad)
    theta = np.arctan2(f[:, 1, 0] - f[:, 0, 1], f[:, 0, 0] + f[:, 1, 1])
    c, s = np.cos(theta), np.sin(theta)
    u00 = c * f[:, 0, 0] + s * f[:, 1, 0]
    u11 = -s * f[:, 0, 1] + c * f[:, 1, 1]
    u01 = c * f[:, 0, 1] + s * f[:, 1, 1]
    u10 = -s * f[:, 0, 0] + c * f[:, 1, 0]
    return np.stack([u00 - 1.0, u11 - 1.0, u01 + u10], axis=-1), theta


def rotate_stress(stress: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """R s R^T for stresses [s_xx, s_yy, s_xy] in the element's rotated frame."""
    c, s = np.cos(theta), np.sin(theta)
    sxx, syy, sxy = stress[:, 0], stress[:, 1], stress[:, 2]
    return np.stack([c * c * sxx - 2 * c * s * sxy + s * s * syy,
                     s * s * sxx + 2 * c * s * sxy + c * c * syy,
                     c * s * (sxx - syy) + (c * c - s * s) * sxy], axis=-1)


def plane_strain_stress(strain: np.ndarray, lam: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """s_xx = (lambda + 2 mu) e_xx + lambda e_yy,  s_yy = lambda e_xx + (lambda + 2 mu) e_yy,  s_xy = mu g_xy."""
    exx, eyy, gxy = strain[..., 0], strain[..., 1], strain[..., 2]
    return np.stack([(lam + 2 * mu) * exx + lam * eyy, lam * exx + (lam + 2 * mu) * eyy, mu * gxy], axis=-1)


def cst_internal_forces(grad: np.ndarray, area: np.ndarray, stress: np.ndarray) -> np.ndarray:
    """Nodal internal forces per unit thickness, f_i = A B_i^T s (c, 3, 2):

    f_ix = A (s_xx dN_i/dx + s_xy dN_i/dy),  f_iy = A (s_xy dN_i/dx + s_yy dN_i/dy).
    """
    sxx, syy, sxy = stress[:, 0, None], stress[:, 1, None], stress[:, 2, None]
    fx = area[:, None] * (sxx * grad[..., 0] + sxy * grad[..., 1])
    fy = area[:, None] * (sxy * grad[..., 0] + syy * grad[..., 1])
    return np.stack([fx, fy], axis=-1)


def strain_energy(area: np.ndarray, strain: np.ndarray, stress: np.ndarray) -> float:
    """U = sum A/2 (s_xx e_xx + s_yy e_yy + s_xy g_xy), J per m of thickness."""
    return 0.5 * float(np.sum(area * np.einsum("ck,ck->c", strain, stress)))


def von_mises(stress: np.ndarray, poisson_ratio: np.ndarray | float) -> np.ndarray:
    """Equivalent stress in plane strain, with s_zz = nu (s_xx + s_yy):

    s_vm = sqrt(((s_xx - s_yy)^2 + (s_yy - s_zz)^2 + (s_zz - s_xx)^2) / 2 + 3 s_xy^2).
    """
    sxx, syy, sxy = stress[..., 0], stress[..., 1], stress[..., 2]
    szz = np.asarray(poisson_ratio) * (sxx + syy)
    return np.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) + 3 * sxy**2)


def cst_stiffness_row_sums(grad: np.ndarray, area: np.ndarray, lam: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Row sums of |K_e| per node and direction (c, 3, 2), K_e = A B^T D B: the Gershgorin bound's input."""
    c = len(area)
    bmat = np.zeros((c, 3, 6))
    bmat[:, 0, 0::2] = grad[..., 0]
    bmat[:, 1, 1::2] = grad[..., 1]
    bmat[:, 2, 0::2] = grad[..., 1]
    bmat[:, 2, 1::2] = grad[..., 0]
    d = np.zeros((c, 3, 3))
    d[:, 0, 0] = d[:, 1, 1] = lam + 2 * mu
    d[:, 0, 1] = d[:, 1, 0] = lam
    d[:, 2, 2] = mu
    k = area[:, None, None] * np.einsum("cki,ckl,clj->cij", bmat, d, bmat)
    return np.abs(k).sum(2).reshape(c, 3, 2)
