"""Compiled (numba) time-stepping kernels: a pass over the cohesive edges, then one over the cells.

They compute exactly the equations of :mod:`pfdem.laws` (the co-rotational CST of
``laws.elasticity``, whose numpy form the tests compare them with, and the cohesive law
itself, whose scalar functions they inline). With a node per cell corner (intrinsic
cohesive edges), the edge pass leaves each integration point's force in a per-point
array, and the cell pass assigns every node its bulk force plus the forces of its (at
most two) integration points, read through a fixed per-node slot table. No force is
scattered, so the passes can run over the edges and cells in any order (and over any
subset, the active set), while each node still sums the same terms in the same order on
any number of ranks: results agree to the last bit.
"""

from __future__ import annotations

import math

import llvmlite.binding as llvm
import numpy as np
from numba import njit

from pfdem.laws.cohesive import beyond_strength, damage_from_ratio, initiation_ratio, normal_scalar, shear_scalar
from pfdem.laws.contact import barycentric, counterclockwise, friction_force, pair_geometry


#: Compiled as numpy does (no ZeroDivisionError checks): every division in these kernels is by
#: a quantity that the setup keeps nonzero (areas, lengths, strengths, masses).
FAST = dict(cache=True, error_model="numpy")

# The time loop's passes index with unsigned integers (np.uint64): numba then leaves out the
# negative-index wrap-around of every array access, about 9 % of each pass (measured). Mixed
# signed and unsigned arithmetic would turn into floats in numba, hence ``e + e`` and
# ``U1 = np.uint64(1)`` rather than ``2 * e + 1``.
U1 = np.uint64(1)
U2 = np.uint64(2)



def vectorised(signature):
    """``njit(signature)`` compiled now, with LLVM allowed more run-time checks of a loop's index
    arithmetic than its default 16 (the 2 e + 1, 4 e + 3 of interleaved arrays need more; LLVM
    has had the option since 3.7), and the default restored at once, so that no other loop of
    the process is compiled differently."""
    def compile_now(fn):
        llvm.set_option("", "-vectorize-scev-check-threshold=128")
        try:
            return njit(signature, **FAST)(fn)
        finally:
            llvm.set_option("", "-vectorize-scev-check-threshold=16")
    return compile_now


@njit(inline="always", **FAST)
def biot_strain(h00, h01, h10, h11, corotational):
    """The strain of a CST and its rotation (cos, sin) from its displacement gradient
    H = sum_i u_i (x) grad N_i, as [e_xx, e_yy, g_xy].

    Co-rotational: F = I + H, R(theta) its polar rotation with cos theta = a / r,
    sin theta = b / r (a = F_00 + F_11, b = F_10 - F_01, r = sqrt(a^2 + b^2)), Biot strain
    e = R^T F - I: zero under any rigid rotation, the small strain for small ones. Written in
    H, with cos theta - 1 = -b^2 / ((a + r) r), so that no reference position enters and
    H = 0 gives e = 0 exactly (a cell at rest is at rest to the last bit, which the active
    set relies on); past a quarter turn (a <= 0) cos theta - 1 is formed directly, where it
    does not cancel. Otherwise the small strain e = sym(H) and no rotation.
    """
    if corotational:
        a = 2.0 + h00 + h11
        b = h10 - h01
        r = math.sqrt(a * a + b * b)
        cs, sn = a / r, b / r
        cm1 = -b * b / ((a + r) * r) if a > 0.0 else cs - 1.0
        return cs, sn, cm1 + cs * h00 + sn * h10, cm1 + cs * h11 - sn * h01, cs * (h01 + h10) + sn * (h11 - h00)
    return 1.0, 0.0, h00, h11, h01 + h10


@njit(inline="always", **FAST)
def hooke(exx, eyy, gxy, lam, mu):
    """Plane-strain stress [s_xx, s_yy, s_xy] of the strain [e_xx, e_yy, g_xy]."""
    m2 = lam + 2.0 * mu
    return m2 * exx + lam * eyy, lam * exx + m2 * eyy, mu * gxy


