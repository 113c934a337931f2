# SPDX-License-Identifier: BSD-3-Clause
"""The electrostatic tractor (touchless.tractor, docs/tractor.md).

Against the reference simulator (tests/python/reference/tractor_bsk.json, made by
make_tractor_reference.py with bsk 2.12.1): its etSphericalControl case by case, its unit test's
published values, and its reorbit scenario at converged steps. Against analytic results: Gauss's
da/dt, the formation's steady thrust, the orbit energy and the work done, point-mass relative
gravity in extended precision. And the engine law where the reference law is weak.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import touchless
from touchless import _core, tractor

REF = json.loads((Path(__file__).parent / "reference" / "tractor_bsk.json").read_text())
MU = 3.986004418e14


def law_args(c: dict) -> dict:
    keys = ("r_S_N", "v_S_N", "r_T_N", "v_T_N", "sigma_BN", "F_es_S_N", "m_S_kg", "m_T_kg", "mu_m3_s2",
            "L_r_m", "theta_r_rad", "phi_r_rad")
    d = {k: c[k] for k in keys}
    d["K"] = np.array(c["K"])
    d["P"] = np.array(c["P"])
    return d


def test_reference_file_is_from_bsk() -> None:
    assert REF["reference"].startswith("bsk 2.12.1")
    assert len(REF["law"]) >= 50


@pytest.mark.parametrize("k", range(60))
def test_reference_law_matches_bsk_case_by_case(k: int) -> None:
    c = REF["law"][k]
    out = tractor.et_spherical_reference(**law_args(c))
    for key, ref in (("thrust_N", c["thrust_N"]), ("thrust_B", c["thrust_B"])):
        ref = np.array(ref)
        assert np.linalg.norm(out[key] - ref) <= 1e-9 * np.linalg.norm(ref), key


def test_reference_law_reproduces_the_unit_test_values() -> None:
    c = REF["unit_test"]
    out = tractor.et_spherical_reference(**law_args(c))
    # The published values were made elsewhere; the module itself misses them by ~1.2e-12 N.
    assert np.max(np.abs(out["thrust_N"] - c["expected_N"])) < 3e-12
    assert np.max(np.abs(out["thrust_B"] - c["expected_B"])) < 3e-12
    assert np.linalg.norm(out["thrust_N"] - c["thrust_N"]) <= 1e-12 * np.linalg.norm(c["thrust_N"])


def test_engine_law_agrees_with_the_reference_where_the_reference_is_exact() -> None:
    # Circular orbit, the target on the reference point at rest in the Hill frame: the CW model
    # of the reference law is then exact to O(L/r), and both laws give the same thrust.
    c = dict(REF["unit_test"])
    r = np.array(c["r_S_N"])
    v = np.array(c["v_S_N"])
    H = hill(r, v)
    rho_H = np.array([0.0, -30.0, 0.0])
    w = np.cross(r, v) / r.dot(r)
    rho = H.T @ rho_H
    c.update(r_T_N=list(r + rho), v_T_N=list(v + np.cross(w, rho)))
    ref = tractor.et_spherical_reference(**law_args(c))["thrust_N"]
    eng = tractor.tug_thrust(**law_args(c))["thrust_N"]
    assert np.linalg.norm(eng - ref) <= 1e-5 * np.linalg.norm(ref)


def hill(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    x = r / np.linalg.norm(r)
    z = np.cross(r, v)
    z /= np.linalg.norm(z)
    return np.array([x, np.cross(z, x), z])


def state_at(theta_deg: float, phi_deg: float, L: float = 30.0, rate_H=(0.0, 0.0, 0.0)) -> dict:
    c = dict(REF["unit_test"])
    r = np.array(c["r_S_N"])
    v = np.array(c["v_S_N"])
    H = hill(r, v)
    th, ph = math.radians(theta_deg), math.radians(phi_deg)
    rho_H = L * np.array([math.cos(ph) * math.sin(th), -math.cos(ph) * math.cos(th), -math.sin(ph)])
    w = np.cross(r, v) / r.dot(r)
    rho = H.T @ rho_H
    c.update(r_T_N=list(r + rho), v_T_N=list(v + np.cross(w, rho) + H.T @ np.array(rate_H)),
             F_es_S_N=[0.0, 0.0, 0.0])
    return c


def test_engine_law_takes_the_short_way_across_180_deg() -> None:
    c = state_at(-175.0, 0.0)
    c["theta_r_rad"] = math.radians(170.0)
    ref = np.linalg.norm(tractor.et_spherical_reference(**law_args(c))["thrust_N"])
    eng = np.linalg.norm(tractor.tug_thrust(**law_args(c))["thrust_N"])
    # The same 15 deg error measured the short way, with theta_r = -10 deg at theta = 5 deg:
    c2 = state_at(5.0, 0.0)
    c2["theta_r_rad"] = math.radians(-10.0)
    ref_short = np.linalg.norm(tractor.et_spherical_reference(**law_args(c2))["thrust_N"])
    assert ref > 10 * eng  # the reference winds 345 deg the long way
    assert eng == pytest.approx(ref_short, rel=0.2)


def test_engine_law_is_regular_at_the_poles() -> None:
    rate = (1e-3, 2e-3, 0.0)
    near = [np.linalg.norm(tractor.tug_thrust(**law_args(state_at(0.0, p, rate_H=rate)))["thrust_N"])
            for p in (89.0, 89.99, 89.9999, 90.0)]
    assert all(np.isfinite(near))
    assert max(near) <= 1.05 * min(near)
    ref = [np.linalg.norm(tractor.et_spherical_reference(**law_args(state_at(0.0, p, rate_H=rate)))["thrust_N"])
           for p in (89.0, 89.99, 89.9999)]
    assert ref[2] > 100 * ref[0]  # the reference grows as 1/cos(phi)


@pytest.mark.parametrize(
    ("K", "why"),
    [(np.zeros((3, 3)), "positive definite"), (np.diag([4e-7, 4e-7, 0.0]), "positive definite"),
     (np.array([[4e-7, 1e-7, 0], [0, 4e-7, 0], [0, 0, 4e-7]]), "symmetric")],
)
def test_engine_law_refuses_gains_the_reference_accepts(K: np.ndarray, why: str) -> None:
    c = law_args(REF["unit_test"])
    c["K"] = K
    assert np.all(np.isfinite(tractor.et_spherical_reference(**c)["thrust_N"]))
    with pytest.raises(ValueError, match=f"^K = .*{why}"):
        tractor.tug_thrust(**c)


def test_engine_law_refuses_bad_states() -> None:
    c = law_args(REF["unit_test"])
    with pytest.raises(ValueError, match="^mu_m3_s2"):
        tractor.tug_thrust(**{**c, "mu_m3_s2": 0.0})
    with pytest.raises(ValueError, match="bound orbit"):
        tractor.tug_thrust(**{**c, "v_S_N": list(np.array(c["v_S_N"]) * 1.5)})
    with pytest.raises(ValueError, match="coincide"):
        tractor.tug_thrust(**{**c, "r_T_N": c["r_S_N"]})
    with pytest.raises(ValueError, match="^servicer_mass_kg"):
        tractor.tug_thrust(**{**c, "m_S_kg": -1.0})
    # The reference form gives NaN for coincident craft: the reason the engine checks.
    assert not np.all(np.isfinite(tractor.et_spherical_reference(**{**c, "r_T_N": c["r_S_N"]})["thrust_N"]))


def test_relative_gravity_against_extended_precision() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        r = rng.normal(size=3)
        r *= rng.uniform(7e6, 4.3e7) / np.linalg.norm(r)
        rho = rng.normal(size=3) * rng.uniform(1, 100)
        rl = r.astype(np.longdouble)
        sl = rl - rho.astype(np.longdouble)
        mu = np.longdouble(MU)
        direct = -mu * (rl / np.sqrt(rl @ rl) ** 3 - sl / np.sqrt(sl @ sl) ** 3)
        got = tractor._core.relative_gravity(MU, r, rho)
        assert np.max(np.abs(got - direct.astype(float))) <= 1e-11 * np.linalg.norm(direct.astype(float))


@pytest.mark.parametrize("orbit", [1, 5])
def test_reorbit_matches_bsk_at_converged_steps(orbit: int) -> None:
    runs = {r["dt_s"]: r for r in REF["reorbit"]}
    fine, finer = runs[3.0]["marks"][orbit - 1], runs[1.0]["marks"][orbit - 1]
    # bsk itself is converged at these steps (its 300 s default is not: it applies each
    # thrust one step late).
    assert abs(fine["delta_a_m"] - finer["delta_a_m"]) < 1e-3 * finer["delta_a_m"]
    for law in ("reference", "engine"):
        r = tractor.run("reference", law=law, hours=finer["t_s"] / 3600.0)
        assert r.status == "completed"
        assert r.t_end_s == pytest.approx(finer["t_s"], abs=1e-6)
        assert r.delta_a_m == pytest.approx(finer["delta_a_m"], rel=5e-3), law
        if orbit == 5:
            assert abs(r["separation_m"][-1] - finer["separation_m"]) < 0.01
            assert abs(r["separation_m"][-1] - 30.0) < 0.01


@pytest.fixture(scope="module")
def steady() -> tractor.TugResult:
    return tractor.run(hours=144.0, output_dt_s=300.0)


def test_gauss_rate_and_steady_thrust(steady: tractor.TugResult) -> None:
    s = steady.series
    late = s["t_s"] > 3 * 86400  # transient settled (time constant ~ 1/(zeta w_n) ~ 30 min)
    t, a = s["t_s"][late], s["a_T_m"][late]
    rate = np.polyfit(t, a, 1)[0]
    F_t = float(np.mean(s["F_es_t_N"][late]))
    gauss = tractor.gauss_rate_m_s(F_t, 2000.0, float(np.mean(a)))
    assert rate == pytest.approx(gauss, rel=0.01)
    hold = tractor.steady_thrust_N(float(np.mean(s["F_es_N"][late])), 500.0, 2000.0)
    assert float(np.mean(s["thrust_N"][late])) == pytest.approx(hold, rel=0.01)
    assert np.max(np.abs(s["separation_m"][late] - 30.0)) < 1e-3


def test_delta_v_and_propellant_bookkeeping() -> None:
    r = tractor.run(hours=48.0, isp_s=3000.0)
    s = r.series
    # Rocket equation: m0/m = exp(dV / (Isp g0)).
    assert s["m_S_kg"][0] / s["m_S_kg"][-1] == pytest.approx(math.exp(r.dv_S_m_s / (3000.0 * 9.80665)), rel=1e-9)
    assert r.propellant_kg == pytest.approx(s["m_S_kg"][0] - s["m_S_kg"][-1], rel=1e-12)
    # Servicer Delta-V ~ (1 + m_T/m_S) x the target's, both dominated by the steady pull.
    assert r.dv_S_m_s == pytest.approx((1 + 2000 / 500) * r.dv_T_m_s, rel=0.05)


def test_orbit_energy_holds_without_forces() -> None:
    # Potentials +-1 V: the attraction is ~3e-12 N, and the work column shows how little it does.
    r = tractor.run(hours=2400.0, phi_S_V=1.0, phi_T_V=-1.0, output_dt_s=86400.0, rtol=1e-12)
    E = r["energy_T_J_kg"]
    assert np.max(np.abs(r["work_T_J_kg"])) < 1e-10 * abs(E[0])
    assert np.max(np.abs(E - E[0])) < 1e-10 * abs(E[0])


@pytest.mark.parametrize(("rtol", "bound"), [(1e-11, 1e-5), (1e-12, 1e-7)])
def test_work_equals_energy_change_with_every_force(rtol: float, bound: float) -> None:
    # The mismatch is the integrator's error on the absolute orbit (|r| ~ 4e7 m): ~0.03 J/kg
    # over 20 days at the default rtol (a 0.2 m error in a), 1e-5 J/kg at 1e-12.
    r = tractor.run(hours=480.0, j2=True, sun=True, moon=True, srp=True, output_dt_s=3600.0, rtol=rtol)
    E, W = r["energy_T_J_kg"], r["work_T_J_kg"]
    assert np.max(np.abs(W)) > 1e3  # the forces did measurable work
    assert np.max(np.abs((E - E[0]) - W)) < bound * np.max(np.abs(W))


def test_eccentric_orbit_engine_law_holds_where_reference_drifts() -> None:
    common = dict(hours=48.0, e0=0.3, a0_m=30000e3, output_dt_s=300.0)
    eng = tractor.run(**common)
    ref = tractor.run(law="reference", **common)
    late = eng["t_s"] > 86400
    err_eng = np.max(np.abs(eng["separation_m"][late] - 30.0))
    err_ref = np.max(np.abs(ref["separation_m"][late] - 30.0))
    assert err_eng < 1e-3
    assert err_ref > 10 * err_eng


def test_reorbit_300_km_ends_at_the_target() -> None:
    r = tractor.run(delta_a_target_m=300e3, hours=4800.0, output_dt_s=3600.0)
    assert r.status == "target-reached"
    assert r.delta_a_m == pytest.approx(300e3, rel=1e-6)
    assert 50 < r.t_end_s / 86400 < 150
    # The target's Delta-V for a circular rise: n da/2 integrated, ~10.9 m/s for 300 km.
    a0, a1 = 42164e3, 42164e3 + 300e3
    dv_ideal = math.sqrt(MU / a0) - math.sqrt(MU / a1)
    assert r.dv_T_m_s == pytest.approx(dv_ideal, rel=0.01)


@pytest.mark.parametrize(
    ("kw", "field"),
    [({"phi_T_V": 25e3}, "phi_T_V"), ({"L_r_m": 9.0}, "L_r_m"), ({"K_diag": [4e-7, 0.0, 4e-7]}, r"K_diag\[1\]"),
     ({"P_diag": [-1.0, 1e-3, 1e-3]}, r"P_diag\[0\]"), ({"e0": 1.0}, "e0"), ({"servicer_mass_kg": 0.0}, "servicer_mass_kg"),
     ({"rho0_H_m": [0.0, -5.0, 0.0]}, "rho0_H_m"), ({"isp_s": 0.0}, "isp_s"), ({"force_limit_N": -1.0}, "force_limit_N"),
     ({"keep_out_m": 5.0}, "keep_out_m"), ({"unknown": 1}, "unknown"), ({"theta_r_deg": 1.8e308}, "theta_r_deg"),
     ({"f0_deg": 400.0}, "f0_deg"), ({"i0_deg": -361.0}, "i0_deg")],
)
def test_bad_settings_name_the_field(kw: dict, field: str) -> None:
    with pytest.raises(ValueError, match=f"^{field}"):
        tractor.run(**kw)


def test_thrust_limit_is_respected() -> None:
    # Above the steady 2.67 mN but below the approach's peak: saturated, then settled.
    r = tractor.run(hours=24.0, force_limit_N=3e-3, output_dt_s=60.0)
    assert np.max(r["thrust_N"]) <= 3e-3 * (1 + 1e-12)
    assert np.sum(r["thrust_N"] > 3e-3 * (1 - 1e-9)) >= 2
    assert r.status == "completed"
    assert abs(r["separation_m"][-1] - 30.0) < 1e-3
    # Below the steady thrust the servicer cannot hold the pair apart: they touch.
    weak = tractor.run(hours=24.0, force_limit_N=2e-3)
    assert weak.status == "contact" and "touched" in weak.message


def test_ephemerides_are_plausible() -> None:
    for mjd in np.linspace(60000, 60365, 13):
        s = np.linalg.norm(tractor._core.sun_position_N(mjd)) / 1.495978707e11
        m = np.linalg.norm(tractor._core.moon_position_N(mjd)) / 1e3
        assert 0.982 < s < 1.018
        assert 355e3 < m < 408e3
    # March equinox 2025 (20 March 09:01 UTC, MJD 60754.376): the Sun on the equinox of date, which
    # precession (50.29"/yr over 25.2 yr) puts 0.35 deg west of the J2000 equinox of this frame.
    u = tractor._core.sun_position_N(60754.376)
    assert math.degrees(math.atan2(u[1], u[0])) == pytest.approx(-50.29 * 25.22 / 3600, abs=0.1)
    assert abs(u[2]) / np.linalg.norm(u) < 4e-3  # sin(23.4 deg) sin(0.35 deg) off the equator


def test_toml_settings(tmp_path: Path) -> None:
    p = tmp_path / "tug.toml"
    p.write_text('[tug]\nbase = "reference"\nname = "t"\nL_r_m = 25.0\nhours = 12.0\n')
    s = tractor.load_settings(p)
    assert s.L_r_m == 25.0 and s.law == "reference" and s.mu_m3_s2 == 3.98600436e14
    p.write_text("[tug]\nL_r_m = -1.0\n")
    with pytest.raises(ValueError, match="tug.toml: L_r_m"):
        tractor.load_settings(p)


def test_study_tractor_small_grid(tmp_path: Path) -> None:
    from touchless.studies import STUDIES

    s = STUDIES["tractor"](tmp_path, separations_m=(20.0, 30.0), potentials_V=(25e3,), target_masses_kg=(2000.0,),
                           delta_a_m=20e3, trade_days=1.0, trade_separations_m=(15.0,), trade_depths=(0.0, 1.0),
                           mission=False, progress=False)
    fixed, full = s["trade"]
    assert full["T_ratio_end"] < fixed["T_ratio_end"] and full["rate_km_day"] < fixed["rate_km_day"]
    assert s["all_reached"] and s["runs"] == 2 + 2 + 3  # grid, reference point (+ perturbed), 3 charging limits
    assert (tmp_path / "tractor.parquet").exists() and (tmp_path / "tractor_days.png").exists()
    # Closer is faster: the pull grows roughly as 1/L^2 (more with the mutual capacitance).
    import pandas as pd

    df = pd.read_parquet(tmp_path / "tractor.parquet")
    g = df[df["case"] == "grid"].set_index("L_r_m")
    assert g.loc[20.0, "days"] < (20 / 30) ** 2 * g.loc[30.0, "days"]
    assert s["dv_T_over_ideal"] == pytest.approx(1.0, rel=0.01)


BODY = dict(target_model="box-and-panel", target_mass_kg=3000.0, servicer_radius_m=2.0, L_r_m=15.0,
            phi_S_V=20e3, phi_T_V=-20e3, omega0_deg_s=[0.53, 1.07, 1.6], output_dt_s=1800.0)


@pytest.fixture(scope="module")
def tug_and_detumble() -> dict[str, tractor.TugResult]:
    return {law: tractor.run(hours=48.0, potential_law=law, detumble_depth=1.0, **BODY) for law in ("fixed", "detumble")}


def test_detumble_while_tugging_drains_spin_at_a_tug_cost(tug_and_detumble: dict[str, tractor.TugResult]) -> None:
    fixed, det = tug_and_detumble["fixed"], tug_and_detumble["detumble"]
    assert fixed.T_rot_ratio > 0.95  # fixed potentials barely touch the spin
    assert det.T_rot_ratio < 0.8
    assert 0.3 * fixed.delta_a_m < det.delta_a_m < 0.9 * fixed.delta_a_m
    # The sign is kept (the pull never becomes a push) and the magnitude stays in its band.
    phi = det["phi_T_V"]
    assert np.all(phi <= 0) and np.all(phi >= -20e3)
    assert np.ptp(phi) > 5e3
    assert np.all(fixed["phi_T_V"] == -20e3)


def test_box_and_panel_target_spins_freely_without_charge() -> None:
    # +-1 V: torque-free, so the rotational energy and |H| hold (Euler's equations).
    r = tractor.run(hours=12.0, **{**BODY, "phi_S_V": 1.0, "phi_T_V": -1.0})
    T = r["T_rot_J"]
    assert np.max(np.abs(T - T[0])) < 1e-7 * T[0]


def test_box_and_panel_keep_out_is_its_bounding_sphere() -> None:
    s = tractor.settings(**{k: v for k, v in BODY.items() if k != "omega0_deg_s"})
    assert s.keep_out_distance_m() == pytest.approx(12.5, abs=0.01)  # 2 m servicer, as the detumble's
    with pytest.raises(ValueError, match="^L_r_m"):
        tractor.run(**{**BODY, "L_r_m": 12.0})


@pytest.mark.parametrize(
    ("kw", "field"),
    [({"potential_law": "detumble"}, "potential_law"), ({"omega0_deg_s": [0.0, 0.0, 1.0]}, "omega0_BN_B_rad_s"),
     ({**BODY, "target_mass_kg": 2000.0}, "target_mass_kg"), ({**BODY, "detumble_depth": 1.5}, "detumble_depth"),
     ({**BODY, "omega0_deg_s": [0.0, 0.0, 0.0], "detumble_ratio_target": 0.1}, "detumble_ratio_target"),
     ({**BODY, "quat0_BN": [0.0, 0.0, 0.0, 0.0]}, "quat0_BN.norm")],
)
def test_detumble_settings_are_checked(kw: dict, field: str) -> None:
    with pytest.raises(ValueError, match=f"^{field}"):
        tractor.run(**kw)


MISSION_BASE = dict(target_model="box-and-panel", target_mass_kg=3000.0, servicer_radius_m=2.0,
                    omega0_deg_s=[0.9, 1.7, -0.6], output_dt_s=3600.0, isp_s=3000.0)


def mission_phases(detumble_days: float = 30.0, tug_km: float = 20.0) -> list[dict]:
    return [
        dict(name="detumble", kind="detumble", T_ratio=0.01, max_hours=24 * detumble_days,
             scenario={"base": "fig8", "guidance": "hold", "hold_slew_h": 3.0, "output_dt_s": 600.0,
                       "potential_law": "minor-axis-energy", "law_transverse_weight": 0.1}),
        dict(name="transfer", kind="transfer", L_r_m=20.0, phi_S_V=0.0, phi_T_V=0.0, max_hours=24.0, arc_step_deg=20.0),
        dict(name="tug", kind="tug", L_r_m=20.0, phi_S_V=25e3, phi_T_V=-25e3, delta_a_m=tug_km * 1e3, max_hours=2400.0,
             requires_detumbled=True),
    ]


@pytest.fixture(scope="module")
def removal() -> tractor.TugResult:
    return tractor.mission(MISSION_BASE, mission_phases())


def test_removal_detumbles_on_the_detumble_engine_then_tugs(removal: tractor.TugResult) -> None:
    r = removal
    assert r.status == "completed"
    assert [p["exit"] for p in r.phases] == ["detumbled", "time", "delta-a"]
    det, tra, tug = r.phases
    # The exit is the first output sample at or below T/T0 = 1e-2 of the detumble engine's run.
    T = r.detumble.T
    assert det["T_ratio_end"] <= 0.01 < T[-2] / T[0]
    assert det["t_end_s"] == r.detumble.t[-1] and r.detumble.stats["exit"] == "T-ratio"
    assert tra["t_end_s"] - tra["t_start_s"] == pytest.approx(86400.0)
    assert tug["delta_a_m"] == pytest.approx(20e3, rel=1e-6)
    assert tug["separation_min_m"] > 19.9 and tug["separation_max_m"] < 20.1
    # The phases' spans tile the run; the per-phase Delta-V and propellant add up to the run's.
    assert det["t_start_s"] == 0 and det["t_end_s"] == tra["t_start_s"] and tra["t_end_s"] == tug["t_start_s"]
    assert sum(p["dv_S_m_s"] for p in r.phases) == pytest.approx(r.dv_S_m_s, rel=1e-9)
    assert sum(p["propellant_kg"] for p in r.phases) == pytest.approx(r.propellant_kg, rel=1e-9)
    # The detumble engine's law flips the servicer's sign (its switches are counted); the tug
    # keeps both fixed; the walk around the target never comes inside the keep-out.
    assert det["switches"] == r.detumble.stats["switches"] > 10
    assert np.min(r.detumble.phi_S) < 0 < np.max(r.detumble.phi_S)
    assert np.all(r["phi_S_V"][r["phase"] == 2] == 25e3)
    assert tra["separation_min_m"] > 12.5 and r.min_separation_m > 12.5
    # The tug engine starts where the detumble left: the same separation and spin energy.
    assert r["separation_m"][0] == pytest.approx(np.linalg.norm(r.detumble.r_H[-1]), rel=1e-12)
    assert r["T_rot_J"][0] == pytest.approx(T[-1], rel=1e-12)


def test_removal_of_a_random_tumble() -> None:
    # State 6 of benchmarks/removal_tumbles.py (seed 20261224, 2 deg/s), the slowest of its first
    # nine: the held guidance drains it in 8.7 d (the tug engine's own detumble phase, the
    # smoothed switch law at a fixed point, now removed, completed 8 of 24 random tumbles, issue 29).
    # Its MRP (0.160622241279, -0.596986943929, 0.452355674226) as the quaternion (1 - s^2, 2 sigma) / (1 + s^2).
    r = tractor.mission({**MISSION_BASE, "omega0_deg_s": [0.651311386966, 0.64756646109, 1.776640412599],
                         "quat0_BN": [0.26038353455785335, 0.20244562819183035, -0.752432514474124, 0.5701416435582667]},
                        mission_phases(tug_km=5.0))
    assert r.status == "completed", r.message
    assert [p["exit"] for p in r.phases] == ["detumbled", "time", "delta-a"]
    assert 5.0 < r.phases[0]["t_end_s"] / 86400 < 15.0


def test_mission_stops_before_a_tug_that_needs_the_detumble() -> None:
    r = tractor.mission(MISSION_BASE, mission_phases(detumble_days=0.5))
    assert r.status == "detumble-not-reached"
    assert [p["exit"] for p in r.phases] == ["time", "time", "not-started"]
    assert r.t_end_s == pytest.approx(1.5 * 86400.0)


@pytest.mark.parametrize(
    ("edit", "field"),
    [((2, "phi_T_V", 25e3), r"phases\[2\]\.phi_T_V"), ((2, "L_r_m", 11.0), r"phases\[2\]\.L_r_m"),
     ((0, "T_ratio", 0.0), r"phases\[0\]\.T_ratio"), ((2, "potential_law", "switch"), r"phases\[2\]\.potential_law"),
     ((1, "max_hours", 0.0), r"phases\[1\]\.max_hours"), ((1, "kind", "tugging"), r"phases\[1\]\.kind"),
     ((0, "L_r_m", 15.0), r"phases\[0\]\.L_r_m"), ((1, "kind", "detumble"), r"phases\[1\]\.kind"),
     ((0, "scenario", {"guidance": "nope"}), r"phases\[0\]\.scenario"),
     ((0, "scenario", {"servicer_radius_m": 3.0}), r"phases\[0\]\.scenario\.servicer_radius_m"),
     ((1, "arc_step_deg", 200.0), r"phases\[1\]\.arc_step_deg")],
)
def test_mission_refuses_phases_that_cannot_run(edit: tuple, field: str) -> None:
    i, k, v = edit
    phases = mission_phases()
    phases[i][k] = v
    with pytest.raises(ValueError, match=f"^{field}"):
        tractor.mission(MISSION_BASE, phases)


def test_a_tug_cannot_require_a_detumble_that_is_not_there() -> None:
    with pytest.raises(ValueError, match=r"^phases\[1\]\.requires_detumbled"):
        tractor.mission(MISSION_BASE, mission_phases()[1:])


def test_mission_cli_with_the_shipped_file(tmp_path: Path) -> None:
    from touchless import load
    from touchless.cli import main

    text = (Path(tractor.__file__).parent / "data" / "missions" / "fig8-removal.toml").read_text()
    f = tmp_path / "short.toml"
    f.write_text(text.replace("delta_a_m = 300000.0", "delta_a_m = 5000.0"))
    assert main(["mission", str(f), "--out", str(tmp_path / "out")]) == 0
    s = json.loads((tmp_path / "out" / "mission_summary.json").read_text())
    assert [p["exit"] for p in s["phases"]] == ["detumbled", "time", "delta-a"]
    assert (tmp_path / "out" / "mission.png").exists()
    det = load(tmp_path / "out" / "detumble.h5")  # the detumble phase, every array of the engine
    assert det.scenario.guidance == "hold" and det.T[-1] <= 0.01 * det.T[0]
    assert s["phases"][0]["t_end_s"] == pytest.approx(det.t[-1])
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('kind = "transfer"', 'kind = "coast"'))
    assert main(["mission", str(bad), "--out", str(tmp_path / "o2")]) != 0


def test_charging_potentials_in_sunlight_and_eclipse() -> None:
    from touchless import charging

    # Near the March equinox the GEO orbit crosses the Earth's shadow once a day.
    r = tractor.run(hours=24.0, potentials="charging", epoch_mjd=60754.0, output_dt_s=30.0)
    lit = r["sunlit"]
    shadow_min = float(np.sum(lit == 0) * 30.0 / 60.0)
    # Cylindrical shadow, Sun in the orbit plane: 2 asin(R_E / a) / n = 69.4 min.
    n = math.sqrt(MU / 42164e3**3)
    assert shadow_min == pytest.approx(2 * math.asin(6378136.3 / 42164e3) / n / 60.0, abs=2.0)
    # The potentials are the charging model's equilibria for these craft, beam and plasma.
    for flag in (0, 1):
        area = lambda R: dict(capacitance_F=R / 8.99e9, area_m2=4 * math.pi * R * R,  # noqa: E731
                              sunlit_area_m2=math.pi * R * R * flag, speed_m_s=math.sqrt(MU / 42164e3))
        eq = charging.equilibrium(charging.plasma("quiet"), charging.Craft(**area(5.0)), charging.Craft(**area(4.0)),
                                  tracking=charging.Tracking(on=True, phi_S_cmd_V=25e3, phi_T_cmd_V=-25e3,
                                                             beam_energy_eV=6e4, beam_current_max_A=1e-3,
                                                             emitter_current_max_A=1e-3))
        assert np.all(r["phi_T_V"][lit == flag] == pytest.approx(eq["phi_T_V"], rel=1e-12))
        assert np.all(r["phi_S_V"][lit == flag] == pytest.approx(eq["phi_S_V"], rel=1e-12))
    # In sunlight the target's photoelectrons beat a 1 mA beam: far short of -25 kV; in eclipse it gets there.
    assert np.max(r["phi_T_V"][lit == 1]) > -5e3
    assert np.min(r["phi_T_V"][lit == 0]) == pytest.approx(-25e3, rel=1e-6)
    assert np.all(r["beam_power_W"] > 0)
    ideal = tractor.run(hours=24.0, epoch_mjd=60754.0, output_dt_s=600.0)
    assert r.delta_a_m < 0.2 * ideal.delta_a_m
    with pytest.raises(ValueError, match="^plasma"):
        tractor.run(hours=2.4, potentials="charging", plasma="stormy")
    with pytest.raises(ValueError, match="^potentials"):
        tractor.run(**{**BODY, "hours": 2.4, "potentials": "charging"})


def test_guide_removal_file_runs(tmp_path: Path) -> None:
    """docs/guide.md's own-tumble removal file, as written, with the tug cut to 2 km."""
    import re

    guide = (Path(__file__).resolve().parents[2] / "docs" / "guide.md").read_text()
    (block,) = [b for b in re.findall(r"```toml\n(.*?)```", guide, flags=re.S) if "[[phase]]" in b]
    f = tmp_path / "my-removal.toml"
    f.write_text(block.replace("delta_a_m = 300000.0", "delta_a_m = 2000.0"))
    r = tractor.mission(str(f))
    assert r.status == "completed", r.message
    assert [p["kind"] for p in r.phases] == ["detumble", "transfer", "tug"]
    assert [p["exit"] for p in r.phases] == ["detumbled", "time", "delta-a"]
    assert np.allclose(np.degrees(r.detumble.scenario.omega0_BN_B_rad_s), [1.5, -1.0, 0.8], rtol=1e-14)


