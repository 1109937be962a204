"""Extrinsic cohesive edges: the continuum until an edge fails, then a cut with linear softening.

Before any cut the mesh must be the continuous mesh of ``interfaces.model = "none"``; a cut
must split the nodes at its vertices as the fan's connectivity says, conserve momentum and
dissipate exactly the fracture energy of the edge's kind.
"""

import numpy as np
import pytest
from mpi4py import MPI

from pfdem.laws import extrinsic as law
from pfdem.mesh import build_mesh
from pfdem.partition import distribute
from pfdem.scene import load_scene
from pfdem.solver.model import Model
from tests.fragments import block_mesh, block_scene, momentum, simulate

H = 0.125e-3
EXTRINSIC = ["interfaces.model='extrinsic'"]
#: Two equal grains (feldspar both) meeting along x = 1 mm, bonded by a grain boundary of 30 MPa.
SAME_GRAINS = ["minerals.1.density=2570", "minerals.1.youngs_modulus=60e9", "minerals.1.poisson_ratio=0.29"]


def boundary(t_n0=30e6, t_s0=30e6, g_I=10.0, g_II=10.0):
    return [f"interfaces.grain_boundary.tensile_strength={t_n0}", f"interfaces.grain_boundary.shear_strength={t_s0}",
            f"interfaces.grain_boundary.mode_I_energy={g_I}", f"interfaces.grain_boundary.mode_II_energy={g_II}"]


def pulled_bar(tmp_path, v_left, v_right, gb, t_end=1.5e-6):
    """Two grains 1 mm x 0.25 mm side by side, thrown apart with the velocities of each side
    (m/s, vectors); returns the simulation and, at every history row, (t, momentum, energies)."""
    mesh = block_mesh([(0.0, 0.0, 1e-3, 0.25e-3, 0), (1e-3, 0.0, 1e-3, 0.25e-3, 1)], H)
    scene = block_scene((0.5e-3, 0.1e-3), t_end, [*EXTRINSIC, *SAME_GRAINS, *gb])
    rows = []

    def watch(state):
        p = MPI.COMM_WORLD.allreduce(momentum(state.sim, state.v))
        rows.append((state.t, p, state.energies()))

    def throw(X, C):
        return np.where(C[:, :1] < 1e-3, np.asarray(v_left, float), np.asarray(v_right, float))

    sim = simulate(mesh, scene, tmp_path, initial_velocity=throw, probe=watch)
    return sim, rows


def boundary_edges(sim):
    e = sim.model.edges
    return e.kind == 1


@pytest.mark.parametrize("direction", ["mode I", "mode II"])
def test_a_bar_pulled_apart_dissipates_the_kinds_fracture_energy(tmp_path, direction):
    """Pulled apart (mode I, G = 10 J/m^2) or sheared (mode II: t_s0 = 10 MPa, G_II = 4 J/m^2
    against G_I = 10 J/m^2): the boundary alone is cut, with the mode that reached the
    strength, softens and fails, dissipating G of its mode over its 0.25 mm to 1e-6."""
    if direction == "mode I":
        v, gb, energy = ([-6.0, 0.0], [6.0, 0.0]), boundary(), 10.0
    else:
        v, gb, energy = ([0.0, -6.0], [0.0, 6.0]), boundary(t_s0=10e6, g_II=4.0), 4.0
    sim, rows = pulled_bar(tmp_path, *v, gb)
    e = sim.model.edges
    gb = boundary_edges(sim)
    assert (e.edge_damage()[gb] >= 1).all() and not (~e.welded[~gb]).any()  # the boundary alone, all of it
    mode = e.edge_mode()[gb & e.owned]
    assert (mode == (0 if direction == "mode I" else 1)).all()
    assert rows[-1][2].dissipated == pytest.approx(energy * 0.25e-3, rel=1e-6)
    assert abs(rows[-1][2].balance_error) < 2e-3


def test_unequal_energies_take_the_mix_at_insertion(tmp_path):
    """Pulled apart with G_II = 4 J/m^2 < G_I = 10 J/m^2: the traction recovered at the bar's
    corners has a shear part (free surfaces), so each edge's G_c sits between the two, by the
    power law on the mix at insertion; the dissipation is the sum of the edges' G_c L to 1e-9."""
    sim, rows = pulled_bar(tmp_path, [-6.0, 0.0], [6.0, 0.0], boundary(g_II=4.0))
    e = sim.model.edges
    gb = boundary_edges(sim)
    tn, ts = e.t0[gb].T
    m_I = tn**2 / (tn**2 + (ts / e.beta[gb]) ** 2)
    g_c = 1.0 / (m_I / 10.0 + (1.0 - m_I) / 4.0)
    assert (g_c < 10.0).all() and (g_c > 0.95 * 10.0).all()
    assert 0.5 * e.strength[gb, 0] * e.strength[gb, 1] == pytest.approx(g_c, rel=1e-12)
    assert rows[-1][2].dissipated == pytest.approx(float((g_c * e.length[gb]).sum()), rel=1e-9)


