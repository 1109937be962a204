"""Property: any valid scene stepped below the stable limit (cfl < 1) finishes with finite
fields and a closed energy balance. Never a traceback, never an instability, never NaN in an
output file, never a silent blow-up. Scenes are drawn by hypothesis over sizes, materials, strengths, seeds,
loads, steps and kinematics on small meshes (derandomized, so CI sees the same examples; a
hunt with fresh examples: PFDEM_RANDOM_SCENES=200 ./run python -m pytest tests/test_random_scenes.py)."""

import json
import math
import os

import h5py
import numpy as np
from conftest import run_pfdem
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

#: The balance a finished run must keep, once its external work is 1 % of its peak.
BALANCE_BOUND = 0.05
#: Examples per test run (CI: 8, derandomized); PFDEM_RANDOM_SCENES=200 for a long hunt.
EXAMPLES = int(os.environ.get("PFDEM_RANDOM_SCENES", "8"))
HUNT = "PFDEM_RANDOM_SCENES" in os.environ


@st.composite
def scenes(draw):
    outer = draw(st.floats(4e-3, 8e-3))
    inner = draw(st.floats(0.6e-3, 0.3 * outer))
    h_inner = draw(st.floats(0.35e-3, 0.8e-3))
    h_outer = draw(st.floats(h_inner, 1.5e-3))
    sets = [f"geometry.outer_radius={outer!r}", f"geometry.inner_radius={inner!r}",
            f"geometry.h_inner={h_inner!r}", f"geometry.h_outer={h_outer!r}",
            f"seed={draw(st.integers(0, 1000))}",
            f"microstructure.kind='{draw(st.sampled_from(['voronoi', 'homogeneous']))}'",
            f"t_end={draw(st.floats(0.5e-6, 2.5e-6))!r}", "output.every=0.5e-6", "output.history_every=0.05e-6",
            f"solver.cfl={draw(st.floats(0.2, 0.9))!r}",
            f"solver.kinematics='{draw(st.sampled_from(['corotational', 'small_strain']))}'",
            f"explosive.initial_pressure={draw(st.floats(0.01e9, 3e9))!r}",
            f"contact.friction={draw(st.sampled_from([0.0, 0.3]))}",
            f"gauges=[{{name='mid', position=[{0.5 * (inner + outer)!r}, 0.0]}}]"]
    for k in (0, 1):  # feldspar, quartz
        sets += [f"minerals.{k}.youngs_modulus={draw(st.floats(20e9, 120e9))!r}",
                 f"minerals.{k}.poisson_ratio={draw(st.floats(0.05, 0.35))!r}",
                 f"minerals.{k}.density={draw(st.floats(2000.0, 3500.0))!r}",
                 f"minerals.{k}.grain_size={draw(st.floats(1.5e-3, 5e-3))!r}"]
    for kind in ("intragranular", "grain_boundary"):
        sets += [f"interfaces.{kind}.tensile_strength={draw(st.floats(5e6, 100e6))!r}",
                 f"interfaces.{kind}.shear_strength={draw(st.floats(5e6, 150e6))!r}",
                 f"interfaces.{kind}.mode_I_energy={draw(st.floats(0.5, 100.0))!r}",
                 f"interfaces.{kind}.mode_II_energy={draw(st.floats(0.5, 200.0))!r}"]
    sets.append(f"interfaces.stiffness_factor={draw(st.floats(2.0, 100.0))!r}")
    return sets


def finite_outputs(out):
    """No NaN or infinity in any numeric output file that exists."""
    bad = []
    if (out / "fields.h5").is_file():
        with h5py.File(out / "fields.h5", "r") as f:
            f.visititems(lambda name, d: bad.append(name) if isinstance(d, h5py.Dataset) and d.dtype.kind == "f"
                         and not np.isfinite(d[...]).all() else None)
    for name in ("energy.csv", "load.csv"):
        if (out / name).is_file():
            a = np.genfromtxt(out / name, delimiter=",", skip_header=1)
            if a.size and not np.isfinite(a).all():
                bad.append(name)
    if (out / "gauges.csv").is_file():
        g = np.genfromtxt(out / "gauges.csv", delimiter=",", names=True, dtype=None, encoding=None)
        if g.size and not all(np.isfinite(g[k]).all() for k in g.dtype.names if k != "gauge"):
            bad.append("gauges.csv")
    return bad


@settings(max_examples=EXAMPLES, deadline=None, derandomize=not HUNT, database=None, phases=[Phase.generate],
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(sets=scenes())
def test_a_valid_scene_below_the_stable_step_finishes_finite_and_balanced(sets, tmp_path_factory):
    out = tmp_path_factory.mktemp("random")
    args = [a for s in sets for a in ("--set", s)]
    r = run_pfdem("run", "paper-baseline", "-o", str(out), "-q", *args)
    assert "Traceback" not in r.stderr, r.stderr
    # Every scene drawn is valid and steps at a cfl below 1: it must finish, not stop unstable.
    assert r.returncode == 0, (r.returncode, r.stderr, sets)
    assert not finite_outputs(out), (finite_outputs(out), sets)
    s = json.loads((out / "summary.json").read_text())
    assert all(math.isfinite(v) for v in (s["energy"]["external_work"], s["energy"]["kinetic"], s["dt"]))
    e = np.genfromtxt(out / "energy.csv", delimiter=",", names=True)
    working = np.abs(e["external_work"]) >= 0.01 * np.abs(e["external_work"]).max()
    assert np.abs(e["balance_error"][working]).max() < BALANCE_BOUND, sets
