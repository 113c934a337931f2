# SPDX-License-Identifier: BSD-3-Clause
"""Generates charging_bsk.json: the reference simulator's own numbers for tests/python/test_charging_reference.py.

Run in an environment with the reference simulator installed (it is not a test dependency: it is
large and pins its own numpy), from this directory:

    python -m venv venv-bsk && venv-bsk/bin/pip install bsk==2.12.1 numpy
    venv-bsk/bin/python make_charging_reference.py        # ~2 min, writes charging_bsk.json

Contents (every number is bsk's output, nothing is computed here except the inputs):
- "currents": random cases over plasma, light, beam and potentials (both ion regimes, blocked
  and open beams, phi = 0 exactly), each with bsk's eight published currents at those potentials.
- "runs": potentials at output times from RK4 runs at a small task period dt and at dt/2 (so the
  test can check that the reference run itself is converged before comparing with it).
- "stability": the sunlit case integrated by bsk at a 0.1 s task period (its RK4 is unstable there).
"""

from __future__ import annotations

import json
import math
import platform
import time
from pathlib import Path

import numpy as np

import bsk_charging as ref

BASE = {
    "plasma": dict(n_e_m3=1e6, T_e_eV=1e3, n_i_m3=1e6, T_i_eV=5e2, ion_bulk_speed_m_s=0.0,
                   photo_current_A_m2=2e-5, T_photo_eV=2.0),
    "servicer": dict(capacitance_F=2.2253e-10, area_m2=50.27, sunlit_area_m2=12.57, speed_m_s=3074.66),
    "target": dict(capacitance_F=2.78e-10, area_m2=64.0, sunlit_area_m2=24.0, speed_m_s=3074.66),
    "beam": None,
}


def variant(plasma=None, servicer=None, target=None, beam=None) -> dict:
    c = json.loads(json.dumps(BASE))
    c["plasma"].update(plasma or {})
    c["servicer"].update(servicer or {})
    c["target"].update(target or {})
    c["beam"] = beam
    return c


def random_case(rng: np.random.Generator, k: int) -> tuple[dict, float, float]:
    lu = lambda lo, hi: float(10 ** rng.uniform(math.log10(lo), math.log10(hi)))  # noqa: E731
    plasma = dict(n_e_m3=lu(1e4, 1e8), T_e_eV=lu(1.0, 3e4), n_i_m3=lu(1e4, 1e8), T_i_eV=lu(1e-3, 3e4),
                  ion_bulk_speed_m_s=float(rng.choice([0.0, rng.uniform(0, 6e5)])),
                  photo_current_A_m2=lu(1e-6, 1e-4), T_photo_eV=lu(0.5, 5.0))
    craft = []
    for _ in range(2):
        A = lu(1.0, 200.0)
        lit = float(rng.choice([0.0, rng.uniform(0, 0.5 * A)]))
        craft.append(dict(capacitance_F=lu(1e-11, 1e-9), area_m2=A, sunlit_area_m2=lit,
                          speed_m_s=float(rng.uniform(0, 8000))))
    beam = None
    if k % 3:
        beam = dict(energy_eV=lu(10.0, 5e4), current_A=lu(1e-6, 2e-3), alpha=float(rng.uniform(0, 1)))
    kind = k % 5
    if kind == 0:
        phi_S = phi_T = 0.0
    elif kind == 1 and beam:  # near or past the beam cut-off
        phi_T = float(rng.uniform(-3e4, 3e4))
        phi_S = phi_T + beam["energy_eV"] + float(rng.uniform(-100, 100))
    else:
        phi_S, phi_T = (float(x) for x in rng.uniform(-3e4, 3e4, 2) * 10 ** rng.uniform(-4, 0, 2))
    return dict(plasma=plasma, servicer=craft[0], target=craft[1], beam=beam), phi_S, phi_T