def test_equal_energies_are_dissipated_whatever_the_mix():
    """The mixed-mode toughness of equal G_I = G_II is G for any traction at insertion, and the
    dissipation to failure is sigma_c d_c / 2 = G_c along any path (the law's work is t dd)."""
    beta = 2.0
    for tn, ts in ((30e6, 0.0), (20e6, 30e6), (5e6, 55e6), (-10e6, 60e6)):
        sc, dc = law.strength_at_insertion(tn, ts, beta, 7.0, 7.0)
        assert 0.5 * sc * dc == pytest.approx(7.0, rel=1e-14)
        # Work of the tractions along a curved opening path to failure, by the trapezoidal rule.
        path = np.linspace(0.0, 1.0, 20001) ** 2
        dn, ds = 1.2 * dc * path, 0.8 * dc * np.sin(3 * path) / beta
        dmax, work, trac, last = 0.0, 0.0, None, (0.0, 0.0)
        for a, b in zip(dn, ds):
            t = law.tractions(a, b, dmax, sc, dc, beta, 0.0, max(tn, 0.0), ts)
            if trac is not None:
                work += 0.5 * ((trac[0] + t[0]) * (a - last[0]) + (trac[1] + t[1]) * (b - last[1]))
            trac, last, dmax = t, (a, b), t[2]
        assert dmax >= dc and work == pytest.approx(7.0, rel=1e-4)
        assert law.dissipated(0.0, dmax, sc, dc) == pytest.approx(7.0, rel=1e-14)


def test_a_mixed_mode_cut_conserves_momentum_and_dissipates_g(tmp_path):
    """Thrown apart obliquely and unevenly (net momentum): the total momentum stays what it was
    through every cut, to round-off, and the boundary dissipates G (equal energies)."""
    sim, rows = pulled_bar(tmp_path, [-3.0, -4.0], [9.0, 2.0], boundary(g_I=6.0, g_II=6.0))
    e = sim.model.edges
    assert (e.edge_damage()[boundary_edges(sim)] >= 1).all()
    p0 = rows[0][1]
    scale = np.abs(p0).max()
    drift = max(np.abs(p - p0).max() for _, p, _ in rows)
    assert drift < 1e-12 * scale
    assert rows[-1][2].dissipated == pytest.approx(6.0 * 0.25e-3, rel=1e-6)
    # Both mode terms acted: the tractions at insertion were mixed.
    gb = boundary_edges(sim) & e.owned
    assert (np.abs(e.t0[gb, 1]) > 0.05 * np.abs(e.t0[gb, 0])).all()


def fan_model(shape):
    """A model of extrinsic edges on a block of ``shape`` (nx, ny) cells of leg H, serial."""
    nx, ny = shape
    mesh = block_mesh([(0.0, 0.0, nx * H, ny * H, 0)], H)
    scene = block_scene((H, H), 1e-6, EXTRINSIC)
    return Model(scene, distribute(mesh, MPI.COMM_SELF, overlap=1))


def cut_and_count(model, vertex, edges):
    """Cut these edges (by the model's edge index) and return the nodes (groups) at the vertex."""
    model.edges.welded[edges] = False
    model.groups.cut(np.asarray(edges))
    return model.groups.groups_at(vertex)


def test_a_vertex_splits_into_as_many_nodes_as_its_fan_has_pieces():
    """Interior vertex (a fan of six cells, a cycle): 1, 2, 3 and all 6 cuts give 1, 2, 3 and 6
    nodes; boundary vertex (an open fan of three cells): the first cut already gives two."""
    m = fan_model((4, 4))
    xy = m.part.vertex_xy
    ids = m.part.vertex_id
    centre = ids[np.argmin(np.linalg.norm(xy - [2 * H, 2 * H], axis=1))]
    at = np.flatnonzero((m.edges.vertices == centre).any(1))
    angle = np.arctan2(*(m.edges.mid[at] - [2 * H, 2 * H]).T[::-1])
    around = at[np.argsort(angle)]  # the six edges in turn round the vertex
    assert len(around) == 6 and m.groups.groups_at(centre) == 1
    assert cut_and_count(m, centre, [around[0]]) == 1  # still connected the other way round
    assert cut_and_count(m, centre, [around[3]]) == 2
    assert cut_and_count(m, centre, [around[1]]) == 3
    assert cut_and_count(m, centre, around) == 6

    m = fan_model((4, 4))
    side = m.part.vertex_id[np.argmin(np.linalg.norm(m.part.vertex_xy - [2 * H, 0.0], axis=1))]
    at = np.flatnonzero((m.edges.vertices == side).any(1))  # interior edges only: the fan's two
    assert m.groups.groups_at(side) == 1
    assert cut_and_count(m, side, [at[0]]) == 2
    assert cut_and_count(m, side, at) == len(at) + 1


