"""The compiled kernels compute the same forces as the numpy form of the laws."""

import types

import numpy as np
import pytest
from numba import njit

from pfdem.laws import cohesive as law
from pfdem.laws.elasticity import (
    corotational_strain,
    cst_gradients,
    cst_internal_forces,
    cst_strain,
    lame,
    plane_strain_stress,
    rotate_stress,
    strain_energy,
)
from pfdem.solver.edges import cohesive_slots
from pfdem.solver.kernels import arrays, bulk, cohesive, integrate


def random_triangles(n, seed):
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 3, 2))
    clockwise = np.cross(xy[:, 1] - xy[:, 0], xy[:, 2] - xy[:, 0]) < 0
    xy[clockwise] = xy[clockwise][:, [0, 2, 1]]
    return xy, rng


def test_linear_bulk_kernel_equals_the_numpy_cst():
    xy, rng = random_triangles(40, 3)
    area, grad = cst_gradients(xy)
    lam, mu = lame(np.full(40, 60e9), np.full(40, 0.25))
    nodes = np.arange(120).reshape(40, 3)
    u = rng.normal(size=(120, 2)) * 1e-6
    f = np.zeros((120, 2))
    bulk.bulk_forces(u, nodes, np.arange(40), grad, area, lam, mu, False, f)
    expected = -cst_internal_forces(grad, area, plane_strain_stress(cst_strain(grad, u[nodes]), lam, mu)).reshape(-1, 2)
    assert np.allclose(f, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def test_corotational_kernel_is_the_small_strain_cst_for_small_motion_and_blind_to_rotation():
    xy, rng = random_triangles(40, 5)
    X = xy.reshape(-1, 2)
    area, grad = cst_gradients(xy)
    lam, mu = lame(np.full(40, 60e9), np.full(40, 0.25))
    nodes = np.arange(120).reshape(40, 3)
    u = rng.normal(size=(120, 2)) * 1e-9
    f_lin, f_rot = np.zeros((120, 2)), np.zeros((120, 2))
    bulk.bulk_forces(u, nodes, np.arange(40), grad, area, lam, mu, False, f_lin)
    bulk.bulk_forces(u, nodes, np.arange(40), grad, area, lam, mu, True, f_rot)
    assert np.allclose(f_rot, f_lin, rtol=1e-6, atol=1e-6 * np.abs(f_lin).max())
    # A finite deformation, then rotated rigidly by 2 rad: same strain, forces turned with it.
    u = rng.normal(size=(120, 2)) * 1e-4
    f_rot = np.zeros((120, 2))
    bulk.bulk_forces(u, nodes, np.arange(40), grad, area, lam, mu, True, f_rot)
    angle = 2.0
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    x_rot = (X + u) @ rot.T
    f_big = np.zeros((120, 2))
    bulk.bulk_forces(x_rot - X, nodes, np.arange(40), grad, area, lam, mu, True, f_big)
    assert np.allclose(f_big, f_rot @ rot.T, rtol=1e-9, atol=1e-9 * np.abs(f_rot).max())
    strain, _ = corotational_strain(grad, x_rot[nodes])
    small, _ = corotational_strain(grad, (X + u)[nodes])
    assert np.allclose(strain, small, rtol=1e-9, atol=1e-15)


def test_the_stress_kernel_is_hookes_law_of_the_numpy_strain_turned_to_x_y():
    """The gauges' and frames' stress: s = D e for the small strain; R D e' R^T for the
    co-rotational strain e' and rotation R, also after a large rigid rotation (which turns
    the stress with it)."""
    xy, rng = random_triangles(40, 7)
    X = xy.reshape(-1, 2)
    area, grad = cst_gradients(xy)
    lam, mu = lame(np.full(40, 60e9), np.full(40, 0.25))
    nodes = np.arange(120).reshape(40, 3)
    cells = np.arange(40)[::-1].copy()  # any order: row k is cell cells[k]
    u = rng.normal(size=(120, 2)) * 1e-4
    small = plane_strain_stress(cst_strain(grad, u[nodes]), lam, mu)[cells]
    assert np.allclose(bulk.xy_stresses(u, nodes, cells, grad, lam, mu, False), small, rtol=1e-12,
                       atol=1e-12 * np.abs(small).max())
    for angle in (0.0, 2.0):
        rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        x = (X + u) @ rot.T
        strain, theta = corotational_strain(grad, x[nodes])
        expected = rotate_stress(plane_strain_stress(strain, lam, mu), theta)[cells]
        got = bulk.xy_stresses(x - X, nodes, cells, grad, lam, mu, True)
        assert np.allclose(got, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_spinning_triangle_keeps_zero_stress_energy_and_angular_momentum():
    xy = np.array([[[0.0, 0.0], [1e-3, 0.0], [0.2e-3, 0.9e-3]]])
    X = xy.reshape(-1, 2)
    centre = X.mean(0)
    area, grad = cst_gradients(xy)
    lam, mu = lame(np.array([60e9]), np.array([0.25]))
    rho = 2600.0
    m = np.full(3, rho * area[0] / 3)
    omega = 2e5  # rad/s: 20 turns in 0.63 ms
    r = X - centre
    v = omega * np.column_stack([-r[:, 1], r[:, 0]])
    c = np.sqrt((lam[0] + 2 * mu[0]) / rho)
    dt = 0.1 * 1e-3 / c
    u = np.zeros_like(X)
    nodes = np.arange(3).reshape(1, 3)

    def force(u):
        f = np.zeros_like(u)
        bulk.bulk_forces(u, nodes, np.arange(1), grad, area, lam, mu, True, f)
        return f

    def energy_and_momentum(u, v):
        strain, _ = corotational_strain(grad, (X + u)[nodes])
        U = strain_energy(area, strain, plane_strain_stress(strain, lam, mu))
        x = X + u - (X + u).mean(0)
        L = np.sum(m * (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0]))
        return 0.5 * np.sum(m[:, None] * v**2) + U, L, U

    e0, l0, _ = energy_and_momentum(u, v)
    v_half = v + 0.5 * dt * force(u) / m[:, None]
    worst_u = 0.0
    for _ in range(int(2 * np.pi * 20 / omega / dt)):
        u += dt * v_half
        a = force(u) / m[:, None]
        v_now = v_half + 0.5 * dt * a
        v_half += dt * a
        e, momentum, U = energy_and_momentum(u, v_now)
        worst_u = max(worst_u, U)
    # After 20 turns the only stress is the centrifugal one, strain ~ rho omega^2 L^2 / E
    # (a small-strain CST would instead reach strains of order one): its energy stays below
    # that bound, and energy and angular momentum hold to round-off-level drift.
    centrifugal = rho * omega**2 * (1e-3) ** 2 / (lam[0] + 2 * mu[0])
    assert worst_u < 10 * centrifugal * e0
    assert abs(e - e0) < 1e-5 * e0  # central differences: O((omega dt)^2) = 1.6e-5 oscillation, no drift
    assert abs(momentum - l0) < 1e-9 * abs(l0)


def edge_pass(u, node_a, node_b, n, t, length, current_frame, kn, ks, tn0, ts0, g, damage, dn, ds, mode, reach=0.5):
    """Run the cohesive edge pass over edges with one law (t_n0, t_s0, G_I = G_II = g) and per-edge
    penalties, each breaking beyond ``reach`` times its length. Returns (point forces, couples,
    the kernel's return values)."""
    ne = len(node_a)
    stiffness = np.column_stack([np.broadcast_to(kn, ne), np.broadcast_to(ks, ne)]).astype(float)
    table = np.array([[tn0, ts0, g, g, 0.0]])
    point_force, couple = np.zeros((2 * ne, 2)), np.zeros((ne, 2))
    out = cohesive.cohesive_forces(u, np.arange(ne), node_a, node_b, n, t, np.broadcast_to(length, ne).astype(float),
                                  current_frame, stiffness, np.zeros(ne, np.int8), table, damage, dn, ds,
                                  np.ones(ne, bool), mode, point_force, couple, np.zeros((2, ne), np.int64),
                                  np.zeros(2 * ne), 0.0, reach)
    return point_force, couple, out


def edge_forces(u, node_a, node_b, *law_and_state):
    """The edge pass (:func:`edge_pass`), then its point forces gathered onto the nodes through the
    slot table, as the cell pass does. Returns (nodal forces, the kernel's return values)."""
    point_force, couple, out = edge_pass(u, node_a, node_b, *law_and_state)
    return gathered(point_force, couple, node_a, node_b, len(u)), out


def gathered(point_force, couple, node_a, node_b, nnodes):
    """The edge pass's point forces on their nodes, in numpy: +T_k on the A node and -T_k on the B
    node of point k = 2 e + p, and the frame's couple +Q n / 2 on both nodes at p = 0, -Q n / 2 at p = 1."""
    f = np.zeros((nnodes, 2))
    pf = point_force.reshape(-1, 2, 2)
    q = couple[:, None, :] * np.array([1.0, -1.0])[None, :, None]
    np.add.at(f, node_a, pf + q)
    np.add.at(f, node_b, q - pf)
    return f


def paired_cells(seed):
    """40 random triangles and 20 cohesive edges, edge e tying side 0-1 of cell 2e to side 0-1 of
    cell 2e + 1 (one point per node), in random directions: (xy, rng, area, grad, node ids,
    node_a, node_b, normals, tangents)."""
    xy, rng = random_triangles(40, seed)
    area, grad = cst_gradients(xy)
    node_a = np.stack([6 * np.arange(20), 6 * np.arange(20) + 1], axis=1)
    angle = rng.random(20) * 2 * np.pi
    t = np.column_stack([np.cos(angle), np.sin(angle)])
    n = np.column_stack([t[:, 1], -t[:, 0]])
    return xy, rng, area, grad, np.arange(120).reshape(40, 3), node_a, node_a + 3, n, t


def test_cohesive_kernel_equals_the_law_and_counts_dissipation():
    rng = np.random.default_rng(4)
    ne = 30
    node_a = np.arange(2 * ne).reshape(ne, 2)
    node_b = node_a + 2 * ne
    angle = rng.random(ne) * 2 * np.pi
    t = np.column_stack([np.cos(angle), np.sin(angle)])
    n = np.column_stack([t[:, 1], -t[:, 0]])
    k = np.full(2 * ne, 1e15)
    strength_n, strength_s, g = np.full(2 * ne, 30e6), np.full(2 * ne, 60e6), np.full(2 * ne, 50.0)
    w = np.full(2 * ne, 2.5e-4)
    u = rng.normal(size=(4 * ne, 2)) * 5e-8
    damage, dn, ds = np.zeros(2 * ne), np.zeros(2 * ne), np.zeros(2 * ne)
    mode = np.full(2 * ne, -1, np.int8)
    f, (dissipated, _, _) = edge_forces(u, node_a, node_b, n, t, 5e-4, False, 1e15, 1e15, 30e6, 60e6, 50.0,
                                        damage, dn, ds, mode)
    jump = u[node_b] - u[node_a]
    dn_ref = np.einsum("epi,ei->ep", jump, n).ravel()
    ds_ref = np.einsum("epi,ei->ep", jump, t).ravel()
    d_ref = law.update_damage(dn_ref, ds_ref, np.zeros(2 * ne), k, k, strength_n, strength_s, g, g)
    tn, ts = law.tractions(dn_ref, ds_ref, d_ref, k, k)
    assert np.allclose(dn, dn_ref) and np.allclose(ds, ds_ref) and np.array_equal(damage, d_ref)
    assert (damage > 0).any() and (damage < 1).any()
    force = (w * tn).reshape(-1, 2)[..., None] * n[:, None] + (w * ts).reshape(-1, 2)[..., None] * t[:, None]
    assert np.allclose(f[node_a.ravel()], force.reshape(-1, 2)) and np.allclose(f[node_b.ravel()], -force.reshape(-1,
                                                                                                                  2))
    psi0 = 0.5 * law.undamaged_energy(dn_ref, ds_ref, k, k)  # mean of the zero start and the end
    assert np.isclose(dissipated, np.sum(w * psi0 * d_ref))


def edge_pair(rng, length=5e-4):
    """One cohesive edge between two faces: points A0, A1 (cell A) and B0, B1 (cell B)."""
    angle = rng.random() * 2 * np.pi
    t = np.array([np.cos(angle), np.sin(angle)])
    n = np.array([t[1], -t[0]])
    p = rng.random(2) * 1e-3
    X = np.array([p, p + length * t, p, p + length * t])  # A0, A1, B0, B1
    return X, n[None], t[None]


def current_frame_edge(u, X, n, t, damage=None, kn=2e15, ks=1e15):
    """Forces, separations and damage of one current-frame cohesive edge at displacements u."""
    damage = np.zeros(2) if damage is None else damage.copy()
    dn, ds = np.zeros(2), np.zeros(2)
    f, _ = edge_forces(u, np.array([[0, 1]]), np.array([[2, 3]]), n, t, np.linalg.norm(X[1] - X[0]), True, kn, ks,
                       30e6, 60e6, 50.0, damage, dn, ds, np.full(2, -1, np.int8))
    return f, dn, ds, damage


def mixed_edges(rng, ne):
    """ne edges with their own four nodes, both law rows, and separations and damage spread over
    every path of the edge pass: below strength, beyond it (damage grows, or starts), partly and
    fully damaged, closed and open."""
    angle = rng.uniform(0.0, 2.0 * np.pi, ne)
    t = np.column_stack([np.cos(angle), np.sin(angle)])
    side = rng.choice([-1.0, 1.0], ne)[:, None]
    n = side * np.column_stack([t[:, 1], -t[:, 0]])
    node_a = np.column_stack([4 * np.arange(ne), 4 * np.arange(ne) + 1])
    node_b = node_a + 2
    law_row = rng.integers(0, 2, ne).astype(np.int8)
    table = np.array([[8e6, 20e6, 30.0, 60.0, 0.0], [4e6, 10e6, 10.0, 20.0, 0.0]])
    stiffness = np.column_stack([rng.uniform(0.5, 2.0, ne), rng.uniform(0.5, 2.0, ne)]) * 1e15
    # openings around the initiation opening t0 / K ~ 1e-8 m, from a tenth to five times it
    u = rng.normal(size=(4 * ne, 2)) * 1e-8 * rng.uniform(0.1, 5.0, (4 * ne, 1))
    u[np.repeat(rng.random(ne) < 0.05, 4)] *= 1e3  # past the final opening 2 G_c / t_0 ~ 5e-6 m
    # and a common motion of each point's two nodes, much larger than the jumps: the edges' current
    # frames turn while most stay below strength (the vectorised loop's frame update)
    common = rng.normal(size=(ne, 2, 2)) * 1e-5
    u[node_a] += common
    u[node_b] += common
    # and a few whose faces have parted by a fraction of their length: beyond their reach
    far = rng.random(ne) < 0.03
    u[node_b[far]] += rng.normal(size=(far.sum(), 2, 2)) * 2e-4
    damage = np.where(rng.random(2 * ne) < 0.5, 0.0, rng.random(2 * ne))
    damage[rng.random(2 * ne) < 0.2] = 1.0
    full_edges = rng.random(ne) < 0.1
    damage.reshape(ne, 2)[full_edges] = 1.0
    u[np.repeat(full_edges & (rng.random(ne) < 0.5), 4)] *= 1e-3  # broken, and open or shut far below strength
    dn, ds = rng.normal(size=(2, 2 * ne)) * 1e-8
    length = rng.uniform(0.5e-4, 2e-4, ne)
    return dict(u=u, node_a=node_a, node_b=node_b, normal=n, tangent=t, length=length, stiffness=stiffness,
                law=law_row, table=table, damage=damage, dn=dn, ds=ds, owned=rng.random(ne) < 0.8, far=far)


def edge_by_edge_pass():
    """cohesive.cohesive_forces compiled with every run of edges taken edge by edge with the full
    law (its vectorised block path never used)."""
    py = cohesive.cohesive_forces.py_func
    scalar = types.FunctionType(py.__code__, {**vars(cohesive), "SHORT_RUN": 2**62}, "edge_by_edge")
    return njit(error_model="numpy")(scalar)


@pytest.mark.parametrize("current_frame", [True, False])
@pytest.mark.parametrize("law", ["maxs", "mohr-coulomb", "friction"])
def test_the_blocked_edge_pass_is_the_edge_by_edge_pass_to_the_bit(current_frame, law):
    """The edge pass runs in blocks: a vectorised loop at the present damage, then the full law
    for the edges it flags. Over edges on every path, both laws, active lists with gaps (short
    runs) and runs longer than a block, it must give what the full law gives edge by edge, to
    the last bit: forces, couples, damage, separations, initiation modes, the events, the
    friction's slips and the dissipated energy summed in the same order. So must it with the
    Mohr-Coulomb shear strength (the screen includes the pressure) and with friction (every
    damaged edge takes the full law)."""
    rng = np.random.default_rng(7)
    ne = 3 * cohesive.EDGE_BLOCK + 100
    edges = mixed_edges(rng, ne)
    mu = 0.6 if law == "friction" else 0.0
    if law == "mohr-coulomb":
        edges["table"][:, 4] = np.tan(np.radians([30.0, 45.0]))
    keep = rng.random(ne) < 0.9
    keep[cohesive.EDGE_BLOCK // 2: 2 * cohesive.EDGE_BLOCK] = True  # one run longer than a block
    active = np.flatnonzero(keep)

    def run(kernel):
        e = edges
        st = dict(damage=e["damage"].copy(), dn=e["dn"].copy(), ds=e["ds"].copy(),
                  init_mode=np.full(2 * ne, -1, np.int8), point_force=np.full((2 * ne, 2), np.nan),
                  couple=np.full((ne, 2), np.nan), slip=e["ds"] * 0.5)
        events = np.zeros((2, ne), np.int64)
        lost, n_full, n_released = kernel(
            e["u"], active, e["node_a"], e["node_b"], e["normal"], e["tangent"], e["length"], current_frame,
            e["stiffness"], e["law"], e["table"], st["damage"], st["dn"], st["ds"], e["owned"], st["init_mode"],
            st["point_force"], st["couple"], events, st["slip"], mu, 0.5)
        return st, lost, list(events[0, :n_full]), list(events[1, :n_released])

    blocked, lost, full, released = run(cohesive.cohesive_forces)
    single, ref_lost, ref_full, ref_released = run(edge_by_edge_pass())
    for name in single:
        assert np.array_equal(blocked[name], single[name], equal_nan=True), name
    assert lost == ref_lost and lost > 0.0
    assert full == ref_full and len(full) > 0
    assert released == ref_released and len(released) > 0
    # every path was taken: damage started, short runs and vectorised blocks, edges not listed untouched
    assert (blocked["init_mode"] >= 0).sum() > 0
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate([[0], keep, [0]]))))[::2]
    assert runs.min() < cohesive.SHORT_RUN and runs.max() > cohesive.EDGE_BLOCK
    assert np.isnan(blocked["point_force"][~np.repeat(keep, 2)]).all()
    # the edges parted beyond their reach broke: fully damaged, free of force, ready to leave
    parted = np.linalg.norm(edges["u"][edges["node_b"]] - edges["u"][edges["node_a"]], axis=2).max(axis=1)
    far = np.flatnonzero(edges["far"] & keep & (parted > 0.5 * edges["length"]))
    assert len(far) > 0 and np.isin(far, released).all()
    assert (blocked["damage"].reshape(-1, 2)[far] == 1.0).all()
    assert (blocked["point_force"].reshape(-1, 4)[far] == 0.0).all()


