# SPDX-License-Identifier: BSD-3-Clause
"""The tumble Monte Carlo: random tumbles (uniform attitude, random spin axis at 2 deg/s) on the
paper's set-up, each detumbled by the paper's law and by the hold guidance (docs/model.md §10).
Prints each guidance's fraction of runs that reach T/T0 <= 1e-2, with its Wilson 95 %
interval; the study writes its table, figures and summary into --out."""

import argparse
import json
from pathlib import Path

from touchless.studies import tumbles

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--quick", action="store_true", help="2 tumbles of 0.5 h instead of 40 of 240 h")
p.add_argument("--out", default=".", help="directory of the study's files")
args = p.parse_args()

n, hours = (2, 0.5) if args.quick else (40, 240.0)
summary = tumbles(Path(args.out) / "tumbles", n=n, hours=hours, guidances=("paper", "hold"), progress=False)
for name, res in summary["results"].items():
    s = res[f"success_1e-2_{hours:g}h"]
    lo, hi = s["wilson95"]
    print(f"{name}: {s['k']}/{res['runs']} reach T/T0 <= 1e-2 in {hours:g} h (Wilson 95 %: {lo:.2f}-{hi:.2f}), "
          f"median dV {res['dV_m_s']['median']:.3g} m/s")  # fmt: skip
print(json.dumps(summary["figures"]))
