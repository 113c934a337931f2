# SPDX-License-Identifier: BSD-3-Clause
"""The tumble Monte Carlo and the guidance tools (touchless.studies.tumbles, touchless.guidance;
docs/model.md §10): the statistics, the reach map against a direct evaluation, the planner's
constraint, the re-planned run's frames, and the study end to end at a small size."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import touchless
from touchless import guidance
from touchless.studies.tumbles import tumble_metrics, tumbles, wilson_interval


def test_wilson_interval_matches_the_formula_and_its_limits():
    lo, hi = wilson_interval(0, 40)
    assert lo == 0.0 and 0.08 < hi < 0.09  # the rule of three's neighbour: 3.84 / (40 + 3.84)
    assert hi == pytest.approx(1.959963984540054**2 / (40 + 1.959963984540054**2))
    lo, hi = wilson_interval(20, 40)
    assert lo == pytest.approx(1 - hi)
    assert lo < 0.5 < hi
    assert wilson_interval(40, 40)[1] == 1.0


def test_dcm_and_quaternion_round_trip_match_the_engine():
    s = touchless.scenario("fig8", hours=0.5)
    r = touchless.run(s, progress=False)
    inertia = np.asarray(s.mass_properties().inertia_cm_B_kg_m2)
    C = guidance.dcm_BN(r.quat_BN[-1])
    assert np.allclose(C.T @ inertia @ r.omega_BN_B[-1], r.H_N[-1], rtol=1e-9)
    q = np.asarray(r.quat_BN[-1]) / np.linalg.norm(r.quat_BN[-1])
    assert np.allclose(touchless._core.quat_from_dcm(guidance.dcm_BN(q)), q * np.sign(q[0]), atol=1e-12)


def test_reach_map_is_the_mean_greedy_rate_of_the_control_model():
    s = touchless.scenario("fig8")
    u = np.array([[0.0, 1.0, 0.0]])
    R = guidance.reach_map(s, u, [17.5], window_s=60.0, samples=1)
    # samples = 1: the initial attitude (B = N) only, so the servicer is at 17.5 u in B.
    it = guidance.control_interaction(s)
    e = it.evaluate(17.5 * u[0], s.phi_max_V, s.phi_T_V)
    w = np.asarray(s.omega0_BN_B_rad_s)
    phi = s.phi_max_V
    expected = -w @ (phi**2 * np.asarray(e.L_SS) + s.phi_T_V**2 * np.asarray(e.L_TT)) + phi * abs(s.phi_T_V) * abs(
        w @ np.asarray(e.L_ST)
    )
    assert R.shape == (1, 1)
    assert R[0, 0] == pytest.approx(expected, rel=1e-12)
    with pytest.raises(ValueError, match="distances_m"):
        guidance.reach_map(s, u, [-1.0])


def test_axis_authority_shows_the_minor_axis_starved():
    a = guidance.axis_authority(touchless.scenario("fig8"), 17.5, directions=200)
    # The panel's long axis (minor principal axis) has under 5 % of the others' authority.
    assert a["max_N_m"][0] < 0.05 * min(a["max_N_m"][1:])
    assert a["principal_kg_m2"][0] < a["principal_kg_m2"][1] <= a["principal_kg_m2"][2]


def _orbit_min_m(X, n, t0, samples=20000):
    """[m] min |r_H| over one period from t0 of the natural orbit X (eq 12, written out here)."""
    A1, A2, xo, yo, B1, B2 = X
    t = t0 + np.linspace(0.0, 2 * np.pi / n, samples)
    c, s = np.cos(n * t), np.sin(n * t)
    r = np.stack([A1 * c - A2 * s + xo, -2 * A1 * s - 2 * A2 * c - 1.5 * n * t * xo + yo, B1 * c - B2 * s])
    return float(np.linalg.norm(r, axis=0).min())


def test_replanned_orbit_starts_drift_free_at_the_approach_distance():
    """Guidance 'replan' at t = 0: the natural orbit of the largest mean reach, drift-free,
    scaled so that it comes no closer than 1.02 x the keep-out; the run starts on it."""
    s = touchless.scenario("fig8", hours=1, guidance="replan", replan_h=6)
    assert s.keep_out_distance_m() == pytest.approx(12.5, abs=1e-2)
    r = touchless.run(s, progress=False)
    assert r.completed, r.error
    X = np.asarray(r.X_r)
    n = s.mean_motion_rad_s
    assert X[2] == 0.0  # x_off: no along-track drift
    # The planner scales on 72 samples; the dense minimum is at most a sliver below.
    assert _orbit_min_m(X, n, 0.0) == pytest.approx(1.02 * s.keep_out_distance_m(), rel=2e-3)
    assert _orbit_min_m(X, n, 0.0) >= s.keep_out_distance_m()
    assert np.allclose(r.r_H[0], [X[0] + X[2], -2 * X[1] + X[3], X[4]], atol=1e-12)  # on the orbit at t = 0
    assert r.stats["replans"] == 1 and r.stats["impulse_dv_m_s"] == 0.0
    # Reproducible: the planner's random stream is seeded.
    r2 = touchless.run(s, progress=False)
    assert np.array_equal(np.asarray(r2.X_r), X) and np.array_equal(r2.T, r.T)


def test_replanned_orbit_impulses_are_passively_safe_and_counted():
    """Every re-plan is one impulse onto a natural orbit through the servicer's position that
    never enters the keep-out; its Delta-V is in dV and in stats['impulse_dv_m_s']."""
    s = touchless.scenario("fig8", hours=18, guidance="replan", replan_h=6)
    r = touchless.run(s, progress=False)
    assert r.completed, r.error
    n, keep = s.mean_motion_rad_s, s.keep_out_distance_m()
    assert r.stats["replans"] == 3  # t = 0, 6 h, 12 h (none at the final time)
    assert r.stats["min_separation_m"] >= keep
    dv = np.asarray(r.dV)
    jumps = []
    for h in (6, 12):
        k = int(np.searchsorted(r.t, h * 3600.0))
        assert r.t[k] == h * 3600.0
        # The orbit flown after the impulse, from the sample's state (the LROE of r_H, v_H at t).
        X = np.asarray(r.X)[k]
        assert abs(X[2]) < 1e-9 * np.linalg.norm(X)  # drift-free
        assert _orbit_min_m(X, n, r.t[k]) >= keep
        jumps.append(dv[k] - dv[k - 1])
    assert sum(jumps) >= r.stats["impulse_dv_m_s"] > 0
    assert dv[-1] >= r.stats["impulse_dv_m_s"]
    assert np.all(np.diff(dv) >= 0)
    with pytest.raises(ValueError, match="guidance"):
        touchless.scenario("fig8", guidance="replan", relative_motion="fixed-inertial")
    with pytest.raises(ValueError, match="guidance"):
        touchless.scenario("fig8", guidance="replan-ish")


def test_tumbles_study_end_to_end(tmp_path):
    summary = tumbles(tmp_path, n=3, hours=6, guidances=("paper", "paper-hysteresis", "vp"), workers=2, progress=False)
    assert (tmp_path / "tumbles_success.png").stat().st_size > 0
    assert (tmp_path / "tumbles_axes.png").stat().st_size > 0
    saved = json.loads((tmp_path / "tumbles_summary.json").read_text())
    assert saved["n"] == 3 and saved["seed"] == 19
    for name in ("paper", "paper-hysteresis", "vp"):
        res = summary["results"][name]
        assert res["runs"] == 3 and res["failed_runs"] == 0
        assert 0 <= res["success_1e-2_6h"]["wilson95"][0] <= res["success_1e-2_6h"]["wilson95"][1] <= 1
    # The same states for every guidance (one seed): the sampled tumbles agree row by row.
    import pandas as pd

    runs = pd.read_csv(tmp_path / "tumbles_runs.csv")
    a = runs[runs.guidance == "paper"]["omega0_BN_B_rad_s_x"].to_numpy()
    b = runs[runs.guidance == "vp"]["omega0_BN_B_rad_s_x"].to_numpy()
    assert np.array_equal(a, b)
    assert np.allclose(np.degrees(np.linalg.norm(runs[[f"omega0_BN_B_rad_s_{c}" for c in "xyz"]], axis=1)), 2.0)
    with pytest.raises(ValueError, match="guidances"):
        tumbles(tmp_path, n=1, hours=1, guidances=("nope",))


def test_tumble_metrics_read_the_result():
    r = touchless.run(touchless.scenario("fig8", hours=30), progress=False)
    m = tumble_metrics(r)
    assert m["T_24h"] == pytest.approx(float(np.interp(24.0, r.hours, r.T / r.T[0])))
    assert math.isnan(m["T_120h"])
    assert m["min_separation_m"] == pytest.approx(17.5, rel=1e-6)
    assert np.linalg.norm([m["spin_axis_x"], m["spin_axis_y"], m["spin_axis_z"]]) == pytest.approx(1.0)
    assert "target_delta_a_m" not in m  # without the target's orbit block
    # With it: the target's Delta-a read off the result, and the Delta-V equivalent n Delta-a / 2.
    ro = touchless.run(touchless.scenario("fig8", hours=30, target_orbit=True), progress=False)
    mo = tumble_metrics(ro)
    assert mo["target_delta_a_m"] == ro.target_delta_a[-1] != 0.0
    assert math.isnan(mo["target_delta_a_to_1e-2_m"])  # fig8 does not reach 1e-2 in 30 h
    assert mo["T_24h"] == m["T_24h"]  # the block only observes


def test_minor_axis_part_and_the_inertia_ratio():
    s = touchless.scenario("fig8")
    inertia = np.asarray(s.mass_properties().inertia_cm_B_kg_m2)
    lam, V = np.linalg.eigh(inertia)
    w = 0.02 * V[:, 0] + 0.003 * V[:, 2]
    assert np.allclose(guidance.minor_axis_part(s, w), 0.02 * V[:, 0], atol=1e-15)
    assert guidance.dynamic_inertia_ratio(s, V[:, 0]) == pytest.approx(1.0)
    assert guidance.dynamic_inertia_ratio(s, V[:, 2]) == pytest.approx(lam[2] / lam[0])


def test_held_guidance_keeps_the_keep_out_and_counts_its_thrust():
    s = touchless.scenario("fig8", hours=16, potential_law="minor-axis-energy", guidance="hold", replan_h=8,
                           hold_distance_m=12.75, hold_slew_h=3)
    r = touchless.run(s, progress=False)
    assert r.completed, r.error
    assert r.stats["replans"] == 2  # t = 0 and 8 h
    # The hold point changes once, at the sample after 8 h, and has the hold distance.
    changed = np.flatnonzero(np.linalg.norm(np.diff(r.hold_N, axis=0), axis=1) > 0)
    assert changed.size <= 1 and all(r.t[i] == 8 * 3600 for i in changed)
    assert np.allclose(np.linalg.norm(r.hold_N, axis=1), 12.75)
    assert r.stats["min_separation_m"] >= s.keep_out_distance_m()
    assert r.stats["min_separation_m"] == pytest.approx(12.75, rel=1e-3)  # the slew from 17.5 m ends on the sphere
    assert r.dV[-1] > r.dV[len(r.dV) // 2] > 0
    assert r.T[-1] < r.T[0]
    with pytest.raises(ValueError, match="replan_h"):
        touchless.scenario(s, replan_h=0.0)


def test_held_guidance_saves_loads_and_runs_from_a_file(tmp_path):
    """The held guidance is a scenario field: a TOML file selects it, `touchless run` runs it,
    and its Result (hold_N included) saves to HDF5 and loads back."""
    import subprocess
    import sys

    f = tmp_path / "held.toml"
    f.write_text('preset = "fig8-lf"\nhours = 2.0\nguidance = "hold"\nreplan_h = 1.0\nhold_slew_h = 0.5\n')
    out = subprocess.run([sys.executable, "-m", "touchless", "run", str(f), "--out", str(tmp_path / "o"),
                          "--no-progress"], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    saved = sorted((tmp_path / "o").glob("*.h5"))
    assert saved, list((tmp_path / "o").iterdir())
    r = touchless.load(saved[0])
    assert r.scenario.guidance == "hold" and r.stats["replans"] == 2
    assert np.allclose(np.linalg.norm(r.hold_N, axis=1), 1.02 * r.scenario.keep_out_distance_m())


@pytest.mark.parametrize("name", ["hold", "hold-dwell", "hold-15", "hold-stall", "axis-law", "replan"])
def test_the_study_guidances_are_valid_settings(name):
    from touchless.studies.tumbles import GUIDANCES

    touchless.scenario("fig8", **GUIDANCES[name])  # raises ValueError if a field or value is wrong


def test_study_from_the_command_line(tmp_path):
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "touchless", "study", "tumbles", "--out", str(tmp_path), "--n", "2", "--hours", "3",
         "--guidances", "paper,hold", "--omega-deg-s", "1", "--seed", "5", "--no-progress"],
        capture_output=True, text=True, timeout=600,
    )
    assert out.returncode == 0, out.stderr
    summary = json.loads((tmp_path / "tumbles_summary.json").read_text())
    assert summary["seed"] == 5 and summary["omega_deg_s"] == 1.0
    assert set(summary["results"]) == {"paper", "hold"}
    bad = subprocess.run([sys.executable, "-m", "touchless", "study", "cone", "--out", str(tmp_path), "--seed", "1"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode != 0 and "tumbles and removal studies" in bad.stderr


def test_a_minor_axis_spin_drains_held_at_the_reach_maximum_and_not_on_the_papers_orbit():
    """The stall of docs/model.md §10.1 and its remedy (§10.5): from a pure spin about the
    panel's long axis at 1 deg/s, 24 h on the paper's orbit barely move T; held at the
    direction of the largest reach with the minor-axis law, T falls several times more."""
    base = touchless.scenario("fig8")
    e1 = np.linalg.eigh(np.asarray(base.mass_properties().inertia_cm_B_kg_m2))[1][:, 0]
    s = touchless.scenario("fig8", hours=24, omega0_BN_B_rad_s=(math.radians(1.0) * e1).tolist())
    paper = touchless.run(s, progress=False)
    held = touchless.run(touchless.scenario(s, potential_law="minor-axis-energy", guidance="hold", replan_h=4,
                                            hold_distance_m=12.75, hold_stall_ratio=2.0, hold_slew_h=3), progress=False)
    drop_paper = 1 - paper.T[-1] / paper.T[0]
    drop_held = 1 - held.T[-1] / held.T[0]
    assert drop_paper < 0.05
    assert drop_held > 5 * drop_paper
    assert held.stats["min_separation_m"] >= s.keep_out_distance_m()


@pytest.mark.parametrize("name", ["realistic", "field-accurate"])
def test_the_study_configurations_are_valid_settings(name, tmp_path, monkeypatch):
    # The field-accurate truth's table takes minutes to build: here its model is swapped for
    # Table 3's on a coarse grid, so that every other field is checked as the study sets it.
    from touchless.studies.tumbles import CONFIGURATIONS

    monkeypatch.setenv("TOUCHLESS_CACHE_DIR", str(tmp_path))
    fields = dict(CONFIGURATIONS[name])
    if str(fields.get("truth_model", "")).startswith("tabulated:"):
        assert fields["truth_model"] == "tabulated:box-and-panel-gsmsm-400" and fields["servicer_spheres"] == 32
        fields["truth_model"] = "tabulated:table3-3;n_face=8;n_radial=6;r_min_m=13"
    s = touchless.scenario("fig8", **fields)
    assert s.charging and s.sensing_gm_std == 0.05


def test_charging_options_belong_to_the_charging_study(tmp_path):
    import subprocess
    import sys

    bad = subprocess.run([sys.executable, "-m", "touchless", "study", "tumbles", "--out", str(tmp_path), "--truth",
                          "table3-3"], capture_output=True, text=True, timeout=120)
    assert bad.returncode != 0 and "charging study" in bad.stderr


def test_torque_authority_bounds_the_torque_beyond_the_keep_out():
    """No servicer position at or beyond the keep-out and no potential |phi_S| <= phi_max gives
    a larger |L_T| than torque_authority: checked at random points the grid did not sample."""
    s = touchless.scenario("fig8")
    L_max = guidance.torque_authority(s, directions=1500)
    it = guidance.truth_interaction(s)
    rng = np.random.default_rng(30)
    d_k = s.keep_out_distance_m()
    worst = 0.0
    for _ in range(3000):
        u = rng.normal(size=3)
        r = d_k * rng.uniform(1.0, 1.3) * u / np.linalg.norm(u)
        phi_S = rng.uniform(-1, 1) * s.phi_max_V
        worst = max(worst, float(np.linalg.norm(it.evaluate(r, phi_S, s.phi_T_V).torque(phi_S, s.phi_T_V))))
    assert worst <= L_max
    # At the keep-out and at the ends phi_S = +-phi_max, random directions come within the
    # grid's 5 % margin and its gaps of it: the bound is not loose by more than that.
    ends = 0.0
    for _ in range(1500):
        u = rng.normal(size=3)
        e = it.evaluate(d_k * u / np.linalg.norm(u), s.phi_max_V, s.phi_T_V)
        ends = max(ends, *(float(np.linalg.norm(e.torque(p, s.phi_T_V))) for p in (s.phi_max_V, -s.phi_max_V)))
    assert 0.85 * L_max <= ends <= L_max
    # A pure minor-axis spin: the energy form of the bound, (1 - sqrt(level)) I_1 omega / L_max.
    lam, V = np.linalg.eigh(np.asarray(s.mass_properties().inertia_cm_B_kg_m2))
    w = math.radians(2.0) * V[:, 0]
    t = guidance.detumble_time_bound_h(s, w, L_max)
    assert t * 3600 == pytest.approx(max(0.9 * lam[0] * math.radians(2.0),
                                         lam[0] * math.radians(2.0) - math.sqrt(0.01 * lam[0] * lam[2]) * math.radians(2.0))
                                     / L_max, rel=1e-12)
    with pytest.raises(ValueError, match="level"):
        guidance.detumble_time_bound_h(s, w, L_max, level=1.0)
    with pytest.raises(ValueError, match="L_max_N_m"):
        guidance.detumble_time_bound_h(s, w, 0.0)
    with pytest.raises(ValueError, match="servicer_spheres"):
        guidance.torque_authority(touchless.scenario("fig8", servicer_spheres=32))


def test_hold_barrier_fields_are_refused_out_of_range():
    with pytest.raises(ValueError, match="hold_barrier_n"):
        touchless.scenario("fig8", hold_barrier_n=5.0)
    with pytest.raises(ValueError, match="hold_barrier_band_m"):
        touchless.scenario("fig8", hold_barrier_band_m=-1.0)
    assert touchless.scenario("fig8").hold_barrier_n == 1000.0  # on by default