def test_shut_broken_edges_stay_on_the_vectorised_path_and_only_open_ones_take_the_full_law():
    """A fully damaged edge that is shut at a point carries only the normal penalty K_n <-d_n>,
    however far it is sheared: its damage cannot grow (D = max(D, D_trial) = 1) and it does not
    leave the kernel, so the block's screen keeps it on the vectorised loop (late in a blast
    nearly every listed edge is one). The screen sends down the full law a point beyond strength
    that is not fully damaged, and a fully damaged edge open at both points (it is released)."""
    ne = 5
    L, kn, ks, tn0, ts0 = 1e-4, 2e15, 1e15, 30e6, 60e6
    normal = np.tile([0.0, 1.0], (ne, 1))
    tangent = np.tile([1.0, 0.0], (ne, 1))
    node_a = np.column_stack([4 * np.arange(ne), 4 * np.arange(ne) + 1])
    node_b = node_a + 2
    shear, shut, opened = 5 * ts0 / ks, -1e-9, 1e-9  # shear five times beyond strength
    jumps = {  # (d_n, d_s) at the two points, and the damage there
        "broken, shut and sheared": ((shut, shear), (shut, shear), (1.0, 1.0)),
        "broken, shut at one point": ((shut, shear), (opened, shear), (1.0, 1.0)),
        "broken and open": ((opened, shear), (opened, 0.0), (1.0, 1.0)),
        "one point softening beyond strength": ((shut, shear), (shut, shear), (0.5, 1.0)),
        "intact below strength": ((shut, 0.1 * ts0 / ks), (opened, 0.0), (0.0, 0.0)),
    }
    u = np.zeros((4 * ne, 2))
    damage = np.zeros(2 * ne)
    for e, ((n0, s0), (n1, s1), d) in enumerate(jumps.values()):
        u[node_b[e, 0]] = (s0, n0)
        u[node_b[e, 1]] = (s1, n1)
        damage[2 * e: 2 * e + 2] = d
    scratch = np.empty((6, cohesive.EDGE_BLOCK))
    hard = np.zeros(cohesive.EDGE_BLOCK, np.bool_)
    cohesive._edge_jumps(u, node_a, node_b, 0, ne, scratch)
    cohesive._elastic_edges(0, ne, normal.reshape(-1), tangent.reshape(-1), np.full(ne, L), True,
                            np.tile([kn, ks], ne).astype(float), np.zeros(ne, np.int8),
                            (tn0, ts0, 0.0, tn0, ts0, 0.0), False, damage, np.zeros(2 * ne), np.zeros(2 * ne),
                            np.zeros(4 * ne), np.zeros(2 * ne), *scratch, hard, 0.25)
    assert dict(zip(jumps, hard[:ne])) == {
        "broken, shut and sheared": False, "broken, shut at one point": False, "broken and open": True,
        "one point softening beyond strength": True, "intact below strength": False}


