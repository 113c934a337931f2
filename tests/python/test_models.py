# SPDX-License-Identifier: BSD-3-Clause
"""touchless.models (MSM models by name or file), the truth_model / control_model scenario
fields and the cylinder target (issue 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import touchless
from touchless import models

W8 = tuple(np.array([0.9, 1.7, -0.6]) * math.pi / 180)


def short(name: str = "fig8", **kw):
    # A fixed reference orbit: these tests are about the models, not the optimizer.
    base = dict(orbit="custom", X_r_m=[0, 0, 0, 17.5, 0, 0], hours=0.5)
    base.update(kw)
    return touchless.scenario(name, **base)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_table3_names_match_the_engine_tables(n):
    m = models.load_model(f"table3-{n}")
    r, p = touchless.msm_model(n, cm=(0, 0, 0))
    assert m["radius_m"] == list(r) and m["position_O_m"] == p.tolist()
    assert set(m) == {"name", "radius_m", "position_O_m", "provenance"}
    assert "Table 3" in m["provenance"]


def test_generated_and_cylinder_names():
    g = models.load_model("generated-200")
    assert len(g["radius_m"]) == 200 and len(g["position_O_m"]) == 200
    c = models.load_model("cylinder-equal-3")
    assert [row[2] for row in c["position_O_m"]] == pytest.approx([-3.0, 0.0, 3.0])
    assert len(set(c["radius_m"])) == 1
    for bad in ("generated-5", "generated-401", "cylinder-equal-4", "table3-4", "no-such-model"):
        with pytest.raises(ValueError, match=bad):
            models.load_model(bad)


@pytest.mark.parametrize("name", ["table3-3", "generated-30", "cylinder-equal-2"])
def test_save_load_round_trip_is_exact(tmp_path, name):
    m = models.load_model(name)
    p = models.save_model(m, tmp_path / "m.toml")
    text = p.read_text()
    assert 'units = "m"' in text and "frame = " in text
    assert models.load_model(p) == m
    assert models.load_model(str(p)) == m


@pytest.mark.parametrize(
    "body, key",
    [
        ("radius_m = [1.0, -2.0]\nposition_O_m = [[0,0,0],[0,0,5]]", "radius_m[1]"),
        ("radius_m = [1.0, 2.0]\nposition_O_m = [[0,0,0]]", "position_O_m has 1 rows"),
        ("radius_m = [1.0]\nposition_O_m = [[0,0]]", "position_O_m[0]"),
        ("radius_m = [1.0]\nposition_O_m = [[0,'a',0]]", "position_O_m[0][1]"),
        ("radius_m = [1.0]\nposition_O_m = [[0,nan,0]]", "position_O_m[0][1]"),
        ("radius_m = []\nposition_O_m = []", "radius_m"),
        ("position_O_m = [[0,0,0]]", "missing key radius_m"),
        ("radius_m = [1.0]", "missing key position_O_m"),
        ('radius_m = [1.0]\nposition_O_m = [[0,0,0]]\nunits = "mm"', "units"),
        ('radius_m = [1.0]\nposition_O_m = [[0,0,0]]\nradii = [1]', "radii"),
        ('radius_m = [1.0]\nposition_O_m = [[0,0,0]]\nframe = "N"', "frame"),
        ("radius_m = [1.0", "not valid TOML"),
    ],
)
def test_bad_model_files_name_the_file_and_key(tmp_path, body, key):
    p = tmp_path / "bad.toml"
    p.write_text(body + "\n")
    with pytest.raises(ValueError) as e:
        models.load_model(p)
    assert str(p) in str(e.value) and key in str(e.value)


def test_scenario_field_accepts_dict_none_name_and_round_trips():
    m = models.load_model("table3-2")
    s = touchless.scenario("fig8", truth_model=m, control_model="table3-1")
    assert s.truth_model == m
    assert s.control_model["radius_m"] == models.load_model("table3-1")["radius_m"]
    d = s.to_dict()
    assert touchless.Scenario.from_dict(d) == s
    s2 = s.copy()
    s2.truth_model = None
    assert s2.truth_model is None and s2 != s
    arr = dict(m, radius_m=np.array(m["radius_m"]), position_O_m=np.array(m["position_O_m"]))
    assert touchless.scenario("fig8", truth_model=arr).truth_model == m


@pytest.mark.parametrize(
    "value, words",
    [
        ({"radius_m": [1.0, -1.0], "position_O_m": [[0, 0, 0], [0, 0, 9]]}, ["truth_model.radius_m[1]"]),
        ({"radius_m": [1.0], "position_O_m": [[0, 0, float("inf")]]}, ["truth_model.position_O_m[0][2]"]),
        ({"radius_m": [1.0], "position_O_m": [[0, 0]]}, ["truth_model.position_O_m", "n x 3"]),
        ({"radius_m": [1.0, 2.0], "position_O_m": [[0, 0, 0]]}, ["truth_model.position_O_m.rows"]),
        ({"radius_m": "abc", "position_O_m": [[0, 0, 0]]}, ["truth_model.radius_m"]),
        ({"radius_m": [1.0]}, ["truth_model", "position_O_m"]),
        ({"radius_m": [1.0], "position_O_m": [[0, 0, 0]], "colour": 1}, ["truth_model.colour"]),
        ([1, 2, 3], ["truth_model", "dict"]),
    ],
)
def test_bad_scenario_models_are_value_errors_naming_the_field(value, words):
    with pytest.raises(ValueError) as e:
        touchless.scenario("fig8", truth_model=value)
    for w in words:
        assert w in str(e.value)


def test_truth_model_from_file_is_bit_identical_to_truth_spheres_3(tmp_path):
    p = models.save_model(models.load_model("table3-3"), tmp_path / "t3.toml")
    a = touchless.simulate(short(truth_spheres=3))
    b = touchless.simulate(short(truth_model=str(p)))
    assert b.scenario.truth_model["name"] == "table3-3"
    for f in ("t", "omega_BN_B", "quat_BN", "r_H", "phi_S", "dV", "T"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f


def test_toml_scenario_with_a_model_file_relative_to_it(tmp_path):
    models.save_model(models.load_model("table3-3"), tmp_path / "truth.toml")
    sc = tmp_path / "case.toml"
    sc.write_text(
        'preset = "fig8"\nhours = 0.5\ntruth_model = "truth.toml"\n'
        'control_model = { name = "one", radius_m = [3.021], position_O_m = [[0.0, 0.626, 2.914]] }\n'
    )
    s = touchless.load_scenario(sc)
    assert s.truth_model["radius_m"] == models.load_model("table3-3")["radius_m"]
    assert s.control_model["name"] == "one"
    sc.write_text('preset = "fig8"\ntruth_model = "missing.toml"\n')
    with pytest.raises(ValueError) as e:
        touchless.load_scenario(sc)
    assert str(sc) in str(e.value) and "truth_model" in str(e.value) and "missing.toml" in str(e.value)


def test_five_and_200_sphere_models_run_on_the_dynamic_path():
    t3 = models.load_model("table3-3")
    five = {
        "name": "five",
        "radius_m": t3["radius_m"] + [0.5, 0.5],
        "position_O_m": t3["position_O_m"] + [[1.0, 1.4, 6.0], [-1.0, 1.4, 6.0]],
        "provenance": "test",
    }
    r5 = touchless.simulate(short(truth_model=five, control_model=five, hours=0.25))
    assert r5.completed and r5.stats["switches"] > 0
    r200 = touchless.simulate(short(truth_model="generated-200", hours=0.25))
    assert r200.completed
    # The engine's own generated-200 (truth_spheres = 200) is the same model: same run.
    ref = touchless.simulate(short(truth_spheres=200, hours=0.25))
    assert np.array_equal(r200.omega_BN_B, ref.omega_BN_B)


@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_cylinder_defaults_are_the_shipped_fitted_models(n):
    """The engine's built-in cylinder models (C++ constants) equal the shipped fit files."""
    r, p = touchless._core.cylinder_msm_model(n)
    f = models.load_model(f"cylinder-vmsm-{n}")
    assert r.tolist() == f["radius_m"] and p.tolist() == f["position_O_m"]
    assert "fit_volume" in f["provenance"]


