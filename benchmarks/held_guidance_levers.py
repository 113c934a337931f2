# SPDX-License-Identifier: BSD-3-Clause
"""The levers of the held guidance (docs/model.md §10.7) on the tumbles study's states (seed 19,
2 deg/s, table3, 240 h), each alone, with the per-state bound.
Usage: .venv/bin/python benchmarks/held_guidance_levers.py N OUT_DIR [NAME,NAME,...]"""
import sys
import time
import numpy as np, pandas as pd
import touchless
from touchless import guidance as g
from touchless.studies.tumbles import tumbles, GUIDANCES
n = int(sys.argv[1]); out = sys.argv[2]
H = GUIDANCES["hold"]
levers = {
    "paper": {},
    "hold": H,
    "hold-dwell30": {**H, "dwell_s": 30.0},
    "hold-dwell40": {**H, "dwell_s": 40.0},
    "hold-dwell60": {**H, "dwell_s": 60.0},
    "hold-dwell120": {**H, "dwell_s": 120.0},
    "hold-hyst0.1": {**H, "switch_hysteresis": 0.1},
    "hold-stall": GUIDANCES["hold-stall"],
}
if len(sys.argv) > 3:
    levers = {k: v for k, v in levers.items() if k in sys.argv[3].split(",")}
t0 = time.time()
tumbles(out, n=n, hours=240, seed=19, guidances=levers, workers=2, progress=False)
runs = pd.read_csv(f"{out}/tumbles_runs.csv")
s = touchless.scenario("fig8")
L = g.torque_authority(s)
runs["t_bound_h"] = [g.detumble_time_bound_h(s, [r.omega0_BN_B_rad_s_x, r.omega0_BN_B_rad_s_y, r.omega0_BN_B_rad_s_z], L)
                     for r in runs.itertuples()]
runs["t_over_bound"] = runs["t_1e-2_h"] / runs["t_bound_h"]
runs["switches_per_h"] = runs["switches"] / runs["hours_simulated"]
rows = []
for name in levers:
    d = runs[runs.guidance == name]
    ok = d["t_1e-2_h"] <= 240
    rows.append({"guidance": name, "reach_1e-2": f"{ok.sum()}/{len(d)}", "median_t_h": np.median(np.where(ok, d["t_1e-2_h"], np.inf)),
                 "median_dV_to_1e-2": d["dV_to_1e-2_m_s"].median(), "median_dV_240h": d["dV_m_s"].median(),
                 "median_switches_per_h": d["switches_per_h"].median(), "min_sep_m": d["min_separation_m"].min(),
                 "median_t_over_bound": np.median(np.where(ok, d["t_over_bound"], np.inf)),
                 "min_t_over_bound": d["t_over_bound"].min(), "median_wall_s": d["engine_wall_s"].median()})
tab = pd.DataFrame(rows)
print("L_max", L, "N m; bound median", runs["t_bound_h"].median(), "h")
print(tab.to_string(index=False))
tab.to_csv(f"{out}/levers.csv", index=False)
print("wall", time.time() - t0)