@njit(inline="always", **FAST)
def first_piola(h00, h01, h10, h11, lam, mu, corotational):
    """First Piola stress P = R s of a CST, s = D e of its :func:`biot_strain` (the stress
    whose work is the strain energy of e for an isotropic law)."""
    cs, sn, exx, eyy, gxy = biot_strain(h00, h01, h10, h11, corotational)
    sxx, syy, sxy = hooke(exx, eyy, gxy, lam, mu)
    return cs * sxx - sn * sxy, cs * sxy - sn * syy, sn * sxx + cs * sxy, sn * sxy + cs * syy


@njit(**FAST)
def strain_energy(u, cell_nodes, cells, grad, area, lam, mu, corotational):
    """U = sum over the listed cells of A s:e / 2, with the strain of :func:`biot_strain`."""
    total = 0.0
    for c in cells:
        h00, h01, h10, h11 = _gradient(u, cell_nodes[c, 0], cell_nodes[c, 1], cell_nodes[c, 2], grad[c])
        _, _, exx, eyy, gxy = biot_strain(h00, h01, h10, h11, corotational)
        sxx, syy, sxy = hooke(exx, eyy, gxy, lam[c], mu[c])
        total += 0.5 * area[c] * (sxx * exx + syy * eyy + sxy * gxy)
    return total


@njit(**FAST)
def cohesive_energy(dn, ds, damage, stiffness, length, owned):
    """Elastic energy held by the owned edges' springs: sum over their points of
    (t_n d_n + t_s d_s) / 2 * w, w = L / 2 (:func:`pfdem.laws.cohesive.stored_energy`)."""
    total = 0.0
    for e in range(len(owned)):
        if owned[e]:
            kn, ks, w = stiffness[e, 0], stiffness[e, 1], 0.5 * length[e]
            for k in range(2 * e, 2 * e + 2):
                tn = normal_scalar(dn[k], damage[k], kn)
                ts = shear_scalar(ds[k], damage[k], ks)
                total += 0.5 * (tn * dn[k] + ts * ds[k]) * w
    return total


@njit(inline="always", **FAST)
def _gradient(u, n0, n1, n2, g):
    """H = sum_i u_i (x) grad N_i of one cell with nodes n0, n1, n2 and (3, 2) gradients g."""
    h00 = h01 = h10 = h11 = 0.0
    for i, n in enumerate((n0, n1, n2)):
        h00 += u[n, 0] * g[i, 0]
        h01 += u[n, 0] * g[i, 1]
        h10 += u[n, 1] * g[i, 0]
        h11 += u[n, 1] * g[i, 1]
    return h00, h01, h10, h11


@njit(inline="always", **FAST)
def _resisting(a, p00, p01, p10, p11, g, i):
    """A P grad N_i: the force a cell of area a and first Piola stress P exerts against node i."""
    return a * (p00 * g[i, 0] + p01 * g[i, 1]), a * (p10 * g[i, 0] + p11 * g[i, 1])


@njit(**FAST)
def bulk_forces(u, cell_nodes, cells, grad, area, lam, mu, corotational, f):
    """f_i -= A P grad N_i for each listed cell (CST, plane strain, P from :func:`first_piola`),
    scattered into f: the kernel of a mesh whose cells share nodes (``interfaces.model = "none"``)
    and of the damping forces K v (``corotational`` False)."""
    for c in cells:
        h00, h01, h10, h11 = _gradient(u, cell_nodes[c, 0], cell_nodes[c, 1], cell_nodes[c, 2], grad[c])
        p00, p01, p10, p11 = first_piola(h00, h01, h10, h11, lam[c], mu[c], corotational)
        for i in range(3):
            n = cell_nodes[c, i]
            rx, ry = _resisting(area[c], p00, p01, p10, p11, grad[c], i)
            f[n, 0] -= rx
            f[n, 1] -= ry


@njit(inline="always", **FAST)
def _edge_share(n, slot, side, point_force, couple):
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


