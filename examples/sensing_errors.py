# SPDX-License-Identifier: BSD-3-Clause
"""Potential sensing errors: the controller reads both potentials with a 5 % bias, a 5 %
Gauss-Markov error (60 s correlation) or a 5 % white error (docs/charging.md §11), and switches
on what it reads. Prints each run's energy ratio against exact readings."""

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

import touchless

CASES = {
    "exact": {},
    "bias 5 %": {"sensing_bias": 0.05},
    "Gauss-Markov 5 %": {"sensing_gm_std": 0.05, "sensing_gm_tau_s": 60.0},
    "white 5 %": {"sensing_white_std": 0.05},
}

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--quick", action="store_true", help="1 h instead of 48 h")
p.add_argument("--out", default=".", help="directory of the figure")
args = p.parse_args()

fig, ax = plt.subplots()
drained = {}
for name, overrides in CASES.items():
    # The readings are of the achieved potentials; with charging off these are the commanded ones.
    r = touchless.run("fig8", hours=1 if args.quick else 48, progress=False, **overrides)
    drained[name] = 1 - r.T[-1] / r.T[0]
    print(f"{name}: T/T0 = {r.T[-1] / r.T[0]:.6g}, drained {drained[name] / drained['exact']:.4%} of the exact "
          f"readings' drain, {r.stats['switches']} switches")  # fmt: skip
    ax.plot(r.hours, r.T / r.T[0], label=name)
ax.set(xlabel="time [h]", ylabel="T / T0"), ax.legend()
fig.savefig(Path(args.out) / "sensing_errors.png", dpi=100)
