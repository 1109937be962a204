"""The Jones-Wilkins-Lee equation of state and the isentrope of the detonation products.

p(v, e) = A (1 - w/(R1 v)) exp(-R1 v) + B (1 - w/(R2 v)) exp(-R2 v) + w e / v,

with v the relative volume (V/V0) and e the internal energy per unit initial volume
(Pa). The products expand adiabatically from the constant-volume explosion state
(v = 1, e = E0) along de/dv = -p(v, e).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, vectorize


@vectorize(["float64(float64, float64, float64, float64, float64, float64, float64)"], cache=True)
def _pressure(v, e, A, B, R1, R2, omega):
    return (A * (1 - omega / (R1 * v)) * math.exp(-R1 * v) + B * (1 - omega / (R2 * v)) * math.exp(-R2 * v)
            + omega * e / v)


def jwl_pressure(v: np.ndarray | float, e: np.ndarray | float, A: float, B: float, R1: float, R2: float,
                 omega: float) -> np.ndarray | float:
    """p(v, e) of the JWL equation of state, Pa (scalars or arrays; a compiled ufunc)."""
    return _pressure(v, e, A, B, R1, R2, omega)


@dataclass
class Isentrope:
    """p(v) along the adiabat through (1, E0), tabulated on a logarithmic grid in v."""

    log_v: np.ndarray
    log_p: np.ndarray

    def pressure(self, v: np.ndarray | float) -> np.ndarray:
        """Pressure at relative volume v (log-log interpolation; v < 1 is held at v = 1)."""
        lv = np.log(np.maximum(np.asarray(v, float), 1.0))
        return np.exp(np.interp(lv, self.log_v, self.log_p))

    @property
    def largest_volume(self) -> float:
        """The largest relative volume tabulated."""
        return float(np.exp(self.log_v[-1]))

    @property
    def lowest_pressure(self) -> float:
        """The pressure at the largest relative volume tabulated, Pa: the lowest :meth:`volume_at` takes."""
        return float(np.exp(self.log_p[-1]))

    def volume_at(self, pressure: float) -> float:
        """The relative volume where the isentrope's pressure equals ``pressure`` (p falls with v)."""
        lp = np.log(pressure)
        if not (self.log_p[-1] <= lp <= self.log_p[0]):
            raise ValueError("pressure outside the tabulated isentrope")
        return float(np.exp(np.interp(lp, self.log_p[::-1], self.log_v[::-1])))


def isentrope(A: float, B: float, R1: float, R2: float, omega: float, E0: float, v_max: float = 1e4,
              steps: int = 20000) -> Isentrope:
    """Integrate de/dv = -p(v, e) from (1, E0) to v_max with classical RK4 in s = ln v.

    In s: de/ds = -v p(v, e). 20,000 steps over ln(1e4) agree with an adaptive
    integrator at rtol 1e-11 to better than 1e-7, table interpolation included
    (tests/test_laws.py).
    """
    s = np.linspace(0.0, np.log(v_max), steps + 1)
    e = _rk4_energy(s, float(E0), float(A), float(B), float(R1), float(R2), float(omega))
    p = jwl_pressure(np.exp(s), e, A, B, R1, R2, omega)
    return Isentrope(s, np.log(p))


@njit(cache=True)
def _rk4_energy(s, E0, A, B, R1, R2, omega):
    e = np.empty_like(s)
    e[0] = E0
    h = s[1] - s[0]
    for i in range(len(s) - 1):
        v0, vm, v1 = math.exp(s[i]), math.exp(s[i] + h / 2), math.exp(s[i] + h)
        k1 = -v0 * _pressure(v0, e[i], A, B, R1, R2, omega)
        k2 = -vm * _pressure(vm, e[i] + h / 2 * k1, A, B, R1, R2, omega)
        k3 = -vm * _pressure(vm, e[i] + h / 2 * k2, A, B, R1, R2, omega)
        k4 = -v1 * _pressure(v1, e[i] + h * k3, A, B, R1, R2, omega)
        e[i + 1] = e[i] + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return e
