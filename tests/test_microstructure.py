"""The polycrystal: grain counts, area fractions, sizes, reproducibility."""

import numpy as np
import pytest

from pfdem.microstructure import make_microstructure
from pfdem.microstructure.laguerre import power_diagram
from pfdem.microstructure.tessellation import grain_counts
from pfdem.scene import load_scene


def test_power_cells_tile_the_box_and_equal_weights_give_voronoi():
    rng = np.random.default_rng(0)
    p = rng.random((50, 2))
    d = power_diagram(p, np.zeros(50), [0, 0], [1, 1])
    assert d.areas.sum() == pytest.approx(1.0, rel=1e-12)
    # Each Voronoi centroid lies in its own cell: the nearest seed of the centroid is the seed.
    nearest = np.argmin(((d.centroids[:, None] - p[None]) ** 2).sum(2), axis=1)
    assert (nearest == np.arange(50)).all()


def test_grain_areas_reproduce_fractions_and_sizes():
    s = load_scene("paper-baseline", ["microstructure.fractions_by='area'"])
    t = make_microstructure(s)
    areas, d = t.areas(), t.equivalent_diameters()
    box = np.prod(s.microstructure.box)
    assert areas.sum() == pytest.approx(box, rel=1e-9)
    # N = round(f A / (pi/4 d^2 (1 + cv^2))) with cv = 0.35, by hand for the 50 mm box:
    # feldspar 0.65 * 2500 / (0.7854 * 16 * 1.1225) = 115.2, quartz 0.35 * 2500 / (0.7854 * 25 * 1.1225) = 39.7.
    expected = [115, 40]
    assert grain_counts([0.65, 0.35], [4e-3, 5e-3], box).tolist() == expected
    for m, mineral in enumerate(s.minerals):
        mine = t.mineral == m
        assert mine.sum() == expected[m]
        assert areas[mine].sum() / box == pytest.approx(mineral.area_fraction, abs=0.02 * mineral.area_fraction)
        assert d[mine].mean() == pytest.approx(mineral.grain_size, rel=0.03)
        # A spread of sizes, as in grain-growth morphologies, not identical cells.
        assert 0.2 < d[mine].std() / d[mine].mean() < 0.5


def test_fractions_by_count_give_the_studys_168_grains_109_feldspar_and_59_quartz():
    """The paper presets read 65 / 35 % as shares of the grains: N = round(A / (pi/4 dbar^2)) with
    dbar = 0.65 * 4 + 0.35 * 5 = 4.35 mm gives 2500 / 14.86 = 168.2 -> 168 grains, 0.65 * 168 =
    109.2 -> 109 feldspar and 58.8 -> 59 quartz, the study's own counts. The grains fill the
    box, and a quartz grain is on average (5/4)^2 the area of a feldspar grain."""
    s = load_scene("paper-baseline")
    assert s.microstructure.fractions_by == "count"
    t = make_microstructure(s)
    areas = t.areas()
    assert len(t.grains) == 168 and np.bincount(t.mineral).tolist() == [109, 59]
    assert areas.sum() == pytest.approx(np.prod(s.microstructure.box), rel=1e-9)
    ratio = areas[t.mineral == 1].mean() / areas[t.mineral == 0].mean()
    assert ratio == pytest.approx(25 / 16, rel=0.1)


def test_same_seed_same_grains_other_seed_other_grains():
    s1, s2 = load_scene("paper-baseline"), load_scene("paper-baseline", ["seed=2"])
    a, b, c = make_microstructure(s1), make_microstructure(s1), make_microstructure(s2)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.mineral, b.mineral)
    assert a.vertices.shape != c.vertices.shape or not np.allclose(a.vertices, c.vertices)


def test_homogeneous_is_one_grain():
    t = make_microstructure(load_scene("paper-homogeneous"))
    assert len(t.grains) == 1


def test_grains_folded_over_a_neighbour_by_the_circle_repair_still_tile_the_specimen():
    """A case found by tests/test_random_scenes.py: moving tessellation vertices off the circles
    folded one grain over its neighbour (both polygons valid), so the cut grains covered more
    than the specimen. Each grain now keeps only what the grains before it do not cover."""
    from shapely.ops import unary_union

    from pfdem.microstructure.specimen import cut

    scene = load_scene("paper-baseline", [
        "geometry.outer_radius=0.00709717250495258", "geometry.inner_radius=0.0016394756169413357",
        "geometry.h_inner=0.0006829926385495905", "geometry.h_outer=0.0010706816796612127", "seed=948",
        "minerals.0.grain_size=0.0026022096543298805", "minerals.1.grain_size=0.0035332542270604026"])
    tess = make_microstructure(scene)
    pieces = cut(tess.vertices, tess.grains, scene.geometry)
    total = sum(p.shape.area for p in pieces)
    assert unary_union([p.shape for p in pieces]).area == pytest.approx(total, rel=1e-12)  # no overlap
    ring = np.pi * (scene.geometry.outer_radius ** 2 - scene.geometry.inner_radius ** 2)
    assert total == pytest.approx(ring, rel=1e-2)  # the polygonal ring
