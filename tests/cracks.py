"""A synthetic crack set on a polar lattice whose zones are known by construction.

The lattice has vertices at radii a, a + dr, ..., R and angles 2 pi j / N (1 degree apart),
with a radial edge, a circumferential chord and two diagonals (to j + 1 and j - 1 at the next
radius, 12 to 22 degrees off radial) from every vertex. Broken, by design:

- every edge inside r = 4 mm (the crushed zone; the zone bins are 0.5 mm wide, so the crushed
  radius is exactly 4 mm);
- six radial cracks starting at the crushed zone: straight ones at 60, 90, 120, 270 and 300
  degrees of 3.5, 0.75, 2.5, 1.5 and 3.0 mm, and one zigzag of diagonals between 0 and 359
  degrees (where a two-rank split by the sign of y cuts it at every edge) of 2.0 mm;
- one circumferential crack of 40 chords at r = 10 mm across theta = 180 degrees (it crosses
  the split and the +-pi cut of the polar angle);
- one arc of 10 chords at r = 6 mm (a crack, but too deep to be circumferential);
- two single radial edges far from the rest (microcracks).
"""

from __future__ import annotations

import math

import numpy as np

INNER, OUTER = 1.0e-3, 11.0e-3  # m: 20 zone bins of 0.5 mm
DR = 0.25e-3
N = 360  # 1 degree between lattice angles
RADIAL_CRACKS = {60: 3.5e-3, 90: 0.75e-3, 120: 2.5e-3, 270: 1.5e-3, 300: 3.0e-3}
ZIGZAG = 2.0e-3
CRUSHED = 4.0e-3
ARC = (160, 200, 10.0e-3)  # chords from j = 160 to 200 at r = 10 mm
DEEP_ARC = (220, 230, 6.0e-3)
MICROCRACK_EDGES = 2


def _radius(i):
    return INNER + i * DR


def _index(r):
    return int(round((r - INNER) / DR))


class Lattice:
    """Vertices (i, j) -> id i N + j; edges radial (i, j)-(i+1, j), circumferential (i, j)-(i, j+1)
    and diagonal (i, j)-(i+1, j+1), (i, j)-(i+1, j-1)."""

    def __init__(self):
        self.nr = _index(OUTER)
        ii, jj = np.meshgrid(np.arange(self.nr + 1), np.arange(N), indexing="ij")
        r, th = _radius(ii.ravel()), 2 * math.pi * jj.ravel() / N
        self.xy = np.stack([r * np.cos(th), r * np.sin(th)], axis=1)
        radial = [(i * N + j, (i + 1) * N + j) for i in range(self.nr) for j in range(N)]
        circ = [(i * N + j, i * N + (j + 1) % N) for i in range(self.nr + 1) for j in range(N)]
        plus = [(i * N + j, (i + 1) * N + (j + 1) % N) for i in range(self.nr) for j in range(N)]
        minus = [(i * N + j, (i + 1) * N + (j - 1) % N) for i in range(self.nr) for j in range(N)]
        self.vertices = np.array(radial + circ + plus + minus, np.int64)
        self.index = {}
        for name, group in (("r", radial), ("c", circ), ("+", plus), ("-", minus)):
            self.index.update({(name, v[0]): len(self.index) + k for k, v in enumerate(group)})
        self.broken = np.zeros(len(self.vertices), bool)

    def radial(self, i, j):
        self.broken[self.index[("r", i * N + j % N)]] = True

    def circumferential(self, i, j):
        self.broken[self.index[("c", i * N + j % N)]] = True

    def diagonal(self, i, j, step):
        self.broken[self.index[("+" if step > 0 else "-", i * N + j % N)]] = True

    def arrays(self):
        """(r_mid, broken, end points (n, 2, 2), vertex ids (n, 2), lengths) as the zone code takes them."""
        ends = self.xy[self.vertices]
        mid = ends.mean(1)
        return (np.hypot(mid[:, 0], mid[:, 1]), self.broken.copy(), ends, self.vertices,
                np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1))


def synthetic_cracks() -> Lattice:
    lat = Lattice()
    ends = lat.xy[lat.vertices]
    lat.broken[np.hypot(*ends.transpose(2, 0, 1)).max(1) <= CRUSHED + 1e-12] = True
    i0 = _index(CRUSHED)
    for j, length in RADIAL_CRACKS.items():
        for i in range(i0, i0 + _index(INNER + length)):
            lat.radial(i, j)
    for k, i in enumerate(range(i0, i0 + _index(INNER + ZIGZAG))):
        lat.diagonal(i, 0, -1) if k % 2 == 0 else lat.diagonal(i, N - 1, +1)
    for j0, j1, r in (ARC, DEEP_ARC):
        for j in range(j0, j1):
            lat.circumferential(_index(r), j)
    lat.radial(_index(8.0e-3), 240)
    lat.radial(_index(8.0e-3), 250)
    return lat


def arc_length() -> float:
    j0, j1, r = ARC
    return (j1 - j0) * 2 * r * math.sin(math.pi / N)
