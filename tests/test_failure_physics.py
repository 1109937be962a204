"""The failure physics of the cohesive edges: friction on closed cracks, the Mohr-Coulomb
criterion, deletion at full damage, brittle edges, Abaqus' penalty, and the measures of a
crack pattern's preference for grain boundaries."""

import numpy as np
import pytest
from mpi4py import MPI

from pfdem import fracture
from pfdem.laws import cohesive as law
from pfdem.solver.kernels import cohesive
from tests.fragments import block_mesh, block_scene, simulate

H = 0.25e-3
#: Grain boundaries that break at the first touch (1 kPa, 1 uJ/m^2), between unbreakable grains.
FRAGILE_GB = ["interfaces.grain_boundary.tensile_strength=1e3", "interfaces.grain_boundary.shear_strength=1e3",
              "interfaces.grain_boundary.mode_I_energy=1e-6", "interfaces.grain_boundary.mode_II_energy=1e-6"]


def one_edge(u, kn, ks, tn0, ts0, g, tan_phi=0.0, mu=0.0, damage=None, slip=None, steps=1, path=None, reach=0.5):
    """One straight edge of length 1 mm along x between nodes (0, 1) of cell A and (2, 3) of cell
    B, the jump u_B - u_A at both points taken from rest to ``u`` (2,) in ``steps`` equal
    increments, or along ``path`` (k, 2); it breaks beyond ``reach`` mm. Returns (t_n, t_s, damage,
    slip, dissipated) at the end, tractions in Pa."""
    node_a, node_b = np.array([[0, 1]]), np.array([[2, 3]])
    n, t = np.array([[0.0, 1.0]]), np.array([[1.0, 0.0]])
    table = np.array([[tn0, ts0, g, g, tan_phi]])
    damage = np.zeros(2) if damage is None else damage.copy()
    slip = np.zeros(2) if slip is None else slip.copy()
    dn, ds, mode = np.zeros(2), np.zeros(2), np.full(2, -1, np.int8)
    point_force, couple = np.zeros((2, 2)), np.zeros((1, 2))
    if path is None:
        path = np.outer(np.arange(1, steps + 1) / steps, u)
    lost = 0.0
    for jump in path:
        x = np.zeros((4, 2))
        x[2:] = jump
        out = cohesive.cohesive_forces(x, np.arange(1), node_a, node_b, n, t, np.full(1, 1e-3), False,
                                       np.array([[kn, ks]]), np.zeros(1, np.int8), table, damage, dn, ds,
                                       np.ones(1, bool), mode, point_force, couple, np.zeros((2, 1), np.int64),
                                       slip, mu, reach)
        lost += out[0]
    w = 0.5e-3  # each point's weight L / 2
    return point_force[0, 1] / w, point_force[0, 0] / w, damage, slip, lost


def test_mohr_coulomb_shear_strength_grows_with_the_pressure_and_cuts_off_tension():
    """c + tan(phi) p: at p = 40 MPa and phi = 30 deg, 10 + 23.09 MPa; tension initiates at t_n0
    whatever the angle."""
    kn = ks = 1e15
    tn0, c, phi = 5e6, 10e6, np.tan(np.radians(30.0))
    p = 40e6
    dn = -p / kn
    strength = c + phi * p  # 33.09 MPa
    assert law.shear_strength(dn, kn, c, phi) == pytest.approx(strength, rel=1e-12)
    below = one_edge([0.99 * strength / ks, dn], kn, ks, tn0, c, 50.0, phi)
    above = one_edge([1.01 * strength / ks, dn], kn, ks, tn0, c, 50.0, phi)
    assert (below[2] == 0).all() and (above[2] > 0).all()
    # The same shear with no pressure: beyond the cohesion alone.
    assert (one_edge([0.5 * strength / ks, 0.0], kn, ks, tn0, c, 50.0, phi)[2] > 0).all()
    # MAXS (tan phi = 0) ignores the pressure.
    assert (one_edge([0.5 * strength / ks, dn], kn, ks, tn0, c, 50.0)[2] > 0).all()
    # Tension cut-off: t_n0 = 5 MPa initiates at K_n d_n = 5 MPa, pressure-free.
    assert (one_edge([0.0, 0.99 * tn0 / kn], kn, ks, tn0, c, 50.0, phi)[2] == 0).all()
    assert (one_edge([0.0, 1.01 * tn0 / kn], kn, ks, tn0, c, 50.0, phi)[2] > 0).all()


