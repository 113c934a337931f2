# SPDX-License-Identifier: BSD-3-Clause
"""touchless.msm_nbody (docs/basilisk.md §1) against Basilisk's msmForceTorque: its unit test's
published truth values, the reference file tests/python/reference/msm_nbody_bsk.json written by
bsk 2.12.1 (make_msm_nbody_reference.py), and, where Basilisk is importable, bsk itself; plus
the two-body MsmInteraction, conservation laws and the input errors."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

import touchless

HERE = Path(__file__).resolve().parent
REF = json.loads((HERE / "reference" / "msm_nbody_bsk.json").read_text())


def example():
    spec = importlib.util.spec_from_file_location("basilisk_msm", HERE.parents[1] / "python" / "touchless" / "basilisk.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def rel(a, b) -> float:
    return float(np.linalg.norm(np.subtract(a, b)) / np.linalg.norm(b))


def assert_agrees(r, force_N, torque_B, charges, tol=1e-12):
    for c in range(len(force_N)):
        assert rel(r.force_N[c], force_N[c]) < tol, c
        assert rel(r.torque_B[c], torque_B[c]) < tol, c
        assert rel(r.charges[c], charges[c]) < tol, c


def test_basilisk_unit_test_truth_values():
    # Truth values published in AVSLab/basilisk,
    # src/simulation/dynamics/msmForceTorque/_UnitTest/test_msmForceTorque.py (6 digits).
    f_truth = [[6.48179e-05, 0.00147205, 0.000924806], [0.00107182, -0.000240543, 0.000110224],
               [-0.00113664, -0.00123151, -0.00103503]]
    tau_truth = [[-0.00268192, 0.00295288, -0.000603687], [0.00688387, -0.00209438, -0.00647544],
                 [0.00581629, 0.007876, -0.00986612]]
    q_truth = [[1.99932e-6, 5.73861e-6], [-1.06715e-6, -2.51072e-6, -1.94044e-6], [1.30148e-6, 3.23131e-6]]
    r = touchless.msm_nbody(REF["cases"][0]["craft"], k_c=8.99e9)

    def six_digits(x, truth):  # within half a unit of the 6th significant digit
        unit = 10.0 ** (math.floor(math.log10(abs(truth))) - 5)
        return abs(x - truth) <= 0.5 * unit * (1 + 1e-9)

    for c in range(3):
        assert all(six_digits(x, t) for x, t in zip(r.force_N[c], f_truth[c], strict=True)), (c, r.force_N[c])
        assert all(six_digits(x, t) for x, t in zip(r.torque_B[c], tau_truth[c], strict=True)), (c, r.torque_B[c])
        assert all(six_digits(x, t) for x, t in zip(r.charges[c], q_truth[c], strict=True)), (c, r.charges[c])


def test_reference_file_is_bsk_and_covers_cases():
    assert REF["reference"] == "bsk 2.12.1 msmForceTorque"
    assert REF["cases"][0]["name"] == "basilisk-unit-test"
    sizes = {len(c["craft"]) for c in REF["cases"]}
    assert sizes == {2, 3, 4, 5}
    assert any(np.linalg.norm(k["sigma_BN"]) > 1 for c in REF["cases"] for k in c["craft"])  # shadow sets


@pytest.mark.parametrize("case", REF["cases"], ids=[c["name"] for c in REF["cases"]])
def test_agrees_with_bsk_reference_file(case):
    r = touchless.msm_nbody(case["craft"], k_c=REF["k_c"])
    assert_agrees(r, case["force_N"], case["torque_B"], case["charges"])


def test_agrees_with_bsk_live():
    pytest.importorskip("Basilisk", reason="Basilisk (bsk) is not a test dependency")
    ex = example()
    rng = np.random.default_rng(7)
    for case in REF["cases"][:3]:
        force, torque, charges = ex.basilisk_msm(case["craft"])
        assert_agrees(touchless.msm_nbody(case["craft"], k_c=ex.K_C_BASILISK), force, torque, charges)
    # a fresh case: craft far apart, random attitudes
    craft = [dict(radii=rng.uniform(0.5, 1.5, 3), positions_B=rng.uniform(-2, 2, (3, 3)) * [1, 0, 0] + [[0, 0, 0],
              [0, 3.5, 0], [0, -3.5, 0]], r_BN_N=[15.0 * c, 2.0 * c, -c], sigma_BN=rng.uniform(-0.5, 0.5, 3),
              phi_V=rng.uniform(-3e4, 3e4)) for c in range(3)]
    force, torque, charges = ex.basilisk_msm(craft)
    assert_agrees(touchless.msm_nbody(craft, k_c=ex.K_C_BASILISK), force, torque, charges)


def test_example_two_bodies_agree_with_basilisk_live():
    pytest.importorskip("Basilisk", reason="Basilisk (bsk) is not a test dependency")
    out = example().compare(use_basilisk=True)
    ref = out["Basilisk msmForceTorque"]
    for name, r in out.items():
        assert rel(r["force_B"], ref["force_B"]) < 1e-12, name
        assert rel(r["torque_cm_B"], ref["torque_cm_B"]) < 1e-12, name


def test_example_touchless_forms_agree():
    out = example().compare(use_basilisk=False)
    a, b = out["touchless MsmInteraction"], out["touchless msm_nbody"]
    assert rel(b["force_B"], a["force_B"]) < 1e-12
    assert rel(b["torque_cm_B"], a["torque_cm_B"]) < 1e-12
    assert np.linalg.norm(a["torque_cm_B"]) > 0


def test_two_craft_equal_msm_interaction_and_conserve_momentum():
    radii, pos = touchless.msm_model(3)  # Table 3 about the CM, in B
    res = touchless.msm_interaction(radii, pos, [3.0, 14.0, -6.0], servicer_radius=2.0, phi_S=2e4, phi_T=-1e4)
    r = touchless.msm_nbody([
        dict(radii=radii, positions_B=pos, r_BN_N=[0, 0, 0], phi_V=-1e4),
        dict(radii=[2.0], positions_B=[[0, 0, 0]], r_BN_N=[3.0, 14.0, -6.0], dcm_BN=np.eye(3), phi_V=2e4),
    ])
    assert rel(r.force_N[0], res.force_target_B) < 1e-12
    assert rel(r.torque_B[0], res.torque_target_B) < 1e-12
    assert rel(r.force_N[1], res.force_servicer_B) < 1e-12
    assert rel(np.concatenate(r.charges[::-1]), res.charges) < 1e-12
    assert np.linalg.norm(r.force_N.sum(axis=0)) < 1e-12 * np.linalg.norm(r.force_N[0])
    np.testing.assert_allclose(r.sphere_positions_N[-1], [3.0, 14.0, -6.0])


def test_mrp_is_the_quaternion_rotation():
    theta, e = 1.1, np.array([1.0, -2.0, 2.0]) / 3.0
    dcm = touchless.physics.dcm_BN_from_mrp(e * math.tan(theta / 4))
    # [BN] of a rotation of B from N by theta about e: v_B = [BN] v_N (Rodrigues' formula, transposed)
    ex = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
    expected = (np.cos(theta) * np.eye(3) + (1 - np.cos(theta)) * np.outer(e, e) + np.sin(theta) * ex).T
    np.testing.assert_allclose(dcm, expected, atol=1e-15)


BASE = dict(radii=[1.0, 0.5], positions_B=[[0, 0, 0], [2, 0, 0]], r_BN_N=[0, 0, 0], phi_V=1e4)
FAR = dict(radii=[1.0], positions_B=[[0, 0, 0]], r_BN_N=[20, 0, 0], sigma_BN=[0.1, 0, 0], phi_V=-1e4)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"radii": []}, "craft[1].radii"),
        ({"radii": [1.0, -0.5]}, "craft[1].radii[1]"),
        ({"radii": [1.0, 0.0]}, "craft[1].radii[1]"),
        ({"positions_B": [[0, 0, 0], [2, 0, math.nan]]}, "craft[1].positions_B[1][2]"),
        ({"positions_B": [[1, 1, 1], [1, 1, 1]]}, "craft[1].positions_B"),  # coincident centres
        ({"r_BN_N": [20, math.inf, 0]}, "craft[1].r_BN_N[1]"),
        ({"r_BN_N": [2.5, 0, 0]}, "craft[1].r_BN_N"),  # touches craft 0
        ({"phi_V": math.nan}, "craft[1].phi_V"),
        ({"phi_V": 2e9}, "craft[1].phi_V"),
        ({"sigma_BN": [0, math.nan, 0]}, "craft[1].sigma_BN[1]"),
        ({"dcm_BN": np.diag([1.0, 1.0, 1.1])}, "craft[1].dcm_BN"),
        ({"dcm_BN": -np.eye(3)}, "craft[1].dcm_BN"),
        ({"torque_point_B": [0, 0, math.inf]}, "craft[1].torque_point_B[2]"),
    ],
)
def test_bad_craft_names_the_field(change, field):
    k = {**BASE, "r_BN_N": [20, 0, 0], **change}
    with pytest.raises(ValueError, match=r"^" + field.replace("[", r"\[").replace("]", r"\]") + " ") as info:
        touchless.msm_nbody([BASE, k])
    assert info.value.field == field


def test_bad_craft_structure():
    with pytest.raises(TypeError, match="craft: expected a sequence"):
        touchless.msm_nbody(BASE)
    with pytest.raises(TypeError, match=r"craft\[1\]: expected a mapping"):
        touchless.msm_nbody([BASE, [1, 2]])
    with pytest.raises(ValueError, match=r"craft\[0\]\.radius = .*unknown key"):
        touchless.msm_nbody([{**BASE, "radius": 1}])
    with pytest.raises(ValueError, match=r"craft\[1\]: missing key phi_V"):
        touchless.msm_nbody([BASE, {k: v for k, v in FAR.items() if k != "phi_V"}])
    with pytest.raises(ValueError, match=r"craft\[1\]: sigma_BN and dcm_BN both given"):
        touchless.msm_nbody([BASE, {**FAR, "dcm_BN": np.eye(3)}])
    with pytest.raises(ValueError, match=r"craft\[1\]\.positions_B: expected shape \(1, 3\)"):
        touchless.msm_nbody([BASE, {**FAR, "positions_B": [[0, 0, 0], [1, 1, 1]]}])
    with pytest.raises(TypeError, match=r"craft\[1\]\.phi_V"):
        touchless.msm_nbody([BASE, {**FAR, "phi_V": "10 kV"}])
    with pytest.raises(ValueError, match="craft.size"):
        touchless.msm_nbody([])
    with pytest.raises(ValueError, match="^k_c "):
        touchless.msm_nbody([BASE, FAR], k_c=-1.0)
    r = touchless.msm_nbody([BASE, FAR])
    assert r.force_N.shape == (2, 3) and [q.shape for q in r.charges] == [(2,), (1,)]
