# SPDX-License-Identifier: BSD-3-Clause
"""touchless study charging (python/touchless/studies/charging.py): the charging side against
independent balances, and a short end-to-end run of the study with its table and figure."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from touchless import charging as ch
from touchless.studies.charging import SUNLIT_T_M2, TARGET_AREA_M2, charging, charging_cases


def target_need_A(env, sunlit: bool, phi_T_V: float = -20e3) -> float:
    """Independent balance: what the beam must land on the target to hold phi_T < 0."""
    q, mp, me = ch.elementary_charge_C, 1.6726219e-27, 9.1093837015e-31
    ions = 0.25 * TARGET_AREA_M2 * q * env.n_i_m3 * math.sqrt(8 * q * env.T_i_eV / (math.pi * mp))
    ions *= 1 - phi_T_V / env.T_i_eV
    electrons = 0.25 * TARGET_AREA_M2 * q * env.n_e_m3 * math.sqrt(8 * q * env.T_e_eV / (math.pi * me))
    electrons *= math.exp(phi_T_V / env.T_e_eV)
    photo = env.photo_current_A_m2 * SUNLIT_T_M2 if sunlit else 0.0
    return ions + photo - electrons


def test_charging_cases_against_independent_balances():
    rows = charging_cases([100e-6, 1000e-6], ["quiet"], ["sunlit", "eclipse"])
    by = {(r["light"], r["beam_current_max_uA"]): r for r in rows}
    env = ch.plasma("quiet")
    need_sun, need_ecl = target_need_A(env, True), target_need_A(env, False)
    assert 0.9 * 100e-6 < need_sun < 0.9 * 1000e-6  # the 100 uA beam is too weak in sunlight only
    assert need_ecl < 0.9 * 100e-6
    weak = by[("sunlit", 100.0)]
    assert weak["phi_T_plus_V"] > 0  # the target cannot be held negative at all
    assert weak["phi_S_plus_V"] == pytest.approx(20e3, abs=1e-3)  # the servicer still follows
    for key in (("sunlit", 1000.0), ("eclipse", 100.0), ("eclipse", 1000.0)):
        r = by[key]
        assert r["phi_T_plus_V"] == pytest.approx(-20e3, abs=1e-2)
        assert r["phi_S_minus_V"] == pytest.approx(-20e3, abs=1e-2)
        assert max(r["transition_S_up_ms"], r["transition_S_down_ms"], r["transition_T_ms"]) < 1000.0  # < dwell
    # Held beam power = E_b x the landed current the balance needs / alpha.
    assert by[("eclipse", 100.0)]["beam_power_mean_W"] == pytest.approx(45e3 * need_ecl / 0.9, rel=1e-3)
    assert by[("sunlit", 1000.0)]["beam_power_mean_W"] == pytest.approx(45e3 * need_sun / 0.9, rel=1e-3)


def test_study_writes_its_table_figure_and_answer(tmp_path):
    s = charging(tmp_path, hours=0.25, beam_currents_uA=(100.0, 1000.0), plasmas=("quiet",), progress=False,
                 workers=1)
    assert (tmp_path / "charging.csv").exists() and (tmp_path / "charging.png").exists()
    summary = json.loads((tmp_path / "charging_summary.json").read_text())
    assert summary["beam_current_enough_uA"]["quiet/eclipse"] == 100.0
    # In sunlight the 100 uA case loses the torque: its detumble is far from the ideal one.
    rows = {(r["light"], r["beam_current_max_uA"]): r for r in s["rows"]}
    assert rows[("sunlit", 1000.0)]["phi_T_eff_V"] == pytest.approx(-20e3, abs=1.0)
    assert s["coupling"].startswith("engine")
    # Sensing runs: exact readings are the main table's run; 10 % errors change the run.
    sens = {(r["light"], r["sensing_error"]): r for r in s["sensing"]}
    assert (tmp_path / "charging_sensing.csv").exists()
    assert sens[("sunlit", 0.0)]["T_final_ratio"] == rows[("sunlit", 1000.0)]["T_final_ratio"]
    assert sens[("sunlit", 0.1)]["dV_m_s"] != sens[("sunlit", 0.0)]["dV_m_s"]


def test_frozen_geometry_is_justified_along_fig8():
    """The study's quasi-static coupling: over 1 s the fig8 geometry (tumble, relative orbit) moves
    the potentials at fixed charges by well under 1 % (the MSM capacitance changes slowly), while
    the tracking loop (tau = 1 ms) restores its command within milliseconds."""
    import numpy as np

    import touchless

    r = touchless.run("fig8", hours=0.1, output_dt_s=1.0, progress=False)
    R, P = touchless.msm_model(3)
    n = r.scenario.mean_motion_rad_s

    def C_at(k):
        b0, b1, b2, b3 = r.quat_BN[k]
        BN = np.array([[b0*b0 + b1*b1 - b2*b2 - b3*b3, 2*(b1*b2 + b0*b3), 2*(b1*b3 - b0*b2)],
                       [2*(b1*b2 - b0*b3), b0*b0 - b1*b1 + b2*b2 - b3*b3, 2*(b2*b3 + b0*b1)],
                       [2*(b1*b3 + b0*b2), 2*(b2*b3 - b0*b1), b0*b0 - b1*b1 - b2*b2 + b3*b3]])  # fmt: skip
        a = n * r.t[k]
        NH = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
        return ch.msm_capacitance(R, P, 2.0, BN @ NH @ r.r_H[k])

    Cs = [C_at(k) for k in range(len(r.t))]
    jump = max(np.abs(np.linalg.solve(b, a @ phi) - phi).max()
               for a, b in zip(Cs[:-1], Cs[1:], strict=True) for phi in (np.array([2e4, -2e4]), np.array([-2e4, -2e4])))
    assert 0 < jump < 0.01 * 2e4
    # The loop removes such a step in milliseconds: after 20 ms it is back at the command.
    env = ch.plasma("quiet")
    s = ch.Craft(capacitance_F=2.2247e-10, area_m2=50.27, sunlit_area_m2=12.57, speed_m_s=3074.66)
    t = ch.Craft(capacitance_F=3.4e-10, area_m2=TARGET_AREA_M2, sunlit_area_m2=SUNLIT_T_M2, speed_m_s=3074.66)
    k = ch.Tracking(on=True, phi_S_cmd_V=2e4, phi_T_cmd_V=-2e4, beam_current_max_A=1e-3, emitter_current_max_A=2e-3)
    p = ch.propagate(env, s, t, ch.Beam(energy_eV=45e3, alpha=0.9), 2e4 + jump, -2e4 - jump, [0.02], tracking=k,
                     capacitance_F=Cs[-1])
    assert abs(p["phi_S_V"][-1] - 2e4) < 1e-3 * jump and abs(p["phi_T_V"][-1] + 2e4) < 1e-3 * jump


def test_study_runs_on_a_tabulated_truth(tmp_path, monkeypatch):
    # The charging loop takes the table's capacitance: Table 3's own model tabulated (a coarse
    # grid) gives the direct Table 3 study's detumble to the table's error, and its summary
    # names the truth.
    monkeypatch.setenv("TOUCHLESS_CACHE_DIR", str(tmp_path / "cache"))
    kw = dict(hours=0.25, beam_currents_uA=(1000.0,), plasmas=("quiet",), lights=("sunlit",), sensing_levels=(),
              progress=False, workers=1)
    direct = charging(tmp_path / "direct", **kw)
    tab = charging(tmp_path / "tab", truth_model="tabulated:table3-3;n_face=16;n_radial=8;r_min_m=13", **kw)
    assert direct["truth_model"] == "Table 3" and tab["truth_model"].startswith("tabulated:table3-3")
    assert tab["servicer_spheres"] == 1
    runs = {w: pd.read_parquet(tmp_path / w / "charging_runs.parquet") for w in ("direct", "tab")}
    assert all(json.loads(j)["truth_table"] for j in runs["tab"]["scenario_json"])
    d, t = (runs[w]["T_final_ratio"].to_numpy() for w in ("direct", "tab"))
    assert np.all(t != d)  # another truth, really run
    np.testing.assert_allclose(t, d, rtol=1e-5)  # 1e-7 here: the table's error at 17.5 m
    assert tab["rows"][0]["engine_beam_energy_MJ"] == pytest.approx(direct["rows"][0]["engine_beam_energy_MJ"], rel=1e-3)
    with pytest.raises(ValueError, match="^truth_model"):
        charging(tmp_path / "bad", truth_model="tabulated:no-such-model", **kw)
