"""Time-stepping throughput of ``pfdem run``, serial and on 2 ranks.

    ./run python -m pfdem.bench.solver [--cases paper,200k] [--ranks 1,2]

``paper``: the paper baseline to 32 us (meshing included in the wall time).
``200k``: the paper ring at a uniform h = 0.06 mm (about 200,000 cells) for 0.2 us of
simulated time, fields written only at the end. Each row: cells, steps, stepping
time, cell-steps per second (from summary.json), the command's wall time.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CASES = {
    "paper": [],
    "200k": ["--set", "geometry.h_inner=0.06e-3", "--set", "geometry.h_outer=0.06e-3", "--set", "t_end=0.2e-6",
             "--set", "output.every=0", "--set", "output.history_every=0.05e-6"],
}


def run_once(case: str, ranks: int) -> dict:
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "pfdem", "run", "paper-baseline", "-o", out, "-q", *CASES[case]]
        if ranks > 1:
            cmd = ["mpirun", "-n", str(ranks)] + cmd
        t0 = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            raise SystemExit(r.stderr)
        s = json.loads((Path(out) / "summary.json").read_text())
    return dict(case=case, ranks=ranks, cells=s["cells"], steps=s["steps"], stepping=s["stepping_time_s"],
                rate=s["cell_steps_per_s"], wall=wall)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", default="paper,200k")
    p.add_argument("--ranks", default="1,2")
    a = p.parse_args()
    print(f"{'case':>6} {'ranks':>5} {'cells':>8} {'steps':>6} {'step s':>7} {'cell-steps/s':>13} {'wall s':>7}")
    for case in a.cases.split(","):
        for n in map(int, a.ranks.split(",")):
            r = run_once(case, n)
            print(f"{r['case']:>6} {r['ranks']:5d} {r['cells']:8d} {r['steps']:6d} {r['stepping']:7.2f} "
                  f"{r['rate']:13.3g} {r['wall']:7.2f}", flush=True)


if __name__ == "__main__":
    main()
