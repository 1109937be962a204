"""`pfdem run` end to end: outputs, serial = 2 ranks, instability and bad input exits."""

import json

import h5py
import meshio
import numpy as np
import pytest
from conftest import run_pfdem

SHORT = ["--set", "t_end=1.5e-6", "--set", "output.every=0.5e-6", "--set", "geometry.h_outer=1.2e-3"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for ranks in (1, 2):
        d = tmp_path_factory.mktemp(f"run{ranks}")
        r = run_pfdem("run", "paper-baseline", "-o", str(d), "-q", *SHORT, ranks=ranks)
        assert r.returncode == 0, r.stderr
        out[ranks] = d
    return out


def cohesive_by_id(path):
    with h5py.File(path / "fields.h5", "r") as f:
        ids = f["cohesive/edge_id"][:]
        last = sorted(f["frames"])[-1]
        broken = f[f"frames/{last}/broken"][:]
    return dict(zip(ids.tolist(), broken.tolist()))


def test_every_contract_file_is_written(runs):
    d = runs[1]
    for name in ("scene.toml", "fields.h5", "fields.xdmf", "gauges.csv", "energy.csv", "load.csv", "summary.json"):
        assert (d / name).stat().st_size > 0, name
    assert (d / "gauges.csv").read_text().splitlines()[0] == "t,gauge,x,y,ux,uy,vx,vy,sxx,syy,sxy,srr,stt"
    # The contract's columns first, in order; columns may be added after them.
    assert (d / "energy.csv").read_text().splitlines()[0].startswith(
        "t,kinetic,strain,cohesive_elastic,dissipated,external_work,balance_error")
    assert (d / "load.csv").read_text().splitlines()[0] == "t,volume_ratio,pressure"
    s = json.loads((d / "summary.json").read_text())
    for key in ("pfdem_version", "scene", "ranks", "cells", "nodes", "cohesive_edges", "grains", "dt", "steps", "t_end",
                "wall_time_s", "stepping_time_s", "cell_steps_per_s", "fracture", "zones", "energy", "gauges"):
        assert key in s
    assert s["steps"] * s["dt"] == pytest.approx(1.5e-6)
    assert set(s["fracture"]) >= {"broken", "crack_length_m", "intergranular_fraction", "damaged_length_m"}


def test_fields_open_as_a_time_series_with_both_grids(runs):
    d = runs[2]
    with meshio.xdmf.TimeSeriesReader(d / "fields.xdmf") as reader:
        points, cells = reader.read_points_cells()
        times = [reader.read_data(k)[0] for k in range(reader.num_steps)]
        _, point_data, cell_data = reader.read_data(reader.num_steps - 1)
    assert times == pytest.approx([0, 0.5e-6, 1.0e-6, 1.5e-6],
                                  abs=2e-9)  # frames fall on the first step at or after each time
    assert point_data["displacement"].shape == (len(points), 2)
    text = (d / "fields.xdmf").read_text()
    assert 'Grid Name="cohesive"' in text and 'Name="damage"' in text and 'Name="von_mises"' in text


def test_two_ranks_equal_serial(runs):
    a = np.genfromtxt(runs[1] / "gauges.csv", delimiter=",", names=True, dtype=None, encoding=None)
    b = np.genfromtxt(runs[2] / "gauges.csv", delimiter=",", names=True, dtype=None, encoding=None)
    for k in ("ux", "uy", "vx", "vy", "sxx", "syy", "sxy"):
        scale = np.abs(a[k]).max()
        assert np.abs(a[k] - b[k]).max() <= 1e-9 * scale, k
    assert cohesive_by_id(runs[1]) == cohesive_by_id(runs[2])
    sa, sb = (json.loads((runs[r] / "summary.json").read_text()) for r in (1, 2))
    assert sa["fracture"]["broken"] == sb["fracture"]["broken"]
    assert sum(sa["fracture"]["broken"].values()) > 0
    # Zones: cracks found across the partition without gathering are those found on one rank.
    assert sb["zones"] == pytest.approx(sa["zones"], rel=1e-12)
    # Contact took part (edges released to it) and found the same pairs on both.
    assert sa["contact"]["released_edges"] == sb["contact"]["released_edges"] > 0
    # Every broken edge has its mode at initiation, the same on both, and a failure time.
    for name in ("intragranular", "grain_boundary"):
        assert sum(sa["fracture"]["mode_at_initiation"][name].values()) == sa["fracture"]["broken"][name]
    assert sa["fracture"]["mode_at_initiation"] == sb["fracture"]["mode_at_initiation"]
    first, last = sa["fracture"]["failure_time_s"]["first"], sa["fracture"]["failure_time_s"]["last"]
    assert 0 < first <= last <= sa["t_end"] and sa["fracture"]["failure_time_s"] == sb["fracture"]["failure_time_s"]


def test_shattered_ring_carried_through_contact_is_the_same_on_two_ranks(tmp_path):
    """The paper baseline to 6 us: every edge breaks, the fragments are held by contact, and
    2 ranks reproduce the serial gauges to the last bit."""
    runs = {}
    for ranks in (1, 2):
        runs[ranks] = tmp_path / f"r{ranks}"
        r = run_pfdem("run", "paper-baseline", "-o", str(runs[ranks]), "-q", "--set", "t_end=6e-6",
                      "--set", "output.every=0", ranks=ranks)
        assert r.returncode == 0, r.stderr
    assert (runs[1] / "gauges.csv").read_bytes() == (runs[2] / "gauges.csv").read_bytes()
    s = json.loads((runs[1] / "summary.json").read_text())
    edges = sum(s["cohesive_edges"].values())
    assert sum(s["fracture"]["broken"].values()) > 0.99 * edges
    assert s["contact"]["released_edges"] > 0.9 * edges
    e = np.genfromtxt(runs[1] / "energy.csv", delimiter=",", names=True)
    assert e["contact_elastic"].max() > 0
    late = e["external_work"] > 0.01 * e["external_work"].max()
    assert np.abs(e["balance_error"][late]).max() < 0.01


def test_load_csv_follows_the_jwl_isentrope(runs):
    from pfdem.laws.loads import JWLLoad
    from pfdem.scene import load_scene

    load = JWLLoad(load_scene("paper-baseline").explosive)
    rows = np.loadtxt(runs[1] / "load.csv", delimiter=",", skiprows=1)
    t, ratio, p = rows.T
    assert np.allclose(p, [load(a, b) for a, b in zip(t, ratio)], rtol=1e-12)
    assert ratio[-1] > 1.0  # the hole grows


def test_energy_balance_with_fracture(runs):
    e = np.genfromtxt(runs[1] / "energy.csv", delimiter=",", names=True)
    late = e["external_work"] > 0.01 * e["external_work"].max()
    assert np.abs(e["balance_error"][late]).max() < 0.01
    assert e["dissipated"][-1] > 0


def test_a_time_step_four_times_too_large_stops_with_exit_3_and_keeps_what_was_written(tmp_path):
    out = tmp_path / "x"
    r = run_pfdem("run", "paper-baseline", "-o", str(out), "-q", "--set", "solver.cfl=4", "--set", "t_end=1e-6")
    assert r.returncode == 3, r.stderr
    assert "unstable at step" in r.stderr and "solver.cfl = 4" in r.stderr and "Traceback" not in r.stderr
    with meshio.xdmf.TimeSeriesReader(out / "fields.xdmf") as reader:
        reader.read_points_cells()
        assert reader.num_steps >= 1 and reader.read_data(0)[0] == 0.0
    assert len((out / "energy.csv").read_text().splitlines()) >= 2


def test_bad_scene_for_run_exits_2_and_writes_nothing(tmp_path):
    r = run_pfdem("run", "paper-baseline", "-o", str(tmp_path / "y"), "--set", "solver.cfl=-1")
    assert r.returncode == 2 and "solver.cfl" in r.stderr
    assert not (tmp_path / "y").exists()


def test_summary_ppv_is_the_gauge_peak_velocity(runs):
    s = json.loads((runs[1] / "summary.json").read_text())
    g = np.genfromtxt(runs[1] / "gauges.csv", delimiter=",", names=True, dtype=None, encoding=None)
    rows = g[g["gauge"] == "r4"]
    assert s["gauges"]["r4"]["ppv_m_s"] == pytest.approx(np.hypot(rows["vx"], rows["vy"]).max())
    e = s["energy"]
    assert e["dissipated"] > 0 and e["max_abs_balance_error"] < 0.01


def test_dissipation_is_G_per_unit_length_of_crack(runs):
    # Equal energies G = 0.5 J/m^2 on every edge: a broken edge has dissipated exactly G L,
    # a partly damaged one less than that.
    s = json.loads((runs[1] / "summary.json").read_text())
    broken = sum(s["fracture"]["crack_length_m"].values())
    damaged = sum(s["fracture"]["damaged_length_m"].values())
    assert 0.5 * broken <= s["energy"]["dissipated"] * (1 + 1e-3) <= 0.5 * (broken + damaged) * (1 + 1e-3) + 1e-12


def test_plot_draws_the_runs_figures_with_its_cracks(runs, tmp_path):
    from pfdem.plot import crack_segments, frame_times

    r = run_pfdem("plot", str(runs[1]), "--times", "0.5e-6,1.0e-6")
    assert r.returncode == 0, r.stderr
    for name in ("crack-map.png", "zone-map.png", "von-mises.png", "gauges.png", "energy.png"):
        assert (runs[1] / name).stat().st_size > 10_000, name
    # The crack map draws exactly the broken edges of the last frame, by kind.
    segs, kind = crack_segments(runs[1])
    s = json.loads((runs[1] / "summary.json").read_text())
    assert (kind == 0).sum() == s["fracture"]["broken"]["intragranular"]
    assert (kind == 1).sum() == s["fracture"]["broken"]["grain_boundary"]
    assert np.allclose(frame_times(runs[1]), [0.0, 0.5e-6, 1.0e-6, 1.5e-6])
    # Not a run folder: one clear message, exit 2.
    r = run_pfdem("plot", str(tmp_path))
    assert r.returncode == 2 and "is neither a finished run" in r.stderr and "Traceback" not in r.stderr


def test_summary_splits_the_time_loop_by_phase(runs):
    """summary.json "timing": seconds per phase of the loop, which add up to the stepping time
    (the remainder is "other"), and the peak memory of the largest rank."""
    for ranks in (1, 2):
        s = json.loads((runs[ranks] / "summary.json").read_text())
        timing = s["timing"]
        assert set(timing) == {"bulk", "cohesive", "search", "contact", "load", "exchange", "active", "drift", "kick",
                               "output", "checkpoint", "other"}
        assert all(v >= 0 for v in timing.values())
        assert timing["bulk"] > 0 and timing["cohesive"] > 0
        total = sum(v for k, v in timing.items() if k != "other")
        # Each phase is the slowest rank's, so on 2 ranks the phases may add up to a little more.
        assert total <= s["stepping_time_s"] * (1.0 if ranks == 1 else 1.5)
        assert 50 < s["peak_memory_mb"] < 4000
        # The loop's own peak (it starts over at the loop's start) and the set-up's: the run's is
        # the larger of the two.
        memory = s["memory"]
        assert 50 < memory["setup_peak_mb"] <= s["peak_memory_mb"]
        assert 50 < memory["loop_peak_mb"] <= s["peak_memory_mb"]
        assert s["peak_memory_mb"] == max(memory["setup_peak_mb"], memory["loop_peak_mb"])


def test_the_peak_memory_starts_over_from_the_present_resident_memory():
    """What the loop's peak in summary.json rests on: after 400 MB were touched and freed, the
    restarted peak is the present resident memory, not the 400 MB above it."""
    from pfdem.resources import peak_memory_mb, restart_peak_memory

    big = np.ones(50_000_000)  # 400 MB, touched
    del big
    before = peak_memory_mb()
    assert restart_peak_memory()
    assert peak_memory_mb() < before - 300


def test_an_adaptive_step_grows_as_the_ring_breaks_keeps_the_balance_and_the_ranks_identical(tmp_path):
    """solver.time_step = "adaptive" on the paper baseline for 6 us: the step starts without
    contact's springs, shrinks when contact starts, grows as broken edges leave the cohesive
    kernel; fewer steps than the fixed step, the energy balance closed, 2 ranks = 1 rank."""
    runs = {}
    for ranks in (1, 2):
        runs[ranks] = tmp_path / f"r{ranks}"
        r = run_pfdem("run", "paper-baseline", "-o", str(runs[ranks]), "-q", "--set", "t_end=6e-6",
                      "--set", "output.every=0", "--set", "solver.time_step='adaptive'", ranks=ranks)
        assert r.returncode == 0, r.stderr
    assert (runs[1] / "gauges.csv").read_bytes() == (runs[2] / "gauges.csv").read_bytes()
    s = json.loads((runs[1] / "summary.json").read_text())
    step = s["time_step"]
    assert step["mode"] == "adaptive" and step["changes"] >= 3  # down when contact starts, then up
    assert step["dt_max"] > 1.2 * step["dt_min"]
    # Once contact is on, the smallest step is the fixed step (contact's springs from the start).
    assert s["steps"] < 0.97 * s["t_end"] / step["dt_min"]
    e = np.genfromtxt(runs[1] / "energy.csv", delimiter=",", names=True)
    late = e["external_work"] > 0.01 * e["external_work"].max()
    assert np.abs(e["balance_error"][late]).max() < 0.01


def test_an_adaptive_step_on_a_scene_whose_stiffness_never_changes_is_the_fixed_step(tmp_path):
    """The elastic ring: every re-estimate finds the same step, so the run is the fixed one, bit for bit."""
    out = {}
    for mode in ("fixed", "adaptive"):
        out[mode] = tmp_path / mode
        r = run_pfdem("run", "paper-baseline", "-o", str(out[mode]), "-q", "--set", "interfaces.model='none'",
                      "--set", "microstructure.kind='homogeneous'", "--set", "t_end=3e-6", "--set", "output.every=0",
                      "--set", f"solver.time_step='{mode}'")
        assert r.returncode == 0, r.stderr
    assert (out["fixed"] / "gauges.csv").read_bytes() == (out["adaptive"] / "gauges.csv").read_bytes()
