# SPDX-License-Identifier: BSD-3-Clause
"""Boundary-element electrostatics (touchless.fields) against analytic and literature values.

Coarse meshes keep these fast; the first solve JIT-compiles bempp (about 30 s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

fields = pytest.importorskip("touchless.fields", reason="the fields extra (bempp-cl) is part of the test install")
from touchless.fields import twosphere  # noqa: E402

K = 8.99e9
E0 = 1 / (4 * math.pi * K)


def test_epsilon0_matches_k_c() -> None:
    assert fields.epsilon0(K) == pytest.approx(8.8517e-12, rel=1e-4)
    assert fields.epsilon0(1 / (4 * math.pi * 8.8541878128e-12)) == pytest.approx(8.8541878128e-12, rel=1e-14)


# ------------------------------------------------------------------- the exact series
@pytest.mark.parametrize("d", [2.5, 3.0, 5.0, 10.0])
def test_image_series_matches_bispherical_formula(d: float) -> None:
    # Equal spheres: C11 = a sinh(b) sum_n 1/sinh((2n+1) b), C12 = -a sinh(b) sum_{n>=1} 1/sinh(2n b),
    # cosh(b) = d / 2a (bispherical coordinates; an independent closed form).
    a = 1.3
    beta = math.acosh(d / 2)
    dd = d * a
    c11 = a * math.sinh(beta) * sum(1 / math.sinh((2 * n + 1) * beta) for n in range(60)) / K
    c12 = -a * math.sinh(beta) * sum(1 / math.sinh(2 * n * beta) for n in range(1, 60)) / K
    C = twosphere.two_sphere_capacitance(a, a, dd, K)
    assert C[0, 0] == pytest.approx(c11, rel=1e-13)
    assert C[0, 1] == pytest.approx(c12, rel=1e-12)
    assert C[1, 0] == pytest.approx(C[0, 1], rel=1e-13)


def test_image_force_is_the_coenergy_derivative() -> None:
    a, b, d, p1, p2 = 1.0, 2.0, 4.5, 3e3, -1e3

    def W(dd: float) -> float:  # co-energy at fixed potentials: F = +dW/dd
        v = np.array([p1, p2])
        return 0.5 * v @ twosphere.two_sphere_capacitance(a, b, dd, K) @ v

    h = 1e-5
    F_num = (W(d + h) - W(d - h)) / (2 * h)
    assert twosphere.two_sphere_force(a, b, d, p1, p2, K) == pytest.approx(F_num, rel=1e-7)
    # Newton's third law in the swapped description.
    assert twosphere.two_sphere_force(b, a, d, p2, p1, K) == pytest.approx(
        twosphere.two_sphere_force(a, b, d, p1, p2, K), rel=1e-12)


def test_two_sphere_bad_input() -> None:
    with pytest.raises(ValueError, match="d = 1.5"):
        twosphere.two_sphere_capacitance(1.0, 1.0, 1.5)
    with pytest.raises(ValueError, match="a = -1"):
        twosphere.two_sphere_force(-1.0, 1.0, 5.0, 1.0, 1.0)


# ------------------------------------------------------------------------ meshes
@pytest.mark.parametrize(
    "conductor",
    [fields.box_and_panel(), fields.box((1, 2, 3)), fields.sphere(2.0, (1, 2, 3)), fields.cylinder(1.5, 9.0)],
    ids=lambda c: c.name,
)
def test_meshes_are_closed_oriented_and_refine(conductor) -> None:
    coarse, fine = conductor.mesh(0.8), conductor.mesh(0.4)
    for m in (coarse, fine):
        fields.check_closed(m, conductor.name)
    assert fine.size > 3 * coarse.size
    # The area converges to the exact one (equal for flat faces, O(h^2) for curved ones).
    assert abs(fine.areas.sum() - conductor.area_m2) <= abs(coarse.areas.sum() - conductor.area_m2) + 1e-9
    assert fine.areas.sum() == pytest.approx(conductor.area_m2, rel=0.02)


def test_box_and_panel_is_the_union_outer_surface() -> None:
    m = fields.box_and_panel().mesh(0.5)
    assert m.areas.sum() == pytest.approx(108.4, rel=1e-12)   # no interior face where panel meets bus
    assert m.enclosed_volume() == pytest.approx(27 + 3 * 0.2 * 8.5, rel=1e-12)
    c = m.centroids
    inner = (np.abs(c[:, 2] - 1.5) < 1e-9) & (c[:, 1] > 1.3) & (np.abs(c[:, 0]) < 1.5)
    assert not inner.any()


def test_bad_meshes_are_refused() -> None:
    m = fields.box((1, 1, 1)).mesh(0.5)
    with pytest.raises(ValueError, match="not closed"):
        fields.from_mesh(m.vertices, m.triangles[1:])
    with pytest.raises(ValueError, match="volume"):
        fields.from_mesh(m.vertices, m.triangles[:, ::-1])
    a, b = fields.box((1, 1, 1)).mesh(0.5), fields.box((1, 1, 1), (0.37, 0.23, 0.11)).mesh(0.5)
    with pytest.raises(ValueError, match="self-intersecting"):
        fields.from_mesh(np.vstack([a.vertices, b.vertices]), np.vstack([a.triangles, b.triangles + len(a.vertices)]))
    with pytest.raises(ValueError, match="radius_m"):
        fields.sphere(radius_m=-1.0)
    with pytest.raises(ValueError, match="center_B_m"):
        fields.sphere(1.0, center_B_m=(0, float("nan"), 0))
    with pytest.raises(ValueError, match="edge_length_m"):
        fields.box((1, 1, 1)).mesh(0.0)


# ---------------------------------------------------------------- capacitance checks
def test_sphere_capacitance_extrapolates_to_4_pi_eps0_R() -> None:
    c = fields.capacitance(fields.sphere(1.5), K, edge_length_m=0.3, levels=3)
    exact = 4 * math.pi * E0 * 1.5
    assert c.rate == pytest.approx(2.0, abs=0.3)          # flat triangles on a sphere: O(h^2)
    assert abs(c.value / exact - 1) < 2e-3
    assert abs(c.levels[-1][1] / exact - 1) > abs(c.value / exact - 1)  # extrapolation helps
    assert abs(c.value / exact - 1) <= c.error_estimate   # the estimate is not optimistic here


def test_unit_cube_capacitance_matches_literature() -> None:
    # 0.6606785 (Hwang & Mascagni 2004, random walks); 0.66068 as quoted in the issue.
    c = fields.capacitance(fields.box((1, 1, 1)), K, edge_length_m=0.09, levels=3)
    assert abs(c.value / (4 * math.pi * E0 * 0.6606785) - 1) < 2e-3
    assert c.error_estimate < 2e-3


# ------------------------------------------------------------------ force checks
@pytest.mark.parametrize("d_over_R", [2.5, 5.0, 10.0])
def test_two_sphere_force_against_image_series(d_over_R: float) -> None:
    R = 1.0
    d = d_over_R * R
    a, b = fields.sphere(R, (0, 0, 0), "one"), fields.sphere(R, (d, 0, 0), "two")
    r = fields.interaction(a, b, phi_T=1e4, phi_S=-2.5e4, k_c=K, edge_length_m=0.25, levels=3)
    exact = twosphere.two_sphere_force(R, R, d, 1e4, -2.5e4, K)   # on "two", along +x
    assert r.force_servicer_B[0] == pytest.approx(exact, rel=1e-3)
    assert np.abs(r.force_servicer_B[1:]).max() < 1e-3 * abs(exact)
    np.testing.assert_allclose(r.force_target_B, -r.force_servicer_B, rtol=1e-9, atol=1e-12 * abs(exact))
    C = twosphere.two_sphere_capacitance(R, R, d, K)
    np.testing.assert_allclose(r.capacitance_F, C, rtol=5e-3, atol=5e-3 * C[0, 0])


def test_coulomb_limit_and_torque_reference_points() -> None:
    tgt = fields.box((1, 1, 1))
    far = np.array([40.0, 10.0, -5.0])
    sc = fields.sphere(0.5, far)
    p1, p2 = np.zeros(3), np.array([0.3, -0.2, 0.4])
    sol = fields.solve([tgt, sc], 0.2, K)
    C = sol.capacitance_matrix()
    q = C @ np.array([1e4, 2e4])
    F1, L1 = sol.force_torque(0, [1e4, 2e4], p1)
    F2, L2 = sol.force_torque(0, [1e4, 2e4], p2)
    coulomb = -K * q[0] * q[1] * far / np.linalg.norm(far) ** 3   # on the target
    np.testing.assert_allclose(F1, coulomb, rtol=2e-3 * 1, atol=2e-3 * np.linalg.norm(coulomb))
    np.testing.assert_allclose(F1, F2, rtol=1e-14)
    # L about p2 = L about p1 + (p1 - p2) x F.
    np.testing.assert_allclose(L2, L1 + np.cross(p1 - p2, F1), rtol=1e-9, atol=1e-12 * np.linalg.norm(F1))
    Fs, _ = sol.force_torque(1, [1e4, 2e4], p1)
    np.testing.assert_allclose(Fs, -F1, rtol=1e-10, atol=1e-14)
    # Mutual capacitance: symmetric, negative, and small at 41 m.
    assert C[0, 1] == pytest.approx(C[1, 0], rel=1e-10)
    assert C[0, 1] < 0


def test_interaction_bad_input() -> None:
    tgt, sc = fields.box((1, 1, 1)), fields.sphere(0.5, (5, 0, 0))
    with pytest.raises(ValueError, match="phi_T"):
        fields.interaction(tgt, sc, phi_T=float("nan"), phi_S=1.0)
    with pytest.raises(TypeError, match="servicer"):
        fields.interaction(tgt, "sphere", phi_T=1.0, phi_S=1.0)
    with pytest.raises(ValueError, match="overlap"):
        fields.interaction(tgt, fields.sphere(0.5, (0.6, 0, 0)), phi_T=1.0, phi_S=1.0, edge_length_m=0.3, levels=1)
    with pytest.raises(ValueError, match="edge_length_m"):
        fields.interaction(tgt, sc, 1.0, 1.0, edge_length_m=1e-4, levels=1)   # would not fit in memory
    with pytest.raises(ValueError, match="levels"):
        fields.interaction(tgt, sc, 1.0, 1.0, levels=0)
