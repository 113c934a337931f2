# SPDX-License-Identifier: BSD-3-Clause
"""Mass properties (eqs 5-6), Table 3, the MSM interaction against analytic two-sphere
results and the Coulomb limit (eqs 1-4), its argument checks, and the orbit optimizer."""

from __future__ import annotations

import numpy as np
import pytest

import touchless

KC = 8.99e9


def test_box_and_panel_eq5_eq6():
    bus = touchless.box_and_panel()
    assert bus.mass == pytest.approx(3000.0)
    np.testing.assert_allclose(bus.cm, [0, 0.238, 0.9775], atol=1e-12)
    eq5 = np.array([[21632.3, 0, 0], [0, 21183.5, -3407.57], [0, -3407.57, 4948.87]])
    np.testing.assert_allclose(bus.inertia, eq5, atol=0.05)
    edge = touchless.box_and_panel("x-edge")
    np.testing.assert_allclose(edge.cm, [0.5, 0.238, 0.9775], atol=1e-12)
    eq6 = np.array([[20132.3, 357.0, 1466.25], [357.0, 21183.5, -3407.57], [1466.25, -3407.57, 4948.87]])
    np.testing.assert_allclose(edge.inertia, eq6, atol=0.05)
    with pytest.raises(ValueError, match="offset_mass = 'z-edge'"):
        touchless.box_and_panel("z-edge")


def test_msm_model_table3_relative_to_cm():
    radii, pos = touchless.msm_model(3)
    np.testing.assert_array_equal(radii, [2.039490, 1.323119, 1.120085])
    np.testing.assert_allclose(pos[0], np.array([0, -0.008373, -0.166258]) - [0, 0.238, 0.9775], atol=1e-15)
    assert pos.shape == (3, 3)
    r1, p1 = touchless.msm_model(1, cm=[0, 0, 0])
    np.testing.assert_array_equal(p1, [[0, 0.626, 2.914]])
    assert r1.tolist() == [3.021]
    with pytest.raises(ValueError, match="n_spheres = 4"):
        touchless.msm_model(4)


def two_sphere_exact(R_S, R_T, d, phi_S, phi_T):
    """Closed-form 2x2 solution of k_c S q = phi (eqs 1-2) and the force (4a)."""
    S = np.array([[1 / R_S, 1 / d], [1 / d, 1 / R_T]])
    q = np.linalg.solve(KC * S, [phi_S, phi_T])
    return q, KC * q[0] * q[1] / d**2