def test_target_alone_selects_its_mass():
    """target="cylinder" without the preset uses the cylinder's own 2000 kg in the relative
    dynamics, the box-and-panel its 3000 kg; an explicit target_mass_kg wins."""
    import math  # noqa: PLC0415

    runs = {}
    for target, m in (("cylinder", None), ("cylinder", 2000.0), ("cylinder", 3000.0)):
        s = touchless.Scenario(target=target, hours=0.05, orbit="optimized",
                               **({} if m is None else {"target_mass_kg": m}))
        runs[m] = touchless.run(s, progress=False)
    # With control = truth the feed-forward cancels the electrostatic acceleration, so the
    # mass shows in the feed-forward's Delta-V, proportional to 1/m_S + 1/m_T.
    assert np.array_equal(runs[None].dV, runs[2000.0].dV)
    ratio = runs[3000.0].dV[-1] / runs[2000.0].dV[-1]
    assert ratio == pytest.approx((1 / 500 + 1 / 3000) / (1 / 500 + 1 / 2000), rel=1e-3)
    assert math.isclose(touchless.Scenario().mass_properties().mass_kg, 3000.0, rel_tol=1e-14)


def test_cylinder_target_and_preset():
    s = touchless.scenario("cylinder")
    assert s.target == "cylinder" and s.target_mass_kg is None  # the mass model's own mass
    assert s.mass_properties().mass_kg == pytest.approx(2000.0, rel=1e-14)
    assert np.allclose(s.omega0_BN_B_rad_s, W8)
    mp = s.mass_properties()
    ref = touchless._core.cylinder_shell()
    assert np.array_equal(mp.inertia, ref.inertia) and mp.mass == 2000.0
    R, L, m_l, m_c = 1.5, 9.0, 2000 * 9 / 10.5, 2000 * 1.5 / 10.5
    assert mp.inertia[2, 2] == pytest.approx(m_l * R**2 + m_c * R**2 / 2)
    assert mp.inertia[0, 0] == pytest.approx(m_l * (R**2 / 2 + L**2 / 12) + m_c * (R**2 / 4 + L**2 / 4))
    assert "cylinder" in touchless.presets()
    r = touchless.simulate(short("cylinder", hours=1))
    assert r.completed and r.T[-1] < r.T[0]
    with pytest.raises(ValueError, match="target"):
        touchless.scenario("fig8", target="sphere")
    with pytest.raises(ValueError, match="offset_mass"):
        touchless.scenario("cylinder", offset_mass="x-edge")


def test_result_file_keeps_the_models(tmp_path):
    s = short(truth_model="generated-30", control_model="table3-2", hours=0.1)
    r = touchless.run(s, progress=False)
    p = r.save(tmp_path / "m.h5")
    back = touchless.load(p)
    assert back.scenario == s
    assert back.scenario.truth_model == models.load_model("generated-30")
