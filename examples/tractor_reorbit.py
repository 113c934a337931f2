# SPDX-License-Identifier: BSD-3-Clause
"""The electrostatic tractor (docs/tractor.md): a 500 kg servicer, 30 m ahead at +25 kV, tugs a
2,000 kg target at -25 kV out of GEO. Prints the days and the servicer's Delta-V and propellant
for the rise, ideal potentials against the charging model's with a 5 mA beam, and draws the
target's semimajor axis. The whole removal of fig8's target (detumble, transfer, tug) is the
shipped mission: touchless mission fig8-removal --out DIR."""

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from touchless import tractor

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--quick", action="store_true", help="a 20 km rise instead of 300 km")
p.add_argument("--out", default=".", help="directory of the figure")
args = p.parse_args()

rise_m = 20e3 if args.quick else 300e3
common = dict(delta_a_target_m=rise_m, hours=9600.0, isp_s=3000.0, output_dt_s=3600.0)
runs = {
    "ideal +-25 kV": tractor.run(**common),
    "charging, 5 mA beam": tractor.run(potentials="charging", beam_current_max_A=5e-3, emitter_current_max_A=5e-3,
                                       **common),
}
fig, ax = plt.subplots()
for name, r in runs.items():
    print(f"{name}: {rise_m / 1e3:g} km in {r.t_end_s / 86400:.1f} days, dV_S = {r.dv_S_m_s:.2f} m/s, "
          f"propellant {r.propellant_kg:.3f} kg, wall {r.wall_s:.2f} s")
    ax.plot(r.days, (r["a_T_m"] - r["a_T_m"][0]) / 1e3, label=name)
ax.set_xlabel("days")
ax.set_ylabel("target semimajor-axis rise [km]")
ax.grid(True, alpha=0.3)
ax.legend()
fig.savefig(Path(args.out) / "tractor_reorbit.png", dpi=100)
