# SPDX-License-Identifier: BSD-3-Clause
"""Generates msm_nbody_bsk.json: the reference simulator's own N-body MSM numbers for
tests/python/test_msm_nbody.py.

Run in an environment with the reference simulator installed (it is not a test dependency), from
this directory:

    python -m venv venv-bsk && venv-bsk/bin/pip install bsk==2.12.1 numpy
    venv-bsk/bin/python make_msm_nbody_reference.py        # a second, writes msm_nbody_bsk.json

Contents (every output number is bsk's msmForceTorque, run for one update by basilisk_msm() of
python/touchless/basilisk.py; nothing is computed here except the inputs):
- "basilisk-unit-test": the three craft of bsk's own test (AVSLab/basilisk,
  src/simulation/dynamics/msmForceTorque/_UnitTest/test_msmForceTorque.py);
- "random-K": 2..5 craft with 1..4 spheres each, random MRP attitudes (some |sigma| > 1, the shadow
  set), potentials of either sign, craft kept apart so that no spheres of two craft touch.
Each case: craft (radii [m], positions_B [m] from the body origin, r_BN_N [m], sigma_BN, phi_V
[V]), force_N [N] (inertial), torque_B [N m] (body frame, about the body origin), charges [C].
"""

from __future__ import annotations

import importlib.util
import json
import platform
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("basilisk_msm", HERE.parents[2] / "python" / "touchless" / "basilisk.py")
example = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(example)


def unit_test_craft() -> list[dict]:
    p, r = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [14.0, 5.0, 6.0]], [1.0, 2.0, 1.5]
    return [
        dict(radii=r[:2], positions_B=p[:2], r_BN_N=[10.0, 2.0, 3.0], sigma_BN=[0.1, 0.2, 0.3], phi_V=30e3),
        dict(radii=r, positions_B=p, r_BN_N=[-10.0, -2.0, 3.0], sigma_BN=[-0.1, 0.2, 0.3], phi_V=-10e3),
        dict(radii=r[:2], positions_B=p[:2], r_BN_N=[1.0, 1.0, 0.0], sigma_BN=[0.1, 0.2, -0.3], phi_V=20e3),
    ]


def random_craft(rng: np.random.Generator, m: int) -> list[dict]:
    craft = []
    for c in range(m):
        n = int(rng.integers(1, 5))
        radii = rng.uniform(0.3, 1.5, n)
        pos = rng.uniform(-3.0, 3.0, (n, 3))
        for i in range(n):  # spheres of one craft apart from each other (well conditioned)
            while any(np.linalg.norm(pos[i] - pos[j]) < 1.1 * (radii[i] + radii[j]) for j in range(i)):
                pos[i] = rng.uniform(-3.0, 3.0, 3)
        # craft on a ring 12 m per craft around, each within 8 m of its origin: no contact
        angle = 2 * np.pi * c / m
        ring = 6.0 * m / np.pi + 6.0
        r_BN_N = ring * np.array([np.cos(angle), np.sin(angle), 0.0]) + rng.uniform(-1.0, 1.0, 3)
        sigma = rng.uniform(-0.6, 0.6, 3)
        if rng.uniform() < 0.3:
            sigma = -sigma / (sigma @ sigma)  # the shadow set, |sigma| > 1
        craft.append(dict(radii=radii.tolist(), positions_B=pos.tolist(), r_BN_N=r_BN_N.tolist(),
                          sigma_BN=sigma.tolist(), phi_V=float(rng.uniform(-30e3, 30e3))))
    return craft


def case(name: str, craft: list[dict]) -> dict:
    force, torque, charges = example.basilisk_msm(craft)
    return {"name": name, "craft": craft, "force_N": force.tolist(), "torque_B": torque.tolist(),
            "charges": [q.tolist() for q in charges]}


def main() -> None:
    from Basilisk import __version__ as bsk_version  # noqa: PLC0415

    rng = np.random.default_rng(20261220)
    cases = [case("basilisk-unit-test", unit_test_craft())]
    cases += [case(f"random-{k}", random_craft(rng, 2 + k % 4)) for k in range(12)]
    out = {
        "generator": "tests/python/reference/make_msm_nbody_reference.py",
        "reference": f"bsk {bsk_version} msmForceTorque",
        "python": platform.python_version(),
        "k_c": example.K_C_BASILISK,
        "cases": cases,
    }
    (HERE / "msm_nbody_bsk.json").write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {len(cases)} cases to msm_nbody_bsk.json")


if __name__ == "__main__":
    main()