def test_a_broken_closed_face_carries_the_residual_coulomb_friction():
    """A fully damaged point under 20 MPa of pressure, sheared far: its shear traction is
    mu p = 0.6 x 20 MPa = 12 MPa, in the sense of the slip; opened, it carries none."""
    kn = ks = 1e15
    p = 20e6
    full = np.ones(2)
    # Pressed first, then sheared at that pressure.
    press = np.column_stack([np.zeros(10), -p / kn * np.arange(1, 11) / 10])
    shear = np.column_stack([5e-7 * np.arange(1, 51) / 50, np.full(50, -p / kn)])
    tn, ts, _, slip, lost = one_edge(None, kn, ks, 1e6, 1e6, 1.0, mu=0.6, damage=full, path=np.vstack([press, shear]))
    assert tn == pytest.approx(-p, rel=1e-12) and ts == pytest.approx(0.6 * p, rel=1e-12)
    assert slip[0] == pytest.approx(5e-7 - 0.6 * p / ks, rel=1e-9)
    # The friction work: 12 MPa over the slip, at both points of weight 0.5 mm.
    assert lost == pytest.approx(2 * 0.5e-3 * 0.6 * p * (5e-7 - 0.6 * p / ks), rel=0.03)
    tn, ts, *_ = one_edge([-5e-7, -p / kn], kn, ks, 1e6, 1e6, 1.0, mu=0.6, damage=full, steps=50)
    assert ts == pytest.approx(-0.6 * p, rel=1e-12)
    tn, ts, *_ = one_edge([5e-7, 1e-8], kn, ks, 1e6, 1e6, 1.0, mu=0.6, damage=full, steps=50)
    assert tn == 0.0 and ts == 0.0
    # Without friction the broken face slides freely.
    assert one_edge([5e-7, -p / kn], kn, ks, 1e6, 1e6, 1.0, damage=full)[1] == 0.0


def test_an_edge_too_soft_for_its_energy_fails_at_once_dissipating_what_it_held():
    """Abaqus' Table 1 read in SI: K = 3e10 Pa/m, t_n0 = 20 MPa, G = 0.5 J/m^2, so the energy held
    at initiation, t0^2 / (2 K) = 6.7 kJ/m^2, is far above G: the point fails at once."""
    k, t0, g = 3e10, 20e6, 0.5
    assert t0**2 / (2 * k) > g
    # it fails 0.67 mm open: a reach beyond that leaves the failure to the law
    _, _, damage, _, lost = one_edge([0.0, 1.001 * t0 / k], k, k, t0, 2 * t0, g, steps=50, reach=10.0)
    assert (damage == 1.0).all()
    held = 0.5 * k * (t0 / k) ** 2  # J/m^2 held when it failed
    assert lost == pytest.approx(2 * 0.5e-3 * held, rel=0.03)


