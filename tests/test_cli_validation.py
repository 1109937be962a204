"""Every bad input reaches the user as one line naming the key, exit status 2, nothing written."""

import pytest
from conftest import run_pfdem

BAD = [
    (["--set", "geometry.inner_radus=1e-3"], "geometry.inner_radius"),
    (["--set", "geometry.h_inner=abc"], "geometry.h_inner"),
    (["--set", "geometry.h_inner=-1e-3"], "geometry.h_inner"),
    (["--set", "geometry.inner_radius=0.02"], "geometry.inner_radius"),
    (["--set", "geometry.h_inner=2e-3"], "geometry.h_inner"),
    (["--set", "minerals.0.area_fraction=0.6"], "minerals.area_fraction"),
    (["--set", "minerals.1.poisson_ratio=0.5"], "minerals.1.poisson_ratio"),
    (["--set", "microstructure.kind='file'", "--set", "microstructure.file='missing.tess'"], "microstructure.file"),
    (["--set", "geometry.h_outer=0.02", "--set", "geometry.h_inner=0.01"], "geometry.h_outer"),
    (["--set", "geometry.shape='hexagon'"], "geometry.shape"),
    (["--set", "output.fields=['damage', 'heat']"], "output.fields"),
    (["--set", "gauges.0.position=[0.5, 0]"], "gauges.0.position"),
    (["--set", "seed=1.5"], "seed"),
    (["--set", "solver.active_set=1"], "solver.active_set"),
    (["--set", "solver.flush_subnormals='yes'"], "solver.flush_subnormals"),
    # Below the isentrope's range: the products could not fill the hole at so low a pressure.
    (["--set", "explosive.initial_pressure=1e4"], "explosive.initial_pressure"),
]


@pytest.mark.parametrize("args,key", BAD, ids=[b[1] + str(i) for i, b in enumerate(BAD)])
def test_bad_scene_value_exits_2_naming_the_key(tmp_path, args, key):
    out = tmp_path / "out"
    r = run_pfdem("mesh", "paper-baseline", "-o", str(out), *args)
    assert r.returncode == 2, r.stderr
    lines = [x for x in r.stderr.splitlines() if x.startswith("pfdem: error")]
    assert len(lines) == 1 and key in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists()


def test_bad_command_line_exits_2():
    r = run_pfdem("mesh", "paper-baseline")
    assert r.returncode == 2 and "Traceback" not in r.stderr and "-o" in r.stderr


def test_unknown_scene_name_suggests_a_preset():
    r = run_pfdem("scene", "paper-baseIine")
    assert r.returncode == 2 and "paper-baseline" in r.stderr


def test_scene_prints_resolved_toml():
    r = run_pfdem("scene", "paper-baseline", "--set", "seed=3")
    assert r.returncode == 0
    assert "seed = 3" in r.stdout and "[interfaces.grain_boundary]" in r.stdout and "[[minerals]]" in r.stdout


@pytest.mark.parametrize("ranks", [1, 2])
def test_a_run_over_its_step_budget_stops_before_stepping_naming_the_cause(tmp_path, ranks):
    """Unbreakable strengths (1e12 Pa) with the default energies: the consistency rule raises
    every penalty to t0^2 / G_min = 2e24 Pa/m, a step of about 1e-13 s and a hundred million
    steps to 32 us. The run stops before stepping, exit 2, one line naming solver.max_steps,
    the raised penalty and the keys that set it; nothing is written. Within the budget the same
    scene would run."""
    out = tmp_path / "out"
    sets = ["--set", "geometry.h_inner=1e-3", "--set", "geometry.h_outer=2e-3"]
    for kind in ("intragranular", "grain_boundary"):
        sets += ["--set", f"interfaces.{kind}.tensile_strength=1e12", "--set", f"interfaces.{kind}.shear_strength=1e12"]
    r = run_pfdem("run", "paper-baseline", "-o", str(out), *sets, ranks=ranks)
    assert r.returncode == 2, r.stderr
    lines = [x for x in r.stderr.splitlines() if x.startswith("pfdem: error")]
    assert len(lines) == 1, r.stderr
    assert "solver.max_steps = 10000000" in lines[0] and "cohesive penalty sets it" in lines[0]
    assert "raised to t0^2/G_min" in lines[0] and "mode_I_energy" in lines[0]
    assert "Traceback" not in r.stderr and not out.exists()
    # The bulk alone: a short run over a tiny budget names the bulk.
    r = run_pfdem("run", "paper-baseline", "-o", str(out), "--set", "interfaces.model='none'",
                  "--set", "solver.max_steps=10", "--set", "t_end=1e-6", ranks=ranks)
    assert r.returncode == 2 and "the bulk sets it" in r.stderr and not out.exists(), r.stderr
