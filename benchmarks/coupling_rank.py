# SPDX-License-Identifier: BSD-3-Clause
"""How far a large truth model's MSM solve can be reduced (issue 10: the 400-sphere truth).

For one servicer sphere at r, every evaluation needs g = S_TT^-1 c(r), with the couplings
c_i(r) = 1 / |r - rho_i| to the N target spheres: O(N^2) per evaluation. A reduction to
a basis of k vectors costs O(N k) per evaluation, so it pays only for k well below N.
This script measures two such k for the fitted surface models
(python/touchless/data/models/*-smsm-400.toml) over the servicer positions a run can
reach (12-25 m from the CM, all directions):

* the multipole degree L at which an expansion about the CM converges to 1e-9. Terms
  fall as (rho_max / r)^L, and the count of coefficients is (L + 1)^2;
* the numerical rank of the coupling vectors at 1e-6, 1e-9 and 1e-12: the smallest k
  that any linear reduction can have, multipoles or not.

Run it with the project's venv from the repository root:

    .venv/bin/python benchmarks/coupling_rank.py [--samples 3000] [--r-min 12] [--r-max 25]
"""

from __future__ import annotations

import argparse
import math
import tomllib
from pathlib import Path

import numpy as np

MODELS = Path(__file__).resolve().parents[1] / "python" / "touchless" / "data" / "models"
#: [m] the box-and-panel's CM in its model frame O (docs/model.md §1); the cylinder's is its centroid.
CM_BOX_O = np.array([0.0, 0.238, 0.9775])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=3000)
    ap.add_argument("--r-min", type=float, default=12.0, help="[m] nearest servicer distance from the CM")
    ap.add_argument("--r-max", type=float, default=25.0, help="[m] farthest servicer distance from the CM")
    ap.add_argument("--r-ref", type=float, default=17.5, help="[m] the distance the convergence ratio is given at")
    a = ap.parse_args()
    if not (0 < a.r_min < a.r_max) or a.samples < 10:
        raise SystemExit(f"need 0 < r_min < r_max and samples >= 10 (got {a.r_min}, {a.r_max}, {a.samples})")
    rng = np.random.default_rng(0)
    print(f"servicer at {a.r_min:g}-{a.r_max:g} m from the CM, all directions, {a.samples} positions\n")
    print(f"{'model':26} {'N':>4} {'rho_max [m]':>11} {'ratio':>6} {'L(1e-9)':>7} {'(L+1)^2':>7}  rank at 1e-6 / 1e-9 / 1e-12")
    for name in ("box-and-panel-smsm-400", "cylinder-smsm-400"):
        d = tomllib.loads((MODELS / f"{name}.toml").read_text())
        P = np.asarray(d["position_O_m"], dtype=float)
        cm = CM_BOX_O if name.startswith("box") else P.mean(axis=0)
        rho_max = float(np.linalg.norm(P - cm, axis=1).max())
        ratio = rho_max / a.r_ref
        L = math.ceil(math.log(1e-9) / math.log(ratio))
        u = rng.normal(size=(a.samples, 3))
        u /= np.linalg.norm(u, axis=1)[:, None]
        r = (a.r_min + (a.r_max - a.r_min) * rng.random(a.samples))[:, None] * u + cm
        C = 1.0 / np.linalg.norm(r[:, None, :] - P[None, :, :], axis=2)  # couplings, one row per position
        sv = np.linalg.svd(C, compute_uv=False)
        sv /= sv[0]
        ranks = " / ".join(str(int((sv > t).sum())) for t in (1e-6, 1e-9, 1e-12))
        print(f"{name:26} {len(P):>4} {rho_max:>11.2f} {ratio:>6.3f} {L:>7} {(L + 1) ** 2:>7}  {ranks}")


if __name__ == "__main__":
    main()