def hinged_edge(angles, kn=1e12, strength=1e12, reach=0.5):
    """An edge of 1 mm along x, face A fixed, face B hinged at point 0 and swung open by each of
    ``angles`` (rad) in turn, its frame the current one. Returns per angle (|point forces|,
    dissipated, released count), the energy the edge held after each pass, the final damage
    each pass's separations (d_n, d_s) at point 1 and the points' initiation modes."""
    node_a, node_b = np.array([[0, 1]]), np.array([[2, 3]])
    n, t = np.array([[0.0, 1.0]]), np.array([[1.0, 0.0]])
    length = 1e-3
    table = np.array([[strength, strength, 1e9, 1e9, 0.0]])
    damage, dn, ds, slip = np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2)
    mode, point_force, couple = np.full(2, -1, np.int8), np.zeros((2, 2)), np.zeros((1, 2))
    stiffness, owned = np.array([[kn, kn]]), np.ones(1, bool)
    X = np.array([[0.0, 0.0], [length, 0.0], [0.0, 0.0], [length, 0.0]])
    rows, held, separations = [], [], []
    for angle in angles:
        x = X.copy()
        x[3] = length * np.array([np.cos(angle), np.sin(angle)])
        lost, _, released = cohesive.cohesive_forces(
            x - X, np.arange(1), node_a, node_b, n, t, np.full(1, length), True, stiffness, np.zeros(1, np.int8),
            table, damage, dn, ds, owned, mode, point_force, couple, np.zeros((2, 1), np.int64), slip, 0.0, reach)
        rows.append((np.abs(point_force).max() + np.abs(couple).max(), lost, released))
        held.append(cohesive.cohesive_energy(dn, ds, damage, stiffness, np.full(1, length), owned, slip, 0.0))
        separations.append((dn[1], ds[1]))
    return rows, held, damage, separations, mode


def test_an_edge_swung_past_its_reach_breaks_and_leaves_with_what_it_held():
    """A face hinged open like a door: point 1 parts by 2 L sin(theta / 2), which passes L / 2 at
    theta = 28.96 deg. Up to there the unbreakable edge holds the elastic energy of its
    separations; beyond it the edge breaks, dissipating what it held plus the work of its last
    traction over the breaking step (trapezoidal, down to zero: K d_old . (d_new - d_old) w / 2,
    d_new in the current frame, whose mid-line is L t_0 + u_B1 / 2), and carries no force
    however far the face swings on (as it neared 180 deg, the mid-line of the two faces would
    shrink to nothing and its frame turn over, reading the opening as a full compression)."""
    angles = np.radians(np.arange(1.0, 180.0, 1.0))
    kn, length = 1e12, 1e-3
    rows, held, damage, separations, mode = hinged_edge(angles, kn=kn)
    breaks = int(np.argmax([released for *_, released in rows]))
    assert np.degrees(angles[breaks]) == pytest.approx(29.0)  # the first whole degree past 28.96
    assert all(force > 0 and lost == 0.0 for force, lost, _ in rows[:breaks])
    force, lost, _ = rows[breaks]
    jump = length * np.array([np.cos(angles[breaks]) - 1.0, np.sin(angles[breaks])])  # u_B1
    mid = np.array([length, 0.0]) + jump / 2
    t = mid / np.linalg.norm(mid)
    new = np.array([jump @ np.array([-t[1], t[0]]), jump @ t])
    old = np.array(separations[breaks - 1])
    expected = held[breaks - 1] + 0.5 * (length / 2) * kn * old @ (new - old)
    assert held[breaks - 1] > 0 and lost == pytest.approx(expected, rel=1e-12)
    assert lost > held[breaks - 1]  # the edge was still being stretched
    assert mode[1] == 0  # it never initiated: broken by its opening, which is mostly normal
    assert all(force == 0.0 and released == 1 for force, _, released in rows[breaks:])
    assert sum(lost for _, lost, _ in rows[breaks + 1:]) == 0.0 and held[-1] == 0.0
    assert (damage == 1.0).all()
    # A reach beyond the swing keeps the edge whole: it never breaks.
    whole, _, intact, _, _ = hinged_edge(angles[:60], reach=10.0)
    assert all(released == 0 for *_, released in whole) and (intact == 0.0).all()


