# SPDX-License-Identifier: BSD-3-Clause
"""MSM fitting and the fast target response (touchless.fields.fit / .response)."""

from __future__ import annotations

import math

import numpy as np
import pytest

fields = pytest.importorskip("touchless.fields", reason="the fields extra (bempp-cl) is part of the test install")
from touchless.fields import fit  # noqa: E402
from touchless.fields.response import TargetResponse  # noqa: E402

K = 8.99e9
CM = np.array([0.0, 0.238, 0.9775])


def _msm_dataset(model: dict, positions: np.ndarray, about: np.ndarray) -> fit.Dataset:
    """A dataset whose 'truth' is an MSM model itself (for fitting tests)."""
    n = positions.shape[0]
    ds = fit.Dataset(positions, about, np.zeros((n, 3, 3)), np.zeros((n, 3, 3)), np.zeros((n, 2, 2)), 2.0, K, 0, 0.0, 0.0)
    F, L = fit.msm_decomposition(model, ds)
    ds.F, ds.L = F, L
    return ds


def test_volume_fit_recovers_a_known_sphere_model() -> None:
    truth = {"radius_m": np.array([2.1, 1.4]), "position_O_m": np.array([[0.0, 0.1, 0.2], [0.0, 1.5, 7.9]])}
    pos = fit.sample_positions(30, 12.0, 30.0, CM, seed=3)
    ds = _msm_dataset(truth, pos, CM)
    start = {"radius_m": np.array([1.8, 1.0]), "position_O_m": np.array([[0.0, 0.4, 0.8], [0.0, 1.2, 7.0]])}
    m = fit.fit_volume(2, ds, start=start, capacitance_F=fit.self_capacitance(truth, K))
    np.testing.assert_allclose(m["radius_m"], truth["radius_m"], rtol=1e-6)
    np.testing.assert_allclose(m["position_O_m"], truth["position_O_m"], atol=1e-5)
    err = fit.summarize(fit.msm_errors(m, ds))
    assert err["vecF_max"] < 1e-7 and err["vecL_max"] < 1e-6


def test_msm_errors_see_a_wrong_model() -> None:
    truth = {"radius_m": np.array([2.0]), "position_O_m": np.array([[0.0, 0.5, 2.0]])}
    pos = fit.sample_positions(10, 15.0, 30.0, CM, seed=4)
    ds = _msm_dataset(truth, pos, CM)
    assert fit.summarize(fit.msm_errors(truth, ds))["dF_max"] < 1e-12
    bigger = {"radius_m": np.array([2.02]), "position_O_m": truth["position_O_m"]}  # 1 % more charge per volt
    e = fit.summarize(fit.msm_errors(bigger, ds))
    assert 0.005 < e["dF_median"] < 0.05


def test_self_capacitance_of_one_sphere_and_of_two_far_apart() -> None:
    one = {"radius_m": [1.5], "position_O_m": [[0, 0, 0]]}
    assert fit.self_capacitance(one, K) == pytest.approx(1.5 / K, rel=1e-14)
    two = {"radius_m": [1.0, 1.0], "position_O_m": [[0, 0, 0], [1e6, 0, 0]]}
    assert fit.self_capacitance(two, K) == pytest.approx(2.0 / K, rel=1e-5)


def test_surface_msm_matches_the_capacitance_and_sits_on_the_surface() -> None:
    tgt = fields.box((3.0, 3.0, 3.0))
    C = 2.2e-10
    m = fit.surface_msm(tgt, 60, C, K)
    assert fit.self_capacitance(m, K) == pytest.approx(C, rel=1e-10)
    p = np.asarray(m["position_O_m"])
    assert np.allclose(np.abs(p).max(axis=1), 1.5)   # every centre on a face of the cube
    assert len({tuple(x) for x in p.round(9)}) == 60
    with pytest.raises(ValueError, match="n = 1"):
        fit.surface_msm(tgt, 1, C, K)


