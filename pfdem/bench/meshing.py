"""Meshing and partitioning cost against mesh size, on 1 and 2 ranks.

    ./run python -m pfdem.bench.meshing [--sizes 0.5e-3,0.25e-3,0.12e-3,0.06e-3] [--ranks 1,2]

Runs ``pfdem mesh`` on the paper baseline with a uniform element size h for each
size and rank count, and prints one row each: cells, the mesh and the partition
times pfdem reports, the wall time of the whole command and its peak resident
memory (largest rank, from /usr/bin/time when present).
"""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

from pfdem import launch
from pfdem.bench import table


def run_once(h: float, ranks: int) -> dict:
    with tempfile.TemporaryDirectory() as out:
        timer = ["/usr/bin/time", "-f", "MAXRSS %M"] if os.path.exists("/usr/bin/time") else []
        r = launch.run("paper-baseline", Path(out), [f"geometry.h_inner={h}", f"geometry.h_outer={h}"], ranks,
                       verb="mesh", quiet=False, prefix=timer)
    if r.returncode != 0:
        raise SystemExit(r.stderr)
    cells = int(re.search(r"cells: (\d+)", r.stdout).group(1))
    t_mesh, t_part = map(float, re.search(r"time: mesh ([\d.]+) s, partition \+ distribute ([\d.]+) s",
                                          r.stdout).groups())
    rss = re.findall(r"MAXRSS (\d+)", r.stderr)
    return dict(h=h, ranks=ranks, cells=cells, mesh_s=t_mesh, partition_s=t_part, wall_s=r.wall_s,
                peak_rss_mb=(int(rss[-1]) / 1024 if rss else float("nan")))


def main() -> None:
    table(__doc__, "sizes", "0.5e-3,0.25e-3,0.12e-3,0.06e-3", float, run_once,
          [("h (m)", "h", "9.3g"), ("ranks", "ranks", "5d"), ("cells", "cells", "8d"), ("mesh s", "mesh_s", "7.2f"),
           ("part s", "partition_s", "7.2f"), ("wall s", "wall_s", "7.2f"), ("RSS MB", "peak_rss_mb", "7.0f")])


if __name__ == "__main__":
    main()
