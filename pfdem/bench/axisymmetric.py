"""An independent reference: radial elastic waves in a plane-strain ring, 1D in r.

rho u_tt = d(s_rr)/dr + (s_rr - s_tt)/r on a < r < R, with
s_rr = (lambda + 2 mu) u_r + lambda u/r,  s_tt = lambda u_r + (lambda + 2 mu) u/r,
s_rr(a) = -p(t), s_rr(R) = 0. Linear finite elements in r with the axisymmetric
weight r dr, lumped mass, central differences; fine enough (dr = a few um) to be
converged far below the 2D errors it judges.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence


def radial_velocity(a: float, R: float, E: float, nu: float, rho: float, pressure: Callable[[float], float],
                    t_end: float, radii: Sequence[float], every: float, elements: int = 3000,
                    cfl: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Radial velocity at ``radii`` sampled every ``every`` s from 0 to t_end: (times, v[len(times), len(radii)])."""
    t, v, _ = radial_wave(a, R, E, nu, rho, pressure, t_end, radii, every, elements, cfl)
    return t, v


def radial_wave(a: float, R: float, E: float, nu: float, rho: float, pressure: Callable[[float], float], t_end: float,
                radii: Sequence[float], every: float, elements: int = 3000, cfl: float = 0.5) -> tuple:
    """Radial velocity and radial stress at ``radii`` every ``every`` s from 0 to t_end:
    (times, v_r[len(times), len(radii)], s_rr[len(times), len(radii)]); s_rr is interpolated
    between element midpoints (constant strain per element)."""
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    m_ = lam + 2 * mu
    r = np.linspace(a, R, elements + 1)
    dr = r[1] - r[0]
    rm = 0.5 * (r[1:] + r[:-1])
    mass = np.zeros(elements + 1)
    mass[:-1] += rho * dr * (2 * r[:-1] + r[1:]) / 6
    mass[1:] += rho * dr * (r[:-1] + 2 * r[1:]) / 6
    c = np.sqrt(m_ / rho)
    dt = cfl * dr / c
    steps = int(np.ceil(t_end / dt))
    dt = t_end / steps
    u = np.zeros(elements + 1)

    def radial_stress(u):
        er = (u[1:] - u[:-1]) / dr
        et = 0.5 * (u[1:] + u[:-1]) / rm
        return m_ * er + lam * et, lam * er + m_ * et

    def force(u, t):
        srr, stt = radial_stress(u)
        f = np.zeros_like(u)
        # -int (s_rr N' + s_tt N / r) r dr, one-point rule per element
        f[:-1] += srr * rm - stt * dr / 2
        f[1:] += -srr * rm - stt * dr / 2
        f[0] += a * pressure(t)
        return f

    acc = force(u, 0.0) / mass
    v = 0.5 * dt * acc
    times = [0.0]
    samples = [np.zeros(len(radii))]
    stresses = [np.zeros(len(radii))]
    next_t = every
    for n in range(steps):
        t = (n + 1) * dt
        u += dt * v
        acc = force(u, t) / mass
        if t >= next_t - 1e-9 * dt:
            times.append(t)
            samples.append(np.interp(radii, r, v + 0.5 * dt * acc))
            stresses.append(np.interp(radii, rm, radial_stress(u)[0]))
            next_t += every
        v += dt * acc
    return np.array(times), np.array(samples), np.array(stresses)
