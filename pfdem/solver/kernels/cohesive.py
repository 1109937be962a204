"""The cohesive edges: the per-point forces and damage of the intrinsic law, the couple of the
current frame, the energy the springs hold, and the per-node gather of the point forces.

With a node per cell corner, the edge pass leaves each integration point's force in a
per-point array, and the cell pass (:mod:`pfdem.solver.kernels.integrate`) gives every node
the forces of its (at most two) points, read through a fixed per-node slot table. No force
is scattered, so the passes can run over the edges and cells in any order (and over any
subset, the active set), while each node still sums the same terms in the same order on any
number of ranks. The law is :mod:`pfdem.laws.cohesive`, whose scalar functions are inlined.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pfdem.laws.cohesive import (
    beyond_strength,
    damage_from_ratio,
    friction_traction,
    initiation_ratio,
    normal_scalar,
    shear_scalar,
    shear_strength,
)
from pfdem.solver.kernels.arrays import FAST, U1, U2, vectorised


@njit(**FAST)
def cohesive_energy(dn: np.ndarray, ds: np.ndarray, damage: np.ndarray, stiffness: np.ndarray, length: np.ndarray,
                    owned: np.ndarray, slip: np.ndarray, mu: float) -> float:
    """Elastic energy held by the owned edges' springs: sum over their points of
    (t_n d_n + t_s d_s) / 2 * w, w = L / 2 (:func:`pfdem.laws.cohesive.stored_energy`), and with
    friction (mu > 0) the damaged fraction's friction spring, D tau^2 / (2 K_s) with
    tau = K_s (d_s - p)."""
    total = 0.0
    for e in range(len(owned)):
        if owned[e]:
            kn, ks, w = stiffness[e, 0], stiffness[e, 1], 0.5 * length[e]
            for k in range(2 * e, 2 * e + 2):
                tn = normal_scalar(dn[k], damage[k], kn)
                ts = shear_scalar(ds[k], damage[k], ks)
                total += 0.5 * (tn * dn[k] + ts * ds[k]) * w
                if mu > 0.0 and damage[k] > 0.0:
                    tau = ks * (ds[k] - slip[k])
                    total += damage[k] * tau * tau / (2.0 * ks) * w
    return total


@njit(inline="always", **FAST)
def edge_share(n: int, slot: np.ndarray, side: np.ndarray, point_force: np.ndarray,
               couple: np.ndarray) -> tuple[float, float]:
    """The cohesive force on node n: over its (at most two) integration points k = 2 e + p,
    side * T_k + (+1 at p = 0, -1 at p = 1) * Q_e, slot by slot (a fixed order on any rank)."""
    fx = fy = 0.0
    for s in range(2):
        listed = slot[n, s]
        if listed >= 0:
            k, e = np.uint64(listed), np.uint64(listed >> 1)
            sp = 1.0 - 2.0 * (listed & 1)
            fx += side[n, s] * point_force[k, 0] + sp * couple[e, 0]
            fy += side[n, s] * point_force[k, 1] + sp * couple[e, 1]
    return fx, fy


#: Edges per block of the edge pass: its six scratch rows (24 KB) stay in the L1 cache.
EDGE_BLOCK = 512
#: Runs of fewer consecutive edges than this go edge by edge, with the full law.
SHORT_RUN = 16


@njit(inline="always", **FAST)
def _current_frame(length, nx, ny, tx, ty, hx, hy):
    """An edge's current frame from its reference one and h, half the change of its mid-line:
    m = L t_0 + h, t = m / |m|, n turned from t as n_0 from t_0. Returns (n, t, 1 / |m|)."""
    mx = length * tx + hx
    my = length * ty + hy
    side = nx * ty - ny * tx  # +1 when n = (t_y, -t_x)
    inv_len = 1.0 / math.sqrt(mx * mx + my * my)
    tx, ty = mx * inv_len, my * inv_len
    return side * ty, -side * tx, tx, ty, inv_len


@njit(inline="always", **FAST)
def _point_force(d_n, d_s, damage, kn, ks, w, nx, ny, tx, ty):
    """The force of a point of weight w on its A node: T = w (t_n n + t_s t)."""
    tn = normal_scalar(d_n, damage, kn) * w
    ts = shear_scalar(d_s, damage, ks) * w
    return tn * nx + ts * tx, tn * ny + ts * ty


@njit(inline="always", **FAST)
def _couple_share(d_n, d_s, damage, kn, ks, w):
    """A point's share of Q |m| in :func:`cohesive_forces`: w d_n d_s (K_s (1 - D) - K_n (1 - D [d_n > 0]))."""
    open_n = kn * (1.0 - damage) if d_n > 0.0 else kn
    return w * d_n * d_s * (ks * (1.0 - damage) - open_n)


