# SPDX-License-Identifier: BSD-3-Clause
"""A model fitted to the boundary-element field and used as the truth: a 2-sphere volume MSM
of the box-and-panel is fitted to BEM forces and torques, its errors against the field are
compared with the paper's Table 3 model, and fig8 is run with the fitted model as truth and
Table 3's 3-sphere model as the controller's.

--quick fits to the BEM dataset committed with the tests (tests/python/reference/, computed
by touchless.fields.fit.bem_dataset); without it the dataset is solved here (bempp-cl, a few
minutes; cached in --out)."""

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

import touchless
from touchless.fields import fit
from touchless.models import load_model

CM_B_M = (0.0, 0.238, 0.9775)  # [m] the box-and-panel's CM from the bus centre O (docs/model.md §1)

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--quick", action="store_true", help="the committed dataset and a 1 h run (else: solve, 48 h)")
p.add_argument("--out", default=".", help="directory of the figure (and the BEM cache)")
args = p.parse_args()

if args.quick:
    ds = fit.Dataset.load(Path(__file__).resolve().parents[1] / "tests/python/reference/bem-box-and-panel-fit.npz")
else:
    from touchless import fields

    target = fields.box_and_panel()
    positions = fit.sample_positions(48, 12.0, 30.0, CM_B_M, target=target)
    ds = fit.bem_dataset(target, positions, CM_B_M, cache=Path(args.out) / "cache")

fitted = fit.fit_volume(2, ds, name="bem-fit-2")  # also the fit's cost and diagnostics
models = {"fitted 2": {k: fitted[k] for k in ("name", "radius_m", "position_O_m", "provenance")},
          "table3-3": load_model("table3-3")}  # fmt: skip
for name, model in models.items():
    e = fit.summarize(fit.msm_errors(model, ds))
    print(f"{name}: median |F| error {e['dF_median']:.3%}, median |L| error {e['dL_median']:.3%} against BEM")

hours = 1 if args.quick else 48
r = touchless.run("fig8", truth_model=models["fitted 2"], control_model="table3-3", hours=hours, progress=False)
print(f"fig8 with the fitted truth: T/T0 = {r.T[-1] / r.T[0]:.4g} after {r.hours[-1]:g} h")

for name, model in models.items():
    err = fit.msm_errors(model, ds)
    plt.semilogy(err["r"], err["dF"], ".", label=name)
plt.xlabel("distance from the CM [m]"), plt.ylabel("relative |F| error against BEM"), plt.legend()
plt.savefig(Path(args.out) / "bem_truth_errors.png", dpi=100)
