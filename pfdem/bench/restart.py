"""What checkpoints cost and what a restart saves, on the runs users make:

    ./run python -m pfdem.bench.restart [--cases paper,200k] [--ranks 1,2]

Per case (pfdem.bench.solver's scenes, e.g. ``paper`` the paper baseline to 32 us, ``200k`` the
200,000-cell ring for 0.2 us, ``200k-fracture`` the same through the first 4 us of the blast)
and rank count, four runs: without
checkpoints; with one every eighth of the run (``output.checkpoint_every = t_end / 8``: seven
checkpoints, none at the end); with one at half-time only; and that one continued with
``pfdem run --restart``. Each row: the stepping time without and with checkpoints, the
time of one checkpoint (summary.json timing.checkpoint / 7), the size of
``checkpoint.h5``, the wall time of the full run and of the restart from half-time, and
whether the restarted run wrote exactly what the uninterrupted one wrote
(pfdem.output.compare).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from pfdem import launch
from pfdem.bench import table
from pfdem.bench.solver import CASES
from pfdem.output.compare import differences
from pfdem.scene import load_scene


def _run(out: Path, sets: list[str], ranks: int, restart: bool = False) -> launch.Outcome:
    r = launch.run("paper-baseline", out, sets, ranks, restart=restart)
    if r.summary is None:
        raise SystemExit(f"bench restart: {' '.join(launch.command('run', 'paper-baseline', out, sets, ranks))} "
                         f"failed:\n{r.stderr}")
    return r


def run_once(case: str, ranks: int) -> dict:
    sets = list(CASES[case])
    t_end = load_scene("paper-baseline", sets).t_end
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        plain = _run(tmp / "plain", sets, ranks)
        every = _run(tmp / "every", [*sets, f"output.checkpoint_every={t_end / 8!r}"], ranks)
        size = (tmp / "every" / "checkpoint.h5").stat().st_size
        half = [*sets, f"output.checkpoint_every={t_end / 2!r}"]
        _run(tmp / "half", half, ranks)
        restarted = _run(tmp / "half", half, ranks, restart=True)
        same = differences(tmp / "plain", tmp / "half") == []
    s, c = plain.summary, every.summary
    return dict(case=case, ranks=ranks, cells=s["cells"], stepping=s["stepping_time_s"],
                stepping_ck=c["stepping_time_s"], checkpoint=c["timing"]["checkpoint"] / 7,
                mb=size / 1e6, wall=plain.wall_s, restart_wall=restarted.wall_s, same="yes" if same else "NO")


def main() -> None:
    table(__doc__, "cases", "paper", str, run_once,
          [("case", "case", "14s"), ("ranks", "ranks", "5d"), ("cells", "cells", "7d"),
           ("step s", "stepping", "7.2f"), ("with ckpt s", "stepping_ck", "11.2f"),
           ("s per ckpt", "checkpoint", "10.3f"), ("MB", "mb", "6.1f"),
           ("wall s", "wall", "7.2f"), ("restart wall s", "restart_wall", "14.2f"), ("same", "same", "4s")])


if __name__ == "__main__":
    main()