def test_nothing_failing_is_the_continuous_mesh(tmp_path):
    """Unbreakable extrinsic edges: the same step and the same gauges and energies as the mesh
    without cohesive edges, to round-off (the ring with a JWL load, contact off)."""
    unbreakable = [f"interfaces.{k}.{s}=1e12" for k in ("intragranular", "grain_boundary")
                   for s in ("tensile_strength", "shear_strength")]
    common = ["t_end=2e-6", "geometry.h_outer=1.2e-3", "contact.model='none'", "output.every=0"]
    runs = {}
    for model in ("extrinsic", "none"):
        scene = load_scene("paper-baseline", [*common, *unbreakable, f"interfaces.model='{model}'"])
        rows = []
        out = tmp_path / model
        out.mkdir()
        sim = simulate(build_mesh(scene), scene, out, probe=lambda s, rows=rows: rows.append(
            (s.energies().kinetic, s.energies().strain, s.energies().external_work)))
        runs[model] = sim, np.array(rows), np.loadtxt(out / "gauges.csv", delimiter=",", skiprows=1,
                                                      usecols=range(4, 13))
    (xs, xr, xg), (ns, nr, ng) = runs["extrinsic"], runs["none"]
    assert xs.dt == ns.dt and xs.steps_taken == ns.steps_taken
    assert np.abs(xr - nr).max() <= 1e-10 * np.abs(nr).max()
    for col in range(xg.shape[1]):
        assert np.abs(xg[:, col] - ng[:, col]).max() <= 1e-9 * np.abs(ng[:, col]).max() + 1e-12
    assert not (~xs.model.edges.welded).any()


@pytest.mark.parametrize("mu", [0.3, 0.6])
def test_a_failed_closed_cut_carries_coulomb_friction(mu):
    """One failed edge (d_max > d_c) pressed closed by 1 um against K_c and slid along: its shear
    traction sticks (K_c d_s) until it reaches mu K_c |d_n|, then slides at it; the work beyond
    the elastic stick is dissipated, mu K_c |d_n| per unit slip and area, to 1e-12."""
    from pfdem.solver.kernels.extrinsic import extrinsic_forces

    length, kc, closed = 1e-3, 1e14, -1e-6
    node_a, node_b = np.array([[0, 1]]), np.array([[2, 3]])
    arrays = dict(normal=np.array([[0.0, 1.0]]), tangent=np.array([[1.0, 0.0]]), length=np.array([length]),
                  kc=np.array([kc]), beta=np.array([2.0]), strength=np.array([[30e6, 1e-8]]), t0=np.zeros((1, 2)))
    dmax, damage, dn, ds = np.full(2, 2e-8), np.ones(2), np.zeros(2), np.zeros(2)
    force, couple, events, slip = np.zeros((2, 2)), np.zeros((1, 2)), np.zeros((2, 1), np.int64), np.zeros(2)
    limit = mu * kc * -closed
    stick = limit / kc
    total, slides = 0.0, []
    for s in np.linspace(0.0, 10 * stick, 401)[1:]:
        u = np.array([[0.0, 0.0], [0.0, 0.0], [s, closed], [s, closed]])
        out = extrinsic_forces(u, np.array([0]), node_a, node_b, arrays["normal"], arrays["tangent"],
                               arrays["length"], False, arrays["kc"], arrays["beta"], arrays["strength"],
                               arrays["t0"], dmax, damage, dn, ds, np.array([True]), force, couple, events, 0.5,
                               slip, mu)
        total += out[0]
        slides.append(force[0, 0] / (0.5 * length))
    slides = np.array(slides)
    assert slides[-1] == pytest.approx(limit, rel=1e-12) and slides.max() <= limit * (1 + 1e-12)
    assert force[0, 1] / (0.5 * length) == pytest.approx(kc * closed, rel=1e-12)  # the faces' compression
    # Dissipated: the friction's work past the stick, mu K_c |d_n| (s_end - stick) per unit area.
    assert total == pytest.approx(limit * (10 * stick - stick) * length, rel=1e-9)