def test_fast_response_matches_the_full_solve() -> None:
    # The fast path (factored self blocks, regular coupling, block-preconditioned CG)
    # against bempp's assembly of the whole two-body system, same meshes.
    tgt = fields.box((2.0, 2.0, 4.0))
    h = 0.5
    R = TargetResponse(tgt, 1.0, h, about_B_m=(0.1, 0.0, 0.3), k_c=K, calibrate_servicer=False)
    p = np.array([7.0, 3.0, -2.0])
    d = R.evaluate(p)
    sol = fields.solve([tgt, fields.sphere(1.0, p)], h, K)
    for phi_S, phi_T in ((2e4, -2e4), (-2e4, -2e4), (5e3, 1e4)):
        F, L = sol.force_torque(0, [phi_T, phi_S], np.array([0.1, 0.0, 0.3]))
        np.testing.assert_allclose(d.force_target(phi_S, phi_T), F, rtol=1e-7, atol=1e-9 * np.linalg.norm(F))
        np.testing.assert_allclose(d.torque_target(phi_S, phi_T), L, rtol=1e-6, atol=1e-8 * np.linalg.norm(L))
    C = sol.capacitance_matrix()  # target first; Decomposition.C is servicer first
    np.testing.assert_allclose(d.C, C[::-1, ::-1], rtol=1e-7)
    assert d.iterations < 20
    with pytest.raises(ValueError, match="r_S_B_m"):
        R.evaluate([1.5, 0.0, 0.0])   # the servicer would touch the box


def test_sample_positions_keep_clear_of_the_target() -> None:
    tgt = fields.box_and_panel()
    pos = fit.sample_positions(200, 10.0, 30.0, CM, seed=5, target=tgt)
    d = np.linalg.norm(pos - CM, axis=1)
    assert d.min() >= 10.0 - 1e-9 and d.max() <= 30.0 + 1e-9
    verts = tgt.mesh(0.5).vertices
    gap = np.array([np.linalg.norm(verts - p, axis=1).min() for p in pos]) - 2.0
    assert gap.min() >= 1.0
    # Directions cover the sphere: every octant is sampled.
    octant = (pos - CM > 0) @ np.array([1, 2, 4])
    assert set(octant.tolist()) == set(range(8))
    assert math.isclose(float(np.mean(d)), 20.0, abs_tol=2.0)


def test_calibrated_servicer_removes_its_mesh_dependence() -> None:
    # Servicer meshes of 0.5 and 0.25 m: the calibrated polyhedron gives the same force to
    # 1e-4, the plain inscribed one differs by its O(h^2) capacitance error.
    tgt = fields.box((2.0, 2.0, 4.0))
    p = np.array([6.0, 2.0, 1.0])
    F = {}
    for cal in (True, False):
        for hs in (0.5, 0.25):
            R = TargetResponse(tgt, 1.0, 0.5, k_c=K, servicer_edge_length_m=hs, calibrate_servicer=cal)
            F[cal, hs] = np.linalg.norm(R.evaluate(p).force_target(2e4, -2e4))
            if cal:
                u = np.linalg.solve(R.A_SS, R.mesh_S0.areas)
                assert float(u @ R.mesh_S0.areas) == pytest.approx(4 * math.pi * 1.0, rel=1e-12)
    assert abs(F[True, 0.5] / F[True, 0.25] - 1) < 1e-4
    assert abs(F[False, 0.5] / F[False, 0.25] - 1) > 1e-3


# --- Graded surface MSM against the recorded BEM datasets of the fidelity study ---------
# tests/python/reference/bem-<target>-{fit,check}.npz: the study's extrapolated BEM datasets
# (80 servicer positions each, 10-30 m, levels 0.56/0.4/0.28 m; `touchless study fidelity`
# computes them in ~45 min), recorded with fit.Dataset.save.
REF = __import__("pathlib").Path(__file__).parent / "reference"
BEM_C_F = {"box-and-panel": 3.302577064640472e-10, "cylinder": 3.1821697741289374e-10}


def _band_errors(model: dict, ds: fit.Dataset, servicer_spheres: int) -> dict:
    e = fit.msm_errors(model, ds, servicer_spheres=servicer_spheres)
    s = (e["r"] >= 15.0) & (e["r"] <= 30.0)
    return {k: (float(np.median(e[k][s])), float(e[k][s].max())) for k in ("dF", "dL")}


