# SPDX-License-Identifier: BSD-3-Clause
"""The 3-D viewer: one self-contained HTML page (data, style and drawing code inline, no
network) that animates the tumbling box-and-panel and the servicer on its relative orbit in
the Hill frame, coloured by the sign of the servicer's potential, with a time slider and the
energy beside it. Open the page in any browser; this script also saves the energy as a PNG."""

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

import touchless
from touchless.viewer import write_viewer

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--quick", action="store_true", help="2 h instead of 48 h")
p.add_argument("--out", default=".", help="directory of the result, the page and the figure")
args = p.parse_args()
out = Path(args.out)

r = touchless.run("fig8", hours=2 if args.quick else 48, progress=False)
h5 = r.save(out / "fig8.h5")
page = write_viewer(h5, out / "fig8.html", max_frames=500)
print(f"{page}: {page.stat().st_size / 1e3:.0f} kB for {len(r)} samples, T/T0 = {r.T[-1] / r.T[0]:.4g}")

plt.plot(r.hours, r.T)
plt.xlabel("time [h]"), plt.ylabel("T [J]")
plt.savefig(out / "viewer_energy.png", dpi=100)
