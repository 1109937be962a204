"""Bilinear cohesive law: maximum-nominal-stress (MAXS) initiation, linear softening.

Per integration point, with normal and shear separations d_n, d_s (m), penalty
stiffnesses K_n, K_s (Pa/m), strengths t_n0, t_s0 (Pa) and fracture energies G_I,
G_II (J/m^2):

* initiation (MAXS, Macaulay bracket: compression never initiates):
  r = max(K_n <d_n> / t_n0, K_s |d_s| / t_s0) >= 1;
* along the current separation ray d = d_m e, d_m = sqrt(<d_n>^2 + d_s^2), damage
  starts at d_m0 = d_m / r and completes at d_mf = 2 G_c / (k_e d_m0), with
  k_e d_m^2 = K_n <d_n>^2 + K_s d_s^2 and the mixed-mode toughness from the power law
  (exponent 1) on the energy fractions m_I, m_II: 1 / G_c = m_I / G_I + m_II / G_II
  (equal energies give G_c = G whatever the mix);
* damage D = d_mf (d_m - d_m0) / (d_m (d_mf - d_m0)), clipped to [0, 1], irreversible;
* tractions t_n = K_n d_n (1 - D [d_n > 0]), t_s = K_s d_s (1 - D): unloading goes back
  to the origin with the damaged stiffness, and in compression the full normal penalty
  acts whatever the damage (crack faces do not interpenetrate).

For a pure mode the energy dissipated to complete failure is exactly G per unit area.
Linear softening needs d_mf > d_m0, i.e. G_c larger than the elastic energy stored at
initiation; :func:`consistent_stiffness` raises a penalty that is too soft so that this
holds for every mix (see docs/theory.md).
"""

from __future__ import annotations

import numpy as np


def consistent_stiffness(stiffness, strength, g_min):
    """The penalty actually used: K = max(K, t0^2 / G_min), G_min = min(G_I, G_II).

    With both penalties so bounded, the elastic energy stored at initiation,
    (t_n^2 / K_n + t_s^2 / K_s) / 2 <= G_min <= G_c, so softening is always possible.
    """
    return np.maximum(stiffness, np.asarray(strength) ** 2 / g_min)


def update_damage(dn, ds, damage, kn, ks, tn0, ts0, gI, gII):
    """Damage after separations (dn, ds), given the damage before (arrays over integration points)."""
    dnp = np.maximum(dn, 0.0)
    ratio = np.maximum(kn * dnp / tn0, ks * np.abs(ds) / ts0)
    active = ratio > 1.0
    if not active.any():
        return damage
    dnp, dsa = dnp[active], ds[active]
    kn_, ks_ = kn[active], ks[active]
    dm = np.sqrt(dnp**2 + dsa**2)
    en, es = kn_ * dnp**2, ks_ * dsa**2
    ke = (en + es) / dm**2
    gc = 1.0 / ((en / (en + es)) / gI[active] + (es / (en + es)) / gII[active])
    dm0 = dm / ratio[active]
    dmf = 2.0 * gc / (ke * dm0)
    trial = np.clip(dmf * (dm - dm0) / (dm * (dmf - dm0)), 0.0, 1.0)
    out = damage.copy()
    out[active] = np.maximum(damage[active], trial)
    return out


def tractions(dn, ds, damage, kn, ks):
    """t_n = K_n d_n (1 - D [d_n > 0]),  t_s = K_s d_s (1 - D)  (Pa)."""
    open_ = dn > 0
    tn = kn * dn * np.where(open_, 1.0 - damage, 1.0)
    ts = ks * ds * (1.0 - damage)
    return tn, ts


def stored_energy(dn, ds, damage, kn, ks):
    """Elastic energy per unit area held by the damaged springs: (t_n d_n + t_s d_s) / 2, J/m^2."""
    tn, ts = tractions(dn, ds, damage, kn, ks)
    return 0.5 * (tn * dn + ts * ds)


def undamaged_energy(dn, ds, kn, ks):
    """psi_0 = (K_n <d_n>^2 + K_s d_s^2) / 2: the energy damage acts on, J/m^2.

    The dissipation of an increment dD is psi_0 dD (= -dpsi/dD dD).
    """
    return 0.5 * (kn * np.maximum(dn, 0.0) ** 2 + ks * ds**2)
