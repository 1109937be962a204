"""Extrinsic cohesive edges: the initiation check on the intact edges, the forces of the inserted
ones (:mod:`pfdem.laws.extrinsic`), their energy, and the vertex groups that make the corners
of a vertex one node until a cut separates them.

The point forces land in the same per-point arrays as the intrinsic law's, so the cell pass
(:func:`pfdem.solver.kernels.integrate.cell_forces`) reads them through the same slots.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pfdem.laws import extrinsic as law
from pfdem.laws.cohesive import friction_traction
from pfdem.solver.kernels.arrays import FAST, U1, U2
from pfdem.solver.kernels.bulk import first_piola, gradient
from pfdem.solver.kernels.cohesive import _current_frame


@njit(**FAST)
def cell_stresses(u: np.ndarray, cells: np.ndarray, grad: np.ndarray, lam: np.ndarray, mu: np.ndarray,
                  corotational: bool, stress: np.ndarray) -> None:
    """stress[c] = (P_00, P_01, P_10, P_11), the first Piola stress of each listed cell (node 3c + i)."""
    for c in cells:
        cu = np.uint64(c)
        base = cu + cu + cu
        h00, h01, h10, h11 = gradient(u, base, base + U1, base + U2, grad[c])
        p = first_piola(h00, h01, h10, h11, lam[c], mu[c], corotational)
        stress[c, 0], stress[c, 1], stress[c, 2], stress[c, 3] = p


@njit(**FAST)
def initiation(u: np.ndarray, intact: np.ndarray, cells: np.ndarray, node_a: np.ndarray, node_b: np.ndarray,
               normal: np.ndarray, tangent: np.ndarray, length: np.ndarray, current_frame: bool, stress: np.ndarray,
               law_row: np.ndarray, table: np.ndarray, found: np.ndarray, traction: np.ndarray) -> int:
    """The intact edges whose recovered traction reaches the strength.

    The nominal traction on edge e is T = (P_a + P_b) / 2 N_0, the mean first Piola stress of its
    two cells on its reference normal (force per reference length, as the intrinsic law's);
    t_n = T.n, t_s = T.t in its current frame (:func:`pfdem.solver.kernels.cohesive._current_frame`,
    or the reference one). Where r = :func:`pfdem.laws.extrinsic.insertion_ratio` > 1 with the
    kind's row (t_n0, t_s0, G_I, G_II, tan phi) of ``table``, the edge is listed in ``found`` and
    ``traction`` holds (t_n, t_s, r, mode: 0 tensile, 1 shear, the term that reached r, and the two
    cells' disagreement |(P_a - P_b) N_0| / |T|, how far apart the two constant stresses are).
    Returns how many."""
    count = 0
    for e in intact:
        a, b = cells[e, 0], cells[e, 1]
        nx0, ny0 = normal[e, 0], normal[e, 1]
        p00 = 0.5 * (stress[a, 0] + stress[b, 0])
        p01 = 0.5 * (stress[a, 1] + stress[b, 1])
        p10 = 0.5 * (stress[a, 2] + stress[b, 2])
        p11 = 0.5 * (stress[a, 3] + stress[b, 3])
        tx_, ty_ = p00 * nx0 + p01 * ny0, p10 * nx0 + p11 * ny0
        nx, ny, tx, ty = nx0, ny0, tangent[e, 0], tangent[e, 1]
        if current_frame:
            a0, a1, b0, b1 = node_a[e, 0], node_a[e, 1], node_b[e, 0], node_b[e, 1]
            nx, ny, tx, ty, _ = _current_frame(length[e], nx, ny, tx, ty,
                                               0.5 * (u[a1, 0] + u[b1, 0] - u[a0, 0] - u[b0, 0]),
                                               0.5 * (u[a1, 1] + u[b1, 1] - u[a0, 1] - u[b0, 1]))
        tn = tx_ * nx + ty_ * ny
        ts = tx_ * tx + ty_ * ty
        row = law_row[e]
        tn0, ts0, tan_phi = table[row, 0], table[row, 1], table[row, 4]
        r = law.insertion_ratio(tn, ts, tn0, ts0, tan_phi)
        if r > 1.0:
            found[count] = e
            traction[count, 0], traction[count, 1], traction[count, 2] = tn, ts, r
            traction[count, 3] = 0.0 if max(tn, 0.0) / tn0 >= abs(ts) / (ts0 + tan_phi * max(-tn, 0.0)) else 1.0
            dx = (stress[a, 0] - stress[b, 0]) * nx0 + (stress[a, 1] - stress[b, 1]) * ny0
            dy = (stress[a, 2] - stress[b, 2]) * nx0 + (stress[a, 3] - stress[b, 3]) * ny0
            traction[count, 4] = np.sqrt(dx * dx + dy * dy) / np.sqrt(tx_ * tx_ + ty_ * ty_)
            count += 1
    return count


@njit(**FAST)
def extrinsic_forces(u: np.ndarray, edges: np.ndarray, node_a: np.ndarray, node_b: np.ndarray, normal: np.ndarray,
                     tangent: np.ndarray, length: np.ndarray, current_frame: bool, kc: np.ndarray, beta: np.ndarray,
                     strength: np.ndarray, t0: np.ndarray, dmax: np.ndarray, damage: np.ndarray, dn: np.ndarray,
                     ds: np.ndarray, owned: np.ndarray, point_force: np.ndarray, couple: np.ndarray,
                     events: np.ndarray, reach: float, slip: np.ndarray, mu: float) -> tuple[float, int, int]:
    """Forces of the inserted edges, per integration point (p = 0, 1 at the end nodes, w = L / 2):
    d = u_B - u_A in the edge's frame (current or reference, as the intrinsic pass), the tractions
    of :func:`pfdem.laws.extrinsic.tractions` with the edge's ``strength[e] = (sigma_c, d_c)``,
    ``t0[e]`` (the traction at insertion), ``beta[e]`` and compression penalty ``kc[e]``; the
    force on A is T = w (t_n n + t_s t) (-T on B) and the frame's couple
    Q = sum_p w (t_s d_n - t_n d_s) / |m| as in :func:`pfdem.solver.kernels.cohesive.cohesive_forces`.

    With friction (``mu`` > 0, and faces that resist compression, K_c > 0) the spent fraction D of
    a closed point carries Coulomb friction, t_s += D tau with tau from
    :func:`pfdem.laws.cohesive.friction_traction` (stick stiffness K_c, slip kept in ``slip``), as
    the intrinsic law's damaged fraction does; it dissipates its work over the step
    (trapezoidal) less the change of the energy D tau^2 / (2 K_c) it holds.

    Returns the energy dissipated by owned edges, sum w sigma_c (d_max' - d_max) / 2 (capped at
    d_c), how many edges reached full failure (d_max >= d_c at both points; listed in
    ``events[0]``) and how many are fully failed and open (d_n >= 0 at both points, or parted
    beyond ``reach`` L at a point, which fails it outright, the energy it held spent: listed in
    ``events[1]``)."""
    out = 0.0
    became_full = 0
    released = 0
    for e in edges:
        friction = mu > 0.0 and kc[e] > 0.0
        eu = np.uint64(e)
        e2 = eu + eu
        was_full = damage[e2] >= 1.0 and damage[e2 + U1] >= 1.0
        a0, a1 = np.uint64(node_a[e, 0]), np.uint64(node_a[e, 1])
        b0, b1 = np.uint64(node_b[e, 0]), np.uint64(node_b[e, 1])
        w = 0.5 * length[e]
        nx, ny, tx, ty = normal[e, 0], normal[e, 1], tangent[e, 0], tangent[e, 1]
        inv_len = 0.0
        if current_frame:
            nx, ny, tx, ty, inv_len = _current_frame(
                length[e], nx, ny, tx, ty, 0.5 * (u[a1, 0] + u[b1, 0] - u[a0, 0] - u[b0, 0]),
                0.5 * (u[a1, 1] + u[b1, 1] - u[a0, 1] - u[b0, 1]))
        sc, dc, be, k = strength[e, 0], strength[e, 1], beta[e], kc[e]
        reach_l2 = reach * reach * length[e] * length[e]
        full = True
        opened = True
        far = False
        q = 0.0
        for p in range(2):
            kk = e2 + np.uint64(p)
            a, b = (a0, b0) if p == 0 else (a1, b1)
            jx, jy = u[b, 0] - u[a, 0], u[b, 1] - u[a, 1]
            far = far or jx * jx + jy * jy > reach_l2
            new_n, new_s = jx * nx + jy * ny, jx * tx + jy * ty
            tn, ts, after = law.tractions(new_n, new_s, dmax[kk], sc, dc, be, k, t0[e, 0], t0[e, 1])
            if owned[e]:
                out += w * law.dissipated(dmax[kk], after, sc, dc)
            d_new = law.damage(after, dc)
            if friction and (damage[kk] > 0.0 or d_new > 0.0):
                d_old, old_s = damage[kk], ds[kk]
                tau_old = k * (old_s - slip[kk])
                tau, slip[kk] = friction_traction(new_n, new_s, slip[kk], k, k, mu)
                ts += d_new * tau
                if owned[e]:
                    work = 0.5 * (d_old * tau_old + d_new * tau) * (new_s - old_s)
                    out += w * (work - (d_new * tau * tau - d_old * tau_old * tau_old) / (2.0 * k))
            dmax[kk] = after
            damage[kk] = d_new
            dn[kk], ds[kk] = new_n, new_s
            full = full and damage[kk] >= 1.0
            opened = opened and new_n >= 0.0
            point_force[kk, 0] = w * (tn * nx + ts * tx)
            point_force[kk, 1] = w * (tn * ny + ts * ty)
            if current_frame:
                q += w * (ts * new_n - tn * new_s)
        if far:  # parted beyond its reach: its frame means nothing; it fails outright (its held energy is spent)
            for p in range(2):
                kk = e2 + np.uint64(p)
                if owned[e]:
                    out += w * law.held(dn[kk], ds[kk], dmax[kk], sc, dc, be, k)
                    if friction and damage[kk] > 0.0:  # and the friction spring's
                        tau = k * (ds[kk] - slip[kk])
                        out += w * damage[kk] * tau * tau / (2.0 * k)
                dmax[kk] = max(dmax[kk], dc)
                damage[kk] = 1.0
                dn[kk] = ds[kk] = slip[kk] = 0.0
                point_force[kk, 0] = point_force[kk, 1] = 0.0
            couple[e, 0] = couple[e, 1] = 0.0
            if not was_full:
                events[0, became_full] = e
                became_full += 1
            events[1, released] = e
            released += 1
            continue
        q *= 0.5 * inv_len
        couple[e, 0] = q * nx
        couple[e, 1] = q * ny
        if full and not was_full:
            events[0, became_full] = e
            became_full += 1
        if full and opened:
            events[1, released] = e
            released += 1
    return out, became_full, released


@njit(**FAST)
def extrinsic_energy(edges: np.ndarray, dn: np.ndarray, ds: np.ndarray, dmax: np.ndarray, strength: np.ndarray,
                     beta: np.ndarray, kc: np.ndarray, length: np.ndarray, owned: np.ndarray, damage: np.ndarray,
                     slip: np.ndarray, mu: float) -> float:
    """Elastic energy held by the listed owned edges: sum w :func:`pfdem.laws.extrinsic.held`, and
    with friction the spent fraction's friction spring, D tau^2 / (2 K_c), tau = K_c (d_s - p)."""
    total = 0.0
    for e in edges:
        if owned[e]:
            w = 0.5 * length[e]
            for kk in range(2 * e, 2 * e + 2):
                total += w * law.held(dn[kk], ds[kk], dmax[kk], strength[e, 0], strength[e, 1], beta[e], kc[e])
                if mu > 0.0 and kc[e] > 0.0 and damage[kk] > 0.0:
                    tau = kc[e] * (ds[kk] - slip[kk])
                    total += w * damage[kk] * tau * tau / (2.0 * kc[e])
    return total


@njit(**FAST)
def group_accelerations(stars: np.ndarray, star_ptr: np.ndarray, star_node: np.ndarray, label: np.ndarray,
                        f: np.ndarray, mass: np.ndarray, advanced: np.ndarray) -> None:
    """f[n] := a_g = F_g / M_g on every advanced node n of each listed vertex star, where the group
    g of n is the set of corners of its star with its label, F_g = sum f and M_g = sum m over g
    in the star's order (its cells' serial ids: the same sums on any number of ranks), and
    a = F (1 / M) as the kick forms it. Each corner is in one star, so f is overwritten in place
    after its star has been read."""
    width = 0
    for s in stars:
        width = max(width, star_ptr[s + 1] - star_ptr[s])
    fx = np.empty(width)
    fy = np.empty(width)
    m = np.empty(width)
    for s in stars:
        lo, hi = star_ptr[s], star_ptr[s + 1]
        groups = 0
        for j in range(lo, hi):
            groups = max(groups, label[j] + 1)
        for g in range(groups):
            fx[g] = fy[g] = m[g] = 0.0
        for j in range(lo, hi):
            n, g = star_node[j], label[j]
            fx[g] += f[n, 0]
            fy[g] += f[n, 1]
            m[g] += mass[n]
        for j in range(lo, hi):
            n = star_node[j]
            if advanced[n]:
                g = label[j]
                inv = 1.0 / m[g]
                f[n, 0] = fx[g] * inv
                f[n, 1] = fy[g] * inv


@njit(**FAST)
def relabel(stars: np.ndarray, star_ptr: np.ndarray, star_cell: np.ndarray, label: np.ndarray, edge_ptr: np.ndarray,
            star_edge: np.ndarray, edge_cells: np.ndarray, welded: np.ndarray) -> None:
    """The groups of the listed vertex stars anew: the connected components of each star's cells
    through its welded (intact) edges, labelled 0, 1, ... in the order of their first cell in the
    star (union-find over the star's few cells)."""
    for s in stars:
        lo, hi = star_ptr[s], star_ptr[s + 1]
        n = hi - lo
        parent = np.arange(n)
        for i in range(edge_ptr[s], edge_ptr[s + 1]):
            e = star_edge[i]
            if not welded[e]:
                continue
            ia = ib = -1
            for j in range(n):
                c = star_cell[lo + j]
                if c == edge_cells[e, 0]:
                    ia = j
                elif c == edge_cells[e, 1]:
                    ib = j
            if ia < 0 or ib < 0:
                continue
            while parent[ia] != ia:
                ia = parent[ia]
            while parent[ib] != ib:
                ib = parent[ib]
            if ia != ib:
                parent[max(ia, ib)] = min(ia, ib)
        names = np.full(n, -1)
        k = 0
        for j in range(n):
            r = j
            while parent[r] != r:
                r = parent[r]
            if names[r] < 0:
                names[r] = k
                k += 1
            label[lo + j] = names[r]


@njit(**FAST)
def insertion_states(edges: np.ndarray, traction: np.ndarray, law_row: np.ndarray, table: np.ndarray,
                     beta: np.ndarray, t0: np.ndarray, strength: np.ndarray) -> None:
    """The law's state of newly inserted edges: t0 = s (t_n, t_s), their recovered traction
    brought back to the failure surface (:func:`pfdem.laws.extrinsic.surface_scale`), and
    (sigma_c, d_c) of :func:`pfdem.laws.extrinsic.strength_at_insertion`."""
    for i in range(len(edges)):
        e = edges[i]
        row = law_row[e]
        scale = law.surface_scale(traction[i, 0], traction[i, 1], table[row, 0], table[row, 1], table[row, 4])
        tn, ts = traction[i, 0] * scale, traction[i, 1] * scale
        t0[e, 0], t0[e, 1] = tn, ts
        strength[e, 0], strength[e, 1] = law.strength_at_insertion(tn, ts, beta[e], table[row, 2], table[row, 3])
