# SPDX-License-Identifier: BSD-3-Clause
"""One source of truth for the fields: the C++ field lists (visit_members next to Scenario,
OrbitOptimizerSettings and RunStats) drive the Python properties, to_dict / from_dict, the
known names of TOML files and sweeps and the stats dictionary. These tests walk the list
exposed by the bindings and set every field from Python, TOML and a sweep plan."""

from __future__ import annotations

import math

import numpy as np
import pytest

import touchless
from touchless import _core
from touchless.sweep import plan

KINDS = {"bool", "int", "float", "str", "enum", "vector3", "vector4", "vector6", "optional vector3", "optional float", "nested",
         "sphere model"}


def _default_truth_table() -> str:
    """A small table of the default scenario's truth (a valid truth_table value)."""
    import tempfile  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    path = Path(tempfile.mkdtemp(prefix="touchless-fields-")) / "default.tltab"
    _core.build_table(touchless.Scenario(), r_min_m=13.0, n_face=4, n_radial=3, heldout=0).save(str(path))
    return str(path)


_MODEL = {"name": "two", "radius_m": [2.0, 1.5], "position_O_m": [[0.0, 0.0, 0.0], [0.0, 1.5, 8.0]], "provenance": "test"}

#: A valid value different from the default for fields where a generic change would not do.
SPECIAL = {
    "name": "renamed",
    "offset_mass": "x-edge",
    "truth_spheres": 2,
    "control_spheres": 2,
    "rate_source": "inertial",
    "timing": "sampled",
    "relative_motion": "fixed-inertial",
    "orbit": "custom",
    "quat0_BN": [0.5, 0.5, 0.5, 0.5],
    "believed_cm_B_m": [0.01, 0.25, 0.9],
    "optimizer": {"starts": 3},
    "erk_handover_steps": 0,
    "integrator": "cvode-bdf+erk",
    "max_steps": 1000,
    "target": "cylinder",
    "target_mass_kg": 2500.0,
    "truth_model": _MODEL,
    "control_model": {**_MODEL, "name": "two-c"},
    "charging_plasma": "disturbed",
    "charging_alpha": 0.5,
    "charging_sunlit_area_S_m2": 3.0,
    "charging_sunlit_area_T_m2": 24.0,
    "charging_sun_N": [0.6, 0.0, 0.8],
    "sensing_bias": 0.05,
    "sensing_gm_std": 0.05,
    "sensing_white_std": 0.05,
    "charging_reuse_rtol": 1e-4,
    "charging_transitions": "resolved",
    "potential_law": "momentum-energy",
    "keep_out_m": 14.0,
    "switch_hysteresis": 0.05,
    "r0_H_m": [0.0, 20.0, 0.0],
    "hold_N_m": [0.0, 15.0, 0.0],
    "guidance": "hold",
    "replan_when": "stall",
    "v0_H_m_s": [1e-3, 0.0, 0.0],
    "stop_T_ratio": 0.01,
    "truth_table": _default_truth_table(),
}


def other_value(name: str, kind: str, default):
    """A valid value of the field that differs from its default."""
    if name in SPECIAL:
        return SPECIAL[name]
    if kind == "bool":
        return not default
    if kind == "int":
        return default + 1
    if kind == "float":
        return default * 1.25 if default != 0 else 1.5
    if kind.startswith("vector"):
        return [x * 1.25 + 0.1 for x in default]
    raise AssertionError(f"no test value for {name} ({kind})")


def test_field_info_is_the_cpp_list():
    info = touchless.Scenario.field_info
    names = [n for n, _, _ in info]
    assert tuple(names) == touchless.Scenario.field_names == tuple(touchless.Scenario().to_dict())
    assert len(names) == len(set(names))
    assert {k for _, k, _ in info} <= KINDS
    assert all(doc for _, _, doc in info)
    assert "erk_handover_steps" in names  # was missing before the visitor
    assert touchless.Scenario.aliases == {"omega0_deg_s": "omega0_BN_B_rad_s", "omega_sat_deg_s": "omega_sat_rad_s"}
    opt = [n for n, _, _ in touchless.OrbitOptimizerSettings.field_info]
    assert tuple(opt) == touchless.OrbitOptimizerSettings.field_names


@pytest.mark.parametrize("name,kind", [(n, k) for n, k, _ in touchless.Scenario.field_info])
def test_every_scenario_field_is_set_from_python_and_read_back(name, kind):
    s = touchless.Scenario()
    default = s.to_dict()[name]
    value = other_value(name, kind, default)
    setattr(s, name, value)
    got = s.to_dict()[name]
    if kind == "nested":
        assert got == {**default, **value}
    elif kind in ("float", "int") or kind.startswith("vector") or kind.startswith("optional"):
        assert np.allclose(got, value, rtol=1e-15, atol=0)
    else:
        assert got == value
    assert got != default
    # the same value through from_dict / to_dict and keyword construction, validated
    built = touchless.scenario(None, **{name: value})
    assert built.to_dict()[name] == got
    assert touchless.Scenario.from_dict(built.to_dict()) == built
    # the doc of the property is the C++ one
    doc = dict((n, d) for n, _, d in touchless.Scenario.field_info)[name]
    assert getattr(touchless.Scenario, name).__doc__.startswith(doc.splitlines()[0])


def _toml_value(v):
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else str(v)


