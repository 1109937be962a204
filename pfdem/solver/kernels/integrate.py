"""Central differences on a mesh with a node per cell corner: the cell pass (bulk force plus the
cohesive points' forces), fused with the kick and the drift, and the separate kick and drift.

    a = f / m,  v_{n+1/2} = v_{n-1/2} + dt a,  u_{n+1} = u_n + dt v_{n+1/2}
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pfdem.solver.kernels.arrays import FAST, U1, U2
from pfdem.solver.kernels.bulk import first_piola, gradient, resisting
from pfdem.solver.kernels.cohesive import edge_share


@njit(**FAST)
def cell_forces(u: np.ndarray, cells: np.ndarray, grad: np.ndarray, area: np.ndarray, lam: np.ndarray, mu: np.ndarray,
                corotational: bool, slot: np.ndarray, side: np.ndarray, point_force: np.ndarray, couple: np.ndarray,
                f: np.ndarray) -> None:
    """Internal force of every node of the listed cells of a mesh with a node per cell corner
    (node 3c + i): f = -A P grad N_i (the bulk, :func:`first_piola`) plus the forces of its
    cohesive integration points (:func:`cohesive_forces` leaves them per point). Each node
    belongs to one cell, so f is assigned, not accumulated: no zeroing, no scatter."""
    for j in range(len(cells)):
        c = np.uint64(cells[j])
        base = c + c + c
        h00, h01, h10, h11 = gradient(u, base, base + U1, base + U2, grad[c])
        p00, p01, p10, p11 = first_piola(h00, h01, h10, h11, lam[c], mu[c], corotational)
        for i in range(3):
            n = base + np.uint64(i)
            cx, cy = edge_share(n, slot, side, point_force, couple)
            rx, ry = resisting(area[c], p00, p01, p10, p11, grad[c], i)
            f[n, 0] = cx - rx
            f[n, 1] = cy - ry


@njit(**FAST)
def cell_step(u: np.ndarray, v_half: np.ndarray, v_now: np.ndarray, inv_mass: np.ndarray, cells: np.ndarray,
              grad: np.ndarray, area: np.ndarray, lam: np.ndarray, mu: np.ndarray, corotational: bool, slot: np.ndarray,
              side: np.ndarray, point_force: np.ndarray, couple: np.ndarray, has_extra: np.ndarray, extra: np.ndarray,
              dt: float, write_v: bool, drift: bool) -> None:
    """:func:`cell_forces` fused with the kick and the drift of each cell's own nodes (a node per
    cell corner): f = -A P grad N_i + the cohesive point forces (+ ``extra[n]``, the contact and
    wall forces, on the cells flagged in ``has_extra``, which this pass reads and zeroes), then

        a = f / m,  v_{n+1} = v_{n+1/2} + dt/2 a  (only if ``write_v``),  v_{n+3/2} = v_{n+1/2} + dt a,
        u_{n+2} = u_{n+1} + dt v_{n+3/2}  (only if ``drift``).

    The same operations as cell_forces, then :func:`kick` and :func:`drift`, in one read of each
    cell: f is never stored. A cell reads only its own nodes' u, after the edge pass has read
    them, so updating them in place is safe."""
    for j in range(len(cells)):
        c = np.uint64(cells[j])
        base = c + c + c
        h00, h01, h10, h11 = gradient(u, base, base + U1, base + U2, grad[c])
        p00, p01, p10, p11 = first_piola(h00, h01, h10, h11, lam[c], mu[c], corotational)
        flagged = has_extra[c]
        for i in range(3):
            n = base + np.uint64(i)
            cx, cy = edge_share(n, slot, side, point_force, couple)
            rx, ry = resisting(area[c], p00, p01, p10, p11, grad[c], i)
            fx, fy = cx - rx, cy - ry
            if flagged:
                fx += extra[n, 0]
                fy += extra[n, 1]
                extra[n, 0] = extra[n, 1] = 0.0
            ax, ay = fx * inv_mass[n], fy * inv_mass[n]
            if write_v:
                v_now[n, 0] = v_half[n, 0] + 0.5 * dt * ax
                v_now[n, 1] = v_half[n, 1] + 0.5 * dt * ay
            v_half[n, 0] += dt * ax
            v_half[n, 1] += dt * ay
            if drift:
                u[n, 0] += dt * v_half[n, 0]
                u[n, 1] += dt * v_half[n, 1]


@njit(**FAST)
def drift(nodes: np.ndarray, u: np.ndarray, v_half: np.ndarray, du: np.ndarray, dt: float) -> None:
    """du = dt v_{n+1/2},  u_{n+1} = u_n + du  on the advanced nodes."""
    for i in nodes:
        for d in range(2):
            du[i, d] = dt * v_half[i, d]
            u[i, d] += du[i, d]


@njit(**FAST)
def kick(nodes: np.ndarray, f: np.ndarray, inv_mass: np.ndarray, v_half: np.ndarray, v_now: np.ndarray,
         dt: float) -> None:
    """a = f / m,  v_{n+1} = v_{n+1/2} + dt/2 a,  v_{n+3/2} = v_{n+1/2} + dt a  (f: every force on the node)."""
    for i in nodes:
        for d in range(2):
            a = f[i, d] * inv_mass[i]
            v_now[i, d] = v_half[i, d] + 0.5 * dt * a
            v_half[i, d] += dt * a


@njit(**FAST)
def kinetic_energy(nodes: np.ndarray, mass: np.ndarray, v: np.ndarray) -> float:
    """K = 1/2 sum_i m_i |v_i|^2 over the listed nodes, J/m, summed in their order."""
    total = 0.0
    for n in nodes:
        total += mass[n] * (v[n, 0] * v[n, 0] + v[n, 1] * v[n, 1])
    return 0.5 * total


@njit(**FAST)
def all_finite(nodes: np.ndarray, u: np.ndarray, v: np.ndarray) -> bool:
    """Whether u and v of every listed node are finite (neither NaN nor infinite)."""
    for n in nodes:
        if not (math.isfinite(u[n, 0]) and math.isfinite(u[n, 1]) and math.isfinite(v[n, 0])
                and math.isfinite(v[n, 1])):
            return False
    return True
