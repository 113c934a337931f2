# SPDX-License-Identifier: BSD-3-Clause
"""Models in Basilisk's form (docs/basilisk.md §2): touchless.models.basilisk_spheres, the sphere CSV
written by save_basilisk_csv and read by load_basilisk_csv / load_model / Scenario.truth_model,
and its errors naming the file and the line."""

from __future__ import annotations

import numpy as np
import pytest

import touchless
from touchless import models


@pytest.mark.parametrize("name", ["table3-1", "table3-3", "generated-20", "cylinder-equal-3", "cylinder-vmsm-3"])
def test_csv_round_trip_is_exact(name, tmp_path):
    model = models.load_model(name)
    path = models.save_basilisk_csv(model, tmp_path / f"{name}.csv")
    back = models.load_basilisk_csv(path)
    assert back == model  # name and provenance too; floats with repr
    assert models.load_model(path) == model  # by the file suffix


def test_csv_from_the_cm_and_back(tmp_path):
    model = models.load_model("table3-3")
    cm = touchless.box_and_panel().cm_B_m
    path = models.save_basilisk_csv(model, tmp_path / "cm.csv", origin_B=cm)
    text = path.read_text().splitlines()
    assert "x_m,y_m,z_m,r_m" in text
    assert any(line.startswith("# frame = B") for line in text)
    rows = np.array([[float(v) for v in line.split(",")] for line in text if line[0].isdigit() or line[0] == "-"])
    # independent of the Python shift: the engine's Table 3 model about the same CM
    radii, pos_cm = touchless.msm_model(3, cm=cm)
    np.testing.assert_array_equal(rows[:, 3], radii)
    np.testing.assert_allclose(rows[:, :3], pos_cm, rtol=0, atol=1e-15)
    # read back: the file's origin_B_m line restores positions from O
    back = models.load_basilisk_csv(path)
    np.testing.assert_allclose(back["position_O_m"], model["position_O_m"], rtol=0, atol=1e-15)
    # an explicit origin_B overrides the file's: from O read as if from the CM, it is moved by -cm
    moved = models.load_basilisk_csv(path, origin_B=[0.0, 0.0, 0.0])
    np.testing.assert_allclose(moved["position_O_m"], np.asarray(model["position_O_m"]) - cm, atol=1e-15)


def test_basilisk_spheres_are_the_add_spacecraft_lists():
    radii, pos = models.basilisk_spheres("table3-2", origin_B=[0.0, 1.0, 0.0])
    m = models.load_model("table3-2")
    assert radii == m["radius_m"]
    assert pos == [[p[0], p[1] - 1.0, p[2]] for p in m["position_O_m"]]
    with pytest.raises(ValueError, match=r"origin_B\[2\] = nan"):
        models.basilisk_spheres("table3-2", origin_B=[0.0, 0.0, float("nan")])
    with pytest.raises(ValueError, match="origin_B = 1.0: expected"):
        models.basilisk_spheres("table3-2", origin_B=1.0)


def test_csv_as_truth_and_control_model(tmp_path):
    model = models.load_model("table3-2")
    path = models.save_basilisk_csv(model, tmp_path / "two.csv")
    s = touchless.scenario("fig8", truth_model=str(path), control_model=path)
    for m in (s.truth_model, s.control_model):
        assert m["radius_m"] == pytest.approx(model["radius_m"], rel=0, abs=0)
        np.testing.assert_array_equal(m["position_O_m"], model["position_O_m"])
    # the engine uses it: the same MSM as the built-in name
    a = touchless.scenario("fig8", truth_model="table3-2", hours=0.05)
    b = touchless.scenario("fig8", truth_model=str(path), hours=0.05)
    ra, rb = touchless.run(a, progress=False), touchless.run(b, progress=False)
    np.testing.assert_array_equal(ra.T, rb.T)


GOOD = "# name = m\nx_m,y_m,z_m,r_m\n0,0,0,1\n5,0,0,0.5\n"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("0,0,0,1\n", r":1: expected the header 'x_m,y_m,z_m,r_m', got '0,0,0,1'"),
        ("# only comments\n", r": no header line"),
        ("x_m,y_m,z_m,r_m\n", r": no spheres after the header"),
        ("x_m,y_m,z_m,r_m\n0,0,0,1\n1,2,3\n", r":3: expected 4 values x_m, y_m, z_m, r_m, got 3"),
        ("x_m,y_m,z_m,r_m\n0,0,zero,1\n", r":2: z_m = 'zero': not a number"),
        ("x_m,y_m,z_m,r_m\n0,nan,0,1\n", r":2: y_m = 'nan': must be finite"),
        ("x_m,y_m,z_m,r_m\n\n0,0,0,-1\n", r":3: r_m = '-1': a radius must be > 0"),
        ("# origin_B_m = 1, 2\nx_m,y_m,z_m,r_m\n0,0,0,1\n", r":1: origin_B_m = '1, 2': expected 3 finite"),
        ("# origin_B_m = a, b, c\nx_m,y_m,z_m,r_m\n0,0,0,1\n", r":1: origin_B_m = 'a, b, c': expected x, y, z"),
        ("# name = a\n# name = b\nx_m,y_m,z_m,r_m\n0,0,0,1\n", r":2: name given twice"),
        ("# frame = N\nx_m,y_m,z_m,r_m\n0,0,0,1\n", r": frame = 'N': must be the body frame B"),
    ],
)
def test_bad_csv_names_file_line_and_fault(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=str(path).replace(".", r"\.") + match):
        models.load_basilisk_csv(path)


def test_good_csv_and_scenario_error_names_the_field(tmp_path):
    path = tmp_path / "good.csv"
    path.write_text(GOOD)
    m = models.load_basilisk_csv(path)
    assert m["name"] == "m" and m["radius_m"] == [1.0, 0.5] and m["position_O_m"][1] == [5.0, 0.0, 0.0]
    bad = tmp_path / "bad.csv"
    bad.write_text("x_m,y_m,z_m,r_m\n0,0,0,0\n")
    with pytest.raises(ValueError, match=r"truth_model = .*bad\.csv.*:2: r_m = '0'"):
        touchless.scenario("fig8", truth_model=str(bad))
