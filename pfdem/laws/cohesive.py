"""Bilinear cohesive law: MAXS or Mohr-Coulomb initiation, linear softening, Coulomb friction.

Per integration point, with normal and shear separations d_n, d_s (m), penalty
stiffnesses K_n, K_s (Pa/m), strengths t_n0, t_s0 (Pa) and fracture energies G_I,
G_II (J/m^2):

* initiation (MAXS, Macaulay bracket: compression never initiates):
  r = max(K_n <d_n> / t_n0, K_s |d_s| / t_s0) >= 1; with the Mohr-Coulomb criterion the
  shear strength grows with the normal pressure, t_s0 + tan(phi) K_n <-d_n>
  (:func:`shear_strength`: a tension cut-off t_n0 and a cohesion t_s0);
* along the current separation ray d = d_m e, d_m = sqrt(<d_n>^2 + d_s^2), damage
  starts at d_m0 = d_m / r and completes at d_mf = 2 G_c / (k_e d_m0), with
  k_e d_m^2 = K_n <d_n>^2 + K_s d_s^2 and the mixed-mode toughness from the power law
  (exponent 1) on the energy fractions m_I, m_II: 1 / G_c = m_I / G_I + m_II / G_II
  (equal energies give G_c = G whatever the mix);
* damage D = d_mf (d_m - d_m0) / (d_m (d_mf - d_m0)), clipped to [0, 1], irreversible;
* tractions t_n = K_n d_n (1 - D [d_n > 0]), t_s = K_s d_s (1 - D): unloading goes back
  to the origin with the damaged stiffness, and in compression the full normal penalty
  acts whatever the damage (crack faces do not interpenetrate);
* with friction mu > 0 the damaged fraction D of the interface carries Coulomb friction
  (Alfano & Sacco, Int. J. Numer. Meth. Eng. 68, 2006): t_s = (1 - D) K_s d_s + D tau,
  tau = K_s (d_s - p) with |tau| <= mu <-t_n> (:func:`friction_traction`; the slip p grows
  when the bound is reached, and follows d_s while the faces are open). A fully damaged,
  closed point therefore slides only once its shear exceeds mu times its pressure.

The scalar laws are compiled functions: the time-stepping kernel
(:mod:`pfdem.solver.kernels`) inlines them, and numpy calls the same source as ufuncs.

For a pure mode the energy dissipated to complete failure is exactly G per unit area.
Linear softening needs d_mf > d_m0, i.e. G_c larger than the elastic energy stored at
initiation; :func:`consistent_stiffness` raises a penalty that is too soft so that this
holds for every mix (``interfaces.consistency = "raise"``, see docs/theory.md). Where it
does not hold (``"brittle"``, or Mohr-Coulomb under a pressure that lifts the shear
strength), the point fails at once at initiation, dissipating the energy it held.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, vectorize


def penalty_stiffness(factor: float, youngs_modulus: np.ndarray | float,
                      size: np.ndarray | float) -> np.ndarray | float:
    """The default penalty of an edge, K = factor E / h (Pa/m): the compliance the springs add
    per unit length, 1 / (K h) = 1 / (factor E), is a fixed fraction of the bulk's."""
    return factor * youngs_modulus / size


def consistent_stiffness(stiffness: np.ndarray | float, strength: np.ndarray | float,
                         g_min: float) -> np.ndarray | float:
    """The penalty actually used: K = max(K, t0^2 / G_min), G_min = min(G_I, G_II).

    With both penalties so bounded, the elastic energy stored at initiation,
    (t_n^2 / K_n + t_s^2 / K_s) / 2 <= G_min <= G_c, so softening is always possible.
    """
    return np.maximum(stiffness, np.asarray(strength) ** 2 / g_min)


F8 = "float64"


@njit(cache=True, inline="always")
def initiation_ratio(dn: float, ds: float, kn: float, ks: float, tn0: float, ts0: float) -> float:
    """r = max(K_n <d_n> / t_n0, K_s |d_s| / t_s0): damage can grow only where r > 1."""
    return max(kn * max(dn, 0.0) / tn0, ks * abs(ds) / ts0)


@njit(cache=True, inline="always")
def beyond_strength(dn: float, ds: float, kn: float, ks: float, tn0: float, ts0: float) -> bool:
    """K_n <d_n> > t_n0 or K_s |d_s| > t_s0, without a division. When it is False,
    :func:`initiation_ratio` <= 1 exactly (a <= b gives fl(a / b) <= 1 for b > 0: the division
    is correctly rounded and 1 is a double), so this may screen the ratio's two divisions
    without changing any decision."""
    return kn * max(dn, 0.0) > tn0 or ks * abs(ds) > ts0


@njit(cache=True, inline="always")
def shear_strength(dn: float, kn: float, ts0: float, tan_phi: float) -> float:
    """Mohr-Coulomb: t_s0 + tan(phi) K_n <-d_n>, the cohesion t_s0 raised by the pressure (Pa)."""
    return ts0 + tan_phi * kn * max(-dn, 0.0)


