# SPDX-License-Identifier: BSD-3-Clause
"""fig8 in ten lines: the paper's Fig 8 detumble (optimized orbit, 3-sphere control), its energy
ratio T/T0, and the body rates saved as a figure."""

import argparse

import matplotlib.pyplot as plt

import touchless

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--quick", action="store_true", help="2 h instead of 240 h")
p.add_argument("--out", default=".", help="directory of the figure")
args = p.parse_args()

r = touchless.run("fig8", hours=2 if args.quick else 240, progress=False)
print(f"fig8: T/T0 = {r.T[-1] / r.T[0]:.4g} after {r.hours[-1]:g} h, {r.stats['switches']} switches")
plt.plot(r.hours, r.omega_deg_s, lw=0.5)
plt.xlabel("time [h]"), plt.ylabel("omega_BN_B [deg/s]")
plt.savefig(f"{args.out}/fig8_rates.png", dpi=100)
