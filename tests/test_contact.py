"""Fragments: contact between bodies, friction, spinning fragments and closed cracks.

Each test runs the full stepper (model, contact search and forces, energies) on block
meshes and checks a result known in closed form.
"""

import numpy as np
import pytest

from pfdem.solver import search
from pfdem.solver.kernels.arrays import distinct_sorted
from tests.fragments import block_mesh, block_scene, momentum, simulate, twin_runs

H = 0.25e-3  # element leg, m



def test_candidate_search_finds_exactly_the_brute_force_pairs():
    rng = np.random.default_rng(2)
    mesh = block_mesh([(0, 0, 3e-3, 2e-3, 0)], H)
    x = mesh.points[mesh.cells].reshape(-1, 2) + rng.normal(size=(3 * len(mesh.cells), 2)) * 2e-5
    cell_nodes = np.arange(3 * len(mesh.cells)).reshape(-1, 3)
    nodes = np.arange(0, len(x), 2)
    cells = np.arange(0, len(mesh.cells), 3)
    i, j = search.candidate_pairs(x, nodes, nodes // 3, cells, cell_nodes, 0.3 * H)
    ref = search.brute_force_pairs(x, nodes, nodes // 3, cells, cell_nodes, 0.3 * H)
    assert sorted(zip(i.tolist(), j.tolist())) == sorted(zip(ref[0].tolist(), ref[1].tolist()))
    assert len(i) > len(nodes)


def test_the_search_keys_each_candidate_by_its_cells_serial_ids_lower_first_and_only_with_an_owned_cell():
    # The rebuild's search writes a key per (node, cell) found instead of the two entries: the
    # same pairs as keying the brute-force pairs by hand, on cells numbered apart from their
    # serial ids, some of them ghosts.
    rng = np.random.default_rng(5)
    mesh = block_mesh([(0, 0, 3e-3, 2e-3, 0)], H)
    ncell = len(mesh.cells)
    x = mesh.points[mesh.cells].reshape(-1, 2) + rng.normal(size=(3 * ncell, 2)) * 2e-5
    cell_nodes = np.arange(3 * ncell).reshape(-1, 3)
    layer = np.sort(rng.choice(ncell, ncell // 2, replace=False)).astype(np.int32)
    nodes = cell_nodes[layer].ravel()
    cell_id = rng.permutation(ncell).astype(np.int32) + 7
    owned = rng.random(ncell) < 0.6
    span = int(cell_id.max()) + 1
    args = (x, nodes, np.arange(len(nodes)) // 3, np.arange(len(layer)), cell_nodes[layer], 0.3 * H)
    keys = search.candidate_keys(*args, layer, cell_id, owned, span)
    i, j = search.brute_force_pairs(*args)
    a, b = layer[i // 3], layer[j]
    kept = owned[a] | owned[b]
    lo = np.minimum(cell_id[a], cell_id[b])[kept].astype(np.int64)
    hi = np.maximum(cell_id[a], cell_id[b])[kept]
    assert sorted(keys.tolist()) == sorted((lo * span + hi).tolist())
    assert 0 < len(keys) < len(i)  # some pairs have no owned cell; each found pair once per node
    assert np.array_equal(search.pair_keys(a, b, cell_id, owned, span), (lo * span + hi))
    assert np.array_equal(distinct_sorted(np.sort(keys)), np.unique(keys))
    # And each key's cells come back from it: the lower serial id first.
    order = np.argsort(cell_id)
    ca, cb = search.cells_of_keys(np.unique(keys), span, cell_id[order], order)
    assert np.array_equal(cell_id[ca].astype(np.int64) * span + cell_id[cb], np.unique(keys))
    assert (cell_id[ca] < cell_id[cb]).all()


def test_the_binned_layer_finds_the_pairs_of_new_cells_that_a_direct_search_finds():
    """search.LayerBins, which keeps an extension's search near the cells that join the layer:
    binned at the build, with every node moved up to half the margin since, the pairs between
    the joining cells and the binned ones (both ways, at a margin grown by twice the largest
    move) are exactly those of the brute-force search at the current positions."""
    rng = np.random.default_rng(3)
    mesh = block_mesh([(0, 0, 3e-3, 2e-3, 0)], H)
    X = mesh.points[mesh.cells].reshape(-1, 2)
    cell_nodes = np.arange(3 * len(mesh.cells)).reshape(-1, 3)
    margin = 0.3 * H
    u_built = rng.normal(size=X.shape) * 2e-5
    joining = rng.choice(len(cell_nodes), 40, replace=False)
    layer = np.setdiff1d(np.arange(len(cell_nodes)), joining)
    bins = search.LayerBins(X, u_built, cell_nodes, layer, 3.0 * margin)
    step = rng.normal(size=X.shape)
    u = u_built + 0.5 * margin * step / np.linalg.norm(step, axis=1).max()  # the largest move: margin / 2
    move = float(np.linalg.norm(u - u_built, axis=1).max())
    a, b = bins.pairs(X, u, cell_nodes, joining, margin + 2 * move, move)
    x, grown = X + u, margin + 2 * move
    nodes = cell_nodes[joining].ravel()
    i, j = search.brute_force_pairs(x, nodes, nodes // 3, layer, cell_nodes, grown)  # joining nodes, layer cells
    direct = list(zip((nodes[i] // 3).tolist(), layer[j].tolist()))
    nodes = cell_nodes[layer].ravel()
    i, j = search.brute_force_pairs(x, nodes, nodes // 3, joining, cell_nodes, grown)  # layer nodes, joining cells
    direct += list(zip((nodes[i] // 3).tolist(), joining[j].tolist()))
    # The same (node's cell, cell) hits, each once per node inside the cell's grown box.
    assert sorted(zip(a.tolist(), b.tolist())) == sorted(direct) and len(set(direct)) > 2 * len(joining)


def test_a_cell_that_outruns_the_margin_is_searched_again_alone_and_meets_what_it_reaches():
    """A fragment flying through the layer: one cell of a block jumps 0.55 mm towards a second
    block 0.6 mm away, far more than half the search margin, while the other cells stir by
    less than a quarter of it. The cell alone is searched again from where it is (no
    rebuild), and when it moves on by nearly half the margin into the second block, every
    pair that touches is in the list, its pairs with the second block's cells among them
    (which it could not have had at the build)."""
    from mpi4py import MPI

    from pfdem.partition import distribute
    from pfdem.solver.stepper import Simulation

    mesh = block_mesh([(0, 0, 2e-3, 2e-3, 0), (2.6e-3, 0, 2e-3, 2e-3, 0)], H)
    scene = block_scene((1e-3, 1e-3), 1e-6)
    sim = Simulation(scene, distribute(mesh, MPI.COMM_SELF, overlap=1), MPI.COMM_SELF)
    contact, m = sim.contact, sim.model
    margin = contact.margin
    u = np.zeros_like(m.X)
    contact.update(u)
    assert contact.rebuilds == 1
    corners = m.X[m.cell_nodes]
    on_face = np.isclose(corners[:, :, 0].max(1), 2e-3) & (np.abs(corners[:, :, 1].mean(1) - 1e-3) < H)
    flyer = int(np.flatnonzero(on_face)[0])
    u = np.random.default_rng(4).uniform(-1, 1, u.shape) * 0.15 * margin  # at most 0.21 margin
    u[m.cell_nodes[flyer]] = [0.55e-3, 0.0]
    listed, version = contact.pair_key.copy(), contact.version
    contact.update(u)
    assert (contact.rebuilds, contact.refreshes) == (1, 1)
    # What the list of the version before lacks: exactly the pairs the search added.
    a, b = contact.pairs_added_since(version)
    added = np.setdiff1d(contact.pair_key, listed)
    assert len(added) > 0 and np.array_equal(np.sort(contact._canonical_pairs(a, b)[2]), added)
    a, b = contact.pairs_added_since(version - 1)  # two changes behind: every listed pair
    assert np.array_equal(a, contact.pair_a) and np.array_equal(b, contact.pair_b)
    # On by 0.49 margin: 0.011 mm into the second block's face at x = 2.6 mm.
    u[m.cell_nodes[flyer]] = [0.55e-3 + 0.49 * margin, 0.0]
    contact.update(u)
    assert (contact.rebuilds, contact.refreshes) == (1, 1)
    layer = contact.layer
    nodes = m.cell_nodes[layer].ravel()
    i, j = search.brute_force_pairs(m.X + u, nodes, nodes // 3, layer, m.cell_nodes, 0.0)  # touching
    a, b = nodes[i] // 3, layer[j]
    assert np.isin(contact._canonical_pairs(a, b)[2], contact.pair_key).all()
    met = np.where(a == flyer, b, a)[(a == flyer) | (b == flyer)]
    assert (m.X[m.cell_nodes[met], 0].min(1) >= 2.6e-3 - 1e-12).any()


def run_collision(tmp_path, v=5.0, gap=0.05e-3):
    """Two equal elastic blocks 2 x 1 mm meeting head-on at +-v, frictionless."""
    mesh = block_mesh([(0, 0, 2e-3, 1e-3, 0), (2e-3 + gap, 0, 2e-3, 1e-3, 0)], H)
    centre = 2e-3 + gap / 2
    record = []

    def monitor(state):
        m = state.sim.model
        x = m.X + state.u
        left = m.X[:, 0] < centre
        overlap = x[left, 0].max() - x[~left, 0].min()
        e = state.energies()
        record.append((state.t, overlap, *momentum(state.sim, state.v), e.held, e.kinetic))

    scene = block_scene((1e-3, 0.5e-3), 2 * (gap / 2) / v + 4e-6)
    sim = simulate(mesh, scene, tmp_path, initial_velocity=lambda X, C: np.where(X[:, :1] < centre, v, -v) * [1.0, 0.0],
                   probe=monitor)
    return sim, np.array(record), mesh


def test_colliding_blocks_conserve_momentum_do_not_interpenetrate_and_rebound_elastically(tmp_path):
    sim, rec, mesh = run_collision(tmp_path)
    t, overlap, px, py, energy, kinetic = rec.T
    m_block = sim.model.mass.sum() / 2
    assert sim.contact.on and sim.contact.max_pairs > 0
    # Momentum: zero before, during and after, to round-off of one block's momentum.
    assert np.abs(px).max() < 1e-12 * m_block * 5.0 and np.abs(py).max() < 1e-12 * m_block * 5.0
    # They touched (overlap > 0) and the penalty kept the overlap below 1 % of the element size.
    assert overlap.max() > 0 and overlap.max() < 0.01 * H
    # After separation they fly apart again, with the energy they came with (within 1 %).
    assert overlap[-1] < 0
    x = sim.model.X + sim.u
    left = sim.model.X[:, 0] < 2.025e-3
    assert sim.v[left, 0].mean() < 0 < sim.v[~left, 0].mean()
    assert abs(energy[-1] - energy[0]) < 0.01 * energy[0]
    assert x[left, 0].max() < x[~left, 0].min()


@pytest.mark.parametrize("mu", [0.3, 0.6])
def test_block_sliding_on_a_base_stops_at_the_coulomb_distance(tmp_path, mu):
    """A block pressed by g onto a heavy base, launched at v0: it decelerates at mu g and
    stops after s = v0^2 / (2 mu g)."""
    v0, g = 2.0, 8e4
    lift = 1e-9  # m: the block starts just above the base, and slides freely while it falls onto it
    top = (1e-3, lift, 2e-3, 0.5e-3, 0)
    base = (0.0, -0.75e-3, 6e-3, 0.75e-3, 1)
    mesh = block_mesh([top, base], H)
    stop = v0 / (mu * g)
    scene = block_scene((2e-3, 0.25e-3), 1.3 * stop,
                        [f"contact.friction={mu}", "minerals.1.density=2.65e7", "output.history_every=1e-6"])

    def on_top(X):
        return X[:, 1] > lift / 2

    last = []
    sim = simulate(mesh, scene, tmp_path, initial_velocity=lambda X, C: np.where(on_top(X)[:, None], [v0, 0.0], 0.0),
                   body_acceleration=lambda X, C: np.where(on_top(X)[:, None], [0.0, -g], 0.0),
                   probe=lambda state: last.append(state.energies()))
    m = sim.model
    top_nodes, base_nodes = on_top(m.X), ~on_top(m.X)
    slid = (m.mass[top_nodes] * sim.u[top_nodes, 0]).sum() / m.mass[top_nodes].sum()
    base_moved = (m.mass[base_nodes] * sim.u[base_nodes, 0]).sum() / m.mass[base_nodes].sum()
    expected = v0 * np.sqrt(2 * lift / g) + v0**2 / (2 * mu * g)
    assert abs((slid - base_moved) - expected) < 0.02 * expected
    assert abs(sim.v[top_nodes, 0].mean()) < 0.02 * v0  # and it has stopped
    friction = last[-1].contact  # the friction work
    launched = 0.5 * m.mass[top_nodes].sum() * v0**2  # the block's kinetic energy
    assert friction > 0 and abs(friction - launched) < 0.05 * launched


def test_spinning_fragment_keeps_no_spurious_stress_energy_or_angular_momentum(tmp_path):
    """A bonded 1 x 1 mm fragment (8 triangles, current-frame cohesive edges) spinning a full
    turn at omega = 1e4 rad/s: the only stress is the centripetal one, rho omega^2 R^2 ~ 0.3 MPa
    (small-strain kinematics would give GPa), and energy and angular momentum are kept."""
    omega = 1e4
    mesh = block_mesh([(0, 0, 1e-3, 1e-3, 0)], 0.5e-3)
    c = np.array([0.5e-3, 0.5e-3])
    record = []

    def monitor(state):
        m, u, v = state.sim.model, state.u, state.v
        r = m.X + u - c
        ang = (m.mass * (r[:, 0] * v[:, 1] - r[:, 1] * v[:, 0])).sum()
        e = state.energies()
        stress = m.cell_stress(u, m.owned_cells)
        record.append((state.t, ang, e.held, np.abs(stress).max(), e.dissipated))

    scene = block_scene((0.3e-3, 0.6e-3), 2 * np.pi / omega, ["output.history_every=1e-6"])
    sim = simulate(mesh, scene, tmp_path,
                   initial_velocity=lambda X, C: omega * np.column_stack([-(X[:, 1] - c[1]), X[:, 0] - c[0]]),
                   probe=monitor)
    t, ang, energy, stress, dissipated = np.array(record).T
    assert np.abs(stress).max() < 1e6  # Pa
    assert np.abs(energy - energy[0]).max() < 1e-4 * energy[0]
    assert np.abs(ang - ang[0]).max() < 1e-9 * abs(ang[0])
    assert dissipated.max() == 0.0 and not sim.contact.on
    # It turned once: every node is back where it started, to the step's phase error.
    assert np.abs(sim.u).max() < 0.01 * 1e-3


def test_broken_edge_in_compression_carries_the_normal_force_through_contact(tmp_path):
    """Two grains bonded by a weak boundary are pulled apart (it breaks and opens, and leaves
    the cohesive kernel), then driven back together by body forces: contact stops them at
    the closed crack, below 1 % of the element size, and throws them back."""
    left, right = (0.0, 0.0, 1e-3, 1e-3, 0), (1e-3, 0.0, 1e-3, 1e-3, 1)
    mesh = block_mesh([left, right], H)
    v, g = 1.0, 1e5
    weak = ["interfaces.grain_boundary.tensile_strength=1e6", "interfaces.grain_boundary.shear_strength=1e6",
            "interfaces.grain_boundary.mode_I_energy=1e-3", "interfaces.grain_boundary.mode_II_energy=1e-3",
            "minerals.1.density=2570", "minerals.1.youngs_modulus=60e9", "minerals.1.poisson_ratio=0.29"]
    record = []

    def side(X):  # -1 left grain, +1 right grain, from the node's cell centroid
        return np.where(X[:, :1] < 1e-3, -1.0, 1.0)

    def monitor(state):
        m = state.sim.model
        x = m.X + state.u
        lhs = side(m.node_places(np.arange(m.nnodes))[1])[:, 0] < 0
        record.append((state.t, x[lhs, 0].max() - x[~lhs, 0].min(), state.v[lhs, 0].mean(),
                       state.sim.contact.potential))

    scene = block_scene((0.5e-3, 0.5e-3), 4 * v / g, weak)
    sim = simulate(mesh, scene, tmp_path, initial_velocity=lambda X, C: side(C) * [v, 0.0],
                   body_acceleration=lambda X, C: -side(C) * [g, 0.0], probe=monitor)
    t, overlap, v_left, potential = np.array(record).T
    m = sim.model
    boundary = np.flatnonzero(m.edges.kind == 1)
    assert len(boundary) and not np.isin(boundary, m.edges.in_kernel).any()  # broken and released
    opened = np.argmax(overlap < -1e-7)  # the crack opened (its faces 0.1 um apart) ...
    assert opened > 0
    closed = opened + np.argmax(overlap[opened:] > -1e-9)  # ... and closed again
    assert closed > opened and potential[closed:].max() > 0  # contact carried it
    assert overlap.max() < 0.01 * H  # no interpenetration
    # The left block came back (v > 0), was stopped and thrown back (v < 0) by the contact force.
    assert v_left[opened:closed].max() > 0.5 * v and v_left[closed:].min() < -0.5 * v


def test_extending_the_candidate_list_with_new_faces_gives_the_forces_of_full_rebuilds(tmp_path, monkeypatch):
    """As edges break, their faces join the surface layer. Adding only the new cells' pairs
    (searched with the margin grown by how far the layer has moved) keeps the list complete:
    the run is the same to the last bit as one that rebuilds the whole list each time."""
    from pfdem.mesh import build_mesh
    from pfdem.scene import load_scene
    from pfdem.solver.contact import Contact

    scene = load_scene("paper-baseline", ["t_end=2e-6", "output.every=0", "geometry.h_outer=1.2e-3"])
    runs = twin_runs(tmp_path, build_mesh(scene), scene,
                     lambda extend: monkeypatch.setattr(Contact, "extend_on_new_faces", extend))
    (a, sa), (b, sb) = runs[True], runs[False]
    ca, cb = sa.contact, sb.contact
    assert ca.additions > 10 * ca.rebuilds and cb.additions == 0  # the extension did the work
    for name in ("energy.csv", "gauges.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes()
    assert np.array_equal(ca.model.edges.damage, cb.model.edges.damage)


def test_searching_fast_cells_again_gives_the_forces_of_full_rebuilds(tmp_path, monkeypatch):
    """The paper baseline to 8 us: a few cells outrun half the search margin while the rest of
    the layer has not. Searching those alone again (what they reach is checked above) in
    place of rebuilding the whole list each time changes no bit of the run, and the list is
    rebuilt less often."""
    from pfdem.mesh import build_mesh
    from pfdem.scene import load_scene
    from pfdem.solver.contact import Contact

    scene = load_scene("paper-baseline", ["t_end=8e-6", "output.every=4e-6"])
    runs = twin_runs(tmp_path, build_mesh(scene), scene,
                     lambda refresh: monkeypatch.setattr(Contact, "refresh_fast_cells", refresh))
    (a, sa), (b, sb) = runs[True], runs[False]
    ca, cb = sa.contact, sb.contact
    assert ca.refreshes > 0 and cb.refreshes == 0 and ca.rebuilds < cb.rebuilds
    for name in ("energy.csv", "gauges.csv", "load.csv", "fields.h5"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert np.array_equal(sa.u, sb.u) and np.array_equal(sa.v, sb.v)


def test_flagging_only_the_cells_of_added_pairs_gives_the_forces_of_flagging_every_pair(tmp_path, monkeypatch):
    """The fused cell pass adds contact forces on the cells flagged as listed in a pair. When the
    list changes, the stepper flags the cells of the pairs the change added (an extension adds,
    never removes), and hands the same cells to the active set as moving, not every listed
    pair again: over the paper baseline's first 2 us (cells far from the borehole still at
    rest), with its rebuilds and extensions by new faces, the run is the same to the last bit
    as one that flags and wakes every listed pair's cells at each change."""
    from pfdem.mesh import build_mesh
    from pfdem.scene import load_scene
    from pfdem.solver.contact import Contact

    def every_pair(self, version):
        return self.pair_a, self.pair_b

    added_only = Contact.pairs_added_since
    scene = load_scene("paper-baseline", ["t_end=2e-6", "output.every=1e-6", "geometry.h_outer=1.2e-3"])
    runs = twin_runs(tmp_path, build_mesh(scene), scene,
                     lambda only: monkeypatch.setattr(Contact, "pairs_added_since", added_only if only else every_pair))
    (a, sa), (b, sb) = runs[True], runs[False]
    assert sa.contact.additions > 10 * sa.contact.rebuilds > 0
    assert sa.active.skipped_cell_steps > 0  # the active set was on: cells at rest were skipped
    for name in ("energy.csv", "gauges.csv", "load.csv", "fields.h5"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert np.array_equal(sa.u, sb.u) and np.array_equal(sa.v, sb.v)


@pytest.mark.parametrize("friction, t_end", [(0.0, 4e-6), (0.6, 4e-6), (0.0, 1.2e-6)])
def test_skipping_pairs_known_to_be_apart_changes_nothing(tmp_path, monkeypatch, friction, t_end):
    """A candidate pair found apart by a gap g is not evaluated again while its two cells,
    together, may have moved less than g since: it could not touch; nor while neither has
    moved at all since it was found apart (the outer boundary's cells, touching at their
    corners, before the wave reaches them: at 1.2 us). On a ring breaking up many
    evaluations are skipped, and the run is the same to the last bit as one that evaluates
    every candidate pair every step."""
    from pfdem.mesh import build_mesh
    from pfdem.scene import load_scene
    from pfdem.solver.contact import Contact

    scene = load_scene("paper-baseline", [f"t_end={t_end}", "output.every=0.4e-6", "geometry.h_outer=1.2e-3",
                                          f"contact.friction={friction}"])
    runs = twin_runs(tmp_path, build_mesh(scene), scene,
                     lambda skip: monkeypatch.setattr(Contact, "skip_apart", skip))
    (a, sa), (b, sb) = runs[True], runs[False]
    ca, cb = sa.contact, sb.contact
    assert cb.skipped == 0 and ca.evaluated + ca.skipped == cb.evaluated
    # Many evaluations are skipped (fewer with friction, whose closed broken edges stay bonded).
    assert ca.skipped > (0.05 if t_end > 2e-6 else 0.02) * cb.evaluated
    for name in ("energy.csv", "gauges.csv", "load.csv", "fields.h5"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert np.array_equal(sa.u, sb.u) and np.array_equal(sa.v, sb.v)
    assert np.array_equal(ca.model.edges.damage, cb.model.edges.damage)


def test_a_pair_waits_while_its_gap_or_its_rest_lasts_and_is_tested_again_after():
    """The kernel's skipping, pair by pair: two triangles apart wait while the paths their
    cells have travelled since sum less than the gap; two touching along a line wait only
    while neither moves at all; any move, however small, has them tested again."""
    from pfdem.solver.kernels.contact import contact_forces

    def triangles(dx):  # two cells, nodes 3c + i; the second shifted by dx along x
        return np.array([[0, 0], [1, 0], [0, 1], [1 + dx, 0], [1 + dx, 1], [dx, 1]], float) * 1e-3

    class Pair:
        """The two cells as the time loop sees them: their paths tracked from rest at X."""

        def __init__(self, X):
            self.X, self.last, self.path = X, np.zeros((6, 2)), np.zeros(2)
            self.clearance = np.full(1, -np.inf)

        def step(self, u):
            """The step's tracking, then one evaluation; returns (skipped, largest force)."""
            search.track_moves(u, np.zeros((6, 2)), self.last, np.arange(6), np.inf, np.zeros(2), self.path)
            f = np.zeros((6, 2))
            none = np.full(1, -1)
            out = contact_forces(u, self.X, np.zeros((6, 2)), np.array([0]), np.array([1]), none, np.ones(1, bool),
                                 np.ones(1), np.arange(6).reshape(2, 3), np.ones(6, bool), np.ones(1, bool),
                                 np.ones(1, bool), np.ones(6), 0.0, 1.0, self.path, self.clearance, 1e-12, f)
            assert out[3] + out[4] == 1  # tested or skipped
            return out[4], np.abs(f).max()

    # Hypotenuses parallel, 1 um apart along x (0.71 um across): rejected with that gap, then
    # skipped until the two cells' paths together reach that far.
    at_rest = np.zeros((6, 2))
    pair = Pair(triangles(1e-3))
    assert pair.step(at_rest) == (0, 0.0)
    assert pair.clearance[0] == pytest.approx(1e-6 / np.sqrt(2) - 1e-12, rel=1e-9)  # less the slack
    u = at_rest.copy()
    u[3:, 0] = -0.3e-6  # towards the first
    assert pair.step(u)[0] == 1
    u[:3, 0] = 0.45e-6
    assert pair.step(u)[0] == 0  # 0.75 um of paths: tested again (still apart)
    # One corner alone moving counts: the far corner of the second cell, 0.8 um in.
    pair = Pair(triangles(1e-3))
    assert pair.step(at_rest)[0] == 0
    u = at_rest.copy()
    u[4] = [-0.8e-6, 0.0]  # the second cell's node 1 (at x = 1.001 mm, y = 1 mm)
    assert pair.step(u)[0] == 0
    # A move away counts as much as one back: the first cell moves 0.6 um away (rejected with a
    # gap of 1.6 um along x, 1.13 um across, when its path is 0.6 um), then 1.7 um back, 1.1 um
    # from where it started and 0.1 um into the second cell: a path of 2.3 um, tested, pushed.
    pair = Pair(triangles(1e-3))
    u = at_rest.copy()
    u[:3, 0] = -0.6e-6
    assert pair.step(u) == (0, 0.0)
    assert pair.clearance[0] == pytest.approx(0.6e-6 + 1.6e-6 / np.sqrt(2) - 1e-12, rel=1e-9)
    u[:3, 0] = 1.1e-6
    skipped, force = pair.step(u)
    assert skipped == 0 and force > 0.0
    # Back and forth by less than the gap each way, the path adds up: 0.3 um out, back and out
    # again (0.9 um of path, never more than 0.3 um from the start) has the pair tested again.
    pair = Pair(triangles(1e-3))
    assert pair.step(at_rest)[0] == 0
    u = at_rest.copy()
    for shift, skipped in ((0.3e-6, 1), (0.0, 1), (0.3e-6, 0)):
        u[:3, 0] = shift
        assert pair.step(u)[0] == skipped
    # Sharing the hypotenuse's line, touching at rest: rejected, then skipped while at rest.
    pair = Pair(triangles(0.0))
    assert pair.step(at_rest) == (0, 0.0) and pair.clearance[0] == 0.0
    assert pair.step(at_rest)[0] == 1
    u = at_rest.copy()
    u[4, 1] = 1e-200  # any change of a node's u
    assert pair.step(u)[0] == 0
    # An inverted cell (clockwise): its sides' gaps bound nothing, so the pair never waits.
    pair = Pair(triangles(1e-3)[[0, 2, 1, 3, 4, 5]])
    pair.step(at_rest)
    assert pair.clearance[0] <= 0.0  # no positive clearance: it waits at most while nothing moves