def test_touchless_run_runs_a_mission_file(tmp_path: Path) -> None:
    from touchless.cli import main

    text = (Path(tractor.__file__).parent / "data" / "missions" / "fig8-removal.toml").read_text()
    f = tmp_path / "m.toml"
    f.write_text(text.replace("delta_a_m = 300000.0", "delta_a_m = 1000.0"))
    assert main(["run", str(f), "--out", str(tmp_path / "out")]) == 0
    s = json.loads((tmp_path / "out" / "mission_summary.json").read_text())
    assert [p["exit"] for p in s["phases"]] == ["detumbled", "time", "delta-a"]
    assert (tmp_path / "out" / "detumble.h5").exists()
    assert main(["run", str(f), "--hours", "2", "--out", str(tmp_path / "o2")]) != 0  # a scenario option


def test_a_failed_detumble_keeps_what_it_computed(tmp_path: Path) -> None:
    from touchless.cli import main

    phases = mission_phases()
    phases[0]["scenario"] = {**phases[0]["scenario"], "max_steps": 200}
    r = tractor.mission(MISSION_BASE, phases)
    assert r.status == "failed" and "step budget" in r.message
    assert [p["exit"] for p in r.phases] == ["failed", "not-started", "not-started"]
    assert len(r.detumble) > 1 and not r.detumble.completed and len(r.series["t_s"]) == 0
    text = (Path(tractor.__file__).parent / "data" / "missions" / "fig8-removal.toml").read_text()
    f = tmp_path / "failing.toml"
    f.write_text(text.replace('output_dt_s = 600.0', 'output_dt_s = 600.0\nmax_steps = 200'))
    assert main(["mission", str(f), "--out", str(tmp_path / "out")]) != 0  # the status says it failed
    assert (tmp_path / "out" / "detumble.h5").exists() and (tmp_path / "out" / "mission.html").exists()


