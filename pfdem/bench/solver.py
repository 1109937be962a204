"""Time-stepping throughput of ``pfdem run``, serial and on 2 ranks.

    ./run python -m pfdem.bench.solver [--cases paper,paper-nocontact,200k] [--ranks 1,2]

``paper``: the paper baseline to 32 us (meshing included in the wall time); ``paper-adaptive``:
the same with ``solver.time_step = "adaptive"``;
``paper-nocontact``: the same as before fragments had contact, ``contact.model = "none"``
with small-strain kinematics (co-rotation without contact goes unstable once the ring
has shattered, at 17.5 us), to show what contact and co-rotation cost.
The ``search s`` column is the time spent building contact candidate lists.
``200k``: the paper ring at a uniform h = 0.06 mm (about 200,000 cells) for 0.2 us of
simulated time, fields written only at the end. ``200k-full`` and ``paper-full``: the same
with ``solver.active_set = false`` (every cell computed every step). Each row: cells, steps, stepping
time, cell-steps per second (from summary.json), the command's wall time.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from pfdem import launch
from pfdem.bench import table

CASES = {  # case -> the scene settings it runs the paper baseline with
    "paper": [],
    "paper-nocontact": ["contact.model='none'", "solver.kinematics='small_strain'"],
    "paper-adaptive": ["solver.time_step='adaptive'"],
    "200k": ["geometry.h_inner=0.06e-3", "geometry.h_outer=0.06e-3", "t_end=0.2e-6", "output.every=0",
             "output.history_every=0.05e-6"],
}
# The same with every cell computed every step (the active set off): the throughput of the kernels
# themselves, and what the active set saves.
CASES["200k-full"] = CASES["200k"] + ["solver.active_set=false"]
CASES["paper-full"] = CASES["paper"] + ["solver.active_set=false"]
# The 200k ring through fracture and contact, as users run it: the first 4 us of the blast
# (about 70 % of its edges broken by 2 us), histories as the paper baseline writes them.
CASES["200k-fracture"] = ["geometry.h_inner=0.06e-3", "geometry.h_outer=0.06e-3", "t_end=4e-6", "output.every=0",
                          "output.history_every=0.05e-6"]
# Its first microsecond (contact on from about 0.1 us, a new face nearly every step): a before/after
# pair of the fracture phase in minutes rather than the half hour of the 4 us case.
CASES["200k-fracture-1us"] = CASES["200k-fracture"][:2] + ["t_end=1e-6"] + CASES["200k-fracture"][3:]
# The same with extrinsic edges (the continuum until an edge is cut): the paper baseline to 32 us,
# and the 200k ring through the first 4 us of the blast.
CASES["paper-extrinsic"] = CASES["paper"] + ["interfaces.model='extrinsic'"]
CASES["200k-fracture-extrinsic"] = CASES["200k-fracture"] + ["interfaces.model='extrinsic'"]
# The elastic ring of about 1,300 cells (homogeneous, no cohesive edges, the pulse load) for
# 60 us with a history row every step, as the accuracy benchmark's ring writes them: what a
# small scene pays per step around its kernels.
CASES["elastic-ring"] = ["microstructure.kind='homogeneous'", "interfaces.model='none'", "explosive.load='pulse'",
                         "geometry.h_inner=0.75e-3", "geometry.h_outer=0.75e-3", "t_end=60e-6", "output.every=0",
                         "output.history_every=0.02e-6"]
# The first microsecond of the paper baseline: a quick check that the benchmark runs.
CASES["paper-1us"] = ["t_end=1e-6"]
# The paper baseline until it has shattered (contact on, the list rebuilt and extended): a run that
# calls every kernel the cases call, so that numba has compiled and cached them before any is timed.
CASES["warm-up"] = ["t_end=6e-6"]


def run_once(case: str, ranks: int) -> dict:
    with tempfile.TemporaryDirectory() as out:
        r = launch.run("paper-baseline", Path(out), CASES[case], ranks)
        if r.summary is None:
            raise SystemExit(r.stderr)
        s = r.summary
    return dict(case=case, ranks=ranks, cells=s["cells"], steps=s["steps"], stepping=s["stepping_time_s"],
                rate=s["cell_steps_per_s"], wall=r.wall_s, search=s["contact"]["search_time_s"],
                nodes=s["nodes"], edges=sum(s["cohesive_edges"].values()), timing=s.get("timing", {}),
                peak_memory_mb=s.get("peak_memory_mb", 0.0),
                loop_memory_mb=(s.get("memory", {}).get("loop_peak_mb") or float("nan")),
                skipped=s.get("active_set", {}).get("skipped_cell_steps_fraction", 0.0))


def main() -> None:
    table(__doc__, "cases", "paper,paper-nocontact,200k", str, run_once,
          [("case", "case", "15s"), ("ranks", "ranks", "5d"), ("cells", "cells", "8d"), ("steps", "steps", "6d"),
           ("step s", "stepping", "7.2f"), ("search s", "search", "8.2f"), ("cell-steps/s", "rate", "13.3g"),
           ("wall s", "wall", "7.2f")])


if __name__ == "__main__":
    main()