@njit(**FAST)
def cell_forces(u, cells, grad, area, lam, mu, corotational, slot, side, point_force, couple, f):
    """Internal force of every node of the listed cells of a mesh with a node per cell corner
    (node 3c + i): f = -A P grad N_i (the bulk, :func:`first_piola`) plus the forces of its
    cohesive integration points (:func:`cohesive_forces` leaves them per point). Each node
    belongs to one cell, so f is assigned, not accumulated: no zeroing, no scatter."""
    for j in range(len(cells)):
        c = np.uint64(cells[j])
        base = c + c + c
        h00, h01, h10, h11 = _gradient(u, base, base + U1, base + U2, grad[c])
        p00, p01, p10, p11 = first_piola(h00, h01, h10, h11, lam[c], mu[c], corotational)
        for i in range(3):
            n = base + np.uint64(i)
            cx, cy = _edge_share(n, slot, side, point_force, couple)
            rx, ry = _resisting(area[c], p00, p01, p10, p11, grad[c], i)
            f[n, 0] = cx - rx
            f[n, 1] = cy - ry


@njit(**FAST)
def cell_step(u, v_half, v_now, inv_mass, cells, grad, area, lam, mu, corotational, slot, side, point_force,
              couple, has_extra, extra, dt, write_v, drift):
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
        h00, h01, h10, h11 = _gradient(u, base, base + U1, base + U2, grad[c])
        p00, p01, p10, p11 = first_piola(h00, h01, h10, h11, lam[c], mu[c], corotational)
        flagged = has_extra[c]
        for i in range(3):
            n = base + np.uint64(i)
            cx, cy = _edge_share(n, slot, side, point_force, couple)
            rx, ry = _resisting(area[c], p00, p01, p10, p11, grad[c], i)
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
def gather_edge_forces(nodes, slot, side, point_force, couple, f):
    """f_n += the cohesive force on each listed node (:func:`_edge_share`)."""
    for n in nodes:
        cx, cy = _edge_share(n, slot, side, point_force, couple)
        f[n, 0] += cx
        f[n, 1] += cy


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


@vectorised(f"void(int64, int64, {_F8}, {_F8}, {_F8}, boolean, {_F8}, int8[::1], UniTuple(float64, 4), {_F8}, "
            f"{_F8}, {_F8}, {_F8}, {_F8}, {', '.join([_F8] * 6)}, boolean[::1])")
def _elastic_edges(first, count, normal, tangent, length, current_frame, stiffness, law, strengths, damage, dn, ds,
                   point_force, couple, jx0, jy0, jx1, jy1, hx, hy, hard):
    """The forces and separations of :func:`cohesive_forces` for edges first .. first + count - 1
    at their present damage, from their :func:`_edge_jumps` (jx0 .. hy). On return jx0, jy0,
    jx1, jy1 hold the previous separations (d_n, d_s at points 0 and 1) and ``hard[j]`` says
    whether the edge needs the damage path: beyond strength at a point
    (:func:`pfdem.laws.cohesive.beyond_strength`) or fully damaged. ``strengths`` are the
    (t_n0, t_s0) of law rows 0 and 1 (of a table of one or two rows), picked by ``law[e]`` (a read from the table through
    law[e] would stop the vectorisation: its bounds are unknown). ``normal``, ``tangent``,
    ``stiffness``, ``point_force`` and ``couple`` are flat (C-order) views: one straight loop
    over unit- and fixed-stride arrays, which the compiler vectorises."""
    tn0_a, ts0_a, tn0_b, ts0_b = strengths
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
        hard[jj] = (kn * max(n0, 0.0) > tn0) | (kn * max(n1, 0.0) > tn0) | (ks * abs(s0) > ts0) | (
            ks * abs(s1) > ts0) | ((d0 >= 1.0) & (d1 >= 1.0))


