"""Extrinsic cohesive law: inserted at the strength, linear softening from the traction at insertion.

An extrinsic edge is part of the continuum until the traction on it, recovered from its two
cells' stresses, reaches the strength (:func:`insertion_ratio`, the same MAXS or Mohr-Coulomb
criterion as the intrinsic law). It is then cut, and from zero opening on it follows
(Camacho & Ortiz 1996, Ortiz & Pandolfi 1999), per integration point, with the normal and
shear openings d_n, d_s (m):

* effective opening  d = sqrt(<d_n>^2 + beta^2 d_s^2),  beta = t_s0 / t_n0 of the edge's kind;
* the traction at insertion t0 = s (t_n, t_s), the recovered traction brought back along its
  ray to the failure surface (:func:`surface_scale`; s = 1 / r with MAXS, r >= 1 the
  criterion's ratio at the step it is reached), has the effective strength
  sigma_c = sqrt(<t0_n>^2 + t0_s^2 / beta^2)  (t_n0 in pure tension, and t_s0 / beta = t_n0 in
  pure shear);
* the mixed-mode toughness from the mix at insertion, with the intrinsic law's power law
  (exponent 1): 1 / G_c = m_I / G_I + m_II / G_II with m_I = <t0_n>^2 / sigma_c^2, m_II = 1 - m_I;
  the critical opening d_c = 2 G_c / sigma_c;
* on the envelope (d >= d_max, the largest d so far) the effective traction is
  t = sigma_c (1 - d / d_c); below it, unloading to the origin, t = sigma_c (1 - d_max / d_c) d / d_max;
* tractions  t_n = t d_n / d (d_n > 0),  t_s = t beta^2 d_s / d;  at d = 0 before any opening
  (d_max = 0) the traction at insertion t0 itself, its compression included;
* compression (d_n < 0): t_n = K_c d_n, the faces' contact penalty (0 without contact);
* full failure at d_max >= d_c: only the compression is left.

The work of the tractions is t dd along any path (d dd = <d_n> dd_n + beta^2 d_s dd_s), so the
energy dissipated is the area of the envelope less the elastic triangle under the unloading
line: W_d = sigma_c min(d_max, d_c) / 2, exactly G_c at failure whatever the path and the mix;
the energy held is t d / 2 (+ K_c <-d_n>^2 / 2). :data:`damage` = min(d_max / d_c, 1) is the
fraction of G_c spent.
"""

from __future__ import annotations

import math

from numba import njit

#: Inlined into the compiled kernels; divisions only by quantities the setup keeps nonzero.
FAST = dict(cache=True, error_model="numpy")


@njit(inline="always", **FAST)
def insertion_ratio(tn: float, ts: float, tn0: float, ts0: float, tan_phi: float) -> float:
    """r = max(<t_n> / t_n0, |t_s| / t_s(t_n)), t_s(t_n) = t_s0 + tan(phi) <-t_n> (MAXS with
    tan phi = 0, else Mohr-Coulomb with a tension cut-off): the edge is cut where r > 1."""
    return max(max(tn, 0.0) / tn0, abs(ts) / (ts0 + tan_phi * max(-tn, 0.0)))


@njit(inline="always", **FAST)
def surface_scale(tn: float, ts: float, tn0: float, ts0: float, tan_phi: float) -> float:
    """s such that s (t_n, t_s) lies on the failure surface of :func:`insertion_ratio`, for a
    traction beyond it: the smaller of t_n0 / <t_n> and t_s0 / (|t_s| - tan(phi) <-t_n>) (the
    ray's first crossing of the tension cut-off or of the shear line; 1 / r with MAXS)."""
    s = tn0 / tn if tn > 0.0 else math.inf
    shear = abs(ts) - tan_phi * max(-tn, 0.0)
    if shear > 0.0:
        s = min(s, ts0 / shear)
    return s


@njit(inline="always", **FAST)
def strength_at_insertion(tn: float, ts: float, beta: float, gI: float, gII: float) -> tuple[float, float]:
    """sigma_c and d_c = 2 G_c / sigma_c from the traction at insertion (t_n, t_s), already on
    the failure surface, with G_c from the mix (module docstring)."""
    en = max(tn, 0.0) ** 2
    es = (ts / beta) ** 2
    sc = math.sqrt(en + es)
    gc = 1.0 / ((en / (en + es)) / gI + (es / (en + es)) / gII)
    return sc, 2.0 * gc / sc


@njit(inline="always", **FAST)
def opening(dn: float, ds: float, beta: float) -> float:
    """d = sqrt(<d_n>^2 + beta^2 d_s^2)."""
    dnp = max(dn, 0.0)
    return math.sqrt(dnp * dnp + beta * beta * ds * ds)


@njit(inline="always", **FAST)
def tractions(dn: float, ds: float, dmax: float, sc: float, dc: float, beta: float, kc: float, t0n: float,
              t0s: float) -> tuple[float, float, float]:
    """(t_n, t_s, d_max after) at openings (d_n, d_s) given d_max before (module docstring)."""
    d = opening(dn, ds, beta)
    after = max(dmax, d)
    tn = kc * dn if dn < 0.0 else 0.0
    if after >= dc:
        return tn, 0.0, after
    if d == 0.0:
        if after == 0.0 and dn == 0.0:  # not moved yet: the traction at insertion
            return t0n, t0s, after
        return tn, 0.0, after
    t = sc * (1.0 - d / dc) if d >= dmax else sc * (1.0 - dmax / dc) * d / dmax
    scale = t / d
    if dn > 0.0:
        tn = scale * dn
    return tn, scale * beta * beta * ds, after


@njit(inline="always", **FAST)
def dissipated(dmax_before: float, dmax_after: float, sc: float, dc: float) -> float:
    """Energy per unit area spent as d_max grows: sigma_c (min(d_max', d_c) - min(d_max, d_c)) / 2."""
    return 0.5 * sc * (min(dmax_after, dc) - min(dmax_before, dc))


@njit(inline="always", **FAST)
def held(dn: float, ds: float, dmax: float, sc: float, dc: float, beta: float, kc: float) -> float:
    """Elastic energy per unit area a point holds: t d / 2 on its unloading line, and K_c <-d_n>^2 / 2."""
    out = 0.5 * kc * dn * dn if dn < 0.0 else 0.0
    d = opening(dn, ds, beta)
    if d > 0.0 and dmax < dc:
        t = sc * (1.0 - dmax / dc) * d / dmax if dmax > 0.0 else sc
        out += 0.5 * t * d
    return out


@njit(inline="always", **FAST)
def damage(dmax: float, dc: float) -> float:
    """The fraction of G_c spent: min(d_max / d_c, 1)."""
    return min(dmax / dc, 1.0)
