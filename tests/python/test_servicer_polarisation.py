# SPDX-License-Identifier: BSD-3-Clause
"""A servicer of several spheres polarises: checked against the exact two-sphere image series
(touchless.fields.twosphere, independent of MSM), and in the engine."""

from __future__ import annotations

import numpy as np
import pytest

import touchless
from touchless import _core
from touchless.fields.twosphere import two_sphere_force

K_C = 8.99e9


def _force_along_axis(n: int, d: float, phi_1: float, phi_2: float) -> float:
    """MSM force on sphere 2 (R = 2 m at z = d) from sphere 1 (R = 3 m at 0), each as n
    surface spheres (n = 1: MSM's single spheres)."""
    r1, p1 = _core.servicer_surface_model(3.0, n)
    r2, p2 = _core.servicer_surface_model(2.0, n)
    system = _core.MsmSystem(r1, p1, r2, p2, K_C)
    e = system.evaluate([0.0, 0.0, d], phi_2, phi_1)  # servicer = sphere 2
    return float(e.force_servicer_B[2])


@pytest.mark.parametrize("n", [2, 12, 32, 100])
def test_surface_model_has_the_sphere_capacitance(n):
    r, p = _core.servicer_surface_model(2.0, n)
    assert r.shape == (n,) and p.shape == (n, 3)
    assert np.allclose(np.linalg.norm(p, axis=1), 2.0, rtol=1e-14)
    S = np.where(np.eye(n, dtype=bool), 1.0 / r[:, None],
                 1.0 / np.maximum(np.linalg.norm(p[:, None] - p[None], axis=2), 1e-300))
    C_k = np.linalg.solve(S, np.ones(n)).sum()  # C k_c [m]: independent formula
    assert C_k == pytest.approx(2.0, rel=1e-12)


@pytest.mark.parametrize("phis", [(-20e3, 20e3), (-20e3, -20e3)])
def test_polarisable_spheres_match_the_image_series(phis):
    """One sphere each (the paper's MSM) is off by ~2 % at 15 m; 32 surface spheres each
    bring it under 0.15 %, and under 0.05 % at 20-30 m."""
    errs = {}
    for n in (1, 32):
        errs[n] = [abs(_force_along_axis(n, d, *phis) / two_sphere_force(3.0, 2.0, d, *phis, k_c=K_C) - 1)
                   for d in (15.0, 20.0, 30.0)]
    assert errs[1][0] > 0.015            # the floor the one-sphere servicer cannot remove
    assert errs[32][0] < 0.0015
    assert max(errs[32][1:]) < 0.0005
    assert all(a < b for a, b in zip(errs[32], errs[1]))


def test_msm_system_with_one_sphere_equals_msm_interaction():
    radii, pos = touchless.msm_model(3)
    a = _core.MsmInteraction(radii, pos, 2.0, K_C).evaluate([1.0, 17.0, -2.0], 20e3, -20e3)
    b = _core.MsmSystem(radii, pos, [2.0], [[0.0, 0.0, 0.0]], K_C).evaluate([1.0, 17.0, -2.0], 20e3, -20e3)
    assert np.allclose(a.force_target_B, b.force_target_B, rtol=1e-12, atol=0)
    assert np.allclose(a.torque_target_B, b.torque_target_B, rtol=1e-12, atol=0)


def test_engine_truth_with_a_polarisable_servicer():
    """servicer_spheres changes the truth only: the run differs slightly from the one-sphere
    run (polarisation, ~1e-3 of the torque at 17.5 m), momentum bookkeeping is the same."""
    base = touchless.scenario("fig8-lf", hours=0.5)
    r1 = touchless.run(base, progress=False)
    r32 = touchless.run(touchless.scenario("fig8-lf", hours=0.5, servicer_spheres=32), progress=False)
    assert r32.completed and r1.completed
    dT = abs(r32.T[-1] - r1.T[-1]) / abs(r1.T[0] - r1.T[-1])
    assert 1e-6 < dT < 0.05
    for bad in (0, 401):
        with pytest.raises(ValueError, match="servicer_spheres"):
            touchless.scenario("fig8", servicer_spheres=bad)