@njit(**FAST)
def cohesive_forces(u, active, node_a, node_b, normal, tangent, length, current_frame, stiffness, law, table,
                    damage, dn, ds, owned, init_mode, point_force, couple, events):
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
    ``stiffness[e] = (K_n, K_s)``, law ``table[law[e]] = (t_n0, t_s0, G_I, G_II)`` (one or two
    rows: intragranular and grain boundary).

    ``dn``, ``ds`` hold the previous separations on entry and the new ones on return. Points
    below initiation (:func:`pfdem.laws.cohesive.initiation_ratio` <= 1, screened without its
    divisions by :func:`pfdem.laws.cohesive.beyond_strength`) keep their damage and skip the
    softening path. Returns the energy dissipated by owned edges, sum w psi_0 dD
    (psi_0 at the mean of the old and new separations), how many edges became fully damaged
    (D = 1 at both points) in this call, and how many are fully damaged and open (d_n >= 0 at
    both points too: ready to leave the kernel); their ids are listed in ``events[0]`` and
    ``events[1]`` (each of length >= the number of listed edges). When a point's damage first starts,
    ``init_mode`` records which MAXS term reached 1: 0 tensile, 1 shear.

    ``normal``, ``tangent``, ``length``, ``stiffness``, ``damage``, ``dn``, ``ds``, ``point_force`` and
    ``couple`` must be writable, C-ordered float64 arrays and ``law`` int8, as the model keeps
    them: the vectorised loop is compiled for those types only.

    The listed edges go in blocks of consecutive ids. Each block's separations and forces are
    first computed at the present damage by one vectorised loop (:func:`_elastic_edges`); the
    edges it finds beyond strength at a point, or fully damaged, are then redone one by one
    with the full law. A run of fewer than ``SHORT_RUN`` consecutive edges goes edge by edge
    with the full law. Every value is formed by the same operations either way, so the
    results are those of an edge-by-edge pass to the bit.
    """
    dissipated = 0.0
    became_full = 0
    released = 0
    scratch = np.empty((6, EDGE_BLOCK))
    jx0, jy0, jx1, jy1, hx, hy = scratch[0], scratch[1], scratch[2], scratch[3], scratch[4], scratch[5]
    if table.shape[0] > 2:
        raise ValueError("cohesive_forces: the law table has at most two rows (intragranular, grain boundary)")
    last = table.shape[0] - 1
    strengths = (table[0, 0], table[0, 1], table[last, 0], table[last, 1])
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
                           strengths, damage, dn, ds, flat_force, flat_couple, jx0, jy0, jx1, jy1, hx, hy, hard)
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
            nx, ny = normal[e, 0], normal[e, 1]
            tx, ty = tangent[e, 0], tangent[e, 1]
            w = 0.5 * length[e]
            inv_len = 0.0
            if current_frame:
                nx, ny, tx, ty, inv_len = _current_frame(
                    length[e], nx, ny, tx, ty, 0.5 * (u[a1, 0] + u[b1, 0] - u[a0, 0] - u[b0, 0]),
                    0.5 * (u[a1, 1] + u[b1, 1] - u[a0, 1] - u[b0, 1]))
            kn, ks = stiffness[e, 0], stiffness[e, 1]
            row = law[e]
            tn0, ts0, gI, gII = table[row, 0], table[row, 1], table[row, 2], table[row, 3]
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
                # The ratio's divisions only where the division-free test says it may exceed 1.
                ratio = initiation_ratio(new_n, new_s, kn, ks, tn0, ts0) if beyond_strength(
                    new_n, new_s, kn, ks, tn0, ts0) else 0.0
                if ratio > 1.0:
                    after = damage_from_ratio(new_n, new_s, ratio, before, kn, ks, gI, gII)
                    if before == 0.0 and after > 0.0:
                        init_mode[k] = 0 if kn * max(new_n, 0.0) / tn0 >= ks * abs(new_s) / ts0 else 1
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


@njit(inline="always", **FAST)
def _clearance(gap, reach, slack):
    """The clearance of a pair found apart by ``gap`` when its cells had moved ``reach``:
    g - r - slack, the moves the two cells may add before they can touch; raised to 0 when they
    had not moved at all (r = 0), so that the pair waits while they still have not."""
    c = gap - reach - slack
    return max(c, 0.0) if reach == 0.0 else c


@njit(**FAST)
def contact_forces(u, X, du, pair_a, pair_b, pair_bond, bond_active, pair_kappa, cell_nodes, advanced, counted,
                   trusted, mass, mu, dt, moved, clearance, slack, f):
    """Overlap-area penalty contact between triangles (the equations of
    :mod:`pfdem.laws.contact`): each candidate pair of cells not joined by a cohesive edge
    still in the cohesive kernel (``pair_bond``) has the energy W = kappa A^2 / 2 of its
    overlap area A, and its nodes get the exact gradient f_i = -kappa A dA/dx_i (the six
    forces sum to zero with zero moment about any point, to round-off). Friction opposes
    the two triangles' relative slip at the overlap's centroid, along the tangent of the
    normal force. Forces go to advanced nodes only.

    Pairs known to be apart are skipped. ``moved[c]`` is how far cell c's nodes have moved
    at most since a fixed reference (the candidate list's build). A pair found apart by a
    gap g (a lower bound on the distance between its triangles: the boxes' gap, or the
    separating side's, :func:`pfdem.laws.contact.pair_geometry`) while its cells had moved
    r = moved[a] + moved[b] keeps ``clearance[q] = g - r - slack``. Later, a node has moved at
    most moved[c] + its moved at the check from where it was then, so while
    moved[a] + moved[b] < clearance[q] the triangles are still more than ``slack`` apart: the
    pair would be rejected again, and it is not evaluated (the results are the same to the
    last bit). ``slack`` covers the rounding of the positions and the moves. A pair rejected
    while neither cell had moved (r = 0: cells at rest, or touching at a shared corner) keeps
    a clearance of at least 0, and is skipped while they still have not moved: its nodes
    are where they were, and the test would give the same answer (:func:`_clearance`).

    Returns the penalty energy and the friction dissipation of the counted pairs, how many
    overlapping pairs are not ``trusted`` (their other owner does not hold both cells: a
    partition error), how many pairs were tested (not joined by a bond still in the kernel,
    and not skipped) and how many were skipped as apart."""
    potential = 0.0
    dissipated = 0.0
    untrusted = 0
    tested = 0
    skipped = 0
    grad = np.empty((6, 2))
    cen = np.zeros(2)
    acc = np.empty(3)
    fx = np.empty(6)  # the pair's forces on its six nodes, set in full for every overlapping pair
    fy = np.empty(6)
    nodes = np.empty(6, np.uint64)  # unsigned: no negative-index wrap-around in the accesses
    for q in range(pair_a.shape[0]):
        if pair_bond[q] >= 0 and bond_active[pair_bond[q]]:
            continue
        ca, cb = np.uint64(pair_a[q]), np.uint64(pair_b[q])
        reach = moved[ca] + moved[cb]
        if reach < clearance[q] or (reach == 0.0 and clearance[q] == 0.0):
            skipped += 1
            continue
        tested += 1
        for i in range(3):
            nodes[i] = cell_nodes[ca, i]
            nodes[3 + i] = cell_nodes[cb, i]
        n0, n1, n2, n3, n4, n5 = nodes[0], nodes[1], nodes[2], nodes[3], nodes[4], nodes[5]
        a0x, a0y = X[n0, 0] + u[n0, 0], X[n0, 1] + u[n0, 1]
        a1x, a1y = X[n1, 0] + u[n1, 0], X[n1, 1] + u[n1, 1]
        a2x, a2y = X[n2, 0] + u[n2, 0], X[n2, 1] + u[n2, 1]
        b0x, b0y = X[n3, 0] + u[n3, 0], X[n3, 1] + u[n3, 1]
        b1x, b1y = X[n4, 0] + u[n4, 0], X[n4, 1] + u[n4, 1]
        b2x, b2y = X[n5, 0] + u[n5, 0], X[n5, 1] + u[n5, 1]
        ax0, ax1 = min(a0x, a1x, a2x), max(a0x, a1x, a2x)
        ay0, ay1 = min(a0y, a1y, a2y), max(a0y, a1y, a2y)
        bx0, bx1 = min(b0x, b1x, b2x), max(b0x, b1x, b2x)
        by0, by1 = min(b0y, b1y, b2y), max(b0y, b1y, b2y)
        if ax1 <= bx0 or bx1 <= ax0 or ay1 <= by0 or by1 <= ay0:
            clearance[q] = _clearance(max(bx0 - ax1, ax0 - bx1, by0 - ay1, ay0 - by1), reach, slack)
            continue
        gap, area = pair_geometry(a0x, a0y, a1x, a1y, a2x, a2y, b0x, b0y, b1x, b1y, b2x, b2y, grad, cen, acc)
        if gap >= 0.0:
            # The side's gap bounds the distance only if both cells are ccw (not inverted).
            ccw = counterclockwise(a0x, a0y, a1x, a1y, a2x, a2y) and counterclockwise(b0x, b0y, b1x, b1y, b2x, b2y)
            clearance[q] = _clearance(gap, reach, slack) if ccw else -np.inf
            continue
        if area <= 0.0:
            clearance[q] = _clearance(0.0, reach, slack)
            continue
        if not trusted[q]:
            untrusted += 1
            continue
        kappa = pair_kappa[q]
        scale = -kappa * area
        fnx = fny = 0.0  # normal force on triangle a
        for i in range(3):
            fnx += scale * grad[i, 0]
            fny += scale * grad[i, 1]
        for i in range(6):
            fx[i] = scale * grad[i, 0]
            fy[i] = scale * grad[i, 1]
        if mu > 0.0:
            fn = math.sqrt(fnx * fnx + fny * fny)
            if fn > 0.0:
                tx, ty = -fny / fn, fnx / fn
                wa = barycentric(a0x, a0y, a1x, a1y, a2x, a2y, cen[0], cen[1])
                wb = barycentric(b0x, b0y, b1x, b1y, b2x, b2y, cen[0], cen[1])
                slip = 0.0
                inv = 0.0
                for i in range(3):
                    slip += wa[i] * (tx * du[nodes[i], 0] + ty * du[nodes[i], 1])
                    slip -= wb[i] * (tx * du[nodes[3 + i], 0] + ty * du[nodes[3 + i], 1])
                    inv += wa[i] * wa[i] / mass[nodes[i]] + wb[i] * wb[i] / mass[nodes[3 + i]]
                force = friction_force(fn, slip / dt, mu, 1.0 / inv, dt)
                for i in range(3):
                    fx[i] -= wa[i] * force * tx
                    fy[i] -= wa[i] * force * ty
                    fx[3 + i] += wb[i] * force * tx
                    fy[3 + i] += wb[i] * force * ty
                if counted[q]:
                    dissipated += force * slip
        for i in range(6):
            if advanced[nodes[i]]:
                f[nodes[i], 0] += fx[i]
                f[nodes[i], 1] += fy[i]
        if counted[q]:
            potential += 0.5 * kappa * area * area
    return potential, dissipated, untrusted, tested, skipped


def warm_up() -> None:
    """Compile (or load from the cache) the kernels that first run inside the time loop (damping,
    contact) on a tiny problem; the force kernels first run at step 0, before the loop's clock."""
    u = np.zeros((6, 2))
    f = np.zeros((6, 2))
    nodes = np.arange(6).reshape(2, 3)
    grad = np.ones((2, 3, 2))
    one = np.ones(2)
    bulk_forces(u, nodes, np.arange(2), grad, one, one, one, False, f)
    none = np.zeros(0, np.int64)
    contact_forces(u, np.arange(12.0).reshape(6, 2), u, none, none, none, np.ones(0, np.bool_), np.ones(0), nodes,
                   np.ones(6, np.bool_), np.ones(0, np.bool_), np.ones(0, np.bool_), np.ones(6), 0.5, 1.0,
                   np.zeros(2), np.zeros(0), 0.0, f)


@njit(**FAST)
def select(index, mask):
    """index[mask[index]] in one pass."""
    out = np.empty(len(index), index.dtype)
    k = 0
    for i in index:
        if mask[i]:
            out[k] = i
            k += 1
    return out[:k]


@njit(**FAST)
def splice(a, pos, values):
    """np.insert(a, pos, values) for a 1-D array and non-decreasing positions in [0, len(a)]
    (not checked; the callers' come from np.searchsorted of sorted keys): values[j] goes
    before a[pos[j]] (after the end for pos[j] = len(a)). The runs of a between the positions
    are block copies, so a long array with a few insertions costs about one memory copy."""
    out = np.empty(len(a) + len(values), a.dtype)
    i = k = 0
    for j in range(len(values)):
        p = pos[j]
        out[k:k + p - i] = a[i:p]
        k += p - i
        i = p
        out[k] = values[j]
        k += 1
    out[k:] = a[i:]
    return out


@njit(**FAST)
def merge_sorted(a, a_key, b, b_key):
    """Merge two lists ordered by their keys (a_key, b_key ascending) into one, with its keys;
    on equal keys b's entries come first. Each b entry is placed by binary search in a_key and
    the runs of a between them are block copies (b is the short list: what joins a long one)."""
    pos = np.searchsorted(a_key, b_key)  # before the first a entry with a key >= its own
    return splice(a, pos, b), splice(a_key, pos, b_key)


@njit(**FAST)
def stiffness_rows(cells, cell_nodes, grad, area, lam, mu, edges, node_a, node_b, normal, tangent, length,
                   stiffness, rows, springs):
    """The Gershgorin row sums sum_j |K_ij| per node and direction, without temporary per-cell
    matrices: added to ``rows`` (nnodes, 2), those of each listed cell's CST stiffness
    K_e = A B^T D B (plane strain, cells in the given order); added to ``springs``, those of
    each listed cohesive edge's two point springs k = w (K_n n n^T + K_s t t^T) between its A
    and B nodes (row sum 2 |k| on each), w = L / 2. A node has at most two points, so its
    ``springs`` entry is the same whatever the order of the edges."""
    bm = np.zeros((3, 6))
    for c in cells:
        for i in range(3):
            bm[0, 2 * i] = grad[c, i, 0]
            bm[1, 2 * i + 1] = grad[c, i, 1]
            bm[2, 2 * i] = grad[c, i, 1]
            bm[2, 2 * i + 1] = grad[c, i, 0]
        m2 = lam[c] + 2.0 * mu[c]
        for r in range(6):
            # (D B)[:, r] for the plane-strain D
            d0 = m2 * bm[0, r] + lam[c] * bm[1, r]
            d1 = lam[c] * bm[0, r] + m2 * bm[1, r]
            d2 = mu[c] * bm[2, r]
            total = 0.0
            for q in range(6):
                total += abs(area[c] * (bm[0, q] * d0 + bm[1, q] * d1 + bm[2, q] * d2))
            rows[cell_nodes[c, r // 2], r % 2] += total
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


@njit(**FAST)
def corner_nodes(cells):
    """The nodes 3c, 3c + 1, 3c + 2 of the given cells (a node per cell corner)."""
    out = np.empty(3 * len(cells), cells.dtype)
    for i in range(len(cells)):
        for k in range(3):
            out[3 * i + k] = 3 * cells[i] + k
    return out


@njit(**FAST)
def drift(nodes, u, v_half, du, dt):
    """du = dt v_{n+1/2},  u_{n+1} = u_n + du  on the advanced nodes."""
    for i in nodes:
        for d in range(2):
            du[i, d] = dt * v_half[i, d]
            u[i, d] += du[i, d]


@njit(**FAST)
def kick(nodes, f, inv_mass, v_half, v_now, dt):
    """a = f / m,  v_{n+1} = v_{n+1/2} + dt/2 a,  v_{n+3/2} = v_{n+1/2} + dt a  (f: every force on the node)."""
    for i in nodes:
        for d in range(2):
            a = f[i, d] * inv_mass[i]
            v_now[i, d] = v_half[i, d] + 0.5 * dt * a
            v_half[i, d] += dt * a


@njit(**FAST)
def wall_work(hole_nodes, counted, ext_old, ext, du):
    """The external work of one step on the wall, sum (F_n + F_{n+1})/2 . du over the counted
    (edge, node) entries, F the per-edge nodal forces of :func:`wall_pressure`."""
    work = 0.0
    for e in range(hole_nodes.shape[0]):
        for j in range(2):
            if counted[e, j]:
                n = hole_nodes[e, j]
                work += 0.5 * ((ext_old[e, j, 0] + ext[e, j, 0]) * du[n, 0] + (ext_old[e, j, 1] + ext[e, j, 1]) * du[n, 1])
    return work


@njit(**FAST)
def hole_area_units(u, X, hole_nodes, counted, cx, cy, unit):
    """The borehole area in integer units of ``unit``: sum over counted wall edges a->b of
    round(-1/2 (x_a y_b - x_b y_a) / unit), coordinates about the centre (an exact sum)."""
    total = 0
    for e in range(hole_nodes.shape[0]):
        if not counted[e]:
            continue
        a, b = hole_nodes[e, 0], hole_nodes[e, 1]
        xa, ya = X[a, 0] + u[a, 0] - cx, X[a, 1] + u[a, 1] - cy
        xb, yb = X[b, 0] + u[b, 0] - cx, X[b, 1] + u[b, 1] - cy
        total += np.int64(np.rint(-0.5 * (xa * yb - xb * ya) / unit))
    return total


@njit(**FAST)
def wall_pressure(u, X, hole_nodes, p, f, ext):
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