def test_current_frame_cohesive_edge_is_blind_to_rigid_rotation():
    rng = np.random.default_rng(8)
    X, n, t = edge_pair(rng)
    u = rng.normal(size=(4, 2)) * 1e-8
    f, dn, ds, damage = current_frame_edge(u, X, n, t)
    angle = 2.5  # rad, about the first node
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    x_rot = (X + u - X[0]) @ rot.T + X[0]
    f_rot, dn_rot, ds_rot, damage_rot = current_frame_edge(x_rot - X, X, n, t)
    assert np.allclose(dn_rot, dn, rtol=1e-6, atol=1e-15) and np.allclose(ds_rot, ds, rtol=1e-6, atol=1e-15)
    assert np.allclose(damage_rot, damage, atol=1e-9)
    assert np.allclose(f_rot, f @ rot.T, rtol=1e-6, atol=1e-6 * np.abs(f).max())


def test_current_frame_cohesive_forces_are_the_gradient_of_the_edge_energy():
    """f = -dPsi/dx at frozen damage, with the frame's own derivative included: checked by
    central differences of Psi = sum w psi(d_n, d_s) (the energy the stepper accounts)."""
    rng = np.random.default_rng(9)
    X, n, t = edge_pair(rng)
    u = rng.normal(size=(4, 2)) * 5e-9  # below initiation: the damage stays as given
    damage = np.array([0.4, 0.7])  # damaged, with K_n != K_s: the frame term is not zero
    kn, ks = np.full(2, 2e15), np.full(2, 1e15)

    def energy(u):
        _, dn, ds, _ = current_frame_edge(u, X, n, t, damage, kn[0], ks[0])
        return float(np.sum(2.5e-4 * law.stored_energy(dn, ds, damage, kn, ks)))

    f, _, _, after = current_frame_edge(u, X, n, t, damage, kn[0], ks[0])
    assert np.array_equal(after, damage)
    h = 1e-13
    grad = np.zeros_like(u)
    for i in range(4):
        for d in range(2):
            e = np.zeros_like(u)
            e[i, d] = h
            grad[i, d] = (energy(u + e) - energy(u - e)) / (2 * h)
    assert np.allclose(f, -grad, rtol=1e-5, atol=1e-6 * np.abs(f).max())
    assert np.allclose(f.sum(0), 0.0, atol=1e-9 * np.abs(f).max())  # no net force
    torque = np.sum((X + u)[:, 0] * f[:, 1] - (X + u)[:, 1] * f[:, 0])
    assert abs(torque) < 1e-9 * np.abs(f).max() * 1e-3  # and no net couple: angular momentum kept


