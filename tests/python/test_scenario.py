# SPDX-License-Identifier: BSD-3-Clause
"""Scenarios: presets against docs/model.md §7 and the C++ presets, overrides, enums,
aliases, the to_dict/from_dict round trip, copies and pickling."""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest

import touchless
from touchless import _core

DEG = math.pi / 180

# docs/model.md §7, field by field relative to the defaults.
W6 = [-1.374 * DEG, 0.5 * DEG, 1.374 * DEG]
W8 = [0.9 * DEG, 1.7 * DEG, -0.6 * DEG]
PAPER_PRESETS = {
    "fig6": {"omega0_BN_B_rad_s": W6, "orbit": "optimized"},
    "fig6-lf": {"omega0_BN_B_rad_s": W6, "orbit": "lead-follower"},
    "fig8": {"omega0_BN_B_rad_s": W8, "orbit": "optimized"},
    "fig8-lf": {"omega0_BN_B_rad_s": W8, "orbit": "lead-follower"},
    "fig10": {"omega0_BN_B_rad_s": W8, "orbit": "optimized", "control_spheres": 2},
    "fig12": {"omega0_BN_B_rad_s": W8, "orbit": "optimized", "control_spheres": 1},
    "fig14": {"omega0_BN_B_rad_s": W8, "orbit": "optimized", "offset_mass": "x-edge"},
    # Not from the paper (issue 9): fig8's set-up for the cylindrical rocket body.
    "cylinder": {"omega0_BN_B_rad_s": W8, "orbit": "optimized", "target": "cylinder"},
}

# docs/model.md DEFAULT choices.
MODEL_DEFAULTS = {
    "offset_mass": "bus",
    "truth_spheres": 3,
    "control_spheres": 3,
    "target_mass_kg": None,  # the target's mass model: 3000 kg box-and-panel
    "believed_cm_B_m": None,
    "target": "box-and-panel",
    "truth_model": None,
    "control_model": None,
    "servicer_radius_m": 2.0,
    "servicer_mass_kg": 500.0,
    "k_c": 8.99e9,
    "rcond_min": 1e-12,
    "phi_T_V": -20e3,
    "phi_max_V": 20e3,
    "saturated": False,
    "saturation_eps": 0.05,
    "omega_sat_rad_s": 0.5 * DEG,
    "rate_source": "hill",
    "timing": "continuous",
    "control_period_s": 5.0,
    "dwell_s": 1.0,
    "relative_motion": "orbit",
    "mean_motion_rad_s": 7.2921159e-5,
    "X_r_m": [0.0, 0.0, 0.0, 17.5, 0.0, 0.0],
    "lroe_gain_scale": 1e4,
    "feedforward": True,
    "quat0_BN": [1.0, 0.0, 0.0, 0.0],
    "hours": 240.0,
    # Charging in the loop: off (docs/charging.md "In the engine").
    "charging": False,
    "charging_plasma": "quiet",
    "charging_I_beam_max_A": 1e-3,
    "charging_beam_energy_eV": 45e3,
    "charging_alpha": 0.9,
    "charging_I_emitter_max_A": 2e-3,
    "charging_tau_s": 1e-3,
    "charging_sunlit_area_S_m2": 0.0,
    "charging_sunlit_area_T_m2": 0.0,
    "charging_area_T_m2": 108.4,
    "charging_sun_N": None,
    "charging_eclipse": True,
    "charging_rtol": 1e-4,
    "sensing_bias": 0.0,
    "sensing_gm_std": 0.0,
    "sensing_gm_tau_s": 60.0,
    "sensing_white_std": 0.0,
    "sensing_seed": 0,
    "charging_reuse_rtol": 1e-3,
    "charging_transitions": "averaged",
}


def test_presets_names():
    assert touchless.presets() == ["fig6", "fig6-lf", "fig8", "fig8-lf", "fig10", "fig12", "fig14", "cylinder"]


def test_model_defaults():
    d = touchless.Scenario().to_dict()
    for key, value in MODEL_DEFAULTS.items():
        if isinstance(value, float):
            assert d[key] == pytest.approx(value, rel=1e-15), key
        else:
            assert d[key] == value, key
    assert d["optimizer"]["r_star_m"] == 17.5
    assert d["optimizer"]["samples"] == 50