@njit(**FAST)
def _edge_jumps(u, node_a, node_b, first, count, jump):
    """Rows of ``jump`` for edges first .. first + count - 1: the jumps u_B - u_A at the two points
    (x0, y0, x1, y1) and half the change of the mid-line, ((u_A + u_B)_1 - (u_A + u_B)_0) / 2 (x, y)."""
    for j in range(count):
        e = np.uint64(first + j)
        a0, a1 = np.uint64(node_a[e, 0]), np.uint64(node_a[e, 1])
        b0, b1 = np.uint64(node_b[e, 0]), np.uint64(node_b[e, 1])
        jump[0, j] = u[b0, 0] - u[a0, 0]
        jump[1, j] = u[b0, 1] - u[a0, 1]
        jump[2, j] = u[b1, 0] - u[a1, 0]
        jump[3, j] = u[b1, 1] - u[a1, 1]
        jump[4, j] = 0.5 * (u[a1, 0] + u[b1, 0] - u[a0, 0] - u[b0, 0])
        jump[5, j] = 0.5 * (u[a1, 1] + u[b1, 1] - u[a0, 1] - u[b0, 1])


_F8 = "float64[::1]"


@vectorised(f"void(int64, int64, {_F8}, {_F8}, {_F8}, boolean, {_F8}, int8[::1], UniTuple(float64, 6), boolean, "
            f"{_F8}, {_F8}, {_F8}, {_F8}, {_F8}, {', '.join([_F8] * 6)}, boolean[::1], float64)")
def _elastic_edges(first, count, normal, tangent, length, current_frame, stiffness, law, strengths, friction, damage,
                   dn, ds, point_force, couple, jx0, jy0, jx1, jy1, hx, hy, hard, reach2):
    """The forces and separations of :func:`cohesive_forces` for edges first .. first + count - 1
    at their present damage, from their :func:`_edge_jumps` (jx0 .. hy). On return jx0, jy0,
    jx1, jy1 hold the previous separations (d_n, d_s at points 0 and 1) and ``hard[j]`` says
    whether the edge needs the damage path: beyond strength at a point not yet fully damaged
    (:func:`pfdem.laws.cohesive.beyond_strength`, with the Mohr-Coulomb shear strength), fully
    damaged and open at both points (d_n >= 0: it leaves the kernel), damaged with friction on
    (its faces' Coulomb traction needs the full law), or separated beyond its reach at a point,
    |d|^2 > ``reach2`` L^2. A fully damaged edge shut at a point stays here however far it is
    sheared: its damage cannot grow (D = max(D, D_trial) = 1), so the full law would form the same
    values; late in a blast nearly every listed edge is one.
    ``strengths`` are the (t_n0, t_s0, tan phi) of law rows 0 and 1 (of a table of one or two
    rows), picked by ``law[e]`` (a read from the table through law[e] would stop the
    vectorisation: its bounds are unknown). ``normal``, ``tangent``,
    ``stiffness``, ``point_force`` and ``couple`` are flat (C-order) views: one straight loop
    over unit- and fixed-stride arrays, which the compiler vectorises."""
    tn0_a, ts0_a, phi_a, tn0_b, ts0_b, phi_b = strengths
    for j in range(count):
        jj = np.uint64(j)
        e = np.uint64(first + j)
        e2 = e + e
        e4 = e2 + e2
        nx, ny = normal[e2], normal[e2 + U1]
        tx, ty = tangent[e2], tangent[e2 + U1]
        w = 0.5 * length[e]
        inv_len = 0.0
        if current_frame:
            nx, ny, tx, ty, inv_len = _current_frame(length[e], nx, ny, tx, ty, hx[jj], hy[jj])
        kn, ks = stiffness[e2], stiffness[e2 + U1]
        n0 = jx0[jj] * nx + jy0[jj] * ny
        s0 = jx0[jj] * tx + jy0[jj] * ty
        n1 = jx1[jj] * nx + jy1[jj] * ny
        s1 = jx1[jj] * tx + jy1[jj] * ty
        d0, d1 = damage[e2], damage[e2 + U1]
        reach_l2 = reach2 * length[e] * length[e]
        far = (jx0[jj] * jx0[jj] + jy0[jj] * jy0[jj] > reach_l2) | (jx1[jj] * jx1[jj] + jy1[jj] * jy1[jj] > reach_l2)
        point_force[e4], point_force[e4 + U1] = _point_force(n0, s0, d0, kn, ks, w, nx, ny, tx, ty)
        point_force[e4 + U2], point_force[e4 + U2 + U1] = _point_force(n1, s1, d1, kn, ks, w, nx, ny, tx, ty)
        q = 0.0
        if current_frame:
            q += _couple_share(n0, s0, d0, kn, ks, w)
            q += _couple_share(n1, s1, d1, kn, ks, w)
        q *= 0.5 * inv_len
        couple[e2] = q * nx
        couple[e2 + U1] = q * ny
        jx0[jj], jy0[jj], jx1[jj], jy1[jj] = dn[e2], ds[e2], dn[e2 + U1], ds[e2 + U1]
        dn[e2], ds[e2], dn[e2 + U1], ds[e2 + U1] = n0, s0, n1, s1
        second = law[e] != 0
        tn0 = tn0_b if second else tn0_a
        ts0 = ts0_b if second else ts0_a
        tan_phi = phi_b if second else phi_a
        beyond0 = (kn * max(n0, 0.0) > tn0) | (ks * abs(s0) > shear_strength(n0, kn, ts0, tan_phi))
        beyond1 = (kn * max(n1, 0.0) > tn0) | (ks * abs(s1) > shear_strength(n1, kn, ts0, tan_phi))
        full = (d0 >= 1.0) & (d1 >= 1.0)
        hard[jj] = (beyond0 & (d0 < 1.0)) | (beyond1 & (d1 < 1.0)) | (full & (n0 >= 0.0) & (n1 >= 0.0)) | (
            friction & ((d0 > 0.0) | (d1 > 0.0))) | far