def test_the_initiation_mode_is_the_maxs_term_that_reached_one():
    """An edge opened along its normal initiates in tension (mode 0), one slid along its
    tangent in shear (mode 1); the mode is kept once set."""
    ne = 2
    node_a = np.arange(4).reshape(2, 2)
    node_b = node_a + 4
    n, t = np.array([[0.0, 1.0], [0.0, 1.0]]), np.array([[1.0, 0.0], [1.0, 0.0]])
    u = np.zeros((8, 2))
    u[node_b[0], 1] = 4e-8  # edge 0: opened, K d_n / t_n0 = 1.33
    u[node_b[1], 0] = 8e-8  # edge 1: slid, K d_s / t_s0 = 1.33
    mode = np.full(2 * ne, -1, np.int8)
    damage, dn, ds = np.zeros(2 * ne), np.zeros(2 * ne), np.zeros(2 * ne)
    edge_forces(u, node_a, node_b, n, t, 5e-4, False, 1e15, 1e15, 30e6, 60e6, 50.0, damage, dn, ds, mode)
    assert (damage > 0).all() and mode.tolist() == [0, 0, 1, 1]
    u[node_b[0]] = [8e-7, 0.0]  # now shear it far: its mode stays tensile
    edge_forces(u, node_a, node_b, n, t, 5e-4, False, 1e15, 1e15, 30e6, 60e6, 50.0, damage, dn, ds, mode)
    assert mode.tolist() == [0, 0, 1, 1]


