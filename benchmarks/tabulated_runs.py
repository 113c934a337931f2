"""fig8 with tabulated truths against the direct ones (docs/fields.md "Tabulated
interactions"): T(24 h) and the wall time of each, side by side in one process; the table
builds (cached under $TOUCHLESS_CACHE_DIR) are timed when they happen.

    .venv/bin/python benchmarks/tabulated_runs.py --hours 24                 # the truths below
    .venv/bin/python benchmarks/tabulated_runs.py --hours 24 --direct-32      # + the 166 s direct run
    .venv/bin/python benchmarks/tabulated_runs.py --hours 240 --no-direct     # walls of 240 h runs
"""

from __future__ import annotations

import argparse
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
    args = ap.parse_args()
    base, _ = run(touchless.scenario("fig8", hours=args.hours))
    _, wall3 = run(touchless.scenario("fig8", hours=args.hours))
    print(f"fig8 {args.hours:g} h; Table 3 direct: T = {base.T[-1]:.10g} J, wall {wall3:.3f} s")
    print("truth | direct T [J] | direct wall [s] | tabulated T [J] | rel. diff | tab. wall [s] | x Table 3 | build [s]")
    for label, model, ns in TRUTHS:
        t0 = time.perf_counter()
        st = touchless.scenario("fig8", hours=args.hours, servicer_spheres=ns,
                                truth_model=f"{tables.PREFIX}{model}{args.grid}")
        build = time.perf_counter() - t0
        tab, wall_t = run(st)
        _, wall_t = run(st)  # second run: the table is in memory
        direct_T, wall_d = float("nan"), float("nan")
        if not args.no_direct and (ns == 1 or args.direct_32):
            d, wall_d = run(touchless.scenario("fig8", hours=args.hours, servicer_spheres=ns, truth_model=model))
            direct_T = d.T[-1]
        rel = abs(tab.T[-1] - direct_T) / direct_T
        print(f"{label} | {direct_T:.10g} | {wall_d:.3f} | {tab.T[-1]:.10g} | {rel:.2e} | {wall_t:.3f} | "
              f"{wall_t / wall3:.2f} | {build:.1f}", flush=True)


if __name__ == "__main__":
    main()