@njit(**FAST)
def cohesive_forces(u: np.ndarray, active: np.ndarray, node_a: np.ndarray, node_b: np.ndarray, normal: np.ndarray,
                    tangent: np.ndarray, length: np.ndarray, current_frame: bool, stiffness: np.ndarray,
                    law: np.ndarray, table: np.ndarray, damage: np.ndarray, dn: np.ndarray, ds: np.ndarray,
                    owned: np.ndarray, init_mode: np.ndarray, point_force: np.ndarray, couple: np.ndarray,
                    events: np.ndarray, slip: np.ndarray, mu: float, reach: float) -> tuple[float, int, int]:
    """Damage update and forces of the listed cohesive edges, left per integration point.

    Points at the two end nodes (p = 0, 1), weight w = L / 2; d = u_B - u_A, d_n = d.n,
    d_s = d.t; the point force on A is T = w (t_n n + t_s t) (-T on B), stored in
    ``point_force[2 e + p]``. The frame (n, t) is the reference one, or with
    ``current_frame`` the edge's current mid-line m = L t_0 + ((u_A + u_B)_1 - (u_A + u_B)_0) / 2,
    t = m / |m|, n turned from it as in the reference (a rigid rotation of both faces changes
    no separation). The forces stay the exact gradient of the edge's energy Psi = sum w psi
    by adding the frame's share, from dt = n (n.dm)/|m| and dn = -t (n.dm)/|m|: with
    Q = sum_p (T_s d_n - T_n d_s) / |m| = sum_p w d_n d_s (K_s (1 - D) - K_n (1 - D [d_n > 0])) / |m|
    (zero for an undamaged edge with K_n = K_s), the couple -Q n / 2 acts on both nodes at p = 1
    and +Q n / 2 on both at p = 0; ``couple[e]`` holds +Q n / 2. Per edge: penalties
    ``stiffness[e] = (K_n, K_s)``, law ``table[law[e]] = (t_n0, t_s0, G_I, G_II, tan phi)``
    (one or two rows: intragranular and grain boundary; tan phi = 0 is MAXS, else the
    Mohr-Coulomb shear strength t_s0 + tan phi K_n <-d_n>).

    With friction (``mu`` > 0) the damaged fraction of each point carries Coulomb friction
    (:func:`pfdem.laws.cohesive.friction_traction`, its slip kept in ``slip``):
    t_s = (1 - D) K_s d_s + D tau, Q from the same tractions, and the energy dissipated is the
    work of the tractions over the step (trapezoidal) less the change of the energy the point
    holds, (1 - D) psi_0 + K_n <-d_n>^2 / 2 + D tau^2 / (2 K_s).

    ``dn``, ``ds`` hold the previous separations on entry and the new ones on return. Points
    below initiation (:func:`pfdem.laws.cohesive.initiation_ratio` <= 1, screened without its
    divisions by :func:`pfdem.laws.cohesive.beyond_strength`) keep their damage and skip the
    softening path. Returns the energy dissipated by owned edges, sum w psi_0 dD
    (psi_0 at the mean of the old and new separations), how many edges became fully damaged
    (D = 1 at both points) in this call, and how many are fully damaged and open (d_n >= 0 at
    both points too: ready to leave the kernel); their ids are listed in ``events[0]`` and
    ``events[1]`` (each of length >= the number of listed edges). When a point's damage first starts,
    ``init_mode`` records which MAXS term reached 1: 0 tensile, 1 shear.

    An edge whose faces have separated at a point by more than ``reach`` times its length,
    |d_p| > reach L, is broken outright: its faces are too far apart for a frame built from
    them to mean anything (as a hinged edge swings open, its mid-line shortens and at last
    turns over, which would read as a full compression). Both its points take D = 1, its
    state is zeroed (d_n = d_s = slip = 0, no force, no couple), the owned edge dissipates the
    energy its points held after the last pass (the same terms as the energy held,
    :func:`cohesive_energy`) plus the work of their last tractions over this step, down to
    zero (trapezoidal: (t_old . (d_new - d_old)) / 2 w, d_new in the current frame), a point
    that never initiated records the mode of its opening (tensile where |d_n| >= |d_s|), and
    the edge is listed as fully damaged (if it was not) and as ready to leave the kernel,
    whatever the sign of its d_n.

    ``normal``, ``tangent``, ``length``, ``stiffness``, ``damage``, ``dn``, ``ds``, ``point_force`` and
    ``couple`` must be writable, C-ordered float64 arrays and ``law`` int8, as the model keeps
    them: the vectorised loop is compiled for those types only.

    The listed edges go in blocks of consecutive ids. Each block's separations and forces are
    first computed at the present damage by one vectorised loop (:func:`_elastic_edges`); the
    edges it finds beyond strength at a point that is not fully damaged, or fully damaged and
    open, are then redone one by one with the full law. A run of fewer than ``SHORT_RUN``
    consecutive edges goes edge by edge with the full law. Every value is formed by the same
    operations either way, so the results are those of an edge-by-edge pass to the bit.
    """
    dissipated = 0.0
    became_full = 0
    released = 0
    scratch = np.empty((6, EDGE_BLOCK))
    jx0, jy0, jx1, jy1, hx, hy = scratch[0], scratch[1], scratch[2], scratch[3], scratch[4], scratch[5]
    if table.shape[0] > 2:
        raise ValueError("cohesive_forces: the law table has at most two rows (intragranular, grain boundary)")
    last = table.shape[0] - 1
    strengths = (table[0, 0], table[0, 1], table[0, 4], table[last, 0], table[last, 1], table[last, 4])
    friction = mu > 0.0
    hard = np.empty(EDGE_BLOCK, np.bool_)
    flat_n, flat_t, flat_k = normal.reshape(-1), tangent.reshape(-1), stiffness.reshape(-1)
    flat_force, flat_couple = point_force.reshape(-1), couple.reshape(-1)
    n = len(active)
    i = 0
    while i < n:
        first = active[i]
        count = 1
        while i + count < n and count < EDGE_BLOCK and active[i + count] == first + count:
            count += 1
        # A run of a few edges goes edge by edge: the vectorised loop's set-up would cost more.
        blocked = count >= SHORT_RUN
        if blocked:
            _edge_jumps(u, node_a, node_b, first, count, scratch)
            _elastic_edges(np.int64(first), np.int64(count), flat_n, flat_t, length, current_frame, flat_k, law,
                           strengths, friction, damage, dn, ds, flat_force, flat_couple, jx0, jy0, jx1, jy1, hx, hy,
                           hard, reach * reach)
        for j in range(count):
            if blocked and not hard[j]:
                continue
            # The edge's full law: separations, damage, dissipation, forces (written here, not in
            # a function, which would pay reference counting for its array arguments per edge).
            e = np.uint64(first + j)
            e2 = e + e  # point 2 e
            if blocked:
                old = (jx0[j], jy0[j], jx1[j], jy1[j])  # the separations before _elastic_edges stored the new ones
            else:
                old = (dn[e2], ds[e2], dn[e2 + U1], ds[e2 + U1])
            was_full = damage[e2] >= 1.0 and damage[e2 + U1] >= 1.0
            a0, a1 = np.uint64(node_a[e, 0]), np.uint64(node_a[e, 1])
            b0, b1 = np.uint64(node_b[e, 0]), np.uint64(node_b[e, 1])
            w = 0.5 * length[e]
            kn, ks = stiffness[e, 0], stiffness[e, 1]
            reach_l2 = reach * reach * length[e] * length[e]
            gx0, gy0 = u[b0, 0] - u[a0, 0], u[b0, 1] - u[a0, 1]
            gx1, gy1 = u[b1, 0] - u[a1, 0], u[b1, 1] - u[a1, 1]
            gap0, gap1 = gx0 * gx0 + gy0 * gy0, gx1 * gx1 + gy1 * gy1
            nx, ny = normal[e, 0], normal[e, 1]
            tx, ty = tangent[e, 0], tangent[e, 1]
            inv_len = 0.0
            if current_frame:
                nx, ny, tx, ty, inv_len = _current_frame(
                    length[e], nx, ny, tx, ty, 0.5 * (u[a1, 0] + u[b1, 0] - u[a0, 0] - u[b0, 0]),
                    0.5 * (u[a1, 1] + u[b1, 1] - u[a0, 1] - u[b0, 1]))
            if gap0 > reach_l2 or gap1 > reach_l2:
                # Broken beyond its reach (see above): it lets go of what it held and leaves.
                for p in range(2):
                    k = e2 + np.uint64(p)
                    jx, jy = (gx0, gy0) if p == 0 else (gx1, gy1)
                    new_n, new_s = jx * nx + jy * ny, jx * tx + jy * ty
                    before = damage[k]
                    if before == 0.0 and init_mode[k] < 0:  # never initiated: the mode of its opening
                        init_mode[k] = 0 if abs(new_n) >= abs(new_s) else 1
                    if owned[e]:
                        old_n, old_s = old[p + p], old[p + p + 1]
                        tn_old = normal_scalar(old_n, before, kn)
                        ts_old = shear_scalar(old_s, before, ks)
                        held = 0.5 * (tn_old * old_n + ts_old * old_s)
                        if friction and before > 0.0:
                            tau_old = ks * (old_s - slip[k])
                            held += before * tau_old * tau_old / (2.0 * ks)
                            ts_old += before * tau_old
                        if tn_old != 0.0 or ts_old != 0.0:  # its traction's work over this step, down to zero
                            held += 0.5 * (tn_old * (new_n - old_n) + ts_old * (new_s - old_s))
                        dissipated += w * held
                    damage[k] = 1.0
                    dn[k] = ds[k] = slip[k] = 0.0
                    point_force[k, 0] = point_force[k, 1] = 0.0
                couple[e, 0] = couple[e, 1] = 0.0
                if not was_full:
                    events[0, became_full] = e
                    became_full += 1
                events[1, released] = e
                released += 1
                continue
            row = law[e]
            tn0, ts0, gI, gII, tan_phi = table[row, 0], table[row, 1], table[row, 2], table[row, 3], table[row, 4]
            full = True
            opened = True
            q = 0.0
            for p in range(2):
                k = e2 + np.uint64(p)
                a, b = (a0, b0) if p == 0 else (a1, b1)
                jx = u[b, 0] - u[a, 0]
                jy = u[b, 1] - u[a, 1]
                new_n = jx * nx + jy * ny
                new_s = jx * tx + jy * ty
                before = damage[k]
                after = before
                ts_p = shear_strength(new_n, kn, ts0, tan_phi)  # t_s0 itself for MAXS (tan phi = 0)
                # The ratio's divisions only where the division-free test says it may exceed 1.
                ratio = initiation_ratio(new_n, new_s, kn, ks, tn0, ts_p) if beyond_strength(
                    new_n, new_s, kn, ks, tn0, ts_p) else 0.0
                if ratio > 1.0:
                    after = damage_from_ratio(new_n, new_s, ratio, before, kn, ks, gI, gII)
                    if before == 0.0 and after > 0.0:
                        init_mode[k] = 0 if kn * max(new_n, 0.0) / tn0 >= ks * abs(new_s) / ts_p else 1
                if friction and after > 0.0:
                    # The damaged fraction's Coulomb friction (the full law, written out: see above).
                    old_n, old_s = old[p + p], old[p + p + 1]
                    tau_old = ks * (old_s - slip[k])
                    tau, slip[k] = friction_traction(new_n, new_s, slip[k], kn, ks, mu)
                    tn_new = normal_scalar(new_n, after, kn)
                    ts_new = shear_scalar(new_s, after, ks) + after * tau
                    if owned[e]:
                        tn_old = normal_scalar(old_n, before, kn)
                        ts_old = shear_scalar(old_s, before, ks) + before * tau_old
                        held_old = 0.5 * (tn_old * old_n + shear_scalar(old_s, before, ks) * old_s) + (
                            before * tau_old * tau_old / (2.0 * ks))
                        held_new = 0.5 * (tn_new * new_n + shear_scalar(new_s, after, ks) * new_s) + (
                            after * tau * tau / (2.0 * ks))
                        work = 0.5 * ((tn_old + tn_new) * (new_n - old_n) + (ts_old + ts_new) * (new_s - old_s))
                        dissipated += w * (work - (held_new - held_old))
                    damage[k] = after
                    dn[k], ds[k] = new_n, new_s
                    full = full and after >= 1.0
                    opened = opened and new_n >= 0.0
                    point_force[k, 0] = w * (tn_new * nx + ts_new * tx)
                    point_force[k, 1] = w * (tn_new * ny + ts_new * ty)
                    if current_frame:
                        q += w * (ts_new * new_n - tn_new * new_s)
                    continue
                if ratio > 1.0:
                    if after > before:
                        if owned[e]:
                            old_n = max(old[p + p], 0.0)
                            old_s = old[p + p + 1]
                            cur_n = max(new_n, 0.0)
                            psi0 = 0.25 * (kn * (old_n * old_n + cur_n * cur_n) + ks * (old_s * old_s + new_s * new_s))
                            dissipated += w * psi0 * (after - before)
                        damage[k] = after
                dn[k], ds[k] = new_n, new_s
                full = full and after >= 1.0
                opened = opened and new_n >= 0.0
                point_force[k, 0], point_force[k, 1] = _point_force(new_n, new_s, after, kn, ks, w, nx, ny, tx, ty)
                if current_frame:
                    q += _couple_share(new_n, new_s, after, kn, ks, w)
            q *= 0.5 * inv_len
            couple[e, 0] = q * nx
            couple[e, 1] = q * ny
            if full and not was_full:
                events[0, became_full] = e
                became_full += 1
            if full and opened:
                events[1, released] = e
                released += 1
        i += count
    return dissipated, became_full, released


