# SPDX-License-Identifier: BSD-3-Clause
"""touchless.charging: the issue's API, validation, the capacitance matrix, the sunlit area,
the presets and the tracking loop (docs/charging.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from touchless import charging, msm_model


def example(sunlit: bool = True):
    env = charging.Plasma(n_e_m3=1e6, T_e_eV=1e3, n_i_m3=1e6, T_i_eV=5e2, ion_bulk_speed_m_s=0.0,
                          photo_current_A_m2=2e-5, T_photo_eV=2.0)
    s = charging.Craft(capacitance_F=2.2253e-10, area_m2=50.27, sunlit_area_m2=12.57 if sunlit else 0.0,
                       speed_m_s=3074.66)
    t = charging.Craft(capacitance_F=2.78e-10, area_m2=64.0, sunlit_area_m2=24.0 if sunlit else 0.0,
                       speed_m_s=3074.66)
    return env, s, t


def test_issue_snippet_runs_and_is_consistent():
    env, s, t = example()
    beam = charging.Beam(energy_eV=20e3, current_A=250e-6, alpha=0.9)
    c = charging.currents(env, s, t, beam, phi_S_V=0.0, phi_T_V=0.0)
    assert set(c) == {"servicer", "target"}
    assert set(c["servicer"]) == {"plasma_electron", "plasma_ion", "photoelectric", "electron_beam"}
    assert c["target"]["photoelectric"] == pytest.approx(24.0 * 2e-5, rel=1e-15)
    assert c["target"]["electron_beam"] == pytest.approx(-0.9 * c["servicer"]["electron_beam"], rel=1e-15)
    p = charging.propagate(env, s, t, beam, phi0_S_V=0.0, phi0_T_V=0.0, t_s=[1e-6, 1e-3, 1.0, 100.0])
    assert p["phi_S_V"].shape == (4,) and np.all(np.isfinite(p["phi_T_V"]))
    eq = charging.equilibrium(env, s, t, beam)
    assert eq["found"]
    assert p["phi_S_V"][-1] == pytest.approx(eq["phi_S_V"], rel=1e-8)
    assert p["phi_T_V"][-1] == pytest.approx(eq["phi_T_V"], rel=1e-8)
    # No beam at all: None.
    assert charging.currents(env, s, t, None, 0.0, 0.0)["servicer"]["electron_beam"] == 0.0


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: charging.Plasma(n_e_m3=-1.0), "n_e_m3 = -1"),
        (lambda: charging.Plasma(T_e_eV=0.0), "T_e_eV = 0"),
        (lambda: charging.Plasma(T_photo_eV=float("nan")), "T_photo_eV = nan"),
        (lambda: charging.Beam(alpha=1.5), "alpha = 1.5"),
        (lambda: charging.Beam(alpha=-0.1), "alpha = -0.1"),
        (lambda: charging.Craft(capacitance_F=-1e-10), "capacitance_F = -1e-10"),
        (lambda: charging.Craft(area_m2=10.0, sunlit_area_m2=20.0), "sunlit_area_m2 = 20"),
    ],
)
def test_bad_parameters_are_value_errors_naming_the_field(make, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        make()


def test_bad_potentials_and_times_are_value_errors():
    env, s, t = example()
    with pytest.raises(ValueError, match="phi_S_V"):
        charging.currents(env, s, t, None, phi_S_V=float("inf"), phi_T_V=0.0)
    with pytest.raises(ValueError, match="phi0_T_V"):
        charging.propagate(env, s, t, None, 0.0, float("nan"), [1.0])
    with pytest.raises(ValueError, match=r"t_s\[1\]"):
        charging.propagate(env, s, t, None, 0.0, 0.0, [1.0, 0.5])
    with pytest.raises(ValueError, match="ion_law"):
        charging.equilibrium(env, s, t, None, ion_law="fast")
    # A field set later is checked again when the model uses it.
    s.sunlit_area_m2 = 100.0
    with pytest.raises(ValueError, match="servicer.sunlit_area_m2"):
        charging.currents(env, s, t, None, 0.0, 0.0)


def test_msm_capacitance_matches_an_independent_elastance_solve():
    import touchless

    R, P = (np.asarray(x, dtype=float) for x in msm_model(3))  # from the nominal CM
    r = np.array([0.0, 17.5, 0.0])
    C = charging.msm_capacitance(R, P, 2.0, r)
    k = touchless.K_COULOMB
    pos = np.vstack([r, P])
    rad = np.concatenate([[2.0], R])
    d = np.linalg.norm(pos[:, None] - pos[None, :], axis=2)
    np.fill_diagonal(d, rad)
    inv = np.linalg.inv(k / d)
    ref = np.array([[inv[0, 0], inv[0, 1:].sum()], [inv[1:, 0].sum(), inv[1:, 1:].sum()]])
    np.testing.assert_allclose(C, ref, rtol=1e-12)
    assert C[0, 1] < 0 and abs(C[0, 1] - C[1, 0]) < 1e-12 * C[0, 0]
    # The mutual term at 17.5 m: about 10 % of the servicer's self-capacitance.
    assert 0.05 < -C[0, 1] / C[0, 0] < 0.2


def test_box_and_panel_sunlit_area_from_the_sun_direction():
    A = charging.box_and_panel_sunlit_area_m2
    assert A([0, 1, 0]) == pytest.approx(9.0 + 3.0 * 8.5)  # bus face + panel face
    assert A([1, 0, 0]) == pytest.approx(9.0 + 0.2 * 8.5)
    assert A([0, 0, -1]) == pytest.approx(9.0 + 3.0 * 0.2)
    diag = A([1, 1, 1])
    assert diag == pytest.approx((27.0 + 0.2 * 8.5 + 3.0 * 8.5 + 0.6) / math.sqrt(3))
    with pytest.raises(ValueError, match="sun_B"):
        A([0, 0, 0])
    assert A([0, 2, 0]) == A([0, 1, 0])  # any length


def test_cylinder_sunlit_area_from_the_sun_direction():
    A = charging.cylinder_sunlit_area_m2
    D, L = 3.0, 9.0  # the rocket body (docs/fields.md)
    assert A([1, 0, 0]) == pytest.approx(D * L)  # side-on
    assert A([0, 0, -1]) == pytest.approx(math.pi * D * D / 4)  # end-on
    c = math.cos(math.radians(30))
    assert A([math.sin(math.radians(30)), 0, c]) == pytest.approx(D * L * 0.5 + math.pi * D * D / 4 * c)
    with pytest.raises(ValueError, match="sun_B"):
        A([math.nan, 0, 1])


def test_presets_order_by_eclipse_charging():
    phis = []
    for name in ("quiet", "disturbed", "severe"):
        env = charging.plasma(name)
        _, s, t = example(sunlit=False)
        phis.append(charging.equilibrium(env, s, t)["phi_T_V"])
    assert phis[0] > phis[1] > phis[2]  # the hotter the plasma, the more negative in eclipse
    assert phis[2] < -1e4
    with pytest.raises(ValueError, match="plasma = 'storm'"):
        charging.plasma("storm")


def test_tracking_loop_power_and_transition():
    env, s, t = example()
    k = charging.Tracking(on=True, phi_S_cmd_V=20e3, phi_T_cmd_V=-20e3, beam_energy_eV=45e3,
                          beam_current_max_A=1e-3, emitter_current_max_A=2e-3, tau_s=1e-3)
    times = np.linspace(0.0, 0.1, 1001)[1:]
    p = charging.propagate(env, s, t, None, 0.0, 0.0, times, tracking=k)
    assert p["phi_S_V"][-1] == pytest.approx(20e3, rel=1e-6)
    assert p["phi_T_V"][-1] == pytest.approx(-20e3, rel=1e-6)
    st = p["stats"]
    assert st["beam_energy_J"] > 0 and st["beam_power_peak_W"] <= 1e-3 * 45e3 * (1 + 1e-12)
    # Held state: the beam current balances the target's ion and photo currents (/alpha = 1 here).
    c = charging.currents(env, s, t, None, 20e3, -20e3, tracking=k)
    need = c["target"]["plasma_ion"] + c["target"]["photoelectric"] + c["target"]["plasma_electron"]
    assert c["I_beam_A"] == pytest.approx(need, rel=1e-9)
    # A 20 keV beam cannot reach the target across 40 kV: the "+" state is not held.
    k.beam_energy_eV = 20e3
    eq = charging.equilibrium(env, s, t, None, tracking=k)
    assert eq["found"] and eq["phi_S_V"] - eq["phi_T_V"] < 20e3 + 1.0


def test_voltage_estimator_statistics_and_determinism():
    n, dt, tau, sd = 20000, 1.0, 10.0, 50.0
    est = charging.VoltageEstimator(bias_V=100.0, gm_std_V=sd, gm_tau_s=tau, seed=3)
    e = np.array([est.measure(k * dt, -20e3) + 20e3 for k in range(n)])
    assert e.mean() == pytest.approx(100.0, abs=4 * sd * math.sqrt(2 * tau / (n * dt)))
    assert e.std() == pytest.approx(sd, rel=0.1)
    x = e - e.mean()
    lag1 = float(x[1:] @ x[:-1] / (x @ x))
    assert lag1 == pytest.approx(math.exp(-dt / tau), abs=0.03)  # Gauss-Markov correlation
    again = charging.VoltageEstimator(bias_V=100.0, gm_std_V=sd, gm_tau_s=tau, seed=3)
    assert [again.measure(k * dt, -20e3) + 20e3 for k in range(5)] == list(e[:5])
    white = charging.VoltageEstimator(white_std_V=0.1, relative=True, seed=1)
    w = np.array([white.measure(float(k), -20e3) for k in range(5000)]) + 20e3
    assert w.std() == pytest.approx(0.1 * 20e3, rel=0.05)  # 10 % of the potential
    with pytest.raises(ValueError, match="t_s"):
        white.measure(1.0, 0.0)
    with pytest.raises(ValueError, match="gm_tau_s"):
        charging.VoltageEstimator(gm_tau_s=0.0)


def test_geo_eclipse_geometry():
    # Equinox: the longest shadow, 2 asin(R_E/r) of the orbit (about 69 min at GEO).
    full = charging.eclipse_duration_h(0.0)
    assert full * 60 == pytest.approx(2 * math.degrees(math.asin(6378136.3 / 4.2164e7)) / 360 * 23.9345 * 60, rel=1e-9)
    assert 65 < full * 60 < 72
    assert charging.eclipse_duration_h(8.0) < full and charging.eclipse_duration_h(8.0) > 0
    assert charging.eclipse_duration_h(9.0) == 0.0 and charging.eclipse_duration_h(23.44) == 0.0
    # The sampled shadow agrees with the closed form.
    th = np.linspace(-math.pi, math.pi, 200001)
    for dec in (0.0, 5.0, 8.0):
        frac = charging.in_eclipse(th, dec).mean()
        assert frac * 23.9345 == pytest.approx(charging.eclipse_duration_h(dec), abs=2e-4)
    assert not charging.in_eclipse(math.pi, 0.0)  # local noon: lit
