"""Zones on a synthetic crack set whose crushed zone, radial and circumferential cracks are known."""

import math

import numpy as np
import pytest
from mpi4py import MPI

from pfdem import fracture
from tests.cracks import (
    ARC,
    CRUSHED,
    INNER,
    MICROCRACK_EDGES,
    OUTER,
    RADIAL_CRACKS,
    ZIGZAG,
    arc_length,
    synthetic_cracks,
)

SELF = MPI.COMM_SELF


def zones_of(lattice, center=(0.0, 0.0), rotate=0.0, shift=(0.0, 0.0), relabel=None):
    r_mid, broken, ends, vertices, lengths = lattice.arrays()
    c, s = math.cos(rotate), math.sin(rotate)
    ends = ends @ np.array([[c, s], [-s, c]]) + np.asarray(shift)
    if relabel is not None:
        vertices = relabel[vertices]
    return fracture.zones(r_mid, broken, ends, vertices, lengths, np.asarray(center) + shift, INNER, OUTER, SELF)


def expected():
    radial = list(RADIAL_CRACKS.values()) + [ZIGZAG]
    return {"crushed_radius_m": CRUSHED, "radial_cracks": len(radial), "max_radial_crack_m": max(radial),
            "radial_crack_length_m": sum(radial), "radial_crack_tip_radius_m": CRUSHED + max(radial),
            "circumferential_cracks": 1, "circumferential_crack_length_m": arc_length(),
            "cracks": len(radial) + 2, "microcrack_edges": MICROCRACK_EDGES}


def check(z):
    for key, value in expected().items():
        assert z[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_crushed_zone_radial_and_circumferential_cracks_are_found():
    check(zones_of(synthetic_cracks()))


def test_zones_do_not_depend_on_orientation_position_or_vertex_numbering():
    """Rotated so that the arc no longer straddles the +-pi cut, or the zigzag does; moved; renumbered."""
    lattice = synthetic_cracks()
    perm = np.random.default_rng(3).permutation(len(lattice.xy))
    for angle in (math.radians(100.0), math.radians(-175.0), math.radians(180.5)):
        check(zones_of(lattice, rotate=angle, shift=(0.02, -0.01), relabel=perm))


def test_no_crushed_zone_when_the_wall_is_intact():
    """Without the crushed edges the radial cracks start at r = 4 mm all the same; the crushed radius is 0."""
    lattice = synthetic_cracks()
    r_mid, *_ = lattice.arrays()
    lattice.broken[r_mid < CRUSHED] = False
    z = zones_of(lattice)
    assert z["crushed_radius_m"] == 0.0
    assert z["radial_cracks"] == len(RADIAL_CRACKS) + 1
    assert z["max_radial_crack_m"] == pytest.approx(max(RADIAL_CRACKS.values()), rel=1e-9)


def test_a_short_chain_is_a_microcrack_not_a_crack():
    """Cut the 0.75 mm radial crack to two edges: it leaves the radial count for the microcrack tally."""
    lattice = synthetic_cracks()
    r_mid, _, ends, *_ = lattice.arrays()
    theta = np.arctan2(ends[:, :, 1], ends[:, :, 0])
    on_90 = np.all(np.isclose(theta, math.pi / 2), axis=1) & lattice.broken & (r_mid > CRUSHED)
    assert on_90.sum() == 3
    lattice.broken[np.flatnonzero(on_90)[-1]] = False
    z = zones_of(lattice)
    assert z["radial_cracks"] == len(RADIAL_CRACKS)  # five straight ones are left, one being the zigzag
    assert z["microcrack_edges"] == MICROCRACK_EDGES + 2


def test_an_arc_near_the_borehole_is_not_circumferential():
    """The outer arc moved to r = 7 mm (inside the outer third) is a crack of no class."""
    lattice = synthetic_cracks()
    r_mid, _, ends, *_ = lattice.arrays()
    j0, j1, r = ARC
    on_arc = lattice.broken & np.isclose(np.hypot(*ends.transpose(2, 0, 1)), r).all(1)
    lattice.broken[on_arc] = False
    i = int(round((7.0e-3 - INNER) / 0.25e-3))
    for j in range(j0, j1):
        lattice.circumferential(i, j)
    z = zones_of(lattice)
    assert z["circumferential_cracks"] == 0 and z["circumferential_crack_length_m"] == 0.0
    assert z["cracks"] == expected()["cracks"]


def test_a_crack_that_turns_away_from_radial_is_not_radial():
    """Ten diagonals all stepping the same way from r = 8 mm: each is within 45 degrees of radial
    (about 34 degrees off), but the chain as a whole leaves the 30 degree cone: a crack, not radial."""
    lattice = synthetic_cracks()
    i0 = int(round((8.0e-3 - INNER) / 0.25e-3))
    for k in range(10):
        lattice.diagonal(i0 + k, 20 + k, +1)
    z = zones_of(lattice)
    assert z["radial_cracks"] == expected()["radial_cracks"]
    assert z["cracks"] == expected()["cracks"] + 1


def test_no_broken_edge_no_zone():
    lattice = synthetic_cracks()
    lattice.broken[:] = False
    assert zones_of(lattice) == fracture.no_zones()


def test_each_edge_gets_the_class_of_its_crack():
    """The per-edge view (the zone map) agrees with the counts: 53 radial edges (14 + 3 + 10 + 6 + 12
    straight, 8 zigzag), 40 circumferential, 10 in the deep arc, 2 microcracks, the rest crushed."""
    lattice = synthetic_cracks()
    r_mid, broken, ends, vertices, lengths = lattice.arrays()
    z, classes = fracture.edge_zones(r_mid, broken, ends, vertices, lengths, np.zeros(2), INNER, OUTER)
    assert z == zones_of(lattice)
    tally = np.bincount(classes, minlength=6)
    assert tally[fracture.RADIAL] == 53 and tally[fracture.CIRCUMFERENTIAL] == 40
    assert tally[fracture.OTHER_CRACK] == 10 and tally[fracture.MICROCRACK] == MICROCRACK_EDGES
    assert tally[fracture.CRUSHED] == (broken & (r_mid < CRUSHED)).sum()
    assert tally[fracture.INTACT] == (~broken).sum()
