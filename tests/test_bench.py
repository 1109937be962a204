"""The benchmark commands end to end on their smallest settings (the measurements themselves live in docs/)."""

import csv
import json
import os

from conftest import run_pfdem


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_bench_accuracy_measures_the_ring_converging_at_second_order(tmp_path):
    r = run_pfdem("bench", "accuracy", "-o", str(tmp_path), "-q", "--families", "ring", "--sizes", "1e-3,0.5e-3")
    assert r.returncode == 0, r.stderr
    table = rows(tmp_path / "work_precision.csv")
    error = {(float(x["h_m"]), x["gauge"], x["metric"]): float(x["value"]) for x in table}
    for gauge in ("r3", "r5", "r7", "r5d45", "r5d90"):
        assert error[(0.5e-3, gauge, "v_r")] < error[(1e-3, gauge, "v_r")] / 2.5, gauge  # order > 1.3
    order = {(x["gauge"], x["metric"]): float(x["order"]) for x in rows(tmp_path / "orders.csv")}
    assert order[("r5", "v_r")] > 1.7
    assert all(float(x["stepping_time_s"]) > 0 and int(x["cells"]) > 0 for x in table)
    assert (tmp_path / "ring-convergence.png").stat().st_size > 10_000


def test_bench_stability_long_run_keeps_the_energy(tmp_path):
    """20 us of the elastic ring after a 2 us pulse: the total energy is constant to 1e-3 of the work."""
    r = run_pfdem("bench", "stability", "-o", str(tmp_path), "-q", "--families", "long", "--long-end", "20e-6")
    assert r.returncode == 0, r.stderr
    (row,) = rows(tmp_path / "stability.csv")
    assert row["status"] == "stable", row
    drift = [float(x["energy_error"]) for x in rows(tmp_path / "long_drift.csv") if float(x["t_s"]) >= 2.5e-6]
    assert max(drift) - min(drift) < 1e-3


def test_bench_speed_splits_the_loop_by_phase_against_the_roofline(tmp_path):
    r = run_pfdem("bench", "speed", "-o", str(tmp_path), "-q", "--cases", "paper-1us", "--ranks", "1", "--repeat", "1")
    assert r.returncode == 0, r.stderr
    (row,) = rows(tmp_path / "speed_summary.csv")
    phases = {k: float(v) for k, v in row.items() if k.endswith("_s") and k[:-2] in
              ("bulk", "cohesive", "search", "contact", "load", "exchange", "active", "drift", "kick", "output",
               "other")}
    assert len(phases) == 11 and phases["bulk_s"] > 0 and phases["cohesive_s"] > 0
    assert sum(phases.values()) <= float(row["stepping_s"]) * 1.01
    # The active set skipped part of the first microsecond, and the computed rate says so.
    assert 0 < float(row["skipped_fraction"]) < 1
    assert float(row["computed_cell_steps_per_s_per_core"]) < float(row["cell_steps_per_s_per_core"])
    assert 0 < float(row["fraction_of_roofline"]) < 1
    assert (tmp_path / "speed.png").stat().st_size > 10_000
    # A warm-up run came first, so that no timed run compiles kernels.
    assert json.loads((tmp_path / "roofline.json").read_text())["warm_up_wall_s"] > 0


def test_the_memory_script_reports_the_set_up_and_loop_peaks_per_cell_above_the_smallest_mesh():
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "pfdem.bench.memory", "--sizes", "0.5e-3,0.3e-3", "--ranks", "1"],
                       capture_output=True, text=True, timeout=300, env=os.environ.copy())
    assert r.returncode == 0, r.stderr
    header, small, large = r.stdout.strip().splitlines()
    assert "setup KB/cell" in header and "loop KB/cell" in header
    cells = [int(line.split()[2]) for line in (small, large)]
    assert cells[1] > 2 * cells[0]
    setup_kb, loop_kb = map(float, large.split()[-2:])
    assert 0 < setup_kb < 20 and 0 < loop_kb < 20


def test_the_kernel_timings_script_runs_on_the_current_kernels():
    """pfdem.bench.kernels calls the kernels directly: it must follow their signatures."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "pfdem.bench.kernels"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    for line in ("edge pass", "broken", "cell pass", "fused cell", "drift+kick"):
        assert line in r.stdout and "ns per" in r.stdout


def test_the_pair_kernel_script_saves_lists_and_compares_two_checkouts_kernels_in_a_run():
    """pfdem.bench.contact_kernel on the paper baseline's first 2 us: a saved list's
    outcomes and the blocks' geometry against pair_geometry, to the last bit; and --against this
    same checkout: both kernels called at every step from the given one, with the same results."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    script = [sys.executable, "-m", "pfdem.bench.contact_kernel", "--set", "t_end=2e-6", "--set", "output.every=0"]
    r = subprocess.run([*script, "--steps", "700"], capture_output=True, text=True, timeout=300,
                       env=os.environ.copy())
    assert r.returncode == 0, r.stderr
    assert "overlapping" in r.stdout and "ns per tested pair" in r.stdout
    assert "the same to the last bit" in r.stdout and "DIFFERENT" not in r.stdout
    root = Path(__file__).resolve().parents[1]
    r = subprocess.run([*script, "--against", str(root), "--from", "600"], capture_output=True, text=True,
                       timeout=300, env=os.environ.copy())
    assert r.returncode == 0, r.stderr
    assert "the same results at every step" in r.stdout and "other first" in r.stdout


def test_bench_refuses_an_unknown_family_with_one_line():
    r = run_pfdem("bench", "stability", "-o", "unused", "--families", "cfl,wobble")
    assert r.returncode == 2 and "--families = 'cfl,wobble'" in r.stderr and "Traceback" not in r.stderr


def test_the_contact_bound_script_runs_with_the_contact_rows_scaled():
    """pfdem.bench.contact_bound replaces Contact.stiffness_rows: it must follow its name."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "pfdem.bench.contact_bound", "--scales", "1,0", "--t-end", "0.5e-6"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    lines = [line.split() for line in r.stdout.splitlines()[1:]]
    assert len(lines) == 2 and all(line[1] == "0" for line in lines), r.stdout
    # Without contact's rows in the bound the adaptive step is longer: the scaling took effect.
    assert int(lines[1][2]) < int(lines[0][2]), r.stdout


def test_the_restart_benchmark_times_checkpoints_and_restarts_to_the_same_results():
    """pfdem.bench.restart on the paper baseline's first microsecond: seven checkpoints, a
    restart from half-time that writes what the uninterrupted run writes."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "pfdem.bench.restart", "--cases", "paper-1us", "--ranks", "1"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    row = r.stdout.splitlines()[1]
    values = dict(zip(["case", "ranks", "cells", "step", "with", "per", "mb", "wall", "restart", "same"], row.split()))
    assert values["case"] == "paper-1us" and values["same"] == "yes", r.stdout
    assert 0 < float(values["per"]) < 1 and float(values["mb"]) > 0.5, r.stdout
