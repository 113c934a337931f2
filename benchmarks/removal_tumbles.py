# SPDX-License-Identifier: BSD-3-Clause
"""The whole removal (the shipped fig8-removal mission) on random tumbles: how many complete,
in how long, at what Delta-V (docs/tractor.md §3.3).

    .venv/bin/python benchmarks/removal_tumbles.py --n 24 --seed 20261224 [--rate-deg-s 2] [--json F]

Each tumble: the rate's direction uniform on the sphere at --rate-deg-s, the attitude uniform
(a normalised 4-d Gaussian quaternion, its scalar part made >= 0)."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from touchless import tractor

MISSION = Path(tractor.__file__).parent / "data" / "missions" / "fig8-removal.toml"


def tumbles(n: int, seed: int, rate_deg_s: float) -> list[tuple[list[float], list[float]]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        w = rng.normal(size=3)
        w *= rate_deg_s / np.linalg.norm(w)
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        if q[0] < 0:
            q = -q
        out.append((w.tolist(), q.tolist()))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=24)
    ap.add_argument("--seed", type=int, default=20261224)
    ap.add_argument("--rate-deg-s", type=float, default=2.0)
    ap.add_argument("--file", default=str(MISSION), help="the mission file (default: the shipped fig8-removal)")
    ap.add_argument("--json", help="write every run's summary here")
    a = ap.parse_args()
    rows = []
    for i, (w, q) in enumerate(tumbles(a.n, a.seed, a.rate_deg_s)):
        t0 = time.perf_counter()
        r = tractor.mission(a.file, omega0_deg_s=w, quat0_BN=q)
        wall = time.perf_counter() - t0
        det = r.phases[0]
        row = {"i": i, "omega0_deg_s": w, "quat0_BN": q, "status": r.status,
               "exits": [p["exit"] for p in r.phases], "days": r.t_end_s / 86400,
               "detumble_days": det["t_end_s"] / 86400, "dv_detumble_m_s": det["dv_S_m_s"],
               "dv_total_m_s": r.dv_S_m_s, "propellant_kg": r.propellant_kg, "delta_a_km": r.delta_a_m / 1e3,
               "min_separation_m": r.min_separation_m, "switches": det["switches"], "wall_s": wall}
        rows.append(row)
        print(f"{i:3d} {r.status:<22} {' '.join(row['exits']):<28} detumble {row['detumble_days']:6.2f} d "
              f"dV {row['dv_detumble_m_s']:5.2f}/{row['dv_total_m_s']:6.2f} m/s  da {row['delta_a_km']:6.1f} km "
              f"sep_min {row['min_separation_m']:6.3f} m  wall {wall:5.1f} s", flush=True)
    done = [r for r in rows if r["status"] == "completed"]
    med = lambda k, rs: float(np.median([r[k] for r in rs])) if rs else float("nan")  # noqa: E731
    print(f"\n{len(done)}/{len(rows)} complete; median over those: detumble {med('detumble_days', done):.2f} d, "
          f"mission {med('days', done):.1f} d, dV detumble {med('dv_detumble_m_s', done):.2f} m/s, "
          f"dV total {med('dv_total_m_s', done):.2f} m/s, propellant {med('propellant_kg', done):.3f} kg; "
          f"min separation over all runs {min(r['min_separation_m'] for r in rows):.3f} m; "
          f"median wall {med('wall_s', rows):.1f} s")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
