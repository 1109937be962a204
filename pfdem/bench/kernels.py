"""Time per call of each compiled kernel on one rank, for the mesh of a scene.

    ./run python -m pfdem.bench.kernels [--set geometry.h_inner=0.06e-3 --set geometry.h_outer=0.06e-3]

Builds the mesh and the model (serial), then times the bulk kernel, the cohesive kernel,
drift + kick and a force-array allocation (median of 10 calls each, after a warm-up).
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def median_ms(fn, n: int = 10) -> float:
    fn()
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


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
    from pfdem.solver import kernels
    from pfdem.solver.model import Model

    scene = load_scene("paper-baseline", a.overrides)
    m = Model(scene, distribute(build_mesh(scene), MPI.COMM_WORLD))
    kernels.warm_up()
    u = np.random.default_rng(0).normal(size=(m.nnodes, 2)) * 1e-9
    f, v, du, vn = (np.zeros((m.nnodes, 2)) for _ in range(4))
    inv = np.ones(m.nnodes)
    print(f"cells {len(m.bulk_cells)}, cohesive points {2 * m.ncoh}, nodes {m.nnodes}")
    bulk = median_ms(lambda: kernels.bulk_forces(u, m.X, m.cell_nodes, m.bulk_cells, m.grad, m.area, m.lam, m.mu,
                                                 m.corotational, f))
    print(f"bulk      {bulk:8.2f} ms")
    if m.ncoh:
        cohesive = median_ms(lambda: kernels.cohesive_forces(u, m.nodeA, m.nodeB, m.coh_n, m.coh_t, m.weight, m.kn, m.ks,
                                                             m.tn0, m.ts0, m.gI, m.gII, m.damage, m.dn, m.ds,
                                                             m.owned_point, f))
        print(f"cohesive  {cohesive:8.2f} ms")
    print(f"drift+kick{median_ms(lambda: (kernels.drift(m.advanced, u, v, du, 1e-12), kernels.kick(m.advanced, f, f, f, du, inv, v, vn, 1e-12))):8.2f} ms")
    print(f"zeros     {median_ms(lambda: np.zeros((m.nnodes, 2))):8.2f} ms")


if __name__ == "__main__":
    main()
