"""Peak resident memory per cell: meshing, set-up and the time loop, against mesh size.

    ./run python -m pfdem.bench.memory [--sizes 0.5e-3,0.06e-3,0.027e-3] [--ranks 1,2] [--t-end 2e-9]

Runs ``pfdem run`` on the paper baseline at a uniform element size h for each size and rank
count, to ``--t-end`` (the default, a few steps: meshing, partition, the model and one step's
work; ``--t-end 4e-6`` at h = 0.06 mm is the 200k ring through fracture and contact), without
field frames. One row each: cells, the set-up's peak (meshing and partition included) and
the time loop's peak (summary.json "memory": the largest rank's), and for each the memory per
cell above the first size's row on as many ranks (per cell of the largest rank's share: the
cells over the ranks). The first size is the baseline (the interpreter and the libraries, about
275 MB), so list the smallest mesh first.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from pfdem import launch


def run_once(h: float, ranks: int, t_end: float) -> dict:
    with tempfile.TemporaryDirectory() as out:
        s = launch.summary_of("paper-baseline", Path(out), [f"geometry.h_inner={h}", f"geometry.h_outer={h}",
                                                            f"t_end={t_end}", "output.every=0"], ranks,
                              who="pfdem.bench.memory")
    memory = s.get("memory", {})
    return dict(h=h, ranks=ranks, cells=s["cells"], steps=s["steps"], setup_mb=memory.get("setup_peak_mb", 0.0),
                loop_mb=memory.get("loop_peak_mb") or float("nan"), peak_mb=s["peak_memory_mb"])


def per_cell_kb(row: dict, base: dict, key: str) -> float:
    """(peak - the baseline row's peak) per cell of the largest rank's share, KB."""
    return (row[key] - base[key]) * 1024 / ((row["cells"] - base["cells"]) / row["ranks"])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="0.5e-3,0.06e-3,0.027e-3")
    p.add_argument("--ranks", default="1,2")
    p.add_argument("--t-end", type=float, default=2e-9)
    a = p.parse_args()
    sizes = [float(x) for x in a.sizes.split(",")]
    print(f"{'h (m)':>9} {'ranks':>5} {'cells':>8} {'steps':>6} {'setup MB':>9} {'loop MB':>8} {'peak MB':>8} "
          f"{'setup KB/cell':>13} {'loop KB/cell':>12}")
    for ranks in map(int, a.ranks.split(",")):
        base = None
        for h in sizes:
            row = run_once(h, ranks, a.t_end)
            base = base or row
            kb = ("" if row is base else f"{per_cell_kb(row, base, 'setup_mb'):13.2f} "
                  f"{per_cell_kb(row, base, 'loop_mb'):12.2f}")
            print(f"{h:9.3g} {ranks:5d} {row['cells']:8d} {row['steps']:6d} {row['setup_mb']:9.0f} "
                  f"{row['loop_mb']:8.0f} {row['peak_mb']:8.0f} {kb}", flush=True)


if __name__ == "__main__":
    main()
