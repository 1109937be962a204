"""The constitutive laws against hand calculations: CST patch test, cohesive law, JWL."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pfdem.laws import cohesive as law
from pfdem.laws.elasticity import cst_gradients, cst_internal_forces, cst_strain, lame, plane_strain_stress, von_mises
from pfdem.laws.jwl import isentrope, jwl_pressure
from pfdem.laws.loads import JWLLoad, PulseLoad
from pfdem.scene import load_scene


# ----------------------------------------------------------------------------- CST
def test_patch_test_uniform_strain_is_exact():
    rng = np.random.default_rng(1)
    xy = rng.random((50, 3, 2))
    clockwise = np.cross(xy[:, 1] - xy[:, 0], xy[:, 2] - xy[:, 0]) < 0
    xy[clockwise] = xy[clockwise][:, [0, 2, 1]]
    grad_u = np.array([[2e-3, -1e-3], [4e-3, -3e-3]])  # du_i/dx_j
    u = xy @ grad_u.T + np.array([1e-4, -2e-4])
    area, grad = cst_gradients(xy)
    assert (area > 0).all()
    strain = cst_strain(grad, u)
    expected = [grad_u[0, 0], grad_u[1, 1], grad_u[0, 1] + grad_u[1, 0]]
    assert np.allclose(strain, expected, rtol=1e-12, atol=1e-15)


def test_patch_of_triangles_in_uniform_stress_is_in_equilibrium_at_the_inner_node():
    # Four triangles around an interior node: the internal forces there cancel.
    centre = np.array([0.3, 0.4])
    ring = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    xy = np.array([[ring[i], ring[(i + 1) % 4], centre] for i in range(4)])
    area, grad = cst_gradients(xy)
    u = xy @ np.array([[1e-3, 2e-4], [5e-4, -7e-4]]).T
    lam, mu = lame(60e9, 0.25)
    stress = plane_strain_stress(cst_strain(grad, u), lam, mu)
    f = cst_internal_forces(grad, area, stress)
    assert np.allclose(f[:, 2].sum(0), 0, atol=1e-9 * np.abs(f).max())
    assert np.allclose(stress, stress[0])


def test_plane_strain_hooke_and_von_mises():
    lam, mu = lame(60e9, 0.25)
    assert lam == pytest.approx(24e9) and mu == pytest.approx(24e9)
    s = plane_strain_stress(np.array([1e-3, 0, 0]), lam, mu)
    assert s == pytest.approx([72e6, 24e6, 0])
    # Pure shear: von Mises = sqrt(3) |s_xy|
    assert von_mises(np.array([0.0, 0.0, 10e6]), 0.25) == pytest.approx(np.sqrt(3) * 10e6)


# ------------------------------------------------------------------------ cohesive
K, TN, TS, G = 1e15, 30e6, 60e6, 50.0


def drive(dn_path, ds_path, kn=K, ks=K, gI=G, gII=G):
    """Apply a separation history point by point; return tractions, damage and the work done."""
    d = np.zeros(1)

    def arr(x):
        return np.atleast_1d(np.asarray(x, float))

    work, t_old, d_old = 0.0, (0.0, 0.0), (0.0, 0.0)
    dissipated = 0.0
    out = []
    for dn, ds in zip(dn_path, ds_path):
        before = d
        d = law.update_damage(arr(dn), arr(ds), d, arr(kn), arr(ks), arr(TN), arr(TS), arr(gI), arr(gII))
        psi0 = law.undamaged_energy(arr([dn, d_old[0]]), arr([ds, d_old[1]]), kn, ks).mean()
        dissipated += float(psi0 * (d - before)[0])
        tn, ts = law.tractions(arr(dn), arr(ds), d, arr(kn), arr(ks))
        work += 0.5 * ((t_old[0] + tn[0]) * (dn - d_old[0]) + (t_old[1] + ts[0]) * (ds - d_old[1]))
        t_old, d_old = (tn[0], ts[0]), (dn, ds)
        out.append((tn[0], ts[0], d[0]))
    # The solver's dissipation (psi_0 dD, midpoint rule) is the tractions' work less what the springs still hold.
    stored = float(law.stored_energy(arr(dn), arr(ds), d, arr(kn), arr(ks))[0])
    assert dissipated == pytest.approx(work - stored, rel=1e-4, abs=1e-9 * G)
    return np.array(out), work


def test_pure_opening_follows_the_bilinear_law_and_dissipates_G():
    d0 = TN / K
    df = 2 * G / TN
    path = np.linspace(0, 1.2 * df, 4001)
    res, work = drive(path, np.zeros_like(path))
    tn = res[:, 0]
    expected = np.where(path <= d0, K * path, np.clip(TN * (df - path) / (df - d0), 0, None))
    assert np.allclose(tn, expected, atol=1e-6 * TN)
    assert res[-1, 2] == 1.0
    assert work == pytest.approx(G, rel=1e-5)


def test_pure_shear_dissipates_G_either_sign():
    df = 2 * G / TS
    path = -np.linspace(0, 1.1 * df, 4001)
    res, work = drive(np.zeros_like(path), path)
    assert res[-1, 2] == 1.0 and res[-1, 1] == 0.0
    assert work == pytest.approx(G, rel=1e-5)


def test_mixed_mode_with_equal_energies_dissipates_G_whatever_the_mix():
    for angle in (15, 45, 75):
        r = np.linspace(0, 5 * G / TN, 8001)
        res, work = drive(r * np.cos(np.radians(angle)), r * np.sin(np.radians(angle)))
        assert res[-1, 2] == 1.0
        assert work == pytest.approx(G, rel=1e-5)


def test_unloading_goes_back_to_the_origin_with_the_damaged_stiffness():
    d0, df = TN / K, 2 * G / TN
    peak = d0 + 0.4 * (df - d0)
    path = np.concatenate([np.linspace(0, peak, 2001), np.linspace(peak, 0, 2001), np.linspace(0, peak, 2001)])
    res, _ = drive(path, np.zeros_like(path))
    damage = res[2000, 2]
    assert damage == pytest.approx(df * (peak - d0) / (peak * (df - d0)))
    unload = res[2001:4002]
    assert np.allclose(unload[:, 0], (1 - damage) * K * path[2001:4002])
    assert np.allclose(unload[:, 2], damage)  # irreversible, no growth while unloading or reloading below the peak
    assert res[-1, 0] == pytest.approx(res[2000, 0])


def test_compression_is_never_damaged_and_a_broken_edge_resists_closing():
    res, _ = drive(-np.linspace(0, 1e-6, 100), np.zeros(100))
    assert res[-1, 2] == 0.0 and res[-1, 0] == pytest.approx(-K * 1e-6)
    df = 2 * G / TN
    path = np.concatenate([np.linspace(0, 1.2 * df, 5000), np.linspace(1.2 * df, -1e-7, 5000)])
    res, _ = drive(path, np.zeros_like(path))
    assert res[4999, 2] == 1.0 and res[4999, 0] == 0.0
    assert res[-1, 0] == pytest.approx(-K * 1e-7)


def test_too_soft_penalty_is_raised_to_make_softening_possible():
    g = 0.5
    k = law.consistent_stiffness(np.array([1.2e15]), 60e6, g)
    assert k[0] == pytest.approx(60e6**2 / g)
    path = np.linspace(0, 3 * g / 60e6, 8001)
    res, work = drive(np.zeros_like(path), path, ks=k[0], gI=g, gII=g)
    assert res[-1, 2] == 1.0 and work == pytest.approx(g, rel=1e-5)
    assert law.consistent_stiffness(np.array([1e18]), 60e6, g)[0] == 1e18


# ----------------------------------------------------------------------------- JWL
PETN = dict(A=5.86e11, B=2.16e10, R1=5.81, R2=1.77, omega=0.282)


def test_jwl_constant_volume_explosion_pressure_of_petn():
    assert jwl_pressure(1.0, 7.38e9, **PETN) == pytest.approx(6.85e9, rel=2e-3)


def test_isentrope_against_an_independent_integration():
    iso = isentrope(E0=7.38e9, **PETN)
    sol = solve_ivp(lambda v, e: -jwl_pressure(v, e, **PETN), (1.0, 50.0), [7.38e9], rtol=1e-11, atol=1.0,
                    dense_output=True)
    for v in (1.5, 3.0, 10.0, 40.0):
        assert iso.pressure(v) == pytest.approx(jwl_pressure(v, sol.sol(v)[0], **PETN), rel=1e-7)
    v = np.geomspace(1, 1e3, 200)
    assert np.all(np.diff(iso.pressure(v)) < 0)


def test_fill_volume_for_the_initial_pressure_and_the_load_ramp():
    e = load_scene("paper-baseline").explosive
    load = JWLLoad(e)
    assert load.isentrope.pressure(load.v1) == pytest.approx(1.6e9, rel=1e-9)
    assert 1.5 < load.v1 < 2.1
    assert load(0.5e-6, 1.0) == pytest.approx(0.8e9, rel=1e-9)
    assert load(2e-6, 1.2) < load(2e-6, 1.1) < load(2e-6, 1.0) == pytest.approx(1.6e9, rel=1e-9)


def test_pulse_shape():
    e = load_scene("paper-baseline", ["explosive.load='pulse'", "explosive.peak_pressure=1e8"]).explosive
    p = PulseLoad(e)
    assert p(0.5e-6) == pytest.approx(0.5e8) and p(1e-6) == pytest.approx(1e8)
    assert p(1e-6 + 5e-6) == pytest.approx(1e8 / np.e)


def test_overlap_area_of_two_triangles_and_its_gradient():
    """The contact law's overlap area equals shapely's intersection, its gradient equals
    central differences, and the forces -kappa A dA/dx sum to zero with zero moment."""
    from shapely.geometry import Polygon

    from pfdem.laws.contact import overlap

    rng = np.random.default_rng(12)
    grad, cen = np.zeros((6, 2)), np.zeros(2)
    a, b = np.arange(3), np.arange(3, 6)
    checked = 0
    for _ in range(200):
        x = rng.random((6, 2))
        for tri in (x[:3], x[3:]):  # make both counter-clockwise
            if np.cross(tri[1] - tri[0], tri[2] - tri[0]) < 0:
                tri[[1, 2]] = tri[[2, 1]]
        area = overlap(x, a, b, grad, cen)
        expected = Polygon(x[:3]).intersection(Polygon(x[3:])).area
        assert abs(area - expected) < 1e-12
        if expected < 1e-3:
            continue
        checked += 1
        g = grad.copy()
        h = 1e-7
        for i in range(6):
            for d in range(2):
                e = np.zeros((6, 2))
                e[i, d] = h
                fd = (overlap(x + e, a, b, grad, cen) - overlap(x - e, a, b, grad, cen)) / (2 * h)
                assert abs(g[i, d] - fd) < 1e-6
        assert np.allclose(g.sum(0), 0.0, atol=1e-12)  # translation leaves A unchanged
        assert abs(np.sum(x[:, 0] * g[:, 1] - x[:, 1] * g[:, 0])) < 1e-12  # so does rotation
        centroid = Polygon(x[:3]).intersection(Polygon(x[3:])).centroid
        assert np.allclose(cen, [centroid.x, centroid.y], atol=1e-9)
    assert checked > 30


@pytest.mark.parametrize("b", [
    [[1.0, 0.0], [2.0, 0.5], [1.0, 1.0]],  # touching a along its side x = 1 only: no overlap
    [[0.0, 0.0], [1.0, 1.0], [0.0, 1.0]],  # touching a along its diagonal: no overlap
    [[0.5, 0.0], [1.5, 0.0], [0.5, 1.0]],  # a side along a's side, both triangles on the same side of it
    [[1.0, 0.2], [1.0, 0.9], [0.4, 0.6]],  # a side inside a's side x = 1, pointing the other way
    [[0.3, 0.0], [1.0, 0.0], [1.0, 0.8]],  # two sides on a's two sides, a corner on a's corner
])
def test_overlap_of_triangles_with_coincident_sides_takes_each_boundary_segment_once(b):
    """Faces in exact contact (sides on one line, as two blocks meeting flat): the area is the
    intersection's, zero for triangles that only touch, and the gradient still sums to zero
    (no net contact force, momentum kept); counting a shared segment from both triangles
    would give a net force, from one only a contour that does not close."""
    from shapely.geometry import Polygon

    from pfdem.laws.contact import overlap

    x = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], *b])
    grad, cen = np.zeros((6, 2)), np.zeros(2)
    for first, second in ((np.arange(3), np.arange(3, 6)), (np.arange(3, 6), np.arange(3))):
        area = overlap(x, first, second, grad, cen)
        expected = Polygon(x[:3]).intersection(Polygon(x[3:])).area
        assert abs(area - expected) < 1e-15
        assert area > 0.05 or expected == area == 0.0
        g = np.empty_like(grad)  # rows of grad follow (first, second); put them back on the nodes
        g[first], g[second] = grad[:3], grad[3:]
        assert np.allclose(g.sum(0), 0.0, atol=1e-15)
        assert abs(np.sum(x[:, 0] * g[:, 1] - x[:, 1] * g[:, 0])) < 1e-15


def test_the_separating_axis_test_rejects_exactly_the_pairs_without_overlap():
    """contact.separating_gap >= 0 (the cheap rejection before clipping) says separated only when the
    intersection has no area, and for two triangles also whenever it has none (a separating
    line always runs along a side): random pairs and neighbours sharing a side."""
    from shapely.geometry import Polygon

    from pfdem.laws.contact import separating_gap

    rng = np.random.default_rng(21)
    a, b = np.arange(3), np.arange(3, 6)
    rejected = 0
    for k in range(400):
        x = rng.random((6, 2))
        if k % 2:  # neighbours sharing a side, as cells of a mesh do
            x[3], x[4] = x[1], x[0]
        for tri in (x[:3], x[3:]):
            if np.cross(tri[1] - tri[0], tri[2] - tri[0]) < 0:
                tri[[1, 2]] = tri[[2, 1]]
        area = Polygon(x[:3]).intersection(Polygon(x[3:])).area
        if separating_gap(x, a, b) >= 0.0:
            rejected += 1
            assert area < 1e-15
        else:
            assert area > 1e-12
    assert rejected > 100


def test_the_separating_gap_is_a_lower_bound_on_the_distance_between_the_triangles():
    """contact.separating_gap is >= 0 only for triangles without a common area, and then at
    most the distance between them (the margin by which a skipped pair stays apart), with
    shapely as the independent reference; a side of zero length gives 0."""
    from shapely.geometry import Polygon

    from pfdem.laws.contact import separating_gap

    rng = np.random.default_rng(5)
    a, b = np.arange(3), np.arange(3, 6)
    apart = 0
    for _ in range(400):
        x = rng.random((6, 2))
        x[3:] += rng.normal(scale=0.5, size=2)  # some pairs far apart, some overlapping
        for tri in (x[:3], x[3:]):
            if np.cross(tri[1] - tri[0], tri[2] - tri[0]) < 0:
                tri[[1, 2]] = tri[[2, 1]]
        gap = separating_gap(x, a, b)
        pa, pb = Polygon(x[:3]), Polygon(x[3:])
        assert (gap >= 0.0) == (pa.intersection(pb).area < 1e-15)
        if gap >= 0.0:
            apart += 1
            assert gap <= pa.distance(pb) * (1 + 1e-12) + 1e-15
            assert gap > 0.0 or pa.distance(pb) < 1e-12
    assert apart > 100
    x = np.array([[0, 0], [0, 0], [0, 1], [3, 0], [4, 0], [3, 1]], float)  # a collapsed side
    assert separating_gap(x, a, b) == 0.0


def test_the_kernels_pair_evaluation_is_the_separating_test_then_the_clipping():
    """contact.pair_geometry, which the contact kernel calls for every pair whose boxes meet, gives
    separating_gap's gap and, where no side separates, overlap's area, gradient and centroid, to
    the last bit: it clips with the cross products its separating-axis test computed, side by
    side as far as the test went. Random pairs, neighbours sharing a side, and a nudged copy of
    a shared side (touching to within rounding)."""
    from pfdem.laws.contact import overlap, pair_geometry, separating_gap

    rng = np.random.default_rng(33)
    a, b = np.arange(3), np.arange(3, 6)
    grad, cen, acc = np.zeros((6, 2)), np.zeros(2), np.zeros(3)
    ref_grad, ref_cen = np.zeros((6, 2)), np.zeros(2)
    clipped = 0
    for k in range(600):
        x = rng.random((6, 2))
        if k % 3 == 1:  # neighbours sharing a side, as cells of a mesh do
            x[3], x[4] = x[1], x[0]
        if k % 3 == 2:  # the shared side moved by a few ulps, as nodes of broken edges are
            x[3], x[4] = x[1] * (1 + 4e-16 * rng.normal()), x[0] * (1 - 4e-16 * rng.normal())
        for tri in (x[:3], x[3:]):
            if np.cross(tri[1] - tri[0], tri[2] - tri[0]) < 0:
                tri[[1, 2]] = tri[[2, 1]]
        cen[:] = ref_cen[:] = 0.0
        gap, area = pair_geometry(*x.ravel(), grad, cen, acc)
        assert gap == separating_gap(x, a, b)
        if gap >= 0.0:
            assert area == 0.0
            continue
        clipped += 1
        assert area == overlap(x, a, b, ref_grad, ref_cen)
        assert np.array_equal(grad, ref_grad) and np.array_equal(cen, ref_cen)
    assert clipped > 150


def test_the_branch_free_geometry_of_a_block_is_the_pair_geometry_to_the_last_bit():
    """kernels.contact.block_geometry (pair_geometry_open over many pairs in SIMD lanes) gives,
    for every pair it calls plain, pair_geometry's gap and, where no side separates, its area,
    gradient and centroid, to the last bit; it calls plain exactly the pairs whose 18 crosses
    are all nonzero and finite (the others go back to pair_geometry). Random pairs, slightly
    overlapping neighbours at the scale of the mesh, neighbours sharing a side or a corner
    exactly (a cross 0), nudged copies of a shared side, and a non-finite corner."""
    from pfdem.laws.contact import pair_geometry, side_crosses
    from pfdem.solver.kernels.contact import block_geometry

    rng = np.random.default_rng(44)
    n = 2400
    xs = np.empty((n, 6, 2))
    for k in range(n):
        x = rng.random((6, 2))
        kind = k % 6
        if kind == 1:  # neighbours sharing a side exactly
            x[3], x[4] = x[1], x[0]
        elif kind == 2:  # the shared side moved by a few ulps
            x[3], x[4] = x[1] * (1 + 4e-16 * rng.normal()), x[0] * (1 - 4e-16 * rng.normal())
        elif kind == 3:  # cells of 0.1 mm pressed together by up to a micrometre
            x = 1e-4 * x
            x[3], x[4] = x[1] + rng.normal(scale=1e-6, size=2), x[0] + rng.normal(scale=1e-6, size=2)
        elif kind == 4:  # a shared corner
            x[3] = x[0]
        for tri in (x[:3], x[3:]):
            if np.cross(tri[1] - tri[0], tri[2] - tri[0]) < 0:
                tri[[1, 2]] = tri[[2, 1]]
        xs[k] = x
    xs[7, 1, 0] = np.inf
    xs[13, 4, 1] = np.nan
    corners = np.ascontiguousarray(xs.reshape(n, 12).T)
    gap, area, plain = np.empty(n), np.empty(n), np.empty(n, bool)
    grad, cen = np.empty((12, n)), np.empty((2, n))
    block_geometry(corners, n, gap, area, grad, cen, plain)
    g, c, acc = np.zeros((6, 2)), np.zeros(2), np.zeros(3)
    overlapping = 0
    for k in range(n):
        x = xs[k]
        crosses = [side_crosses(*p, *q, *x[3:].ravel()) for p, q in ((x[0], x[1]), (x[1], x[2]), (x[2], x[0]))]
        crosses += [side_crosses(*p, *q, *x[:3].ravel()) for p, q in ((x[3], x[4]), (x[4], x[5]), (x[5], x[3]))]
        crosses = np.array(crosses)
        assert plain[k] == (np.all(crosses != 0.0) and np.all(np.isfinite(crosses)))
        if not plain[k]:
            continue
        c[:] = 0.0
        ref_gap, ref_area = pair_geometry(*x.ravel(), g, c, acc)
        assert gap[k] == ref_gap
        if ref_gap < 0.0:
            overlapping += 1
            assert area[k] == ref_area
            assert np.array_equal(grad[:, k], g.ravel())
            assert ref_area <= 0.0 or np.array_equal(cen[:, k], c)  # the centroid of a positive area
    assert overlapping > 400 and (~plain).sum() > 2 * n // 6  # both paths exercised


def test_the_pair_kernel_adds_a_lists_forces_as_its_pairs_one_by_one():
    """kernels.contact.contact_forces gathers the pairs whose boxes meet in blocks and adds their
    forces in list order: on a list of several blocks, f, the clearances, the penalty energy and
    the friction dissipation equal those of the pairs evaluated one at a time, in order, to the
    last bit (random cells pressed together, friction on, some nodes not advanced, some pairs
    not counted)."""
    from pfdem.solver.kernels.contact import BLOCK, contact_forces

    rng = np.random.default_rng(7)
    ncell = 400
    centres = rng.random((ncell, 2)) * 0.6
    X = np.repeat(centres, 3, axis=0) + rng.normal(scale=0.05, size=(3 * ncell, 2))
    cells = np.arange(3 * ncell).reshape(ncell, 3)
    flip = np.cross(X[cells[:, 1]] - X[cells[:, 0]], X[cells[:, 2]] - X[cells[:, 0]]) < 0
    cells[flip] = cells[flip][:, [0, 2, 1]]
    u = rng.normal(scale=1e-3, size=X.shape)
    du = rng.normal(scale=1e-5, size=X.shape)
    near = np.linalg.norm(centres[:, None] - centres[None], axis=2) < 0.2
    pair_a, pair_b = np.nonzero(np.triu(near, 1))
    npair = len(pair_a)
    assert npair > 3 * BLOCK
    bond = np.full(npair, -1, np.int64)
    bond[::17] = np.arange(len(bond[::17]))
    bond_active = rng.random(len(bond[::17])) < 0.5
    kappa = rng.uniform(1.0, 2.0, npair)
    counted = rng.random(npair) < 0.9
    trusted = np.ones(npair, bool)
    advanced = rng.random(3 * ncell) < 0.9
    mass = rng.uniform(1.0, 2.0, 3 * ncell)
    path = np.ones(ncell)

    def run(sel, f, clearance):
        return contact_forces(u, X, du, pair_a[sel], pair_b[sel], bond[sel], bond_active, kappa[sel], cells,
                              advanced, counted[sel], trusted[sel], mass, 0.3, 1e-3, path, clearance, 0.0, f)

    f_list, clear_list = np.zeros_like(X), np.full(npair, -np.inf)
    potential, dissipated, _, tested, _ = run(np.arange(npair), f_list, clear_list)
    f_one, clear_one = np.zeros_like(X), np.full(npair, -np.inf)
    totals = np.zeros(2)
    for q in range(npair):
        one = clear_one[q:q + 1].copy()
        e, d, *_ = run(np.array([q]), f_one, one)
        clear_one[q] = one[0]
        totals += (e, d)
    assert np.array_equal(f_list, f_one) and np.array_equal(clear_list, clear_one)
    overlapping = np.sum(np.isinf(clear_list) & ~(bond_active[np.maximum(bond, 0)] & (bond >= 0)))
    assert overlapping > BLOCK and np.abs(f_list).max() > 0.0 and dissipated != 0.0
    # the sums are in list order, pair by pair: one float at a time
    energy = dissipation = 0.0
    for q in range(npair):
        e, d, *_ = run(np.array([q]), np.zeros_like(X), np.full(1, -np.inf))
        energy += e
        dissipation += d
    assert potential == energy and dissipated == dissipation


def test_a_side_with_a_nan_gap_is_clipped_as_the_separate_test_and_overlap_did():
    """With a non-finite coordinate, the first side the sign test calls separating can have a
    NaN gap. pair_geometry then stops there and clips, as the separating-axis test followed by
    the clipping always did: it must not go on to a later side with a finite gap and call the
    pair apart (the contact kernel gave such pairs their NaN forces, and the run's
    non-finite check stops it)."""
    from pfdem.laws.contact import overlap, pair_geometry

    x = np.array([[0.0, 0.0], [-np.inf, 0.0], [0.0, 1.0], [2.0, 0.0], [3.0, 0.0], [3.0, 1.0]])
    grad, cen, acc = np.zeros((6, 2)), np.zeros(2), np.zeros(3)
    gap, area = pair_geometry(*x.ravel(), grad, cen, acc)
    assert np.isnan(gap)  # not b's separating side's sqrt(2)
    expected = overlap(x, np.arange(3), np.arange(3, 6), np.zeros((6, 2)), np.zeros(2))
    assert np.array_equal(area, expected, equal_nan=True)


def test_the_division_free_screen_never_hides_a_ratio_above_one():
    """cohesive.beyond_strength (K_n <d_n> > t_n0 or K_s |d_s| > t_s0) is False only where the
    MAXS ratio is <= 1, to the last bit: random separations, and ones within a few ulps of
    the strengths, where rounding could differ."""
    from pfdem.laws.cohesive import beyond_strength, initiation_ratio

    rng = np.random.default_rng(8)
    kn, ks, tn0, ts0 = 2e15, 1e15, 1e7, 3e7
    dn = np.concatenate([rng.normal(scale=tn0 / kn, size=2000),
                         tn0 / kn * (1 + rng.integers(-8, 9, 2000) * 2.0**-52)])
    ds = np.concatenate([rng.normal(scale=ts0 / ks, size=2000),
                         ts0 / ks * (1 + rng.integers(-8, 9, 2000) * 2.0**-52) * rng.choice([-1, 1], 2000)])
    ratios = np.array([initiation_ratio(a, b, kn, ks, tn0, ts0) for a, b in zip(dn, ds)])
    screened = np.array([beyond_strength(a, b, kn, ks, tn0, ts0) for a, b in zip(dn, ds)])
    assert not (ratios[~screened] > 1.0).any()
    assert (ratios > 1.0).sum() > 500 and (~screened).sum() > 500  # both sides are exercised