def test_an_adaptive_extrinsic_run_starts_at_the_continuums_step_and_keeps_the_ranks_identical(tmp_path):
    """solver.time_step = "adaptive" with extrinsic edges (the paper baseline, 3 us): the step
    starts at the welded continuum's (no contact, no springs), is re-estimated as edges are cut
    and as contact's candidate list changes (its springs at the listed cells' nodes only), never
    exceeds the all-cut bound; the balance closes and 2 ranks equal 1."""
    import json

    from conftest import run_pfdem

    runs = {}
    for ranks in (1, 2):
        runs[ranks] = tmp_path / f"r{ranks}"
        r = run_pfdem("run", "paper-baseline", "-o", str(runs[ranks]), "-q", "--set", "t_end=3e-6",
                      "--set", "output.every=0", "--set", "solver.time_step='adaptive'",
                      "--set", "interfaces.model='extrinsic'", ranks=ranks)
        assert r.returncode == 0, r.stderr
    assert (runs[1] / "gauges.csv").read_bytes() == (runs[2] / "gauges.csv").read_bytes()
    s = json.loads((runs[1] / "summary.json").read_text())
    welded = json.loads((runs[1] / "summary.json").read_text())["dt_stable_estimate"] * 0.5
    step = s["time_step"]
    assert step["dt_max"] == pytest.approx(welded, rel=0.02) and step["changes"] >= 2
    assert step["dt_min"] < 0.5 * step["dt_max"]  # cut edges' springs and contact shortened it
    e = np.genfromtxt(runs[1] / "energy.csv", delimiter=",", names=True)
    late = e["external_work"] > 0.01 * e["external_work"].max()
    assert np.abs(e["balance_error"][late]).max() < 0.01


def test_contacts_rows_count_only_the_listed_cells_when_asked():
    """Contact's Gershgorin rows: at every node for the fixed step; at the nodes of the candidate
    list's cells for the adaptive one, so none before there is a list."""
    from pfdem.solver.contact import Contact

    m = fan_model((3, 3))
    c = Contact(block_scene((H, H), 1e-6, EXTRINSIC), m, m.part, MPI.COMM_SELF)
    every = c.stiffness_rows()
    assert (every > 0).all() and len(every) == m.nnodes
    assert not c.stiffness_rows(listed_only=True).any()


def test_the_traction_at_insertion_lies_on_the_failure_surface_compression_included():
    """The recovered traction, past the strength by one step, is brought back along its ray onto
    the surface: 1/r of it with MAXS; with Mohr-Coulomb the shear line t_s0 + tan(phi) <-t_n>,
    which 1/r would overshoot (its intercept does not scale). The law starts from it, its
    compression included."""
    tn0, ts0, tan_phi = 30e6, 60e6, np.tan(np.radians(30.0))
    tn, ts = 33e6, 20e6  # tension, MAXS
    r = law.insertion_ratio(tn, ts, tn0, ts0, 0.0)
    assert law.surface_scale(tn, ts, tn0, ts0, 0.0) == pytest.approx(1.0 / r, rel=1e-15)
    tn, ts = -100e6, 125e6  # shear under compression, Mohr-Coulomb
    r = law.insertion_ratio(tn, ts, tn0, ts0, tan_phi)
    s = law.surface_scale(tn, ts, tn0, ts0, tan_phi)
    assert r > 1 and abs(s * ts) == pytest.approx(ts0 + tan_phi * -s * tn, rel=1e-14)
    assert abs(ts / r) > ts0 + tan_phi * -tn / r  # 1/r lands outside the surface
    beta = ts0 / tn0
    sc, dc = law.strength_at_insertion(s * tn, s * ts, beta, 1.0, 1.0)
    t = law.tractions(0.0, 0.0, 0.0, sc, dc, beta, 1e14, s * tn, s * ts)
    assert t[:2] == (s * tn, s * ts)  # the compression carried at the cut


def test_extrinsic_edges_without_contact_are_warned_of():
    from pfdem.scene.validate import warnings

    quiet = warnings(load_scene("paper-baseline", [*EXTRINSIC]))
    loud = warnings(load_scene("paper-baseline", [*EXTRINSIC, "contact.model='none'"]))
    assert not any("contact.model" in w for w in quiet)
    assert sum("cut faces carry no compression" in w for w in loud) == 1
