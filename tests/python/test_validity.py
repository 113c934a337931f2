# SPDX-License-Identifier: BSD-3-Clause
"""Control-model validity check against the paper's statements (§3.4-3.5, conclusions)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import touchless
from touchless.cli import main
from touchless.validity import ControlModelWarning, charge_centre, check_control_model

NOMINAL_CM = (0.0, 0.238, 0.9775)
X_EDGE_CM = (0.5, 0.238, 0.9775)


@pytest.mark.parametrize("n", [3, 2])
def test_three_and_two_sphere_models_straddle_the_nominal_cm_in_y_and_z(n):
    report = touchless.check_control_model(n)  # default CM: the nominal (bus) one; no warning may be raised
    assert report.valid and report.warnings == []
    assert report.straddles() == {"x": False, "y": True, "z": True}
    x = report.axis("x")
    assert not x.has_offset and x.ok  # all spheres and the CM lie in the y-z plane: no offset in x
    np.testing.assert_allclose(report.cm_O_m, NOMINAL_CM, atol=1e-12)
    for axis in ("y", "z"):
        a = report.axis(axis)
        assert a.min_m < a.cm_m < a.max_m and a.has_offset


def test_table3_positions_are_from_the_bus_centre():
    r3 = check_control_model(3)
    np.testing.assert_allclose(r3.positions_O_m[0], [0, -0.008373, -0.166258])
    np.testing.assert_allclose(r3.radii_m, [2.039490, 1.323119, 1.120085])
    r1 = check_control_model(1, warn=False)
    np.testing.assert_allclose(r1.positions_O_m, [[0, 0.626, 2.914]])


def test_one_sphere_model_does_not_straddle_the_nominal_cm():
    with pytest.warns(ControlModelWarning) as record:
        report = check_control_model(1, "bus")
    assert not report.valid
    assert report.straddles() == {"x": False, "y": False, "z": False}
    assert [a.axis for a in report.axes if a.warning] == ["y", "z"]
    assert len(record) == 2 and "body y axis" in str(record[0].message) and "body z axis" in str(record[1].message)
    y = report.axis("y")
    assert y.cm_offset_charge_m == pytest.approx(0.238 - 0.626)
    assert y.cm_offset_geometric_m == pytest.approx(0.238 - 0.626)
    assert "below" in y.warning  # the sphere sits on the panel side of the CM


@pytest.mark.parametrize("n", [3, 2, 1])
def test_no_model_straddles_the_x_edge_cm_in_x(n):
    with pytest.warns(ControlModelWarning) as record:
        report = check_control_model(n, "x-edge")
    assert "body x axis" in str(record[0].message)
    np.testing.assert_allclose(report.cm_O_m, X_EDGE_CM, atol=1e-12)
    x = report.axis("x")
    assert not x.straddles and x.has_offset and x.warning
    assert x.cm_offset_charge_m == pytest.approx(0.5)
    assert report.warnings[0] == x.warning
    if n > 1:
        assert [a.axis for a in report.axes if a.warning] == ["x"]


def test_explicit_cm_vector_and_custom_model():
    # A pair along x straddles an x offset; the report for a custom model has no Table 3 label.
    radii = [1.0, 1.0]
    pos = [[-2.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
    report = check_control_model((radii, pos), [0.5, 0.0, 0.0])
    assert report.valid and report.straddles()["x"]
    np.testing.assert_allclose(charge_centre(radii, pos), [0.0, 0.0, 0.0], atol=1e-15)
    with pytest.warns(ControlModelWarning, match="custom"):
        check_control_model((radii, pos), [0.0, 0.3, 0.0])


def test_charge_centre_leans_to_the_larger_sphere():
    c = charge_centre([2.0, 1.0], [[0, 0, 0], [0, 0, 10.0]])
    assert 0 < c[2] < 5  # the larger sphere holds more charge


def test_bad_arguments():
    with pytest.raises(ValueError, match="n_spheres"):
        check_control_model(4)
    with pytest.raises(ValueError, match="cm_B"):
        check_control_model(3, "nowhere")
    with pytest.raises(ValueError, match="cm_B"):
        check_control_model(3, [0, 0])
    with pytest.raises(ValueError, match="positions"):
        check_control_model(([1.0], [[0, 0]]), None)
    with pytest.raises(TypeError):
        check_control_model(True)


def test_cli_check_model(capsys):
    assert main(["check-model", "--spheres", "3"]) == 0
    out = capsys.readouterr().out
    assert "valid: every axis with a CM offset is straddled" in out
    assert main(["check-model", "--spheres", "3", "--offset-mass", "x-edge"]) == 1
    assert "NOT VALID" in capsys.readouterr().out
    assert main(["check-model", "--spheres", "1", "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["valid"] is False and [a["straddles"] for a in report["axes"]] == [False, False, False]
    assert main(["check-model", "--spheres", "2", "--cm", "0,0.5,1"]) == 0
    assert main(["check-model", "--spheres", "2", "--cm", "0.1,0.5"]) == 2


def _numpy_charge_centre(r, p):
    """An independent charge centre: the elastance of docs/model.md §2 built here."""
    r, p = np.asarray(r, float), np.asarray(p, float)
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    S = np.where(np.eye(r.size, dtype=bool), 1.0 / r[:, None], 1.0 / np.where(d > 0, d, 1.0))
    q = np.linalg.solve(S, np.ones(r.size))
    return q @ p / q.sum()


def test_charge_centre_comes_from_the_engine():
    for n in (1, 2, 3):
        radii, pos = touchless.msm_model(n)
        c = charge_centre(radii, pos)
        np.testing.assert_allclose(c, _numpy_charge_centre(radii, pos), rtol=0, atol=1e-12)
        inter = touchless.MsmInteraction(radii, pos)
        np.testing.assert_array_equal(inter.target_charge_centre_B_m, c)
        # the unit charges solve S_TT w = 1 (the target block of the engine's elastance)
        S = inter.elastance([1e4, 0, 0])[1:, 1:]
        np.testing.assert_allclose(S @ inter.target_unit_charges_m, np.ones(n), rtol=1e-12)


@pytest.mark.parametrize(
    ("radii", "positions", "fragment"),
    [
        ([1.0, -2.0], [[0, 0, 0], [0, 0, 5]], "model radii[1] = -2"),
        ([1.0, np.nan], [[0, 0, 0], [0, 0, 5]], "model radii[1] = nan"),
        ([1.0, 1.0], [[0, 0, 0], [0, np.inf, 5]], "model positions"),
        ([1.0, 1.0], [[0, 0, 0], [0, 0, 0]], "model positions"),
    ],
)
def test_bad_models_are_refused_by_the_engine_with_the_argument_name(radii, positions, fragment):
    with pytest.raises(ValueError, match=re.escape(fragment)):
        check_control_model((radii, positions), None)