@njit(**FAST)
def spring_rows(edges: np.ndarray, node_a: np.ndarray, node_b: np.ndarray, normal: np.ndarray, tangent: np.ndarray,
                length: np.ndarray, stiffness: np.ndarray, springs: np.ndarray) -> None:
    """The Gershgorin row sums of each listed cohesive edge's two point springs
    k = w (K_n n n^T + K_s t t^T) between its A and B nodes (row sum 2 |k| on each), w = L / 2,
    added to ``springs`` (nnodes, 2). A node has at most two points, so its entry is the same
    whatever the order of the edges."""
    for e in edges:
        nx, ny, tx, ty = normal[e, 0], normal[e, 1], tangent[e, 0], tangent[e, 1]
        w = 0.5 * length[e]
        kn, ks = stiffness[e, 0], stiffness[e, 1]
        kxx = w * (kn * nx * nx + ks * tx * tx)
        kxy = w * (kn * nx * ny + ks * tx * ty)
        kyy = w * (kn * ny * ny + ks * ty * ty)
        rx = 2.0 * (abs(kxx) + abs(kxy))
        ry = 2.0 * (abs(kxy) + abs(kyy))
        for p in range(2):
            for n in (node_a[e, p], node_b[e, p]):
                springs[n, 0] += rx
                springs[n, 1] += ry
