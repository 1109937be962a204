"""``summary.json``: the run's figures (keys may be added, none renamed)."""

from __future__ import annotations

import json
import os
import resource
from pathlib import Path

from mpi4py import MPI

from pfdem import __version__


def write_summary(out: Path, sim, mesh, comm, wall_time: float, stepping_time_s: float, steps: int) -> dict:
    fracture = sim.fracture_summary()
    contact = sim.contact_summary()
    zones = sim.zones()
    cells = comm.allreduce(len(sim.model.owned_cells))
    nodes = comm.allreduce(len(sim.model.advanced))
    # The time loop's split (s, the slowest rank per phase) and the peak resident memory (MB, the
    # largest rank): what `pfdem bench speed` reports.
    timing = {k: comm.allreduce(v, op=MPI.MAX) for k, v in sim.clock.items()}
    skipped = comm.allreduce(sim.active.skipped_cell_steps)
    peak_mb = comm.allreduce(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, op=MPI.MAX)
    if comm.rank != 0:
        return {}
    k, u, c, d, w = sim.last_energies
    coh = {"intragranular": mesh.count(0), "grain_boundary": mesh.count(1)} if sim.model.intrinsic else {"intragranular": 0, "grain_boundary": 0}
    summary = {
        "pfdem_version": __version__,
        "scene": sim.scene.name,
        "ranks": comm.size,
        "cells": cells,
        "nodes": nodes,
        "cohesive_edges": coh,
        "grains": mesh.grains_per_material(),
        "dt": sim.dt_range[0] if sim.adaptive else sim.dt,
        "dt_stable_estimate": sim.dt_stable,
        "time_step": {"mode": sim.scene.solver.time_step, "dt_min": sim.dt_range[0], "dt_max": sim.dt_range[1],
                      "mean_dt": sim.scene.t_end / max(steps, 1), "changes": sim.step_changes},
        "steps": steps,
        "t_end": sim.scene.t_end,
        "wall_time_s": wall_time,
        "stepping_time_s": stepping_time_s,
        "cell_steps_per_s": cells * steps / max(stepping_time_s, 1e-12),
        # Cell passes the active set skipped (cells at rest), as a share of cells x steps.
        "active_set": {"enabled": sim.scene.solver.active_set,
                       "skipped_cell_steps_fraction": skipped / max(cells * (steps + 1), 1)},
        "flush_subnormals": sim.flush_applied,
        "fracture": fracture,
        "zones": zones,
        "energy": {"external_work": w, "dissipated": d, "kinetic": k, "strain": u, "cohesive_elastic": c,
                   "contact_elastic": sim.contact_energies[0], "contact": sim.contact_energies[1],
                   "max_abs_balance_error": sim.max_abs_balance},
        "gauges": {name: {"ppv_m_s": v} for name, v in sim.ppv.items()},
        "raised_penalty_edges": sim.raised_edges,
        "contact": contact,
        "timing": {**timing, "other": max(0.0, stepping_time_s - sum(timing.values()))},
        "peak_memory_mb": peak_mb,
    }
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    os.replace(tmp, out / "summary.json")
    return summary