@pytest.mark.parametrize("name", list(PAPER_PRESETS))
def test_presets_match_model_table_every_field(name):
    expected = touchless.Scenario().to_dict()
    expected["name"] = name
    expected.update(PAPER_PRESETS[name])
    got = touchless.scenario(name).to_dict()
    assert got.keys() == expected.keys()
    for key in expected:
        if key == "omega0_BN_B_rad_s":
            np.testing.assert_allclose(got[key], expected[key], rtol=1e-15, err_msg=key)
        else:
            assert got[key] == expected[key], key


@pytest.mark.parametrize("name", list(PAPER_PRESETS))
def test_python_presets_equal_cpp_presets_every_field(name):
    py = touchless.scenario(name)
    cpp = _core.preset(name)
    for key in touchless.Scenario.field_names:
        a, b = getattr(py, key), getattr(cpp, key)
        if isinstance(a, np.ndarray):
            assert np.array_equal(a, b), key
        elif key == "optimizer":
            assert a.to_dict() == b.to_dict()
        else:
            assert a == b, key
    assert py == cpp


def test_field_names_cover_to_dict():
    s = touchless.Scenario()
    assert tuple(s.to_dict()) == touchless.Scenario.field_names
    # + integrator, servicer_spheres; + 15 charging_*, 5 sensing_*; + 5 potential-law fields, r0_H_m, v0_H_m_s,
    # 3 hold_*, keep_out_m; + truth_table (issue 20); + guidance, replan_h, replan_when, hold_distance_m,
    # hold_directions, hold_stall_ratio (the held guidance in the loop); + stop_T_ratio (a removal's exit);
    # + hold_barrier_n, hold_barrier_band_m (the hold's keep-out barrier); + target_orbit (its orbit block)
    assert len(touchless.Scenario.field_names) == 91
    assert touchless.OrbitOptimizerSettings.field_names == (
        "r_star_m",
        "upper_bound_m",
        "samples",
        "starts",
        "seed",
        "xtol_rel",
        "max_evals",
    )


def test_overrides_and_enums():
    s = touchless.scenario(
        "fig8",
        orbit="lead-follower",
        control_spheres=2,
        hours=24,
        offset_mass="x-edge",
        timing="sampled",
        rate_source="inertial",
        relative_motion="fixed-inertial",
    )
    assert (s.orbit, s.control_spheres, s.hours, s.offset_mass) == ("lead-follower", 2, 24.0, "x-edge")
    assert (s.timing, s.rate_source, s.relative_motion) == ("sampled", "inertial", "fixed-inertial")
    assert s.name == "fig8"
    s.orbit = "Lead_Follower"  # case and underscore tolerant
    assert s.orbit == "lead-follower"
    assert touchless.scenario("fig8").orbit == "optimized"  # presets are not modified


def test_deg_alias():
    s = touchless.scenario("fig8", omega0_deg_s=(1.0, -2.0, 0.5))
    np.testing.assert_allclose(s.omega0_BN_B_rad_s, np.radians([1.0, -2.0, 0.5]), rtol=1e-15)
    np.testing.assert_allclose(s.omega0_deg_s, [1.0, -2.0, 0.5], rtol=1e-15)
    assert "omega0_deg_s" not in s.to_dict()
    s2 = touchless.scenario(omega_sat_deg_s=1.0)
    assert s2.omega_sat_rad_s == pytest.approx(DEG)


def test_optimizer_override_merges():
    s = touchless.scenario("fig8", optimizer={"starts": 3})
    assert s.optimizer.starts == 3
    assert s.optimizer.r_star_m == 17.5
    s.optimizer.seed = 7  # live reference
    assert s.optimizer.seed == 7
    with pytest.raises(ValueError, match=r"optimizer\.seed = -1"):
        s.optimizer = {"seed": -1}


def test_round_trip_and_repr():
    s = touchless.scenario("fig14", hours=12.5, believed_cm_B_m=[0.4, 0.2, 1.0], optimizer={"starts": 4})
    d = s.to_dict()
    s2 = touchless.Scenario.from_dict(d)
    assert s2 == s
    assert s2.to_dict() == d
    assert s != touchless.scenario("fig14")
    r = repr(s)
    assert r.startswith("Scenario(name='fig14'")
    assert "offset_mass='x-edge'" in r and "hours=12.5" in r and "starts=4" in r
    assert eval(repr(touchless.Scenario()), {"Scenario": lambda **kw: kw}) == {"name": "custom"}
    np.testing.assert_array_equal(s2.believed_cm_B_m, [0.4, 0.2, 1.0])


