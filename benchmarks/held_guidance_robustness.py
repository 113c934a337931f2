# SPDX-License-Identifier: BSD-3-Clause
"""Robustness and rates of the hold-dwell guidance (docs/model.md §10.7) on the tumbles study's
states (seed 19): CASE = cm (believed CM off by 0.1 m, a random direction per state, seed 30),
control2 (2-sphere control), rate1 (1 deg/s), rate3 (3 deg/s, 720 h).
Usage: .venv/bin/python benchmarks/held_guidance_robustness.py CASE N"""
import sys
import time
from concurrent.futures import ThreadPoolExecutor
import numpy as np, pandas as pd
import touchless
from touchless.studies.tumbles import GUIDANCES, tumble_samples, tumble_metrics
from touchless.sweep.plan import draw_samples
case, n = sys.argv[1], int(sys.argv[2])
H = dict(GUIDANCES["hold-dwell"])
rate, hours, extra = 2.0, 240.0, {}
if case == "cm":
    pass
elif case == "control2":
    extra = {"control_spheres": 2}
elif case == "rate1":
    rate = 1.0
elif case == "rate3":
    rate, hours = 3.0, 720.0
states = draw_samples(tumble_samples(rate), n, 19)
base = touchless.scenario("fig8", hours=hours, **H, **extra)
cm = np.asarray(base.mass_properties().cm_B_m)
rng = np.random.default_rng(30)
dirs = rng.normal(size=(n, 3)); dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
def one(i):
    over = dict(states[i])
    if case == "cm":
        over["believed_cm_B_m"] = (cm + 0.1 * dirs[i]).tolist()
    try:
        r = touchless.run(touchless.scenario(base, **over), progress=False)
        m = tumble_metrics(r); m["status"] = "ok" if r.completed else "failed"
    except Exception as e:  # a failed run keeps its partial result in the exception
        p = getattr(e, "partial", None)
        m = tumble_metrics(p) if p is not None and len(p) > 1 else {}
        m["status"] = f"error: {e}"[:200]
    return m
t0 = time.time()
with ThreadPoolExecutor(2) as ex:
    d = pd.DataFrame(list(ex.map(one, range(n))))
d.to_csv(f"robust_{case}_{n}.csv", index=False)
ok = d["t_1e-2_h"] <= hours
print(case, f"rate {rate} deg/s, {hours:g} h:", f"{ok.sum()}/{n} reach 1e-2;",
      "median t", np.median(np.where(ok, d["t_1e-2_h"], np.inf)), "h; median dV to 1e-2", d["dV_to_1e-2_m_s"].median(),
      "; switches/h", d["switches_per_h"].median(), "; min sep", d["min_separation_m"].min(),
      "; failed", (d["status"] != "ok").sum(), "; wall", time.time() - t0)