def test_the_old_spelling_of_a_renamed_tug_setting_still_loads(tmp_path):
    """output_step_s is output_dt_s now (the detumble Scenario's name): the old spelling loads,
    with a DeprecationWarning, from keywords, a dict and a file; both at once is refused."""
    with pytest.warns(DeprecationWarning, match="output_step_s is now output_dt_s"):
        s = tractor.settings(output_step_s=1234.0)
    assert s.output_dt_s == 1234.0
    with pytest.warns(DeprecationWarning):
        assert tractor.settings({"output_step_s": 99.0}).output_dt_s == 99.0
    f = tmp_path / "old.toml"
    f.write_text("[tug]\ndays = 1.0\noutput_step_s = 600.0\n")
    with pytest.warns(DeprecationWarning):
        assert tractor.load_settings(f).output_dt_s == 600.0
    with pytest.raises(ValueError, match="both given"):
        tractor.settings(output_step_s=1.0, output_dt_s=2.0)
    # days and max_days are hours and max_hours (the detumble's unit): converted on load.
    with pytest.warns(DeprecationWarning, match=r"days is now hours \(hours = 24 x days\)"):
        assert tractor.settings(days=2.5).hours == 60.0
    f = tmp_path / "old-mission.toml"
    f.write_text('[tug]\nL_r_m = 20.0\n[[phase]]\nkind = "transfer"\nmax_days = 1.0\nphi_S_V = 0.0\nphi_T_V = 0.0\n'
                 '[[phase]]\nkind = "tug"\nmax_days = 2.0\n')
    with pytest.warns(DeprecationWarning, match=r"max_days is now max_hours") as seen:
        _, phases = tractor.load_mission(f)
    assert sorted(str(w.message).split(".")[0] for w in seen) == ["phases[0]", "phases[1]"]
    assert [p.max_hours for p in phases] == [24.0, 48.0]
    with pytest.warns(DeprecationWarning):
        assert tractor.DetumblePhase.from_dict({"kind": "detumble", "max_days": 1.5}).max_hours == 36.0
    with pytest.raises(ValueError, match="both given"):
        tractor.settings(days=1.0, hours=24.0)


