"""The scene file: defaults are the paper baseline, overrides, and round trips."""

import tomllib

import pytest

from pfdem.errors import SceneError
from pfdem.scene import load_scene, preset_names, scene_to_toml, warnings


def test_defaults_are_the_paper_baseline():
    s = load_scene("paper-baseline")
    assert s.t_end == 32e-6 and s.geometry.inner_radius == 1.6125e-3 and s.geometry.outer_radius == 10e-3
    assert [(m.name, m.area_fraction, m.grain_size) for m in s.minerals] == [("feldspar", 0.65, 4e-3), ("quartz", 0.35,
                                                                                                        5e-3)]
    assert s.interfaces.grain_boundary.tensile_strength == 30e6 and s.explosive.A == 5.86e11


def test_grain_boundary_inherits_intragranular_values(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[interfaces.intragranular]\ntensile_strength = 12e6\n"
                 "[interfaces.grain_boundary]\nshear_strength = 7e6\n")
    s = load_scene(str(f))
    assert s.interfaces.grain_boundary.tensile_strength == 12e6
    assert s.interfaces.grain_boundary.shear_strength == 7e6
    assert s.interfaces.intragranular.shear_strength == 60e6


def test_set_overrides_nested_and_listed_keys():
    s = load_scene("paper-baseline", ["interfaces.grain_boundary.tensile_strength=25e6", "minerals.1.density=2700",
                                      "name='x'"])
    assert s.interfaces.grain_boundary.tensile_strength == 25e6
    assert s.minerals[1].density == 2700 and s.minerals[0].density == 2570
    assert s.name == "x"


def test_resolved_scene_round_trips_through_toml(tmp_path):
    s = load_scene("paper-baseline", ["seed=7"])
    text = scene_to_toml(s)
    tomllib.loads(text)
    f = tmp_path / "r.toml"
    f.write_text(text)
    assert load_scene(str(f)) == s


def test_presets_load():
    assert {"paper-baseline", "paper-homogeneous"} <= set(preset_names())
    for name in preset_names():
        load_scene(name)


def test_penalty_consistency_warning_names_kind_and_remedy():
    w = warnings(load_scene("paper-baseline"))
    # tau_s^2 / (2 K) = (60e6)^2 / (2 * 20 * 60e9 / 1e-3) = 1.5 J/m^2 > G_II = 0.5
    assert any("grain_boundary mode II" in x and "1.5 J/m^2" in x and "stiffness_factor >= 60" in x for x in w)
    assert not any("mode I " in x for x in w)
    assert warnings(load_scene("paper-baseline", ["interfaces.stiffness_factor=61"])) == []


def test_a_law_that_completes_beyond_an_edges_reach_is_warned_of():
    """Table 1 in SI with Abaqus' penalty, E_nn = 3e10 Pa over T0 = 1 m, brittle: the grain
    boundaries initiate at t0 / K = 30e6 / 3e10 = 1 mm of opening, beyond half the shortest
    edges (about h_inner / 2 = 0.25 mm); the defaults complete at 2 G / t0 = 33 nm and are not
    warned of, nor is the same scene with a reach of 10 edge lengths (2 mm in shear < 2.5 mm)."""
    sets = ["interfaces.stiffness=3e10", "interfaces.consistency='brittle'"]
    w = warnings(load_scene("paper-baseline", sets))
    assert any("grain_boundary mode I " in x and "0.001 m" in x and "separation_limit" in x for x in w)
    assert not any("separation_limit" in x for x in warnings(load_scene("paper-baseline")))
    assert not any("separation_limit" in x for x in warnings(load_scene("paper-baseline",
                                                                          [*sets, "interfaces.separation_limit=10"])))


def test_unknown_key_suggests_the_right_one():
    with pytest.raises(SceneError, match="did you mean 'geometry.inner_radius'"):
        load_scene("paper-baseline", ["geometry.inner_radus=1e-3"])


def test_an_optional_key_takes_a_value_and_defaults_to_none():
    """Keys whose default is "not given" (a penalty, Abaqus' stiffness) take a number when set."""
    s = load_scene("paper-baseline", ["interfaces.intragranular.normal_stiffness=2e15", "interfaces.stiffness=3e10"])
    assert s.interfaces.intragranular.normal_stiffness == 2e15 and s.interfaces.stiffness == 3e10
    assert load_scene("paper-baseline").interfaces.intragranular.normal_stiffness is None