def test_a_cell_and_an_edge_at_rest_feel_no_force_to_the_last_bit():
    """The co-rotational stress is written in the displacement gradient: H = 0 gives P = 0
    exactly (no reference position enters), which is what lets the active set skip cells at rest."""
    xy, _ = random_triangles(40, 11)
    area, grad = cst_gradients(xy)
    lam, mu = lame(np.full(40, 60e9), np.full(40, 0.25))
    nodes = np.arange(120).reshape(40, 3)
    f = np.zeros((120, 2))
    bulk.bulk_forces(np.zeros((120, 2)), nodes, np.arange(40), grad, area, lam, mu, True, f)
    assert not f.any()
    assert bulk.first_piola(0.0, 0.0, 0.0, 0.0, 70e9, 30e9, True) == (0.0, 0.0, 0.0, 0.0)
    X, n, t = edge_pair(np.random.default_rng(1))
    f, dn, ds, damage = current_frame_edge(np.zeros((4, 2)), X, n, t, np.array([0.3, 0.6]))
    assert not f.any() and not dn.any() and not ds.any()


def test_the_cell_pass_is_the_bulk_plus_the_gathered_edge_forces():
    """cell_forces assigns each node its cell's bulk force plus its cohesive points' forces: the
    same as scattering the bulk and gathering the edge pass's point forces separately."""
    _, rng, area, grad, nodes, node_a, node_b, n, t = paired_cells(12)
    lam, mu = lame(np.full(40, 60e9), np.full(40, 0.25))
    u = rng.normal(size=(120, 2)) * 1e-8
    damage = rng.random(40) * 0.5
    point_force, couple, _ = edge_pass(u, node_a, node_b, n, t, 5e-4, True, 2e15, 1e15, 1e9, 1e9, 50.0, damage,
                                       np.zeros(40), np.zeros(40), np.full(40, -1, np.int8))
    slot, side = cohesive_slots(node_a, node_b, np.arange(20), 120)
    f_edges, f_bulk = gathered(point_force, couple, node_a, node_b, 120), np.zeros((120, 2))
    bulk.bulk_forces(u, nodes, np.arange(40), grad, area, lam, mu, True, f_bulk)
    f = np.full((120, 2), np.nan)  # every node is assigned
    integrate.cell_forces(u, np.arange(40), grad, area, lam, mu, True, slot, side, point_force, couple, f)
    assert np.allclose(f, f_bulk + f_edges, rtol=1e-12, atol=1e-12 * np.abs(f_bulk).max())
    assert np.abs(f_edges).max() > 1e-3 * np.abs(f_bulk).max()  # the edges do contribute


