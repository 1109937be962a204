"""Throughput of the time loop, split by phase, with memory and the roofline.

    ./run pfdem bench speed -o OUT [--cases paper,200k] [--ranks 1,2] [--repeat 3]

Cases (pfdem.bench.solver.CASES): ``paper``, the paper baseline to 32 us (wall time includes
meshing); ``paper-nocontact``; ``200k``, the ring at h = 0.06 mm (about 200,000 cells, intrinsic
cohesive edges everywhere) for 0.2 us; ``200k-fracture``, the same ring through the first 4 us
of the blast, with fracture and contact (``200k-fracture-1us``: its first microsecond, a before/after
pair in minutes); ``paper-extrinsic`` and ``200k-fracture-extrinsic``, the
same with extrinsic edges (``interfaces.model = "extrinsic"``); ``elastic-ring``, the elastic ring of
about 1,300 cells for 60 us with a history row every step (the cost per step of a small scene).
Each case and rank count runs ``--repeat`` times; the table gives medians. A warm-up run comes
first (the paper baseline to 6 us, serial), so that no timed run includes numba compiling the
kernels: in a fresh checkout that run compiles and caches them, and its wall time is reported
as the cold start.

Per row: cells, steps, the median stepping time (and per step) and cell-steps per second (per
core: divided by the ranks; also counting only the cell passes the active set computed), the
wall time, the
median seconds per phase of the loop (bulk and cohesive force kernels, contact search (masks,
staleness check, rebuilds) and contact forces, load with the borehole-area reduction, ghost
exchange, the active set's update, drift,
kick, output; from summary.json "timing", the slowest rank per phase), and the peak resident
memory of the largest rank: the whole run's (meshing included) and the time loop's alone
(summary.json "memory").

The roofline: the bytes a step must stream per cell (BYTES below: each kernel's reads and writes
of its per-cell, per-edge and per-node arrays), over the memory bandwidth measured here with a
numpy copy-add of 160 MB (three streams), is the throughput a memory-bound loop cannot exceed.
Memory per cell is the slope of peak memory between the smallest and the largest serial case,
for the whole run and for the time loop.

Writes OUT/speed.csv (every run), OUT/speed_summary.csv (medians), OUT/roofline.json and
OUT/speed.png (seconds per phase of each row; per-core throughput against the roofline).
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pfdem.bench import read_table, write_table
from pfdem.bench.solver import run_once

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

PHASES = ("bulk", "cohesive", "search", "contact", "load", "exchange", "active", "drift", "kick", "output", "other")

#: Bytes streamed per step (float64 = 8, int64 index = 8, int32 slot = 4; read + write counted
#: twice), by entity, for the intrinsic layout of pfdem.solver.kernels:
#: - a cell (the fused cell pass, kernels.cell_step) reads its index, 6 gradient terms, area,
#:   lambda, mu, and for its 3 nodes 1/m, the 2 slots (int32) and sides (int8), and reads and
#:   writes u and v_half (the kick and the drift are part of the pass; v_{n+1} is written
#:   only on output steps and not counted);
#: - an edge (the edge pass) reads its index, 4 node ids, its frame (n, t), length, (K_n, K_s),
#:   its law row, owner flag, 4 nodes' u, reads + writes damage and separations at 2 points,
#:   writes 2 point forces and its couple, which the cell pass reads back;
#: - a node has no pass of its own.
BYTES = {
    "cell": 8 + 6 * 8 + 3 * 8 + 3 * (8 + 2 * 4 + 2) + 3 * 2 * (2 * 8 * 2),
    "edge": 8 + 4 * 8 + 4 * 8 + 8 + 2 * 8 + 2 + 4 * 2 * 8 + 2 * (8 * 2 + 2 * 8 * 2) + 2 * (3 * 2 * 8),
    "node": 0,
}


def bandwidth(n: int = 10_000_000, repeat: int = 10) -> float:
    """Sustained memory bandwidth of one core, B/s: the best of ``repeat`` c = a + b over n doubles."""
    a, b, c = np.ones(n), np.ones(n), np.empty(n)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        np.add(a, b, out=c)
        best = min(best, time.perf_counter() - t0)
    return 3 * 8 * n / best


def bytes_per_cell_step(cells: int, edges: int, nodes: int) -> float:
    return (cells * BYTES["cell"] + edges * BYTES["edge"] + nodes * BYTES["node"]) / cells


def run(out: Path, cases: Sequence[str], ranks_list: Sequence[int], repeat: int = 3,
        say: Callable[..., None] = print) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    runs, summary = [], []
    bw = bandwidth()
    say(f"  memory bandwidth (one core, numpy c = a + b): {bw / 1e9:.1f} GB/s")
    warm = run_once("warm-up", 1)
    say(f"  warm-up (the paper baseline to 6 us, compiling whatever numba has not cached): {warm['wall']:.2f} s wall")
    for case in cases:
        for ranks in ranks_list:
            rows = []
            for k in range(repeat):
                r = run_once(case, ranks)
                r["repeat"] = k
                rows.append(r)
                runs.append(r)

            def med(key, rows=rows):
                return statistics.median(x[key] for x in rows)

            row = {"case": case, "ranks": ranks, "runs": repeat, "cells": rows[0]["cells"], "steps": rows[0]["steps"],
                   "stepping_s": med("stepping"), "wall_s": med("wall"),
                   "ms_per_step": 1e3 * med("stepping") / rows[0]["steps"],
                   "cell_steps_per_s": rows[0]["cells"] * rows[0]["steps"] / med("stepping"),
                   "peak_memory_mb": med("peak_memory_mb"), "loop_memory_mb": med("loop_memory_mb"),
                   "skipped_fraction": rows[0]["skipped"]}
            row["cell_steps_per_s_per_core"] = row["cell_steps_per_s"] / ranks
            # Cell passes actually computed (the active set skips cells at rest).
            row["computed_cell_steps_per_s_per_core"] = (row["cell_steps_per_s_per_core"]
                                                         * (1.0 - row["skipped_fraction"]))
            for phase in PHASES:
                row[f"{phase}_s"] = statistics.median(x["timing"].get(phase, 0.0) for x in rows)
            b = bytes_per_cell_step(rows[0]["cells"], rows[0]["edges"], rows[0]["nodes"])
            row["bytes_per_cell_step"] = b
            row["roofline_cell_steps_per_s_per_core"] = bw / b
            # Only the computed cell passes stream their bytes.
            row["fraction_of_roofline"] = (row["computed_cell_steps_per_s_per_core"]
                                           / row["roofline_cell_steps_per_s_per_core"])
            summary.append(row)
            say(f"  {case} on {ranks}: {row['stepping_s']:.2f} s stepping ({row['ms_per_step']:.3f} ms per step), "
                f"{row['wall_s']:.2f} s wall, "
                f"{row['cell_steps_per_s_per_core']:.3g} cell-steps/s per core "
                f"({row['computed_cell_steps_per_s_per_core']:.3g} computed, {100 * row['fraction_of_roofline']:.0f} % "
                f"of the roofline), {row['peak_memory_mb']:.0f} MB ({row['loop_memory_mb']:.0f} in the loop); "
                + ", ".join(f"{p} {row[p + '_s']:.2f}" for p in PHASES))
    for r in summary:
        base = next((x for x in summary if x["case"] == r["case"] and x["ranks"] == 1), None)
        r["speedup_over_1_rank"] = base["stepping_s"] / r["stepping_s"] if base else ""
    serial = sorted((r for r in summary if r["ranks"] == 1), key=lambda r: r["cells"])
    memory = {}
    if len(serial) >= 2 and serial[-1]["cells"] > serial[0]["cells"]:
        for key, column in (("kb_per_cell", "peak_memory_mb"), ("loop_kb_per_cell", "loop_memory_mb")):
            memory[key] = ((serial[-1][column] - serial[0][column]) * 1024 / (serial[-1]["cells"] - serial[0]["cells"]))
    roofline = {"bandwidth_B_per_s": bw, "bytes": BYTES, "warm_up_wall_s": warm["wall"], **memory}
    (out / "roofline.json").write_text(json.dumps(roofline, indent=1) + "\n")
    write_table(out / "speed.csv", [{k: v for k, v in r.items() if k != "timing"} for r in runs])
    write_table(out / "speed_summary.csv", summary)
    if memory:
        say(f"  memory: {memory['kb_per_cell']:.2f} KB per cell above the smallest case "
            f"({memory['loop_kb_per_cell']:.2f} KB in the time loop)")
    say(f"  wrote {plot(out)}")
    return summary


def plot(out: Path) -> Path:
    """speed.png from OUT/speed_summary.csv: the loop's seconds by phase for each case and rank
    count, and the computed cell-steps per second per core against the roofline."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pfdem.plot import save

    rows = read_table(out / "speed_summary.csv")
    labels = [f"{r['case']}, {r['ranks']} rank{'s' if r['ranks'] != '1' else ''}" for r in rows]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(14, 0.6 * len(rows) + 2.2), dpi=100)
    left = np.zeros(len(rows))
    colours = plt.get_cmap("tab20").colors
    for k, phase in enumerate(PHASES):
        width = np.array([float(r.get(f"{phase}_s") or 0.0) for r in rows])
        ax.barh(labels, width, left=left, color=colours[k % len(colours)], label=phase)
        left += width
    ax.invert_yaxis()
    ax.set_xlabel("seconds in the time loop (slowest rank per phase)")
    ax.legend(fontsize=7, ncol=4, loc="lower right")
    computed = [float(r["computed_cell_steps_per_s_per_core"]) for r in rows]
    roof = [float(r["roofline_cell_steps_per_s_per_core"]) for r in rows]
    y = np.arange(len(rows))
    bx.barh(y, roof, color="0.85", label="roofline (bytes per cell-step / bandwidth)")
    bx.barh(y, computed, color="tab:blue", label="computed cell-steps/s per core")
    bx.axvline(1e7, color="tab:red", ls="--", lw=0.8, label="target 1e7")
    bx.set_yticks(y, labels)
    bx.invert_yaxis()
    bx.set_xlabel("cell-steps per second per core")
    bx.legend(fontsize=7, loc="lower right")
    return save(fig, out / "speed.png")
