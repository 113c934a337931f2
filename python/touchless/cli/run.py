# SPDX-License-Identifier: BSD-3-Clause
"""``touchless list | run | plot | paper``: single runs, saved results, the paper's figures."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..sweep.table import atomic_write
from ._common import (
    EXIT_USAGE,
    add_progress_flags,
    err,
    guarded,
    positive_float,
    progress_of,
    run_failure_tail,
)

if TYPE_CHECKING:
    from .._core import Scenario
    from ..result import Result


def _cmd_list(_args: argparse.Namespace) -> int:
    from ..scenarios import PRESET_DESCRIPTIONS, presets

    for name in presets():
        print(f"{name:8s}  {PRESET_DESCRIPTIONS.get(name, '')}")
    return 0


def _load_target(target: str, args: argparse.Namespace) -> Scenario:
    from ..scenarios import load_scenario, presets, scenario

    overrides: dict[str, Any] = {}
    if args.hours is not None:
        overrides["hours"] = args.hours
    if args.orbit is not None:
        overrides["orbit"] = args.orbit
    if args.control_spheres is not None:
        overrides["control_spheres"] = args.control_spheres
    if args.guidance is not None:
        overrides["guidance"] = args.guidance
    if args.offset_mass is not None:
        overrides["offset_mass"] = args.offset_mass
    if args.output_dt is not None:
        overrides["output_dt_s"] = args.output_dt
    if target.endswith(".toml") or (target not in presets() and Path(target).is_file()):
        base = load_scenario(target)
    else:
        base = scenario(target)
    return scenario(base, **overrides)


def _summary(r: Result) -> str:
    if len(r) == 0:
        return f"{r.name}: no samples"
    return (
        f"{r.name}: {r.hours[-1]:.2f} h, {len(r)} samples, T {r.T[0]:.4g} -> {r.T[-1]:.4g} J "
        f"(x{r.T[-1] / r.T[0]:.3g}), |omega| {abs(r.omega_deg_s[-1]).max():.3g} deg/s max, "
        f"dV {r.dV[-1]:.4g} m/s, {r.stats.get('switches', 0)} switches, wall {r.stats.get('wall_s', 0):.1f} s"
    )


def _cmd_run(args: argparse.Namespace) -> int:
    from .._core import SimulationError
    from ..plotting import save_run_figures
    from ..result import run

    from .mission import is_mission_file, run_mission_file

    if is_mission_file(args.target):  # [[phase]] tables: a mission (touchless mission FILE)
        given = [f"--{k.replace('_', '-')}" for k in ("hours", "orbit", "control_spheres", "guidance", "offset_mass",
                                                      "output_dt") if getattr(args, k) is not None]
        if given or args.csv:
            err(f"{args.target} is a mission file: {', '.join(given + (['--csv'] if args.csv else []))} "
                "are options of a scenario run (a mission's phases set their own)")
            return EXIT_USAGE
        return run_mission_file(args.target, args.out)
    try:
        s = _load_target(args.target, args)
    except ValueError as e:
        err(str(e))
        return EXIT_USAGE
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    h5 = out / f"{s.name}.h5"
    progress = progress_of(args)
    try:
        r = run(s, progress=progress)
    except (KeyboardInterrupt, SimulationError) as e:
        return run_failure_tail(e, h5)
    atomic_write(h5, r.save)
    print(_summary(r))
    print(f"wrote {h5}")
    if args.csv:
        print(f"wrote {r.to_csv(out / f'{s.name}.csv')}")
    if not args.no_plots:
        for p in save_run_figures(r, out):
            print(f"wrote {p}")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from ..plotting import save_run_figures
    from ..result import load

    try:
        r = load(args.result)
    except (OSError, ValueError) as e:
        err(f"cannot read {e}")  # the message starts with the file name
        return EXIT_USAGE
    out = Path(args.out) if args.out else Path(args.result).parent
    for p in save_run_figures(r, out):
        print(f"wrote {p}")
    return 0


def _cmd_paper(args: argparse.Namespace) -> int:
    from ..paper import reproduce

    def body() -> int:
        t0 = time.perf_counter()
        reproduce(args.out_dir, hours=args.hours, jobs=args.jobs, progress=not args.no_progress)
        print(f"paper figures done in {time.perf_counter() - t0:.1f} s")
        return 0

    return guarded(body, f"interrupted; partial results and their figures saved in {args.out_dir}")


def register(sub: Any) -> None:
    """Adds ``touchless list | run | plot | paper``."""
    sub.add_parser("list", help="list the paper presets").set_defaults(func=_cmd_list)

    r = sub.add_parser("run", help="run a preset, a TOML scenario file or a mission file (as touchless mission); "
                                   "writes OUT/<name>.h5 and figures")
    r.add_argument("target", metavar="PRESET|FILE.toml", help="a preset, a scenario file, or a mission file "
                   "([[phase]] tables: the mission's outputs, as touchless mission)")
    r.add_argument("--hours", type=positive_float, help="duration [h] (default: the scenario's, 240 h for presets)")
    r.add_argument("--orbit", choices=["lead-follower", "optimized"], help="reference orbit")
    r.add_argument("--control-spheres", type=int, choices=[1, 2, 3], help="spheres of the control MSM model")
    r.add_argument("--guidance", choices=["orbit", "hold", "replan"],
                   help="relative-position guidance: the reference orbit (the paper's), held at the largest reach "
                        "(hold) or natural orbits re-planned by impulses (replan), every replan_h (docs/model.md §10)")
    r.add_argument("--offset-mass", choices=["bus", "x-edge"], help="offset mass: bus (eq 5) or x-edge (eq 6)")
    r.add_argument("--output-dt", type=positive_float, metavar="S", help="output grid spacing [s] (default 60)")
    r.add_argument("--out", default="out", metavar="DIR", help="output directory (default: ./out)")
    r.add_argument("--csv", action="store_true", help="also write OUT/<name>.csv")
    r.add_argument("--no-plots", action="store_true", help="do not draw figures")
    add_progress_flags(r)
    r.set_defaults(func=_cmd_run)

    pl = sub.add_parser("plot", help="draw the figures of a saved result")
    pl.add_argument("result", metavar="RESULT.h5")
    pl.add_argument("--out", metavar="DIR", help="output directory (default: the result's directory)")
    pl.set_defaults(func=_cmd_plot)

    pa = sub.add_parser("paper", help="run every paper scenario and draw Figs 6-14 into DIR")
    pa.add_argument("out_dir", metavar="DIR")
    pa.add_argument("--hours", type=positive_float, help="duration of every run [h] (default 240)")
    pa.add_argument("--jobs", type=int, default=2, help="runs in parallel (threads; default 2)")
    pa.add_argument("--no-progress", action="store_true", help="never show progress bars")
    pa.set_defaults(func=_cmd_paper)