def test_the_stable_step_rows_are_the_numpy_element_stiffness_row_sums():
    """bulk.stiffness_rows (the Gershgorin bound, without per-cell matrices) equals the row sums of
    |A B^T D B| assembled in numpy, and cohesive.spring_rows adds 2 |w (K_n n n^T + K_s t t^T)| per point."""
    from pfdem.laws.elasticity import cst_stiffness_row_sums

    _, rng, area, grad, nodes, node_a, node_b, n, t = paired_cells(13)
    lam, mu = lame(rng.uniform(20e9, 90e9, 40), rng.uniform(0.1, 0.35, 40))
    stiffness = rng.uniform(1e14, 1e16, (20, 2))
    length = rng.uniform(1e-4, 1e-3, 20)
    rows, springs = np.zeros((120, 2)), np.zeros((120, 2))
    bulk.stiffness_rows(np.arange(40), nodes, grad, area, lam, mu, rows)
    cohesive.spring_rows(np.arange(20), node_a, node_b, n, t, length, stiffness, springs)
    assert np.allclose(rows, cst_stiffness_row_sums(grad, area, lam, mu).reshape(-1, 2), rtol=1e-12)
    k = 0.5 * length[:, None, None] * (stiffness[:, 0, None, None] * n[:, :, None] * n[:, None, :]
                                       + stiffness[:, 1, None, None] * t[:, :, None] * t[:, None, :])
    expected = np.zeros((120, 2))
    for side in (node_a, node_b):
        np.add.at(expected, side.ravel(), np.repeat(2 * np.abs(k).sum(2), 2, axis=0))
    assert np.allclose(springs, expected, rtol=1e-12)


