# SPDX-License-Identifier: BSD-3-Clause
"""``touchless study NAME``: the studies beyond the paper (touchless.studies)."""

from __future__ import annotations

import json
import time
from typing import Any

from ._common import EXIT_USAGE, add_progress_flags, err, guarded, progress_of

#: The studies' names (the functions are imported when a study runs).
STUDY_NAMES = ("cone", "cm-error", "levels", "scaling", "fidelity", "charging", "tumbles", "tractor", "removal")


_FULL_SIZE = """\
studies (defaults take ~1 min each on 2 cores; full sizes in brackets):
  cone      2n runs: n tumble directions (Fibonacci sphere) at |omega0| = 2 deg/s, lead-follower
            vs optimized orbit; --directions rate (omega0 in body axes) | momentum (H evenly) |
            attitude (fig8 body tumble, initial attitude turned so that H spans the sphere)
                                                      default --n 24 --hours 48   [--n 200 --hours 240]
  cm-error  2n + 2 runs: believed CM uniform in a 0.5 m ball, 3- and 2-sphere control
                                                      default --n 16 --hours 48   [--n 200 --hours 240]
  levels    phi_max 10..30 kV x r* 12..30 m (n levels each, plus 20 kV and 17.5 m), both orbits
                                                      default --n 3 --hours 48    [--n 9 --hours 240]
  scaling   the same n runs with 1 and 2 workers: runs per minute
                                                      default --n 16 --hours 12
  fidelity  MSM vs a boundary-element field (box-and-panel, cylinder): Table 3 and fitted models'
            force/torque errors by distance, fig8/fig14/cylinder with a field-fitted truth, the
            smallest r* that still detumbles         default --n 80 --hours 120  [--n 80 --hours 240]
            (BEM datasets cached in DIR/cache; ~40 min on 2 cores the first time)
  charging  quiet/disturbed x sunlit/eclipse x beam limits 100-1000 uA: achieved potentials, transition
            times, beam power, and fig8 with the achieved potentials   default --hours 24  [--hours 240]
            (--truth tabulated:box-and-panel-gsmsm-400 --servicer-spheres 32: the field-accurate truth)
  tumbles   n random tumbles (rate direction and attitude uniform, --omega-deg-s 2, --seed 19) with each
            guidance (--guidances paper,axis-law,hold; also paper-hysteresis, vp, replan, hold-15,
            hold-stall); success at T/T0 <= 1e-2 / 1e-3 with Wilson intervals, Delta-V, final spin axes;
            --configuration realistic | field-accurate: charging, sensing errors and a fitted or tabulated truth
                                                      default --n 20 --hours 240  [--n 200 --hours 240]
  tractor   300 km reorbits by the electrostatic tractor: tug distance 12.5-30 m x potentials 10-30 kV x
            target mass 1,000-3,000 kg (ideal potentials), and the reference point with J2, Sun, Moon
            and SRP (docs/tractor.md)                  ~15 s
  removal   the whole removal of n random tumbles (the tumbles study's states; --omega-deg-s, --seed,
            --configuration) by a mission file (--mission, default fig8-removal): success with
            Wilson intervals, days, Delta-V and propellant per phase (docs/tractor.md §3.3)
                                                      default --n 20  ~1 min     [--n 200]
Each writes DIR/<study>.parquet (rerun to resume), DIR/<study>*.png and DIR/<study>_summary.json.
"""


