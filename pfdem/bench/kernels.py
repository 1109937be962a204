"""Time per call of each compiled kernel on one rank, for the mesh of a scene.

    ./run python -m pfdem.bench.kernels [--set geometry.h_inner=0.06e-3 --set geometry.h_outer=0.06e-3]

Builds the mesh and the model (serial), then times the cohesive edge pass, the cell pass
(bulk plus the gather of the edges' point forces), the fused cell pass the time loop runs
(the same plus the kick and the drift of its nodes), the separate drift + kick, and a force-array
allocation (median and fastest of 15 calls each, after a warm-up), at small random displacements
(every edge below initiation, as ahead of a crack) and in ns per cell or edge. The edge pass
is timed again with every edge fully damaged (each takes the full law, as in a shattered
specimen). On a noisy machine the fastest call is the steadier figure.
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Callable


def timed(fn: Callable, n: int = 15) -> tuple[float, float]:
    """(median, fastest) seconds of n calls of fn, after one warm-up call."""
    fn()
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), float(np.min(times))


def report(name: str, seconds: tuple[float, float], count: int, per: str) -> None:
    median, fastest = seconds
    print(f"{name:<12}{1e3 * median:8.2f} ms  {1e9 * median / count:6.1f} ns per {per} "
          f"(fastest {1e9 * fastest / count:.1f})")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--set", dest="overrides", action="append", default=[])
    a = p.parse_args()
    import petsc4py

    petsc4py.init([])
    from mpi4py import MPI

    from pfdem.mesh import build_mesh
    from pfdem.partition import distribute
    from pfdem.scene import load_scene
    from pfdem.solver.kernels import bulk, integrate
    from pfdem.solver.model import Model

    scene = load_scene("paper-baseline", a.overrides)
    m = Model(scene, distribute(build_mesh(scene), MPI.COMM_WORLD))
    coh, cells_now = m.edges, m.computed.cells
    u = np.random.default_rng(0).normal(size=(m.nnodes, 2)) * 1e-12
    f, v, du, vn = (np.zeros((m.nnodes, 2)) for _ in range(4))
    inv = np.ones(m.nnodes)
    ncell = len(m.bulk_cells)
    print(f"cells {ncell}, cohesive edges {coh.count}, nodes {m.nnodes}")
    if coh.count:
        def edge_pass(damage):
            def run():
                saved = coh.damage
                coh.damage = damage
                try:
                    coh.forces(u, m.computed.edges, m.corotational)
                finally:
                    coh.damage = saved
            return run

        report("edge pass", timed(edge_pass(coh.damage.copy())), coh.count, "edge")
        report("  broken", timed(edge_pass(np.ones_like(coh.damage))), coh.count, "edge")
        cells = timed(lambda: integrate.cell_forces(u, cells_now, m.grad, m.area, m.lam, m.mu, m.corotational,
                                                    coh.slot, coh.side, coh.point_force, coh.couple, f))
    else:
        cells = timed(lambda: bulk.bulk_forces(u, m.cell_nodes, cells_now, m.grad, m.area, m.lam, m.mu,
                                               m.corotational, f))
    report("cell pass", cells, ncell, "cell")
    if coh.count:
        flags = np.zeros(len(m.cell_nodes), bool)
        fused = timed(lambda: integrate.cell_step(u, v, vn, inv, cells_now, m.grad, m.area, m.lam, m.mu,
                                                  m.corotational, coh.slot, coh.side, coh.point_force, coh.couple,
                                                  flags, f, 1e-12, False, True))
        report("fused cell", fused, ncell, "cell")
    nodes = timed(lambda: (integrate.drift(m.advanced, u, v, du, 1e-12),
                           integrate.kick(m.advanced, f, inv, v, vn, 1e-12)))
    report("drift+kick", nodes, len(m.advanced), "node")
    print(f"zeros       {1e3 * timed(lambda: np.zeros((m.nnodes, 2)))[0]:8.2f} ms")


if __name__ == "__main__":
    main()