def test_the_strain_energy_kernel_is_the_numpy_strain_energy():
    """bulk.strain_energy (energy.csv's strain column, no temporaries) against the numpy CST:
    small motion, and a finite deformation turned by 2.5 rad (co-rotation: the same energy)."""
    xy, rng = random_triangles(40, 14)
    X = xy.reshape(-1, 2)
    area, grad = cst_gradients(xy)
    lam, mu = lame(np.full(40, 60e9), np.full(40, 0.25))
    nodes = np.arange(120).reshape(40, 3)
    cells = np.arange(40)
    for scale in (1e-8, 1e-4):
        u = rng.normal(size=(120, 2)) * scale
        strain, _ = corotational_strain(grad, (X + u)[nodes])
        expected = strain_energy(area, strain, plane_strain_stress(strain, lam, mu))
        assert np.isclose(bulk.strain_energy(u, nodes, cells, grad, area, lam, mu, True), expected, rtol=1e-7)
        small = cst_strain(grad, u[nodes])
        assert np.isclose(bulk.strain_energy(u, nodes, cells, grad, area, lam, mu, False),
                          strain_energy(area, small, plane_strain_stress(small, lam, mu)), rtol=1e-12)
        rot = np.array([[np.cos(2.5), -np.sin(2.5)], [np.sin(2.5), np.cos(2.5)]])
        turned = (X + u) @ rot.T - X
        assert np.isclose(bulk.strain_energy(turned, nodes, cells, grad, area, lam, mu, True), expected, rtol=1e-7)


def test_the_compiled_cohesive_energy_is_the_numpy_stored_energy_of_the_owned_edges():
    """cohesive.cohesive_energy, which the history rows use, against laws.cohesive.stored_energy:
    tension and compression, intact and damaged points, edges of another rank left out."""
    rng = np.random.default_rng(11)
    ne = 500
    dn, ds = rng.normal(size=2 * ne) * 1e-8, rng.normal(size=2 * ne) * 1e-8
    damage = np.where(rng.random(2 * ne) < 0.5, 0.0, rng.random(2 * ne))
    stiffness = np.column_stack([rng.uniform(1e14, 1e16, ne), rng.uniform(1e14, 1e16, ne)])
    length = rng.uniform(1e-4, 1e-3, ne)
    owned = rng.random(ne) < 0.7
    per_point = law.stored_energy(dn, ds, damage, np.repeat(stiffness[:, 0], 2), np.repeat(stiffness[:, 1], 2))
    expected = (per_point * np.repeat(length / 2, 2)).reshape(-1, 2)[owned].sum()
    got = cohesive.cohesive_energy(dn, ds, damage, stiffness, length, owned, np.zeros(2 * ne), 0.0)
    assert expected > 0 and got == pytest.approx(expected, rel=1e-12)
    assert cohesive.cohesive_energy(dn, ds, damage, stiffness, length, np.zeros(ne, bool), np.zeros(2 * ne), 0.0) == 0.0