def test_the_tumble_takes_the_detumble_scenarios_names_and_the_old_ones_convert(tmp_path):
    """omega0_B_deg_s / sigma0_BN (MRP) are omega0_BN_B_rad_s / quat0_BN now, the Scenario's;
    omega0_deg_s is the same alias as the Scenario's. The old spellings convert exactly."""
    w_deg, sig = [0.9, 1.7, -0.6], np.array([0.1, 0.3, -0.2])
    bp = dict(target_model="box-and-panel", target_mass_kg=3000.0, servicer_radius_m=2.0)
    with pytest.warns(DeprecationWarning, match="omega0_B_deg_s is now omega0_BN_B_rad_s"):
        old = tractor.settings(**bp, omega0_B_deg_s=w_deg)
    assert np.array_equal(old.omega0_BN_B_rad_s, np.radians(w_deg))
    assert old == tractor.settings(**bp, omega0_deg_s=w_deg)
    assert np.array_equal(np.asarray(old.omega0_deg_s), np.degrees(np.radians(w_deg)))
    with pytest.warns(DeprecationWarning, match="sigma0_BN is now quat0_BN"):
        q = np.asarray(tractor.settings(**bp, sigma0_BN=sig.tolist()).quat0_BN)
    # An independent check: the quaternion of the MRP's DCM (attitude.hpp, Sheppard's method).
    assert np.allclose(q, _core.quat_from_dcm(_core.dcm_BN_from_mrp(sig)), rtol=0, atol=1e-15)
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(ValueError, match="sigma0_BN"):
        tractor.settings(sigma0_BN=[1.0, 2.0])  # refused before the warning
    with pytest.raises(ValueError, match="both given"):
        tractor.settings(sigma0_BN=[0.0, 0.0, 0.0], quat0_BN=[1.0, 0.0, 0.0, 0.0])
    # The removal's detumble phase gets the tumble as given (no conversion on the way).
    s = tractor.settings(**bp, omega0_deg_s=w_deg, quat0_BN=[0.5, 0.5, 0.5, 0.5])
    sc = tractor.DetumblePhase(scenario={"base": "fig8"}).build(s)
    assert np.array_equal(sc.omega0_BN_B_rad_s, s.omega0_BN_B_rad_s)
    assert np.array_equal(sc.quat0_BN, s.quat0_BN)
    f = tmp_path / "old-tumble.toml"
    f.write_text("[tug]\ntarget_model = 'box-and-panel'\ntarget_mass_kg = 3000.0\nomega0_B_deg_s = [0.0, 0.0, 1.0]\n"
                 "sigma0_BN = [0.0, 0.0, 0.0]\n")
    with pytest.warns(DeprecationWarning):
        t = tractor.load_settings(f)
    assert np.array_equal(t.quat0_BN, [1.0, 0.0, 0.0, 0.0]) and t.omega0_BN_B_rad_s[2] == math.radians(1.0)