def test_convex_edges_leave_out_the_reentrant_edge() -> None:
    a, b = fit.convex_edges(fields.box_and_panel().mesh(0.5))
    mid = 0.5 * (a + b)
    # The bus (3 m cube about O) and the panel (x 3 m, y 0.2 m, z 8.5 m on the bus top,
    # flush with +y): the panel's -y face meets the bus top along y = 1.3, z = 1.5, a re-entrant edge.
    assert not np.any((np.abs(mid[:, 1] - 1.3) < 1e-9) & (np.abs(mid[:, 2] - 1.5) < 1e-9))
    # Every corner of the bus bottom is on a convex edge.
    for x in (-1.5, 1.5):
        for y in (-1.5, 1.5):
            assert fit.distance_to_segments(np.array([[x, y, -1.5]]), a, b)[0] < 1e-12
    # A face centre is far from every edge; the cylinder's rims are its only convex edges.
    assert fit.distance_to_segments(np.array([[0.0, -1.5, 0.0]]), a, b)[0] == pytest.approx(1.5)
    ca, cb = fit.convex_edges(fields.cylinder(1.5, 9.0).mesh(0.5))
    assert np.allclose(np.abs(0.5 * (ca + cb))[:, 2], 4.5)


@pytest.mark.parametrize("target", ["box-and-panel", "cylinder"])
@pytest.mark.parametrize("n", [200, 400])
def test_shipped_graded_surface_models_meet_the_targets_on_the_bem_check_set(target: str, n: int) -> None:
    from touchless import models

    m = models.load_model(f"{target}-gsmsm-{n}")
    assert np.size(m["radius_m"]) == n
    assert fit.self_capacitance(m) == pytest.approx(BEM_C_F[target], rel=1e-9)
    ds = fit.Dataset.load(REF / f"bem-{target}-check.npz")
    # Targets for a surface model of >= 200 spheres over 15-30 m (both potential signs):
    # |F| within 0.3 % median and 1 % worst, |L| within 1 % and 3 %, with the servicer that
    # polarises (32 spheres) and with the paper's one-sphere servicer.
    for ns in (32, 1):
        e = _band_errors(m, ds, ns)
        assert e["dF"][0] < 0.003 and e["dF"][1] < 0.01, (ns, e)
        assert e["dL"][0] < 0.01 and e["dL"][1] < 0.03, (ns, e)
    # The equal-sphere surface model of the same size misses the worst torque by far.
    eq = models.load_model(f"{target}-smsm-{n}")
    assert _band_errors(eq, ds, 32)["dL"][1] > 2 * _band_errors(m, ds, 32)["dL"][1]


@pytest.mark.slow
def test_graded_surface_msm_rebuilds_the_shipped_model_from_the_fit_set() -> None:
    from touchless import models

    ds = fit.Dataset.load(REF / "bem-box-and-panel-fit.npz")
    m = fit.graded_surface_msm(fields.box_and_panel(), 200, BEM_C_F["box-and-panel"], ds)
    shipped = models.load_model("box-and-panel-gsmsm-200")
    np.testing.assert_allclose(m["position_O_m"], shipped["position_O_m"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(m["radius_m"], shipped["radius_m"], rtol=1e-6)
    # Denser toward the edges: the spheres near an edge stand for less area than those mid-face.
    a, b = fit.convex_edges(fields.box_and_panel().mesh(0.5))
    d = fit.distance_to_segments(np.asarray(m["position_O_m"]), a, b)
    r = np.asarray(m["radius_m"])
    assert np.median(r[d < 0.2]) < np.median(r[d > 0.8])
    with pytest.raises(ValueError, match="n = 1"):
        fit.graded_surface_msm(fields.box_and_panel(), 1, BEM_C_F["box-and-panel"], ds)
    with pytest.raises(ValueError, match="band_m"):
        fit.graded_surface_msm(fields.box_and_panel(), 50, BEM_C_F["box-and-panel"], ds, band_m=(40.0, 50.0))
    with pytest.raises(ValueError, match="not a BEM dataset"):
        fit.Dataset.load(REF / "charging_bsk.json")
