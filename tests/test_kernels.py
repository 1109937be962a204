"""The compiled kernels compute the same forces as the numpy form of the laws."""

import numpy as np

from pfdem.laws import cohesive as law
from pfdem.laws.elasticity import cst_gradients, cst_internal_forces, cst_strain, lame, plane_strain_stress
from pfdem.solver import kernels


def test_bulk_kernel_equals_the_numpy_cst():
    rng = np.random.default_rng(3)
    xy = rng.random((40, 3, 2))
    clockwise = np.cross(xy[:, 1] - xy[:, 0], xy[:, 2] - xy[:, 0]) < 0
    xy[clockwise] = xy[clockwise][:, [0, 2, 1]]
    area, grad = cst_gradients(xy)
    lam, mu = lame(np.full(40, 60e9), np.full(40, 0.25))
    nodes = np.arange(120).reshape(40, 3)
    u = rng.normal(size=(120, 2)) * 1e-6
    f = np.zeros((120, 2))
    kernels.bulk_forces(u, nodes, np.arange(40), grad, area, lam, mu, f)
    expected = -cst_internal_forces(grad, area, plane_strain_stress(cst_strain(grad, u[nodes]), lam, mu)).reshape(-1, 2)
    assert np.allclose(f, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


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
    f = np.zeros_like(u)
    dissipated = kernels.cohesive_forces(u, node_a, node_b, n, t, w, k, k, strength_n, strength_s, g, g,
                                         damage, dn, ds, np.ones(2 * ne, bool), f)
    jump = u[node_b] - u[node_a]
    dn_ref = np.einsum("epi,ei->ep", jump, n).ravel()
    ds_ref = np.einsum("epi,ei->ep", jump, t).ravel()
    d_ref = law.update_damage(dn_ref, ds_ref, np.zeros(2 * ne), k, k, strength_n, strength_s, g, g)
    tn, ts = law.tractions(dn_ref, ds_ref, d_ref, k, k)
    assert np.allclose(dn, dn_ref) and np.allclose(ds, ds_ref) and np.array_equal(damage, d_ref)
    assert (damage > 0).any() and (damage < 1).any()
    force = (w * tn).reshape(-1, 2)[..., None] * n[:, None] + (w * ts).reshape(-1, 2)[..., None] * t[:, None]
    assert np.allclose(f[node_a.ravel()], force.reshape(-1, 2)) and np.allclose(f[node_b.ravel()], -force.reshape(-1, 2))
    psi0 = 0.5 * law.undamaged_energy(dn_ref, ds_ref, k, k)  # mean of the zero start and the end
    assert dissipated == np.float64(dissipated) and np.isclose(dissipated, np.sum(w * psi0 * d_ref))