def test_removal_hands_the_targets_own_orbit_to_the_tug():
    """Scenario.target_orbit in the detumble phase: the tug starts from the orbit the detumble
    left (the reaction of the attraction moved it), and the mission's Delta-a counts it."""
    phases = mission_phases(detumble_days=0.25)
    phases[0]["scenario"] = {**phases[0]["scenario"], "target_orbit": True}
    r = tractor.mission(MISSION_BASE, phases)
    det = r.detumble
    da = float(det.target_delta_a[-1])
    assert da != 0.0 and np.all(np.isfinite(det.target_dr_N))
    assert r.phases[0]["delta_a_m"] == da
    R0 = (MU / touchless.Scenario().mean_motion_rad_s ** 2) ** (1 / 3)
    assert r["a_T_m"][0] - R0 == pytest.approx(da, abs=1e-6)  # the tug's first sample: the same orbit
    assert r.delta_a_m == pytest.approx(sum(p["delta_a_m"] for p in r.phases), abs=1e-6)
    # Without the block the detumble phase leaves the target on its reference orbit.
    plain = tractor.mission(MISSION_BASE, mission_phases(detumble_days=0.25))
    assert plain.phases[0]["delta_a_m"] == 0.0 and plain["a_T_m"][0] == pytest.approx(R0, abs=1e-6)
