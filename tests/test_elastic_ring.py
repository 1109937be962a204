"""The elastic ring (model "none", homogeneous, pulse load) against the 1D axisymmetric reference."""

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import run_pfdem

from pfdem.bench.axisymmetric import radial_velocity
from pfdem.laws.loads import TableLoad
from pfdem.scene import load_scene

GAUGES = (3e-3, 5e-3, 7e-3)
T_END = 3e-6
#: A smooth pulse, p = 100 MPa sin^2(pi t / 2 us) for t < 2 us (401 rows), as a load table.
PULSE = Path(__file__).parent / "data" / "sin2-pulse.csv"


def ring_scene(h):
    return ["microstructure.kind='homogeneous'", "interfaces.model='none'", "explosive.load='table'",
            f"explosive.file='{PULSE}'",
            f"geometry.h_inner={h}", f"geometry.h_outer={h}", f"t_end={T_END}", "output.every=0",
            "output.history_every=0.02e-6", "gauges=[{name='r3', position=[3e-3, 0.0]}, "
            "{name='r5', position=[5e-3, 0.0]}, {name='r7', position=[7e-3, 0.0]}]"]


def run_ring(tmp_path, h, ranks=1, extra=(), name=None):
    """Run the ring scene (plus ``extra`` settings); return its folder, gauges and energies."""
    args = []
    for s in ring_scene(h) + list(extra):
        args += ["--set", s]
    out = tmp_path / (name or f"ring{h}-{ranks}")
    r = run_pfdem("run", "paper-baseline", "-o", str(out), "-q", *args, ranks=ranks)
    assert r.returncode == 0, r.stderr
    g = np.genfromtxt(out / "gauges.csv", delimiter=",", names=True, dtype=None, encoding=None)
    e = np.genfromtxt(out / "energy.csv", delimiter=",", names=True)
    return out, g, e


@pytest.fixture(scope="module")
def reference():
    s = load_scene("paper-baseline", ring_scene(0.5e-3))
    f = np.array([m.area_fraction for m in s.minerals])
    E = f @ [m.youngs_modulus for m in s.minerals]
    nu = f @ [m.poisson_ratio for m in s.minerals]
    rho = f @ [m.density for m in s.minerals]
    load = TableLoad(s.explosive)
    t, v = radial_velocity(s.geometry.inner_radius, s.geometry.outer_radius, E, nu, rho, load, T_END, GAUGES, 0.02e-6)
    c = np.sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu)) / rho)
    return t, v, c, s.geometry.inner_radius


def errors(g, reference):
    t_ref, v_ref, _, _ = reference
    out = []
    for k, name in enumerate(("r3", "r5", "r7")):
        rows = g[g["gauge"] == name]
        v = np.interp(t_ref, rows["t"], rows["vx"])
        out.append(np.linalg.norm(v - v_ref[:, k]) / np.linalg.norm(v_ref[:, k]))
    return np.array(out)


def test_radial_velocity_matches_the_axisymmetric_reference_and_converges(tmp_path, reference):
    _, g1, e1 = run_ring(tmp_path, 0.5e-3)
    _, g2, _ = run_ring(tmp_path, 0.25e-3)
    err1, err2 = errors(g1, reference), errors(g2, reference)
    assert (err1 < 0.05).all(), err1
    assert (err2 < err1).all(), (err1, err2)
    # Energy balance of the elastic run, once the external work is 1 % of its peak (before that the
    # ratio divides start-up round-off by almost nothing).
    assert np.abs(e1["balance_error"][e1["external_work"] > 0.01 * e1["external_work"].max()]).max() < 0.01


def test_wave_arrives_at_the_gauges_at_the_p_wave_speed(tmp_path, reference):
    _, g, _ = run_ring(tmp_path, 0.25e-3)
    _, _, c, a = reference
    for name, r in zip(("r3", "r5", "r7"), GAUGES):
        rows = g[g["gauge"] == name]
        speed = np.abs(rows["vx"])
        arrival = rows["t"][np.argmax(speed > 0.01 * speed.max())]
        assert arrival == pytest.approx((r - a) / c, abs=0.15e-6)


def test_continuous_mesh_on_two_ranks_equals_serial(tmp_path):
    """Every vertex sums its cells' forces in serial order on any number of ranks: the gauges and
    every field of every frame are the serial run's to the last bit (the velocity of a ghost
    vertex of an owned cell included), the energy totals to round-off."""
    from pfdem.output.compare import differences

    one, g1, e1 = run_ring(tmp_path, 0.5e-3, ranks=1, extra=["output.every=0.5e-6"])
    two, g2, e2 = run_ring(tmp_path, 0.5e-3, ranks=2, extra=["output.every=0.5e-6"])
    assert (one / "gauges.csv").read_bytes() == (two / "gauges.csv").read_bytes()
    assert differences(one, two, other_ranks=True) == []


def test_viscous_damping_dissipates_and_keeps_the_balance(tmp_path):
    out, _, e = run_ring(tmp_path, 0.5e-3, extra=["solver.damping=0.1"], name="damped")
    late = e["external_work"] > 0.01 * e["external_work"].max()
    assert np.abs(e["balance_error"][late]).max() < 0.01
    assert e["dissipated"][-1] > 0.01 * e["external_work"].max()  # no cohesive edges: all of it is viscous
    undamped, _, _ = run_ring(tmp_path, 0.5e-3, name="undamped")
    damped_dt, plain_dt = (json.loads((d / "summary.json").read_text())["dt_stable_estimate"] for d in (out, undamped))
    # dt_stable shrinks by sqrt(1 + xi^2) - xi
    assert damped_dt == pytest.approx(plain_dt * (np.sqrt(1.01) - 0.1), rel=1e-9)


def test_corotational_kinematics_agree_with_small_strain_at_small_strain(tmp_path):
    _, g_small, _ = run_ring(tmp_path, 0.5e-3, extra=["solver.kinematics='small_strain'"], name="small")
    _, g, _ = run_ring(tmp_path, 0.5e-3, extra=["solver.kinematics='corotational'"], name="corot")
    # Two kinematics did run (their gauges differ) ...
    assert not np.array_equal(g["vx"], g_small["vx"])
    # ... and as the strains here are ~1e-3, they differ at that relative level only.
    assert np.abs(g["vx"] - g_small["vx"]).max() < 1e-2 * np.abs(g_small["vx"]).max()


def test_extrinsic_edges_that_never_fail_keep_the_continuums_error(tmp_path, reference):
    """Extrinsic edges on every interior edge, unbreakable, on 1 and 2 ranks: the ring's velocity
    error against the reference is the continuous mesh's to 1e-9 (an intrinsic penalty at the
    default factor makes it about seven times larger: docs/accuracy.md), at the same step."""
    unbreakable = ["interfaces.model='extrinsic'", "contact.model='none'"] + [
        f"interfaces.{k}.{s}=1e12" for k in ("intragranular", "grain_boundary")
        for s in ("tensile_strength", "shear_strength")]
    out_c, g_c, _ = run_ring(tmp_path, 0.5e-3, name="continuum")
    steps_c = json.loads((out_c / "summary.json").read_text())["steps"]
    for ranks in (1, 2):
        out, g, _ = run_ring(tmp_path, 0.5e-3, ranks=ranks, extra=unbreakable,
                             name=f"extrinsic-{ranks}")
        s = json.loads((out / "summary.json").read_text())
        assert s["steps"] == steps_c and s["extrinsic"]["cut"] == 0
        assert errors(g, reference) == pytest.approx(errors(g_c, reference), rel=1e-9)
