"""Meshing and partitioning cost against mesh size, on 1 and 2 ranks.

    ./run python -m pfdem.bench.meshing [--sizes 0.5e-3,0.25e-3,0.12e-3,0.06e-3] [--ranks 1,2]

Runs ``pfdem mesh`` on the paper baseline with a uniform element size h for each
size and rank count, and prints one row each: cells, the mesh and the partition
times pfdem reports, the wall time of the whole command and its peak resident
memory (largest rank, from /usr/bin/time when present).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time


def run_once(h: float, ranks: int) -> dict:
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "pfdem", "mesh", "paper-baseline", "-o", out,
               "--set", f"geometry.h_inner={h}", "--set", f"geometry.h_outer={h}"]
        if ranks > 1:
            cmd = ["mpirun", "-n", str(ranks)] + cmd
        timer = ["/usr/bin/time", "-f", "MAXRSS %M"] if os.path.exists("/usr/bin/time") else []
        t0 = time.perf_counter()
        r = subprocess.run(timer + cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(r.stderr)
    cells = int(re.search(r"cells: (\d+)", r.stdout).group(1))
    t_mesh, t_part = map(float, re.search(r"time: mesh ([\d.]+) s, partition \+ distribute ([\d.]+) s", r.stdout).groups())
    rss = re.findall(r"MAXRSS (\d+)", r.stderr)
    return dict(h=h, ranks=ranks, cells=cells, mesh_s=t_mesh, partition_s=t_part, wall_s=wall,
                peak_rss_mb=(int(rss[-1]) / 1024 if rss else float("nan")))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="0.5e-3,0.25e-3,0.12e-3,0.06e-3")
    p.add_argument("--ranks", default="1,2")
    a = p.parse_args()
    print(f"{'h (m)':>9} {'ranks':>5} {'cells':>8} {'mesh s':>7} {'part s':>7} {'wall s':>7} {'RSS MB':>7}")
    for h in map(float, a.sizes.split(",")):
        for n in map(int, a.ranks.split(",")):
            r = run_once(h, n)
            print(f"{r['h']:9.3g} {r['ranks']:5d} {r['cells']:8d} {r['mesh_s']:7.2f} {r['partition_s']:7.2f} "
                  f"{r['wall_s']:7.2f} {r['peak_rss_mb']:7.0f}", flush=True)


if __name__ == "__main__":
    main()