def _cmd_study(args: Any) -> int:
    from ..studies import STUDIES

    fn = STUDIES[args.study]
    kwargs: dict[str, Any] = {"progress": progress_of(args)}
    if args.hours is not None:
        kwargs["hours"] = args.hours
    if args.n is not None:
        kwargs["n"] = args.n
    if args.directions is not None:
        if args.study != "cone":
            err("--directions is an option of the cone study")
            return EXIT_USAGE
        kwargs["directions"] = args.directions
    if args.configuration is not None:
        if args.study not in ("tumbles", "removal"):
            err("--configuration is an option of the tumbles and removal studies")
            return EXIT_USAGE
        kwargs["configuration"] = args.configuration
    if args.mission is not None:
        if args.study != "removal":
            err("--mission is an option of the removal study")
            return EXIT_USAGE
        from .mission import _resolve

        try:
            kwargs["mission"] = str(_resolve(args.mission))
        except ValueError as e:
            err(str(e))
            return EXIT_USAGE
    if args.guidances is not None and args.study != "tumbles":
        err("--guidances is an option of the tumbles study")
        return EXIT_USAGE
    if args.omega_deg_s is not None or args.guidances is not None or args.seed is not None:
        if args.study not in ("tumbles", "removal"):
            err("--omega-deg-s and --seed are options of the tumbles and removal studies")
            return EXIT_USAGE
        if args.omega_deg_s is not None:
            w = [float(x) for x in args.omega_deg_s.split(",")]
            kwargs["omega_deg_s"] = w[0] if len(w) == 1 else (w[0], w[1])
        if args.guidances is not None:
            kwargs["guidances"] = tuple(args.guidances.split(","))
        if args.seed is not None:
            kwargs["seed"] = args.seed
    if args.truth is not None or args.servicer_spheres is not None:
        if args.study != "charging":
            err("--truth and --servicer-spheres are options of the charging study")
            return EXIT_USAGE
        if args.truth is not None:
            kwargs["truth_model"] = args.truth
        if args.servicer_spheres is not None:
            kwargs["servicer_spheres"] = args.servicer_spheres
    if args.study == "fidelity":
        kwargs.pop("progress", None)
    if args.study == "scaling":
        if args.workers is not None:
            kwargs["worker_counts"] = tuple(range(1, args.workers + 1))
        kwargs["processes"] = args.processes
    else:
        kwargs["workers"] = args.workers
        kwargs["client"] = args.scheduler
        kwargs["processes"] = args.processes

    def body() -> int:
        t0 = time.perf_counter()
        summary = fn(args.out, **kwargs)
        print(json.dumps(summary, indent=2, default=float))
        print(f"study {args.study} done in {time.perf_counter() - t0:.1f} s; wrote {args.out}")
        return 0

    return guarded(body, f"interrupted; finished runs are in {args.out} (rerun the same command to resume)")


def register(sub: Any) -> None:
    """Adds ``touchless study`` to the command line's subparsers."""
    import argparse

    p = sub.add_parser(
        "study",
        help="studies beyond the paper (cone, cm-error, levels, scaling, fidelity, charging, tumbles, tractor, removal) with tables and figures",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=_FULL_SIZE,
    )
    p.add_argument("study", choices=list(STUDY_NAMES))
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--hours", type=float, help="duration of every run [h] (default 48; scaling 12)")
    p.add_argument("--n", type=int, help="directions / samples / levels per axis / runs (see above)")
    p.add_argument("--workers", type=int, help="threads or worker processes (default all cores; scaling: 1..N)")
    p.add_argument("--processes", action="store_true", help="dask LocalCluster worker processes instead of threads")
    p.add_argument("--directions", choices=["rate", "momentum", "attitude"], help="cone: the direction grid")
    p.add_argument("--omega-deg-s", metavar="W[,W_MAX]", help="tumbles: |omega0| [deg/s], or a range lo,hi (default 2)")
    p.add_argument("--guidances", metavar="G,G", help="tumbles: paper, paper-hysteresis, vp, axis-law, replan, hold, ...")
    p.add_argument("--seed", type=int, help="tumbles, removal: seed of the tumble states (default 19)")
    p.add_argument("--mission", metavar="FILE", help="removal: a mission file or a shipped one's name (default fig8-removal)")
    p.add_argument("--configuration", choices=["table3", "realistic", "field-accurate"],
                   help="tumbles, removal: truth, charging and sensing (default table3)")
    p.add_argument("--truth", metavar="MODEL", help="charging: the truth model of the detumble runs (default Table 3), "
                   "e.g. tabulated:box-and-panel-gsmsm-400")
    p.add_argument("--servicer-spheres", type=int, metavar="N", help="charging: the servicer's truth spheres (1 or 32)")
    p.add_argument("--scheduler", metavar="ADDR", help="dask scheduler address (default: threads of this process)")
    add_progress_flags(p)
    p.set_defaults(func=_cmd_study)
