"""The field writer's cost against the number of frames written (serial).

    ./run python -m pfdem.bench.output [--frames 2000] [--cells 200] [--edges 300] [-o OUT]

Writes that many frames of a small ring-sized mesh (random node, cell and edge fields) with
:class:`pfdem.output.fields.FieldWriter`, as a run writes them: each frame's datasets,
a flush, and the XDMF index rewritten. Prints the seconds taken by the first quarter, half,
three quarters and all of the frames: a cost per frame that grows with the frames shows
as later quarters taking longer.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=2000)
    p.add_argument("--cells", type=int, default=200)
    p.add_argument("--edges", type=int, default=300)
    p.add_argument("-o", "--out", type=Path, default=None,
                   help="directory for the files (a temporary one if not given)")
    a = p.parse_args()
    from mpi4py import MPI

    from pfdem.output.fields import FieldWriter

    with tempfile.TemporaryDirectory() as scratch:
        out = a.out or Path(scratch)
        out.mkdir(parents=True, exist_ok=True)
        rng = np.random.default_rng(0)
        n, m = a.cells, a.edges
        writer = FieldWriter(out, MPI.COMM_WORLD, rng.random((n, 3, 2)), {"grain": np.arange(n, dtype=np.int32)},
                             rng.random((m, 2, 2)), {"kind": np.zeros(m, np.int32)})
        quarters, t0 = [], time.perf_counter()
        for k in range(a.frames):
            writer.write(k * 1e-7, {"displacement": rng.random((3 * n, 2))}, {"von_mises": rng.random(n)},
                         {"damage": rng.random(m)})
            if (k + 1) % max(a.frames // 4, 1) == 0:
                quarters.append(time.perf_counter() - t0)
        writer.close()
        size = (out / "fields.xdmf").stat().st_size
    steps = ", ".join(f"{s:.2f}" for s in quarters)
    print(f"{a.frames} frames of {n} cells and {m} edges: {quarters[-1]:.2f} s (at each quarter: {steps} s); "
          f"fields.xdmf {size / 1e6:.2f} MB")


if __name__ == "__main__":
    main()
