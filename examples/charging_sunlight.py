# SPDX-License-Identifier: BSD-3-Clause
"""Charging in the loop in sunlight: fig8 with the potentials made by an electron beam and a
servicer emitter through the charging dynamics (docs/charging.md §10), the sunlit areas
following the attitude and the Earth's shadow (Sun along the N frame's x axis), against the
ideal potentials. The target's photoemission needs 600-750 uA of beam: a 1 mA beam holds
the potentials, a 0.3 mA one does not. Prints the energy ratios and the beam energy."""

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

import touchless

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--quick", action="store_true", help="0.5 h instead of 48 h")
p.add_argument("--out", default=".", help="directory of the figure")
args = p.parse_args()

hours = 0.5 if args.quick else 48.0
sun = {"charging": True, "charging_sun_N": [1.0, 0.0, 0.0], "charging_sunlit_area_S_m2": 0.0,
       "charging_sunlit_area_T_m2": 0.0}  # fmt: skip
runs = {"ideal": {}, "sunlit, 1 mA beam": sun, "sunlit, 0.3 mA beam": {**sun, "charging_I_beam_max_A": 3e-4}}
results = {name: touchless.run("fig8", hours=hours, progress=False, **o) for name, o in runs.items()}
for name, r in results.items():
    print(f"{name}: T/T0 = {r.T[-1] / r.T[0]:.6g} after {r.hours[-1]:g} h, mean phi_T {r.phi_T_achieved.mean():.0f} V, "
          f"beam energy {r.stats['charging_beam_energy_J']:.4g} J")  # fmt: skip

fig, ax = plt.subplots(2, 1, sharex=True)
for name, r in results.items():
    ax[0].plot(r.hours, r.phi_T_achieved / 1e3, lw=0.8, label=name)
    ax[1].plot(r.hours, r.T / r.T[0], label=name)
ax[0].set(ylabel="target potential [kV]"), ax[1].set(xlabel="time [h]", ylabel="T / T0"), ax[1].legend()
fig.savefig(Path(args.out) / "charging_sunlight.png", dpi=100)
