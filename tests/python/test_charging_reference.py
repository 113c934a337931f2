# SPDX-License-Identifier: BSD-3-Clause
"""touchless.charging against the reference simulator's own numbers (bsk 2.12.1
spacecraftChargingDynamics), recorded by tests/python/reference/make_charging_reference.py into
tests/python/reference/charging_bsk.json (bsk is not a test dependency; the script says how to
regenerate the file)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from touchless import charging

REF = json.loads((Path(__file__).parent / "reference" / "charging_bsk.json").read_text())
TERMS = ("plasma_electron", "plasma_ion", "photoelectric", "electron_beam")


def objects(case: dict):
    beam = charging.Beam(**case["beam"]) if case["beam"] else None
    craft = charging.Craft
    return charging.Plasma(**case["plasma"]), craft(**case["servicer"]), craft(**case["target"]), beam


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b) if b != 0 else abs(a)


def test_reference_file_covers_the_regimes():
    cases = REF["currents"]
    assert len(cases) >= 200
    assert REF["reference"].startswith("bsk 2.12.1")
    blocked = [c for c in cases if c["case"]["beam"] and c["currents"]["servicer"]["electron_beam"] == 0.0]
    open_ = [c for c in cases if c["case"]["beam"] and c["currents"]["servicer"]["electron_beam"] != 0.0]
    assert len(blocked) >= 20 and len(open_) >= 20

    def ram(c, craft):
        p = c["case"]["plasma"]
        w = math.sqrt(8 * charging.elementary_charge_C * p["T_i_eV"] / (math.pi * 1.6726219e-27))
        return w < abs(c["case"][craft]["speed_m_s"] - p["ion_bulk_speed_m_s"])

    n_ram = sum(ram(c, k) for c in cases for k in ("servicer", "target"))
    assert 50 <= n_ram <= 2 * len(cases) - 50  # both ion regimes
    assert any(c["phi_S_V"] == 0.0 for c in cases)
    assert any(c["case"]["servicer"]["sunlit_area_m2"] == 0.0 for c in cases)


def test_every_current_term_matches_the_reference():
    worst = 0.0
    for c in REF["currents"]:
        env, s, t, beam = objects(c["case"])
        ours = charging.currents(env, s, t, beam, phi_S_V=c["phi_S_V"], phi_T_V=c["phi_T_V"])
        for craft in ("servicer", "target"):
            assert set(ours[craft]) == set(TERMS)
            for term in TERMS:
                ref = c["currents"][craft][term]
                got = ours[craft][term]
                if ref == 0.0:
                    assert got == 0.0, (craft, term, c)
                else:
                    worst = max(worst, rel(got, ref))
                    assert rel(got, ref) <= 1e-12, (craft, term, got, ref, c)
    print(f"worst relative current difference: {worst:.2e}")


@pytest.mark.parametrize("run", REF["runs"], ids=[r["name"] for r in REF["runs"]])
def test_potentials_match_the_converged_reference_run(run):
    ref = np.array(run["phi_half_dt"])
    coarse = np.array(run["phi"])
    scale = np.maximum(np.abs(ref), 1.0)  # relative, with a 1 V floor near zero crossings
    # The reference run itself is converged: halving its step changes nothing at this level.
    assert np.max(np.abs(coarse - ref) / scale) < 1e-8
    env, s, t, beam = objects(run["case"])
    ours = charging.propagate(env, s, t, beam, phi0_S_V=run["phi0_S_V"], phi0_T_V=run["phi0_T_V"], t_s=run["t_s"])
    got = np.column_stack([ours["phi_S_V"], ours["phi_T_V"]])
    err = np.max(np.abs(got - ref) / scale)
    print(f"{run['name']}: max relative difference {err:.2e}")
    assert err < 1e-6


# Runs whose last output is settled (many time constants): the reference's settled potentials.
SETTLED = ("eclipse-quiet-slow", "eclipse-hot-slow", "sunlit", "ram-sunlit")


@pytest.mark.parametrize("name", SETTLED)
def test_equilibria_match_the_settled_reference(name):
    run = next(r for r in REF["runs"] if r["name"] == name)
    env, s, t, beam = objects(run["case"])
    eq = charging.equilibrium(env, s, t, beam)
    assert eq["found"], eq
    ref = run["phi_half_dt"][-1]
    before = run["phi_half_dt"][-2]  # settled: the last two outputs (a decade apart) agree
    assert rel(before[0], ref[0]) < 1e-10 and rel(before[1], ref[1]) < 1e-10
    print(f"{name}: equilibrium {eq['phi_S_V']:.10g} V, {eq['phi_T_V']:.10g} V; reference {ref[0]:.10g}, {ref[1]:.10g}")
    assert rel(eq["phi_S_V"], ref[0]) < 1e-9
    assert rel(eq["phi_T_V"], ref[1]) < 1e-9


def test_no_equilibrium_with_ram_ions_in_eclipse():
    run = next(r for r in REF["runs"] if r["name"] == "ram-eclipse")
    env, s, t, beam = objects(run["case"])
    eq = charging.equilibrium(env, s, t, beam)
    assert not eq["found"] and "no potential" in eq["reason"]
    # The reference keeps charging: about -2.3 kV per decade of time from 1 s to 100 s.
    phi = np.array(run["phi_half_dt"])[:, 0]
    per_decade = np.diff(phi[-3:])
    assert np.all(per_decade < -1.5e3) and np.all(per_decade > -3e3)


def test_sunlit_case_at_0p1_s_steps_is_stable_where_the_reference_is_not():
    st = REF["stability"]
    env, s, t, beam = objects(st["case"])
    eq = charging.equilibrium(env, s, t, beam)
    assert 3.0 < eq["phi_S_V"] < 4.0  # settles a few volts positive
    ours = charging.propagate(env, s, t, beam, phi0_S_V=0.0, phi0_T_V=0.0, t_s=st["t_s"])
    assert np.allclose(ours["phi_S_V"], eq["phi_S_V"], rtol=1e-9, atol=0)
    assert np.allclose(ours["phi_T_V"], eq["phi_T_V"], rtol=1e-9, atol=0)
    # The reference's RK4 at the same 0.1 s period goes to tens or hundreds of kV negative.
    bsk = np.array(st["phi"])
    assert np.min(bsk) < -1e5
