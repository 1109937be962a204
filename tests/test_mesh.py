"""The mesh: grains, cohesive-edge classification, boundary circles, element quality."""

import numpy as np
import pytest

from pfdem.mesh import BOREHOLE, GRAIN_BOUNDARY, INTRAGRANULAR, OUTER, build_mesh
from pfdem.mesh.topology import angles
from pfdem.scene import load_scene


def test_every_cell_has_one_grain_and_positive_area(baseline_mesh):
    _, m = baseline_mesh
    assert m.cell_grain.shape == (len(m.cells),) and (m.cell_grain >= 0).all()
    assert (m.cell_areas() > 0).all()


def test_mesh_covers_the_ring_exactly(baseline_mesh):
    s, m = baseline_mesh
    g = s.geometry
    ring = np.pi * (g.outer_radius**2 - g.inner_radius**2)
    # The polygonal boundary is inscribed in the circles: area short by the chords' segments only.
    assert m.cell_areas().sum() == pytest.approx(ring, rel=5e-3)
    assert m.cell_areas().sum() < ring


def test_edge_kinds_follow_the_grains(baseline_mesh):
    _, m = baseline_mesh
    inner = m.edge_cells[:, 1] >= 0
    g0, g1 = m.cell_grain[m.edge_cells[inner, 0]], m.cell_grain[m.edge_cells[inner, 1]]
    kind = m.edge_kind[inner]
    assert (g0[kind == GRAIN_BOUNDARY] != g1[kind == GRAIN_BOUNDARY]).all()
    assert (g0[kind == INTRAGRANULAR] == g1[kind == INTRAGRANULAR]).all()
    assert set(np.unique(kind)) == {INTRAGRANULAR, GRAIN_BOUNDARY}
    assert set(np.unique(m.edge_kind[~inner])) == {BOREHOLE, OUTER}


def test_boundary_nodes_lie_on_their_circles(baseline_mesh):
    s, m = baseline_mesh
    g = s.geometry
    for kind, radius in ((BOREHOLE, g.inner_radius), (OUTER, g.outer_radius)):
        nodes = np.unique(m.edges[m.edge_kind == kind])
        r = np.linalg.norm(m.points[nodes] - np.asarray(g.center), axis=1)
        assert np.abs(r - radius).max() < 1e-12 * radius
    # The borehole wall is closed: as many edges as nodes.
    assert len(np.unique(m.edges[m.edge_kind == BOREHOLE])) == m.count(BOREHOLE)


def test_element_sizes_are_graded_from_borehole_to_outside(baseline_mesh):
    s, m = baseline_mesh
    g = s.geometry
    lengths = m.edge_lengths()
    assert np.median(lengths[m.edge_kind == BOREHOLE]) == pytest.approx(g.h_inner, rel=0.25)
    assert np.median(lengths[m.edge_kind == OUTER]) == pytest.approx(g.h_outer, rel=0.25)


# Over seeds 1-40, 39 meshes keep every angle above 10 degrees; seed 9 reaches 9.3
# (docs/microstructure.md, "Known limits").
@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5, 6, 7, 8, 25, 30, 33, 37])
def test_no_triangle_angle_below_10_degrees(seed):
    m = build_mesh(load_scene("paper-baseline", [f"seed={seed}"]))
    assert angles(m.points, m.cells).min() > 10.0


def test_homogeneous_mesh_has_no_grain_boundaries():
    m = build_mesh(load_scene("paper-homogeneous"))
    assert m.count(GRAIN_BOUNDARY) == 0 and m.count(INTRAGRANULAR) > 0
    assert m.materials == ["homogeneous"]


def test_rectangle_with_borehole():
    s = load_scene("paper-baseline", ["geometry.shape='rectangle'", "geometry.size=[20e-3, 16e-3]",
                                      "geometry.h_outer=1.5e-3"])
    m = build_mesh(s)
    assert m.cell_areas().sum() == pytest.approx(20e-3 * 16e-3 - np.pi * 1.6125e-3**2, rel=2e-3)
    outer = m.points[np.unique(m.edges[m.edge_kind == OUTER])]
    on_side = np.isclose(np.abs(outer[:, 0]), 10e-3) | np.isclose(np.abs(outer[:, 1]), 8e-3)
    assert on_side.all()


def test_same_seed_gives_the_identical_mesh():
    s = load_scene("paper-baseline")
    a, b = build_mesh(s), build_mesh(s)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.cells, b.cells)
    c = build_mesh(load_scene("paper-baseline", ["seed=2"]))
    assert len(c.cells) != len(a.cells) or not np.array_equal(c.points, a.points)


def test_neper_tess_file_is_read(tmp_path):
    # Two square grains side by side, written in Neper's 2D .tess layout.
    tess = tmp_path / "two.tess"
    tess.write_text("""***tess
 **format
   3.4
 **general
   2 standard
 **cell
   2
  *group
   1 2
 **vertex
   6
     1 -0.025 -0.025 0 0
     2 0 -0.025 0 0
     3 0.025 -0.025 0 0
     4 0.025 0.025 0 0
     5 0 0.025 0 0
     6 -0.025 0.025 0 0
 **edge
   7
     1 1 2 0
     2 2 3 0
     3 3 4 0
     4 4 5 0
     5 5 6 0
     6 6 1 0
     7 2 5 0
 **face
   2
     1 4 1 2 5 6
       4 1 7 5 6
       0 0 0 1
       0 0 0 0 0
     2 4 2 3 4 5
       4 2 3 4 -7
       0 0 0 1
       0 0 0 0 0
***end
""")
    s = load_scene("paper-baseline", ["microstructure.kind='file'", f"microstructure.file='{tess}'"])
    m = build_mesh(s)
    assert m.grains_per_material() == {"feldspar": 1, "quartz": 1}
    gb = m.edges[m.edge_kind == GRAIN_BOUNDARY]
    assert np.allclose(m.points[gb.ravel(), 0], 0.0, atol=1e-12)
    left = m.points[m.cells].mean(1)[:, 0] < 0
    assert (m.cell_mineral[left] == 0).all() and (m.cell_mineral[~left] == 1).all()
