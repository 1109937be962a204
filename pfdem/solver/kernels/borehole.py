"""The borehole wall: the pressure on the current wall, its work, and the hole's area summed exactly."""

from __future__ import annotations

import numpy as np
from numba import njit

from pfdem.solver.kernels.arrays import FAST


@njit(**FAST)
def wall_work(hole_nodes: np.ndarray, counted: np.ndarray, ext_old: np.ndarray, ext: np.ndarray,
              du: np.ndarray) -> float:
    """The external work of one step on the wall, sum (F_n + F_{n+1})/2 . du over the counted
    (edge, node) entries, F the per-edge nodal forces of :func:`wall_pressure`."""
    work = 0.0
    for e in range(hole_nodes.shape[0]):
        for j in range(2):
            if counted[e, j]:
                n = hole_nodes[e, j]
                work += 0.5 * ((ext_old[e, j, 0] + ext[e, j, 0]) * du[n, 0] + (ext_old[e, j, 1] + ext[e, j, 1]) * du[n,
                                                                                                                     1])
    return work


@njit(**FAST)
def hole_area_units(u: np.ndarray, X: np.ndarray, hole_nodes: np.ndarray, counted: np.ndarray, cx: float, cy: float,
                    unit: float) -> tuple[int, int]:
    """The borehole area in integer units of ``unit``: the sum over counted wall edges a->b of
    q = round(-1/2 (x_a y_b - x_b y_a) / unit), coordinates about the centre, exactly, as two
    int64 sums: of each q's high part floor(q / 2^32) and of its low part q - 2^32 floor(q / 2^32)
    (so the total is hi 2^32 + lo, whatever the order, and a wall blown far from the hole
    cannot overflow 64 bits)."""
    hi = 0
    lo = 0
    for e in range(hole_nodes.shape[0]):
        if not counted[e]:
            continue
        a, b = hole_nodes[e, 0], hole_nodes[e, 1]
        xa, ya = X[a, 0] + u[a, 0] - cx, X[a, 1] + u[a, 1] - cy
        xb, yb = X[b, 0] + u[b, 0] - cx, X[b, 1] + u[b, 1] - cy
        q = np.rint(-0.5 * (xa * yb - xb * ya) / unit)
        high = np.floor(q / 4294967296.0)
        hi += np.int64(high)
        lo += np.int64(q - high * 4294967296.0)
    return hi, lo


@njit(**FAST)
def wall_pressure(u: np.ndarray, X: np.ndarray, hole_nodes: np.ndarray, p: float, f: np.ndarray,
                  ext: np.ndarray) -> None:
    """Pressure p normal to the current wall: each node of edge a->b gets -(p/2)(dy, -dx), added
    to f and kept per (edge, node) in ``ext`` for the work."""
    for e in range(hole_nodes.shape[0]):
        a, b = hole_nodes[e, 0], hole_nodes[e, 1]
        dx = X[b, 0] + u[b, 0] - X[a, 0] - u[a, 0]
        dy = X[b, 1] + u[b, 1] - X[a, 1] - u[a, 1]
        fx, fy = -0.5 * p * dy, 0.5 * p * dx
        ext[e, 0, 0] = ext[e, 1, 0] = fx
        ext[e, 0, 1] = ext[e, 1, 1] = fy
        f[a, 0] += fx
        f[a, 1] += fy
        f[b, 0] += fx
        f[b, 1] += fy