def test_splice_inserts_as_numpy_insert_does():
    """arrays.splice (the candidate list's growth) is np.insert for sorted positions: repeated
    positions keep their values' order, and a position at the end appends."""
    rng = np.random.default_rng(3)
    for dtype in (np.int64, np.float64, np.bool_, np.int32):
        for n, m in ((0, 3), (5, 0), (40, 7), (40, 40)):
            a = rng.integers(0, 9, n).astype(dtype)
            pos = np.sort(rng.integers(0, n + 1, m))
            values = rng.integers(0, 9, m).astype(dtype)
            out = arrays.splice(a, pos, values)
            assert out.dtype == a.dtype and np.array_equal(out, np.insert(a, pos, values))


def test_merge_sorted_is_the_sorted_union_with_the_new_entries_first_on_ties():
    rng = np.random.default_rng(4)
    for n, m in ((0, 4), (6, 0), (100, 5), (30, 30)):
        a_key = np.sort(rng.integers(0, 50, n)).astype(np.int32)
        b_key = np.sort(rng.integers(0, 50, m)).astype(np.int32)
        a, b = rng.integers(0, 10**6, n), rng.integers(0, 10**6, m)
        out, key = arrays.merge_sorted(a, a_key, b, b_key)
        order = np.lexsort((np.r_[np.ones(n), np.zeros(m)], np.r_[a_key, b_key]))  # by key, b first
        assert np.array_equal(key, np.r_[a_key, b_key][order]) and np.array_equal(out, np.r_[a, b][order])


def test_the_hole_area_sums_exactly_however_far_the_wall_is_blown():
    """The wall's area terms are summed as integers (the same total on any partition). A wall blown
    to 50 times its radius, 2,500 times the drilled area, needs more than 64 bits in units of
    2^-52 of that area: the high and low sums still give it, and any split of the edges gives the
    same total to the bit."""
    from pfdem.solver.kernels.borehole import hole_area_units

    rng = np.random.default_rng(5)
    a = 1.6e-3
    unit = np.pi * a**2 * 2.0**-52
    angle = np.sort(rng.uniform(0, 2 * np.pi, 400))[::-1]  # clockwise, as the wall edges run
    radius = 50 * a * rng.uniform(0.9, 1.1, 400)
    x = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
    wall = np.column_stack([np.arange(400), np.roll(np.arange(400), -1)])
    hi, lo = hole_area_units(np.zeros_like(x), x, wall, np.ones(400, bool), 0.0, 0.0, unit)
    area = float(int(hi) * 2**32 + int(lo)) * unit
    xa, xb = x[wall[:, 0]], x[wall[:, 1]]
    exact = -0.5 * np.sum(xa[:, 0] * xb[:, 1] - xb[:, 0] * xa[:, 1])
    assert area / (np.pi * a**2) > 2000 and area == pytest.approx(exact, rel=1e-12)
    assert abs(area / unit) > 2.0**63  # beyond a single int64
    for part in (np.arange(400) % 2 == 0, np.arange(400) < 123):
        h1, l1 = hole_area_units(np.zeros_like(x), x, wall, part, 0.0, 0.0, unit)
        h2, l2 = hole_area_units(np.zeros_like(x), x, wall, ~part, 0.0, 0.0, unit)
        assert (int(h1) + int(h2)) * 2**32 + int(l1) + int(l2) == int(hi) * 2**32 + int(lo)


def test_the_finite_check_finds_a_nan_or_an_infinity_in_u_or_v_of_a_listed_node():
    u, v = np.zeros((6, 2)), np.ones((6, 2))
    nodes = np.array([0, 2, 4])
    assert integrate.all_finite(nodes, u, v)
    for arr, value in ((u, np.nan), (v, np.inf), (v, -np.inf)):
        arr[4, 1] = value
        assert not integrate.all_finite(nodes, u, v)
        arr[4, 1] = 0.0
    u[5, 0] = np.nan  # not a listed node
    assert integrate.all_finite(nodes, u, v)


def test_the_kinetic_energy_kernel_is_half_m_v_squared_over_the_listed_nodes():
    rng = np.random.default_rng(2)
    mass, v = rng.random(8), rng.normal(size=(8, 2))
    nodes = np.array([7, 1, 3])
    expected = 0.5 * np.sum(mass[nodes, None] * v[nodes] ** 2)
    assert integrate.kinetic_energy(nodes, mass, v) == pytest.approx(expected, rel=1e-14)