@pytest.mark.parametrize("d", [6.0, 17.5, 100.0])
def test_two_spheres_against_closed_form(d):
    R_S, R_T, phi_S, phi_T = 2.0, 1.5, 20e3, -20e3
    rho = np.array([0.3, -0.2, 0.5])  # target sphere offset from the target CM
    direction = np.array([1.0, 2.0, 2.0]) / 3.0
    servicer = rho + d * direction
    m = touchless.msm_interaction([R_T], [rho], servicer, R_S, phi_S, phi_T, KC)
    q, F = two_sphere_exact(R_S, R_T, d, phi_S, phi_T)
    np.testing.assert_allclose(m.charges, q, rtol=1e-12)
    F_T = -F * direction  # opposite charges attract: the target is pulled toward the servicer
    np.testing.assert_allclose(m.force_target_B, F_T, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(m.force_servicer_B, -F_T, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(m.torque_target_B, np.cross(rho, F_T), rtol=1e-11, atol=1e-18)


def test_coulomb_limit():
    """Far apart, charges tend to phi R / k_c and the force to Coulomb's law."""
    R_S, R_T, phi_S, phi_T, d = 2.0, 1.0, 20e3, 15e3, 1e5
    m = touchless.msm_interaction([R_T], [[0, 0, 0]], [0, 0, d], R_S, phi_S, phi_T)
    q_S, q_T = phi_S * R_S / KC, phi_T * R_T / KC
    np.testing.assert_allclose(m.charges, [q_S, q_T], rtol=1e-4)
    np.testing.assert_allclose(m.force_target_B, [0, 0, -KC * q_S * q_T / d**2], rtol=1e-4)  # like charges repel


def test_box_and_panel_interaction_properties():
    radii, pos = touchless.msm_model(3)
    r = np.array([3.0, 17.0, 2.0])
    m = touchless.msm_interaction(radii, pos, r)
    np.testing.assert_allclose(m.force_servicer_B, -m.force_target_B, rtol=1e-15)
    # Decomposition (docs/model.md §2) reproduces the evaluated torque and force.
    phi_S, phi_T = 20e3, -20e3
    np.testing.assert_allclose(m.torque(phi_S, phi_T), m.torque_target_B, rtol=1e-12)
    L = phi_S**2 * m.L_SS + phi_S * phi_T * m.L_ST + phi_T**2 * m.L_TT
    np.testing.assert_allclose(L, m.torque_target_B, rtol=1e-12)
    m2 = touchless.msm_interaction(radii, pos, r, phi_S=-phi_S)
    np.testing.assert_allclose(m.torque(-phi_S, phi_T), m2.torque_target_B, rtol=1e-12)
    # Charges solve k_c S q = phi (eq 2).
    S = touchless.MsmInteraction(radii, pos).elastance(r)
    np.testing.assert_allclose(KC * S @ m.charges, [phi_S, phi_T, phi_T, phi_T], rtol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "error", "fragment"),
    [
        ({"target_radii": "abc"}, TypeError, "target_radii"),
        ({"target_radii": [1.0, True]}, ValueError, "target_positions_B: expected shape (2, 3)"),
        ({"target_radii": [[1.0]]}, ValueError, "target_radii: expected shape (n,)"),
        (
            {"target_radii": [], "target_positions_B": np.zeros((0, 3))},
            ValueError,
            "target_radii = []: need at least one sphere",
        ),
        # An empty model is the radii's fault, not the positions' shape (0, 3) against (0,).
        ({"target_radii": [], "target_positions_B": []}, ValueError, "target_radii = []: need at least one sphere"),
        ({"target_radii": [-1.0]}, ValueError, "target_radii[0] = -1: must be finite and > 0"),
        ({"target_radii": [np.nan]}, ValueError, "target_radii[0] = nan"),
        ({"target_radii": [1 + 2j]}, TypeError, "target_radii: expected real numbers"),
        ({"target_positions_B": [[0, 0]]}, ValueError, "target_positions_B: expected shape (1, 3), got (1, 2)"),
        ({"target_positions_B": [[0, 0, "x"]]}, TypeError, "target_positions_B"),
        ({"target_positions_B": [[0, 0, 0], [1]]}, ValueError, "target_positions_B"),
        ({"servicer_position_B": [0, 17.5]}, ValueError, "servicer_position_B: expected shape (3,)"),
        ({"servicer_position_B": [0, np.inf, 0]}, ValueError, "servicer_position_B"),
        ({"servicer_position_B": None}, TypeError, "servicer_position_B"),
        ({"servicer_radius": "2"}, TypeError, "servicer_radius"),
        ({"servicer_radius": 0.0}, ValueError, "servicer_radius = 0: must be finite and > 0"),
        ({"servicer_radius": True}, TypeError, "servicer_radius"),
        ({"phi_S": np.nan}, ValueError, "phi_S = nan"),
        ({"phi_T": [1.0]}, TypeError, "phi_T"),
        ({"k_c": -1.0}, ValueError, "k_c = -1: must be finite and > 0"),
        ({"servicer_position_B": [0, 2.0, 0]}, ValueError, "servicer_position_B = "),
    ],
)
def test_msm_interaction_bad_inputs(kwargs, error, fragment):
    args = {"target_radii": [1.0], "target_positions_B": [[0.0, 0.0, 0.0]], "servicer_position_B": [0, 17.5, 0]}
    args.update(kwargs)
    with pytest.raises(error) as info:
        touchless.msm_interaction(**args)
    assert fragment in str(info.value)


def test_overlap_message_names_argument():
    with pytest.raises(ValueError, match=r"servicer_position_B = .*overlaps target sphere 0"):
        touchless.msm_interaction([1.0], [[0, 0, 0]], [0, 2.5, 0])


def test_ill_conditioned_is_runtime_error():
    with pytest.raises(RuntimeError, match="ill-conditioned") as info:
        touchless.MsmInteraction([1.0], [[0, 0, 0]], 2.0, rcond_min=0.9).evaluate([0, 3.2, 0], 1.0, 1.0)
    assert not isinstance(info.value, ValueError)


def test_optimize_orbit():
    w = np.radians([0.9, 1.7, -0.6])
    o = touchless.optimize_orbit(w, starts=4)
    assert o.X_r.shape == (6,)
    assert np.all(o.X_r >= 0) and np.all(o.X_r <= 100)
    assert o.min_separation >= 17.5 - 1e-9
    assert np.isfinite(o.J)
    H = touchless.box_and_panel().inertia @ w
    settings = touchless.optimizer_settings(starts=4)
    assert touchless.orbit_reward(o.X_r, H, touchless.MEAN_MOTION_GEO, settings) == pytest.approx(o.J)
    # Same answer from the scenario form, and lead-follower is worse for this flat cone.
    o2 = touchless.optimize_orbit(touchless.scenario("fig8", optimizer={"starts": 4}))
    np.testing.assert_array_equal(o2.X_r, o.X_r)
    lf = touchless.orbit_reward([0, 0, 0, 17.5, 0, 0], H, touchless.MEAN_MOTION_GEO, settings)
    assert lf <= o.J


@pytest.mark.parametrize(
    ("kwargs", "error", "fragment"),
    [
        ({"omega0_BN_B": [0.01, 0.02]}, ValueError, "omega0_BN_B: expected shape (3,)"),
        ({"omega0_BN_B": "fast"}, TypeError, "omega0_BN_B"),
        ({"r_star": -1.0}, ValueError, "r_star = -1: must be finite and > 0"),
        ({"offset_mass": "nowhere"}, ValueError, "offset_mass = 'nowhere'"),
        ({"starts": 0}, ValueError, "starts = 0: must be >= 1"),
        ({"omega0_BN_B": [0, 0, 0]}, ValueError, "H_N.norm = 0"),
    ],
)
def test_optimize_orbit_bad_inputs(kwargs, error, fragment):
    args = {"omega0_BN_B": [0.01, 0.02, 0.0]}
    args.update(kwargs)
    with pytest.raises(error) as info:
        touchless.optimize_orbit(**args)
    assert fragment in str(info.value)
