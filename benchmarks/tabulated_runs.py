# SPDX-License-Identifier: BSD-3-Clause
"""fig8 with tabulated truths against the direct ones (docs/fields.md "Tabulated
interactions"): T(24 h) and the wall time of each, side by side in one process; the table
builds (cached under $TOUCHLESS_CACHE_DIR) are timed when they happen.

    .venv/bin/python benchmarks/tabulated_runs.py --hours 24                 # the truths below
    .venv/bin/python benchmarks/tabulated_runs.py --hours 24 --direct-32      # + the 166 s direct run
    .venv/bin/python benchmarks/tabulated_runs.py --hours 240 --no-direct --repeats 7   # walls of 240 h runs

With ``--repeats R`` every tabulated run and a Table 3 direct run beside it are repeated R times,
interleaved, and the ratio is the median of the R pairs' ratios (a run takes about 1 s, and
the shared machine's load moves single ratios by tens of percent).
"""

from __future__ import annotations

import argparse
import statistics
import time

import touchless
from touchless import tables

TRUTHS = [
    ("Table 3, 3 spheres", "table3-3", 1),
    ("box-and-panel-smsm-50", "box-and-panel-smsm-50", 1),
    ("box-and-panel-gsmsm-400", "box-and-panel-gsmsm-400", 1),
    ("gsmsm-400, servicer_spheres = 32", "box-and-panel-gsmsm-400", 32),
]


def run(s):
    """The result and the run's own wall time (stats: the integration, without the orbit optimizer)."""
    r = touchless.run(s, progress=False)
    return r, r.stats["wall_s"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=24)
    ap.add_argument("--direct-32", action="store_true", help="also the direct gsmsm-400 + 32-sphere run")
    ap.add_argument("--no-direct", action="store_true", help="tabulated runs only (and Table 3 direct)")
    ap.add_argument("--grid", default="", help="grid options, e.g. ';n_face=64;n_radial=32'")
    ap.add_argument("--repeats", type=int, default=1, help="interleaved pairs (tabulated, Table 3 direct) per truth")
    args = ap.parse_args()
    table3 = touchless.scenario("fig8", hours=args.hours)
    base, _ = run(table3)
    _, wall3 = run(table3)
    print(f"fig8 {args.hours:g} h; Table 3 direct: T = {base.T[-1]:.10g} J, wall {wall3:.3f} s")
    print("truth | direct T [J] | direct wall [s] | tabulated T [J] | rel. diff | tab. wall [s] (median) | x Table 3 "
          "(median of pairs) | build [s]")
    for label, model, ns in TRUTHS:
        t0 = time.perf_counter()
        st = touchless.scenario("fig8", hours=args.hours, servicer_spheres=ns,
                                truth_model=f"{tables.PREFIX}{model}{args.grid}")
        build = time.perf_counter() - t0
        tab, _ = run(st)  # the first run loads the table
        pairs = []
        for _ in range(max(1, args.repeats)):
            _, w_t = run(st)
            _, w_3 = run(table3)
            pairs.append((w_t, w_3))
        wall_t = statistics.median(w for w, _ in pairs)
        ratio = statistics.median(w / w3 for w, w3 in pairs)
        direct_T, wall_d = float("nan"), float("nan")
        if not args.no_direct and (ns == 1 or args.direct_32):
            d, wall_d = run(touchless.scenario("fig8", hours=args.hours, servicer_spheres=ns, truth_model=model))
            direct_T = d.T[-1]
        rel = abs(tab.T[-1] - direct_T) / direct_T
        print(f"{label} | {direct_T:.10g} | {wall_d:.3f} | {tab.T[-1]:.10g} | {rel:.2e} | {wall_t:.3f} | "
              f"{ratio:.2f} | {build:.1f}", flush=True)


if __name__ == "__main__":
    main()
