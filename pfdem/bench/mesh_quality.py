"""Mesh quality over microstructure seeds: the smallest triangle angle per seed.

    ./run python -m pfdem.bench.mesh_quality [--seeds 1-40] [--set KEY=VALUE ...]

Prints one row per seed (cells, smallest angle, shortest edge) and a summary line:
how many seeds keep every angle above 10 degrees, and the worst angle.
"""

from __future__ import annotations

import argparse

from pfdem.mesh import build_mesh
from pfdem.mesh.topology import angles
from pfdem.scene import load_scene


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="1-40", help="first-last")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    a = p.parse_args()
    first, last = map(int, a.seeds.split("-"))
    worst, good = 180.0, 0
    print(f"{'seed':>5} {'cells':>7} {'min angle':>10} {'min edge (m)':>13}")
    for seed in range(first, last + 1):
        mesh = build_mesh(load_scene("paper-baseline", a.overrides + [f"seed={seed}"]))
        smallest = float(angles(mesh.points, mesh.cells).min())
        worst, good = min(worst, smallest), good + (smallest > 10.0)
        print(f"{seed:5d} {len(mesh.cells):7d} {smallest:10.2f} {mesh.edge_lengths().min():13.3g}", flush=True)
    print(f"{good} of {last - first + 1} seeds keep every angle above 10 degrees; worst {worst:.2f} degrees")


if __name__ == "__main__":
    main()