#: Fields whose test value excludes another's: the cylinder excludes offset_mass = x-edge, the
#: Sun direction the fixed sunlit areas, the initial relative state the fixed-inertial motion,
#: the default truth's table every other truth, the target's orbit the fixed-inertial motion.
_OWN_FILE = ("target", "charging_sun_N", "r0_H_m", "v0_H_m_s", "hold_N_m", "truth_table", "guidance", "target_orbit")


def test_every_scenario_field_is_reachable_from_toml_and_sweeps(tmp_path):
    lines, table, expected = [], [], {}
    for name, kind, _ in touchless.Scenario.field_info:
        default = touchless.Scenario().to_dict()[name]
        value = other_value(name, kind, default)
        if kind == "nested":
            table.append("[optimizer]")
            table += [f"{k} = {_toml_value(v)}" for k, v in value.items()]
        elif name in _OWN_FILE:  # excludes another field's test value: a file of its own
            one = tmp_path / f"{name}.toml"
            one.write_text(f"{name} = {_toml_value(value)}\n")
            got = touchless.load_scenario(one).to_dict()[name]
            assert np.allclose(got, value) if isinstance(value, list) else got == value, name
        else:
            lines.append(f"{name} = {_toml_value(value)}")
        if name not in _OWN_FILE:
            expected[name] = value
        # a sweep over the field: the plan accepts it and its run is valid
        runs = plan(grid={name: [value]})
        assert runs == [{name: value}]
    path = tmp_path / "all.toml"
    path.write_text("\n".join(lines + table) + "\n")
    s = touchless.load_scenario(path)
    d = s.to_dict()
    for name, value in expected.items():
        if isinstance(value, dict):
            assert all(d[name][k] == v for k, v in value.items())
        elif isinstance(value, list):
            assert np.allclose(d[name], value, rtol=1e-15, atol=0), name
        else:
            assert d[name] == value, name


def test_sweep_of_erk_handover_steps_changes_the_integrator():
    df = touchless.sweep("fig8-lf", grid={"erk_handover_steps": [0, 5]}, hours=1.0, progress=False, workers=2)
    assert (df["status"] == "ok").all()
    s0, s5 = (touchless.Scenario.from_dict(__import__("json").loads(j)) for j in df["scenario_json"])
    assert (s0.erk_handover_steps, s5.erk_handover_steps) == (0, 5)


def test_stats_have_every_runstats_field(short_result):
    names = _core.stats_field_names
    assert tuple(short_result.stats) == names
    for key in ("cvode_reinits", "erk_steps", "handovers", "steps", "switches", "integrator"):
        assert key in names
    st = short_result.stats
    assert st["integrator"] == "lawson-dp5" and st["switches"] > 0 and st["restarts"] == st["switches"]
    assert st["erk_steps"] == 0 and st["handovers"] == 0 and st["cvode_reinits"] == 0
    assert 0 < st["steps"] < st["rhs_evals"]


def test_cvode_with_erk_restarts_is_still_selectable():
    r = touchless.run("fig8-lf", progress=False, hours=2.0, integrator="cvode-bdf+erk")
    st = r.stats
    assert 0 < st["erk_steps"] <= st["steps"] and st["switches"] > 0
    assert st["restarts"] >= 1 and st["integrator"] == "cvode-bdf+erk"


def test_bad_integrator_names_the_field():
    with pytest.raises(ValueError, match="integrator = rk4"):
        touchless.scenario("fig8", integrator="rk4")


def test_erk_handover_steps_zero_restarts_cvode_itself():
    r = touchless.run("fig8-lf", progress=False, hours=2.0, integrator="cvode-bdf+erk", erk_handover_steps=0)
    st = r.stats
    assert st["erk_steps"] == 0 and st["handovers"] == 0
    assert st["cvode_reinits"] >= st["switches"] > 0
    assert st["integrator"] == "cvode-bdf"


def test_stats_survive_a_save_and_load(short_result, tmp_path):
    back = touchless.load(short_result.save(tmp_path / "r.h5"))
    assert back.stats == short_result.stats


@pytest.mark.parametrize("value", [-1, 1.5, True, "5"])
def test_bad_erk_handover_steps_names_the_field(value):
    with pytest.raises(ValueError, match="erk_handover_steps"):
        touchless.scenario("fig8", erk_handover_steps=value)


def test_optimizer_fields_from_python():
    for name, kind, _ in touchless.OrbitOptimizerSettings.field_info:
        o = touchless.OrbitOptimizerSettings()
        default = o.to_dict()[name]
        value = other_value(name, kind, default)
        setattr(o, name, value)
        assert math.isclose(o.to_dict()[name], value, rel_tol=1e-15)


def test_names_that_reach_python_keep_units_and_frames(short_result):
    mp = touchless.box_and_panel("bus")
    assert mp.mass_kg == mp.mass == 3000.0
    np.testing.assert_array_equal(mp.cm_B_m, mp.cm)
    np.testing.assert_array_equal(mp.inertia_cm_B_kg_m2, mp.inertia)
    o = touchless.optimize_orbit(np.radians([0.9, 1.7, -0.6]), starts=2)
    np.testing.assert_array_equal(o.X_r_m, o.X_r)
    assert o.min_separation_m == o.min_separation >= 17.5 - 1e-9
    from touchless.result import UNIT_NAMES

    for cpp, short in UNIT_NAMES.items():
        np.testing.assert_array_equal(getattr(short_result, cpp), getattr(short_result, short))