@pytest.mark.parametrize("mu", [0.3, 0.6])
def test_a_block_pressed_on_a_broken_closed_interface_stops_at_the_coulomb_distance(tmp_path, mu):
    """A block on a heavy base, bonded by a grain boundary that breaks at the first touch, pressed
    onto it by g and launched sideways at v0: it slides on the fully damaged, closed interface
    and stops after s = v0^2 / (2 mu g). Contact is off, so the friction can only be the cohesive
    edges' own (before, a broken closed edge had none, and the block slid 2.6 times as far). The
    block bounces on its interface, which opens now and then: 5 % over s is allowed."""
    v0, g = 2.0, 8e4
    mesh = block_mesh([(1e-3, 0.0, 2e-3, 0.5e-3, 0), (0.0, -0.75e-3, 6e-3, 0.75e-3, 1)], H)
    stop = v0 / (mu * g)
    scene = block_scene((2e-3, 0.25e-3), 1.3 * stop, [f"contact.friction={mu}", "minerals.1.density=2.65e7",
                                                      "output.history_every=1e-6", "contact.model='none'",
                                                      *FRAGILE_GB])

    def on_top(X):
        return X[:, 1] > 0.0

    sim = simulate(mesh, scene, tmp_path, initial_velocity=lambda X, C: np.where(on_top(C)[:, None], [v0, 0.0], 0.0),
                   body_acceleration=lambda X, C: np.where(on_top(C)[:, None], [0.0, -g], 0.0))
    m = sim.model
    top = on_top(m.node_places(np.arange(m.nnodes))[1])
    gb = m.edges.kind == 1
    assert (m.edges.edge_damage()[gb] >= 1).all()  # broken, and still the cohesive kernel's
    assert np.isin(np.flatnonzero(gb), m.edges.in_kernel).all()
    slid = (m.mass[top] * sim.u[top, 0]).sum() / m.mass[top].sum()
    base_moved = (m.mass[~top] * sim.u[~top, 0]).sum() / m.mass[~top].sum()
    expected = v0**2 / (2 * mu * g)
    assert abs((slid - base_moved) - expected) < 0.05 * expected
    assert abs(sim.v[top, 0].mean()) < 0.03 * v0


def test_a_deleted_edge_transmits_nothing(tmp_path):
    """Two grains bonded by a weak boundary, pulled apart and driven back together by body forces:
    with on_failure = "delete" the broken boundary is gone and nothing stops them: they pass
    into each other, while with contact (the default) they are stopped at the closed crack."""
    left, right = (0.0, 0.0, 1e-3, 1e-3, 0), (1e-3, 0.0, 1e-3, 1e-3, 1)
    mesh = block_mesh([left, right], H)
    v, g = 1.0, 1e5
    weak = [*FRAGILE_GB, "minerals.1.density=2570", "minerals.1.youngs_modulus=60e9", "minerals.1.poisson_ratio=0.29"]
    result = {}
    for mode in ("delete", "contact"):
        record = []

        def side(X):  # -1 left grain, +1 right grain, from the node's cell centroid
            return np.where(X[:, :1] < 1e-3, -1.0, 1.0)

        def gap(state, record=record):
            m = state.sim.model
            x = m.X + state.u
            lhs = side(m.node_places(np.arange(m.nnodes))[1])[:, 0] < 0
            record.append(x[lhs, 0].max() - x[~lhs, 0].min())

        scene = block_scene((0.5e-3, 0.5e-3), 4 * v / g, [*weak, f"interfaces.on_failure='{mode}'"])
        out = tmp_path / mode
        out.mkdir()
        sim = simulate(mesh, scene, out, initial_velocity=lambda X, C: side(C) * [v, 0.0],
                       body_acceleration=lambda X, C: -side(C) * [g, 0.0], probe=gap)
        result[mode] = (np.array(record), sim)
    overlap, sim = result["delete"]
    gb = sim.model.edges.kind == 1
    assert (sim.model.edges.edge_damage()[gb] >= 1).all()
    assert not np.isin(np.flatnonzero(gb), sim.model.edges.in_kernel).any()
    assert not sim.contact.on  # no face was handed to contact
    assert overlap.max() > 0.2 * H  # they passed into each other (80 um by the end): nothing held them apart
    assert result["contact"][0].max() < 0.01 * H  # contact stopped them


