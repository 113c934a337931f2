# SPDX-License-Identifier: BSD-3-Clause
"""A TOML scenario: fig8 with a 2-sphere control model, a larger potential and a wider
keep-out radius for the orbit optimizer, read by touchless.load_scenario (unknown keys and bad
values are rejected naming the file, the key and the value) and run."""

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

import touchless

SCENARIO = """\
preset = "fig8"
hours = 48
control_spheres = 2
phi_max_V = 25e3
[optimizer]
r_star_m = 20.0
"""

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--quick", action="store_true", help="1 h instead of the file's 48 h")
p.add_argument("--out", default=".", help="directory of the scenario file and the figure")
args = p.parse_args()

path = Path(args.out) / "my.toml"
path.write_text(SCENARIO)
s = touchless.load_scenario(path)
if args.quick:
    s.hours = 1.0
r = touchless.run(s, progress=False)
print(f"{path}: T/T0 = {r.T[-1] / r.T[0]:.4g} after {r.hours[-1]:g} h, min |r| = {r.stats['min_separation_m']:.2f} m")

fig, ax = plt.subplots()
ax.plot(r.r_H[:, 0], r.r_H[:, 1])
ax.set(xlabel="x (radial) [m]", ylabel="y (along-track) [m]", title="servicer in the Hill frame", aspect="equal")
fig.savefig(Path(args.out) / "toml_orbit.png", dpi=100)