def test_copy_pickle():
    s = touchless.scenario("fig10", hours=3)
    for other in (copy.copy(s), copy.deepcopy(s), s.copy(), pickle.loads(pickle.dumps(s))):
        assert other == s
        other.hours = 4
        assert s.hours == 3


def test_arrays_are_copies():
    s = touchless.scenario("fig8")
    w = s.omega0_BN_B_rad_s
    w[0] = 0.5
    assert s.omega0_BN_B_rad_s[0] != 0.5


def test_scenario_from_scenario_and_type_error():
    base = touchless.scenario("fig8-lf")
    s = touchless.scenario(base, hours=5)
    assert s.hours == 5 and base.hours == 240
    with pytest.raises(TypeError, match="scenario name"):
        touchless.scenario(42)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("overrides", "fragments"),
    [
        ({"hours": -1}, ["hours = -1", "(0, 8784]"]),
        ({"horus": 3}, ["horus = 3", "unknown field", "did you mean 'hours'"]),
        ({"orbit": "lf"}, ["orbit = 'lf'", "'lead-follower'"]),
        ({"control_spheres": 4}, ["control_spheres = 4"]),
        ({"control_spheres": 2.5}, ["control_spheres = 2.5", "integer"]),
        ({"control_spheres": True}, ["control_spheres = True"]),
        ({"potentials_on": 1}, ["potentials_on = 1", "bool"]),
        ({"hours": "24"}, ["hours = '24'", "number"]),
        ({"omega0_deg_s": (1, 2)}, ["omega0_deg_s = (1, 2)"]),
        ({"omega0_deg_s": (1, 2, 3), "omega0_BN_B_rad_s": (0, 0, 0)}, ["omega0_deg_s and omega0_BN_B_rad_s"]),
        ({"optimizer": {"starts": 0}}, ["optimizer.starts = 0"]),
        ({"optimizer": {"stars": 1}}, ["optimizer.stars = 1", "unknown field"]),
        ({"optimizer": 5}, ["optimizer = 5"]),
        ({"dwell_s": 0.0}, ["dwell_s = 0"]),
    ],
)
def test_bad_overrides(overrides, fragments):
    with pytest.raises(ValueError) as info:
        touchless.scenario("fig8", **overrides)
    for f in fragments:
        assert f in str(info.value)


def test_unknown_preset():
    with pytest.raises(ValueError, match="preset = fig99: unknown preset") as info:
        touchless.scenario("fig99")
    assert info.value.field == "preset"  # type: ignore[attr-defined]


def test_validate_names_field():
    s = touchless.Scenario()
    s.phi_max_V = -3.0
    with pytest.raises(ValueError, match=r"phi_max_V = -3") as info:
        s.validate()
    assert info.value.field == "phi_max_V"  # type: ignore[attr-defined]


def test_mass_properties_of_scenario():
    mp = touchless.scenario("fig14").mass_properties()
    np.testing.assert_allclose(mp.cm, [0.5, 0.238, 0.9775], atol=1e-12)
    H = touchless.scenario("fig8").initial_momentum_N()
    I5 = touchless.box_and_panel("bus").inertia
    np.testing.assert_allclose(H, I5 @ np.radians([0.9, 1.7, -0.6]), rtol=1e-14)


def test_constructor_keywords():
    s = touchless.Scenario(hours=3, orbit="lead-follower")
    assert (s.hours, s.orbit) == (3.0, "lead-follower")
    assert touchless.Scenario() == touchless.Scenario.from_dict({})
    with pytest.raises(ValueError, match="hours = -3"):
        touchless.Scenario(hours=-3)
    settings = touchless.OrbitOptimizerSettings(starts=2)
    assert settings.starts == 2 and settings == touchless.optimizer_settings(starts=2)


def test_version_matches_package_metadata():
    from importlib.metadata import version

    assert touchless.__version__ == version("touchless")
