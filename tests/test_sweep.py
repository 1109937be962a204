"""`pfdem sweep`: cases from a grid and a list, restart without recomputing, failures recorded."""

import csv
import json

import pytest
from conftest import run_pfdem

from pfdem.errors import SceneError
from pfdem.scene import load_scene
from pfdem.sweep import read_sweep, settings

#: A case that runs in a few seconds: a coarse ring for 0.1 us.
FAST = """
[set]
t_end = 1e-7
"geometry.h_inner" = 1.0e-3
"geometry.h_outer" = 2.0e-3
"output.every" = 0
"""


def write(tmp_path, text, name="sweep.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_presets_of_the_study_load_and_validate():
    for name in ("paper-homogeneous", "paper-baseline", "paper-gb-25", "paper-gb-20"):
        load_scene(name)
    gb25, gb20 = load_scene("paper-gb-25"), load_scene("paper-gb-20")
    assert (gb25.interfaces.grain_boundary.tensile_strength, gb25.interfaces.grain_boundary.shear_strength) == (25e6,
                                                                                                                55e6)
    assert (gb20.interfaces.grain_boundary.tensile_strength, gb20.interfaces.grain_boundary.shear_strength) == (20e6,
                                                                                                                40e6)
    assert gb20.interfaces.intragranular.tensile_strength == 30e6
    granite = load_scene("granite-realistic")  # G_I = K_Ic^2 (1 - nu^2) / E with K_Ic = 1.5 MPa m^0.5
    feldspar = granite.minerals[0]
    expected = (1.5e6) ** 2 * (1 - feldspar.poisson_ratio**2) / feldspar.youngs_modulus
    assert abs(granite.interfaces.intragranular.mode_I_energy - expected) < 0.02 * expected
    sweep = read_sweep("paper-sweep")
    assert [c.scene for c in sweep.cases] == ["paper-homogeneous", "paper-baseline", "paper-gb-25", "paper-gb-20"]
    assert sweep.ranks == 2
    seeds = read_sweep("granite-gb-seeds")  # three strengths on three microstructures
    pairs = [(c.overrides["interfaces.grain_boundary.tensile_strength"], c.overrides["seed"]) for c in seeds.cases]
    assert sorted(pairs) == sorted((t, s) for t in (30e6, 25e6, 20e6) for s in (1, 2, 3))
    load = read_sweep("granite-load-sweep")
    assert sorted({c.overrides["explosive.initial_pressure"] for c in load.cases}) == [0.1e9, 0.15e9, 0.3e9]


def test_the_study_as_run_is_the_baseline_in_abaqus_units_with_deletion():
    """paper-as-run: Table 1's 0.5 N/mm read as 500 J/m^2 on both kinds of edge, fully damaged
    edges deleted, everything else the paper baseline's; its sweep runs the study's four scenes."""
    run, base = load_scene("paper-as-run"), load_scene("paper-baseline")
    for kind in ("intragranular", "grain_boundary"):
        p = getattr(run.interfaces, kind)
        assert (p.mode_I_energy, p.mode_II_energy) == (500.0, 500.0)
        assert (p.tensile_strength, p.shear_strength) == (30e6, 60e6)
    assert run.interfaces.on_failure == "delete" and base.interfaces.on_failure == "contact"
    assert run.interfaces.criterion == "maxs" and run.explosive.initial_pressure == 1.6e9
    assert run.microstructure == base.microstructure and run.geometry == base.geometry
    sweep = read_sweep("paper-as-run-sweep")
    assert [c.name for c in sweep.cases] == ["homogeneous", "gb-30", "gb-25", "gb-20"]
    scenes = {c.name: load_scene(c.scene, settings(sweep, c)) for c in sweep.cases}
    assert scenes["homogeneous"].microstructure.kind == "homogeneous"
    assert all(s.interfaces.on_failure == "delete" for s in scenes.values())
    strengths = [(s.interfaces.grain_boundary.tensile_strength, s.interfaces.grain_boundary.shear_strength)
                 for name, s in scenes.items() if name != "homogeneous"]
    assert strengths == [(30e6, 60e6), (25e6, 55e6), (20e6, 40e6)]


def test_a_grid_expands_to_every_combination_then_the_listed_cases(tmp_path):
    path = write(tmp_path, 'base = "paper-baseline"\n' + FAST + """
[grid]
"interfaces.grain_boundary.tensile_strength" = [30e6, 25e6, 20e6]
seed = [1, 2]
[[cases]]
name = "homogeneous"
scene = "paper-homogeneous"
""")
    sweep = read_sweep(str(path))
    assert len(sweep.cases) == 7
    assert [c.overrides for c in sweep.cases[:3]] == [
        {"interfaces.grain_boundary.tensile_strength": 30e6, "seed": 1},
        {"interfaces.grain_boundary.tensile_strength": 30e6, "seed": 2},
        {"interfaces.grain_boundary.tensile_strength": 25e6, "seed": 1}]
    assert sweep.cases[-1].name == "homogeneous" and sweep.cases[-1].scene == "paper-homogeneous"
    assert sweep.common["t_end"] == 1e-7


def test_a_bad_case_is_refused_before_anything_runs(tmp_path):
    path = write(tmp_path, 'base = "paper-baseline"\n[grid]\n"interfaces.grain_boundary.tensile_strenght" = [1e6]\n')
    with pytest.raises(SceneError, match="case-000.*tensile_strenght.*did you mean"):
        read_sweep(str(path))
    out = tmp_path / "out"
    r = run_pfdem("sweep", str(path), "-o", str(out), "-q")
    assert r.returncode == 2 and "Traceback" not in r.stderr and not out.exists()


def rows(out):
    with open(out / "summary.csv") as f:
        return {r["case"]: r for r in csv.DictReader(f)}


def test_a_sweep_resumes_without_recomputing_and_records_a_failed_case(tmp_path):
    path = write(tmp_path, 'base = "paper-baseline"\nparallel = 2\n' + FAST + """
[grid]
seed = [1, 2]
[[cases]]
name = "too-large-step"  # the paper mesh for 1 us at 4 times the stable step: exit 3
"solver.cfl" = 4.0
t_end = 1e-6
"geometry.h_inner" = 0.5e-3
"geometry.h_outer" = 1.0e-3
""")
    out = tmp_path / "out"
    r = run_pfdem("sweep", str(path), "-o", str(out))
    assert r.returncode == 1 and "1 of 3 sweep cases failed (too-large-step)" in r.stderr
    table = rows(out)
    assert table["case-000"]["status"] == table["case-001"]["status"] == "done"
    assert table["too-large-step"]["status"] == "failed" and "unstable" in table["too-large-step"]["message"]
    assert "exit status 3" in (out / "too-large-step" / "failed.txt").read_text()
    assert table["case-001"]["seed"] == "2" and float(table["case-000"]["cells"]) > 0
    assert "fracture.intergranular_fraction" in table["case-000"]
    # Run again: the two complete cases are not recomputed (their summaries stay untouched).
    stamp = (out / "case-000" / "summary.json").stat().st_mtime_ns
    (out / "case-001" / "summary.json").unlink()  # as if killed before it finished
    r = run_pfdem("sweep", str(path), "-o", str(out))
    assert "1 of 3 cases already complete" in r.stdout
    assert (out / "case-000" / "summary.json").stat().st_mtime_ns == stamp
    assert rows(out)["case-001"]["status"] == "done"
    with open(out / "statistics.csv") as f:
        stats = list(csv.DictReader(f))
    assert stats[0]["cases"] == "2" and "fracture.intergranular_fraction.std" in stats[0]


def test_a_reduced_grain_boundary_sweep_turns_fracture_intergranular(tmp_path):
    """The granite-gb-sweep on a coarse mesh for 10 us: weaker grain boundaries take a
    larger share of the cracks (0.087 -> 0.157 -> 0.188 when measured)."""
    sweep = read_sweep("granite-gb-sweep")
    assert [c.name for c in sweep.cases] == ["gb-30", "gb-25", "gb-20"]
    out = tmp_path / "out"
    r = run_pfdem("sweep", "granite-gb-sweep", "-o", str(out), "-q", "--set", "t_end=10e-6",
                  "--set", "geometry.h_inner=0.8e-3", "--set", "geometry.h_outer=1.5e-3", "--set", "output.every=0")
    assert r.returncode == 0, r.stderr
    table = rows(out)
    fraction = [float(table[name]["fracture.intergranular_fraction"]) for name in ("gb-30", "gb-25", "gb-20")]
    assert fraction[0] < fraction[2] - 0.02 and fraction[0] <= fraction[1] + 0.01
    broken = float(table["gb-30"]["fracture.broken.intragranular"])
    assert broken < 0.9 * float(table["gb-30"]["cohesive_edges.intragranular"])  # the ring is not shattered
    assert table["gb-20"]["interfaces.grain_boundary.tensile_strength"] == "20000000.0"
    # Distinct zones: a crushed zone inside the ring, radial cracks running out of it.
    zones = json.loads((out / "gb-30" / "summary.json").read_text())["zones"]
    assert 1.6e-3 < zones["crushed_radius_m"] < 9e-3
    assert zones["radial_cracks"] >= 2 and zones["radial_crack_tip_radius_m"] > zones["crushed_radius_m"]
    # The zone map of one case redraws exactly the zones its summary counted (pfdem.fracture on
    # one rank from fields.h5 against the run's own reduction).
    from pfdem.plot import edge_zone_classes

    assert run_pfdem("plot", str(out / "gb-30")).returncode == 0
    assert (out / "gb-30" / "zone-map.png").stat().st_size > 10_000
    _, classes, redrawn = edge_zone_classes(out / "gb-30")
    assert redrawn == pytest.approx(zones, rel=1e-12)
    # The sweep's figures.
    r = run_pfdem("plot", str(out))
    assert r.returncode == 0, r.stderr
    assert (out / "fracture.png").stat().st_size > 10_000 and (out / "ppv.png").stat().st_size > 10_000
    assert (out / "claims.png").stat().st_size > 10_000


def test_a_sweep_over_scenes_of_different_kinds_is_drawn_case_by_case(tmp_path):
    """The study's four scenes vary the microstructure's kind and the grain-boundary strength
    together: no numeric key determines the others (the homogeneous ring and the 30/60 MPa
    polycrystal share a strength), so the figures go case by case; the granite seeds sweep's
    strengths determine each other, so it groups by strength over its seeds."""
    from pfdem.plot import sweep_groups

    def case(name, kind, tn):
        (tmp_path / name).mkdir()
        (tmp_path / name / "scene.toml").write_text(
            f'[microstructure]\nkind = "{kind}"\n[interfaces.grain_boundary]\ntensile_strength = {tn}\n')
        return {"case": name, "microstructure.kind": kind if kind != "voronoi" else "",
                "interfaces.grain_boundary.tensile_strength": "" if tn == 30e6 else str(tn), "seed": ""}

    rows = [case("homogeneous", "homogeneous", 30e6), case("gb-30", "voronoi", 30e6),
            case("gb-25", "voronoi", 25e6), case("gb-20", "voronoi", 20e6)]
    meta = {"overridden": ["microstructure.kind", "interfaces.grain_boundary.tensile_strength"]}
    key, groups = sweep_groups(tmp_path, meta, rows)
    assert key == "case" and list(groups) == ["homogeneous", "gb-30", "gb-25", "gb-20"]
    key, groups = sweep_groups(tmp_path, meta, rows[1:])
    assert key == "interfaces.grain_boundary.tensile_strength" and list(groups) == [20e6, 25e6, 30e6]


def pfdem_processes(marker: str) -> list[int]:
    """The pids of the processes whose command line contains ``marker`` (this one's excepted)."""
    import os
    from pathlib import Path

    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and int(entry.name) != os.getpid():
            try:
                if marker in (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace"):
                    pids.append(int(entry.name))
            except OSError:
                pass
    return pids


def test_an_interrupted_sweep_stops_the_cases_it_started(tmp_path):
    """Ctrl-C on a sweep: the cases it started (each in its own process group, which the
    terminal's interrupt does not reach) are stopped with it, and stay pending: a resumed
    sweep reruns them."""
    import signal
    import subprocess
    import sys
    import time

    path = write(tmp_path, 'base = "paper-baseline"\nparallel = 2\n[set]\nt_end = 30e-6\n"output.every" = 0\n'
                           '[grid]\nseed = [1, 2]\n')
    out = tmp_path / "interrupted"
    sweep = subprocess.Popen([sys.executable, "-m", "pfdem", "sweep", str(path), "-o", str(out), "-q"])
    logs = [out / f"case-00{k}" / "run.log" for k in (0, 1)]
    deadline = time.time() + 60
    while not all(log.is_file() for log in logs) or len(pfdem_processes(str(out / "case-"))) < 2:
        assert time.time() < deadline and sweep.poll() is None
        time.sleep(0.2)
    sweep.send_signal(signal.SIGINT)
    assert sweep.wait(timeout=30) == 130
    time.sleep(0.5)
    assert pfdem_processes(str(out / "case-")) == []
    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert [r["status"] for r in rows] == ["pending", "pending"]
    assert not any((out / f"case-00{k}" / "summary.json").exists() for k in (0, 1))


def test_the_statistics_of_a_figure_run_over_the_seeds_where_it_is_defined(tmp_path):
    """Three seeds of one scene; on one of them nothing broke outside the crushed zone, so its
    preference is null: the mean and spread of the preference are those of the other two, and
    the figures defined on every seed keep all three."""
    from pfdem.sweep import Case, Sweep, write_tables

    cases = [Case(f"s{seed}", "paper-baseline", {"seed": seed}) for seed in (1, 2, 3)]
    for case, preference, broken in zip(cases, (2.0, None, 4.0), (10, 20, 30)):
        (tmp_path / case.name).mkdir()
        (tmp_path / case.name / "summary.json").write_text(
            json.dumps({"fracture": {"gb_preference": preference, "broken": broken}}))
    write_tables(Sweep(cases, {}), tmp_path, {c.name: "done" for c in cases})
    with open(tmp_path / "statistics.csv") as f:
        (row,) = list(csv.DictReader(f))
    assert float(row["fracture.gb_preference.mean"]) == 3.0
    assert float(row["fracture.gb_preference.std"]) == pytest.approx(2 ** 0.5)
    assert float(row["fracture.broken.mean"]) == 20.0 and row["cases"] == "3"