def test_abaqus_penalty_is_the_stiffness_over_the_constitutive_thickness():
    """Table 1 read in mm-N-MPa: E_nn = 3e4 MPa over T0 = 1 mm is K = 3e13 Pa/m on every edge; the
    energies of 500 J/m^2 need no raising."""
    from pfdem.mesh import build_mesh
    from pfdem.partition import distribute
    from pfdem.scene import load_scene
    from pfdem.solver.model import Model

    sets = ["interfaces.stiffness=3e10", "interfaces.constitutive_thickness=1e-3"]
    for kind in ("intragranular", "grain_boundary"):
        sets += [f"interfaces.{kind}.mode_I_energy=500", f"interfaces.{kind}.mode_II_energy=500"]
    scene = load_scene("paper-baseline", sets + ["geometry.h_outer=1.5e-3"])
    m = Model(scene, distribute(build_mesh(scene), MPI.COMM_WORLD))
    assert np.all(m.edges.stiffness == 3e13) and not m.edges.raised.any()
    brittle = load_scene("paper-baseline", ["interfaces.stiffness=3e10", "interfaces.consistency='brittle'",
                                            "geometry.h_outer=1.5e-3"])
    mb = Model(brittle, distribute(build_mesh(brittle), MPI.COMM_WORLD))
    assert np.all(mb.edges.stiffness == 3e10) and not mb.edges.raised.any()  # as given, though inconsistent


def test_the_preference_measures_on_a_synthetic_crack_set():
    """Outside a crushed zone of 2 mm: 10 mm of grain boundary (4 broken) and 90 mm of
    intragranular edges (9 broken); inside it everything breaks and does not count. Then the
    intergranular fraction is 4 / 13, the debonded share of the boundaries 0.4, the broken
    share of the grains' edges 0.1, and the preference (0.4 / 0.1) = 4, the odds ratio
    (4 / 9) / (10 / 90)."""
    length = np.concatenate([np.full(10, 1e-3), np.full(90, 1e-3), np.full(50, 1e-3)])
    gb = np.concatenate([np.ones(10, bool), np.zeros(90, bool), np.arange(50) % 2 == 0])
    broken = np.concatenate([np.arange(10) < 4, np.arange(90) < 9, np.ones(50, bool)])
    radius = np.concatenate([np.full(100, 5e-3), np.full(50, 1e-3)])
    got = fracture.path_preference(length, gb, broken, radius, 2e-3, MPI.COMM_SELF)
    assert got["intergranular_fraction_outside_crushed"] == pytest.approx(4 / 13)
    assert got["grain_boundary_debonded_fraction"] == pytest.approx(0.4)
    assert got["intragranular_broken_fraction"] == pytest.approx(0.1)
    assert got["gb_preference"] == pytest.approx((4 / 9) / (10 / 90)) == pytest.approx(4.0)
    # No preference: both kinds broken in proportion to their length.
    even = fracture.path_preference(length[:100], gb[:100], np.arange(100) % 5 == 0, radius[:100], 0.0,
                                    MPI.COMM_SELF)
    assert even["gb_preference"] == pytest.approx(1.0)
    nothing = fracture.path_preference(length, gb, np.zeros(150, bool), radius, 0.0, MPI.COMM_SELF)
    assert nothing["gb_preference"] is None and nothing["intergranular_fraction_outside_crushed"] is None
    # A homogeneous material has no grain boundary to prefer: undefined, not 0.
    uniform = fracture.path_preference(length, np.zeros(150, bool), broken, radius, 0.0, MPI.COMM_SELF)
    assert uniform["gb_preference"] is None and uniform["grain_boundary_debonded_fraction"] is None
    assert uniform["intergranular_fraction_outside_crushed"] == 0.0
    # A shattered specimen: everything inside the crushed zone, nothing outside to measure.
    shattered = fracture.path_preference(length, gb, broken, radius, 1.0, MPI.COMM_SELF)
    assert all(value is None for value in shattered.values())

