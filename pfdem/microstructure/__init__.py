"""Grains: tessellation (Laguerre), mineral assignment, import of Neper/gmsh files, cut to the specimen."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pfdem.microstructure.tessellation import Tessellation, voronoi_polycrystal

if TYPE_CHECKING:
    from collections.abc import Sequence

    from pfdem.scene.schema import Scene


def make_microstructure(scene: Scene) -> Tessellation:
    """The grains of ``microstructure.box`` (or of the file) for a scene, minerals assigned.

    ``homogeneous``: one grain covering the box; its material is the area-weighted mean.
    """
    ms, g = scene.microstructure, scene.geometry
    centre = np.asarray(g.center, float)
    fractions = [m.area_fraction for m in scene.minerals]
    if ms.kind == "file":
        from pfdem.microstructure.readers import read_microstructure
        from pfdem.scene.validate import resolve_path

        return read_microstructure(resolve_path(scene, ms.file), scene)
    half = np.asarray(ms.box, float) / 2
    lo, hi = centre - half, centre + half
    if ms.kind == "homogeneous":
        corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
        return Tessellation(corners, [np.arange(4)], np.zeros(1, int), lo, hi)
    diameters = [m.grain_size for m in scene.minerals]
    return voronoi_polycrystal(fractions, diameters, lo, hi, scene.seed, min_edge=0.5 * g.h_inner,
                               by_count=ms.fractions_by == "count")


def assign_minerals(areas: np.ndarray, fractions: Sequence[float], seed: int, by_count: bool = False) -> np.ndarray:
    """Minerals for grains of given areas: in a seeded random order, each grain goes to the
    mineral furthest below its area share, so the fractions hold to about one grain's area;
    ``by_count``: the fractions are shares of the grains, dealt out in a seeded random order."""
    rng = np.random.default_rng(seed)
    if by_count:
        from pfdem.microstructure.tessellation import split_by_largest_remainder

        counts = split_by_largest_remainder(np.asarray(fractions, float), len(areas))
        return rng.permutation(np.repeat(np.arange(len(counts)), counts))
    need = np.asarray(fractions, float) * areas.sum()
    mineral = np.empty(len(areas), int)
    for i in rng.permutation(len(areas)):
        m = int(np.argmax(need))
        mineral[i] = m
        need[m] -= areas[i]
    return mineral