@njit(cache=True, inline="always")
def friction_traction(dn: float, ds: float, slip: float, kn: float, ks: float, mu: float) -> tuple[float, float]:
    """The Coulomb traction of a crack's faces and their slip after separations (d_n, d_s), given
    the slip p before: the trial tau = K_s (d_s - p) sticks while |tau| <= mu K_n <-d_n>, else
    slips at the bound (p moves so that tau sits on it); open faces (d_n >= 0) carry none, and
    p follows d_s. Returns (tau, p)."""
    if dn >= 0.0:
        return 0.0, ds
    tau = ks * (ds - slip)
    limit = mu * kn * (-dn)
    if tau > limit:
        return limit, ds - limit / ks
    if tau < -limit:
        return -limit, ds + limit / ks
    return tau, slip


@njit(cache=True, inline="always")
def damage_from_ratio(dn: float, ds: float, ratio: float, damage: float, kn: float, ks: float, gI: float,
                      gII: float) -> float:
    """Damage after separations (dn, ds) beyond initiation (ratio > 1), given the damage before."""
    dnp = max(dn, 0.0)
    dm = math.sqrt(dnp * dnp + ds * ds)
    en, es = kn * dnp * dnp, ks * ds * ds
    ke = (en + es) / (dm * dm)
    gc = 1.0 / ((en / (en + es)) / gI + (es / (en + es)) / gII)
    dm0 = dm / ratio
    dmf = 2.0 * gc / (ke * dm0)
    if dmf <= dm0:  # G_c below the energy held at initiation: no softening branch, it fails at once
        return 1.0
    trial = min(max(dmf * (dm - dm0) / (dm * (dmf - dm0)), 0.0), 1.0)
    return max(damage, trial)


@njit(cache=True, inline="always")
def damage_scalar(dn: float, ds: float, damage: float, kn: float, ks: float, tn0: float, ts0: float, gI: float,
                  gII: float) -> float:
    """Damage after separations (dn, ds) at one point, given the damage before."""
    ratio = initiation_ratio(dn, ds, kn, ks, tn0, ts0)
    if ratio <= 1.0:
        return damage
    return damage_from_ratio(dn, ds, ratio, damage, kn, ks, gI, gII)


@njit(cache=True, inline="always")
def normal_scalar(dn: float, damage: float, kn: float) -> float:
    """t_n = K_n d_n (1 - D [d_n > 0]), Pa."""
    return kn * dn * (1.0 - damage) if dn > 0.0 else kn * dn


@njit(cache=True, inline="always")
def shear_scalar(ds: float, damage: float, ks: float) -> float:
    """t_s = K_s d_s (1 - D), Pa."""
    return ks * ds * (1.0 - damage)


# The same laws as numpy ufuncs over arrays: damage_after, normal_traction, shear_traction.
# Each is built on first use (even from numba's cache a ufunc takes about 0.15 s to build, and
# a run's time loop uses the compiled kernels instead).
_UFUNCS = {"damage_after": (damage_scalar, 9), "normal_traction": (normal_scalar, 3),
           "shear_traction": (shear_scalar, 3)}


def __getattr__(name):
    if name not in _UFUNCS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    scalar, nargs = _UFUNCS[name]
    ufunc = vectorize([f"{F8}({', '.join([F8] * nargs)})"], cache=True)(scalar.py_func)
    globals()[name] = ufunc
    return ufunc


def _ufunc(name: str):
    return globals()[name] if name in globals() else __getattr__(name)


def update_damage(dn: np.ndarray, ds: np.ndarray, damage: np.ndarray, kn: np.ndarray, ks: np.ndarray,
                  tn0: np.ndarray | float, ts0: np.ndarray | float, gI: np.ndarray | float,
                  gII: np.ndarray | float) -> np.ndarray:
    """Damage after separations (dn, ds), given the damage before (arrays over integration points)."""
    # The compiled loop may evaluate the softening branch's divisions speculatively for
    # points below initiation; the flags that raises mean nothing.
    with np.errstate(divide="ignore", invalid="ignore"):
        return _ufunc("damage_after")(dn, ds, damage, kn, ks, tn0, ts0, gI, gII)


def tractions(dn: np.ndarray, ds: np.ndarray, damage: np.ndarray, kn: np.ndarray,
              ks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """t_n = K_n d_n (1 - D [d_n > 0]),  t_s = K_s d_s (1 - D)  (Pa)."""
    return _ufunc("normal_traction")(dn, damage, kn), _ufunc("shear_traction")(ds, damage, ks)


def stored_energy(dn: np.ndarray, ds: np.ndarray, damage: np.ndarray, kn: np.ndarray, ks: np.ndarray) -> np.ndarray:
    """Elastic energy per unit area held by the damaged springs: (t_n d_n + t_s d_s) / 2, J/m^2."""
    tn, ts = tractions(dn, ds, damage, kn, ks)
    return 0.5 * (tn * dn + ts * ds)


def undamaged_energy(dn: np.ndarray, ds: np.ndarray, kn: np.ndarray, ks: np.ndarray) -> np.ndarray:
    """psi_0 = (K_n <d_n>^2 + K_s d_s^2) / 2: the energy damage acts on, J/m^2.

    The dissipation of an increment dD is psi_0 dD (= -dpsi/dD dD).
    """
    return 0.5 * (kn * np.maximum(dn, 0.0) ** 2 + ks * ds**2)