def currents_cases(n: int) -> list[dict]:
    rng = np.random.default_rng(12)
    out = []
    for k in range(n):
        case, phi_S, phi_T = random_case(rng, k)
        cur, phi = ref.currents_at(case, phi_S, phi_T)
        assert phi == (phi_S, phi_T), (phi, phi_S, phi_T)  # the potentials did not move
        out.append(dict(case=case, phi_S_V=phi_S, phi_T_V=phi_T, currents=cur))
    return out


def run(name: str, case: dict, phi0: tuple[float, float], dt_s: float, t_out: list[float]) -> dict:
    """Potentials at t_out from bsk RK4 runs at dt and dt/2."""
    res = {"name": name, "case": case, "phi0_S_V": phi0[0], "phi0_T_V": phi0[1], "dt_s": dt_s, "t_s": t_out}
    for key, dt in (("phi", dt_s), ("phi_half_dt", dt_s / 2)):
        dt_ns = round(dt * 1e9)
        assert dt_ns >= 1 and all(round(t * 1e9) % dt_ns == 0 for t in t_out)
        r = ref.Run(case, phi0[0], phi0[1], dt_ns)
        t0 = time.time()
        res[key] = [list(r.run_to(round(t * 1e9))) for t in t_out]
        print(f"{name} dt={dt:g}: {time.time() - t0:.1f} s", flush=True)
    return res


def main() -> None:
    eclipse = dict(servicer=dict(sunlit_area_m2=0.0), target=dict(sunlit_area_m2=0.0))
    beam = dict(energy_eV=20e3, current_A=250e-6, alpha=0.9)
    fast = [1e-6, 1e-5, 1e-4, 1e-3]
    slow = [1e-2, 1e-1, 1.0, 10.0, 100.0]
    runs = [
        # Eclipse, thermal ions: plasma charging only (ms-0.1 s), to -2.4 kV; quiet and disturbed.
        run("eclipse-quiet-fast", variant(**eclipse), (0.0, 0.0), 1e-7, fast),
        run("eclipse-quiet-slow", variant(**eclipse), (0.0, 0.0), 1e-4, slow),
        run("eclipse-hot-slow", variant(plasma=dict(T_e_eV=1.2e4, T_i_eV=6e3), **eclipse), (0.0, 0.0), 1e-4, slow),
        # Eclipse with the beam: the target throttles the beam at its cut-off (tens of us).
        run("eclipse-beam", variant(beam=beam, **eclipse), (0.0, 0.0), 2e-7, [*fast, 1e-2, 1e-1]),
        # Sunlit, no beam: photoemission at phi > 0 (1-2 us time constants), settles at +3.6 V.
        run("sunlit", variant(), (0.0, 0.0), 1e-8, [*fast, 1e-2]),
        # Sunlit with the beam, from charged craft.
        run("sunlit-beam", variant(beam=beam), (1e3, -5e3), 1e-8, [*fast, 1e-2]),
        # Ram ions on the sunlit area (ion bulk speed 4e5 m/s, cold ions): sunlit and eclipse.
        run("ram-sunlit", variant(plasma=dict(T_i_eV=1.0, ion_bulk_speed_m_s=4e5)), (0.0, 0.0), 1e-8, [*fast, 1e-2]),
        run("ram-eclipse", variant(plasma=dict(T_i_eV=1.0, ion_bulk_speed_m_s=4e5), **eclipse), (0.0, 0.0), 1e-4,
            slow),
    ]
    # The sunlit case at a 0.1 s task period (what an ordinary task rate gives).
    r = ref.Run(variant(), 0.0, 0.0, round(0.1e9))
    stab_t = [0.1 * k for k in range(1, 11)]
    stability = dict(case=variant(), dt_s=0.1, t_s=stab_t, phi=[list(r.run_to(round(t * 1e9))) for t in stab_t])
    import Basilisk

    out = dict(
        generator="tests/python/reference/make_charging_reference.py",
        reference=f"bsk {getattr(Basilisk, '__version__', '2.12.1')} spacecraftChargingDynamics",
        python=platform.python_version(),
        currents=currents_cases(300),
        runs=runs,
        stability=stability,
    )
    Path(__file__).with_name("charging_bsk.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
