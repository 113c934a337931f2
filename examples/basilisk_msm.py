# SPDX-License-Identifier: BSD-3-Clause
"""The same two bodies in touchless and in Basilisk's msmForceTorque: the box-and-panel target
(Table 3's 3 spheres) and a 2 m servicer sphere at -20 kV / +20 kV. Prints each code's target
force and torque about the CM in the target frame B, and their differences; the Basilisk half
runs where the bsk package is importable (docs/basilisk.md §3 states the conversions: k_c fixed
at 8.99e9, Basilisk's torque about the body origin, its force in N)."""

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from touchless import basilisk

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--quick", action="store_true", help="(one MSM evaluation either way)")
p.add_argument("--out", default=".", help="directory of the figure")
args = p.parse_args()

try:
    import Basilisk  # noqa: F401

    have_bsk = True
except ImportError:
    have_bsk = False
results = basilisk.compare(use_basilisk=have_bsk)
for name, r in results.items():
    print(f"{name:25s} F_B = {np.array2string(r['force_B'], precision=9)} N")
    print(f"{'':25s} L_B = {np.array2string(r['torque_cm_B'], precision=9)} N m")
ref = results.get("Basilisk msmForceTorque", results["touchless MsmInteraction"])
for name, r in results.items():
    dF = np.linalg.norm(r["force_B"] - ref["force_B"]) / np.linalg.norm(ref["force_B"])
    print(f"{name:25s} force differs from the reference by {dF:.1e}")
if not have_bsk:
    print("Basilisk is not importable here: its half is skipped (pip install bsk==2.12.1 to compare).")

fig, ax = plt.subplots(1, 2, figsize=(8, 3))
for k, (name, r) in enumerate(results.items()):
    ax[0].bar(np.arange(3) + 0.25 * k, r["force_B"] * 1e3, width=0.25, label=name)
    ax[1].bar(np.arange(3) + 0.25 * k, r["torque_cm_B"] * 1e3, width=0.25)
ax[0].set_ylabel("target force [mN], B")
ax[1].set_ylabel("torque about CM [mN m], B")
for a in ax:
    a.set_xticks(np.arange(3) + 0.25, ["x", "y", "z"])
ax[0].legend(fontsize=7)
fig.tight_layout()
fig.savefig(Path(args.out) / "basilisk_msm.png", dpi=100)
