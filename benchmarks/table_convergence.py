# SPDX-License-Identifier: BSD-3-Clause
"""Convergence of a tabulated truth (docs/fields.md "Tabulated interactions"): the table
against the direct truth it replaces on held-out random points, per radial band, for a
list of resolutions.

    .venv/bin/python benchmarks/table_convergence.py                      # Table 3, 1-sphere servicer
    .venv/bin/python benchmarks/table_convergence.py --model box-and-panel-gsmsm-400 --grids 48x24
    .venv/bin/python benchmarks/table_convergence.py --grids 48x24@0,48x24@0.5   # radial focus (fraction of r_min)

Errors at the potentials (+-20 kV, -20 kV): |F| relative to |F|, |L| relative to
max(|L|, 1 % of the median |L|), the capacitance entries relative to the largest entry.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import touchless
from touchless import _core


def errors(s, table, p):
    """Per point: the largest |F| and |L| error of the two potential signs, and the C error
    (the engine's held-out measures, _core.table_errors)."""
    e = _core.table_errors(table, p, _core.truth_coefficients(s, p), 20e3, -20e3)
    n = p.shape[0]
    return {"F": e["F"].reshape(n, 2).max(axis=1), "L": e["L"].reshape(n, 2).max(axis=1), "C": e["C"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="table3-3")
    ap.add_argument("--servicer-spheres", type=int, default=1)
    ap.add_argument("--grids", default="12x12,24x24,48x24,64x32,96x48",
                    help="n_face x n_radial[@radial_focus], comma separated (focus default: the default grid's)")
    ap.add_argument("--r-min", type=float, default=12.5)
    ap.add_argument("--r-max", type=float, default=40.0)
    ap.add_argument("--points", type=int, default=4000)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    s = touchless.scenario("fig8", truth_model=args.model, servicer_spheres=args.servicer_spheres)
    rng = np.random.default_rng(2026)
    d = rng.normal(size=(args.points, 3))
    r = rng.uniform(args.r_min, args.r_max, size=args.points)
    p = d / np.linalg.norm(d, axis=1)[:, None] * r[:, None]
    bands = [args.r_min, 14, 17, 20, 25, 30, args.r_max + 1e-9]
    print(f"model {args.model}, servicer {args.servicer_spheres} sphere(s), contact {_core.table_contact_m(s):.3f} m, "
          f"domain {args.r_min}-{args.r_max} m, {args.points} held-out points")
    print("grid[@focus]  nodes     MB    build_s | band [m]: max F / L / C error")
    for g in args.grids.split(","):
        res, _, at = g.partition("@")
        nf, nr = (int(x) for x in res.split("x"))
        focus = float(at) if at else touchless.tables.DEFAULT_GRID["radial_focus"]  # fraction of r_min
        t0 = time.perf_counter()
        t = _core.build_table(s, r_min_m=args.r_min, r_max_m=args.r_max, n_face=nf, n_radial=nr,
                              radial_focus=focus, threads=args.threads, heldout=0)
        build = time.perf_counter() - t0
        e = errors(s, t, p)
        cells = []
        for lo, hi in zip(bands[:-1], bands[1:]):
            m = (r >= lo) & (r < hi)
            cells.append(f"{lo:g}-{hi:.0f}: {e['F'][m].max():.1e}/{e['L'][m].max():.1e}/{e['C'][m].max():.1e}")
        print(f"{res}@{focus:g}".ljust(12) + f" {t.nodes:8d} {t.nbytes / 1e6:6.1f} {build:8.1f} | "
              f"all: {e['F'].max():.1e}/{e['L'].max():.1e}/{e['C'].max():.1e} | " + " | ".join(cells), flush=True)


if __name__ == "__main__":
    main()
