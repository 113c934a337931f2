# SPDX-License-Identifier: BSD-3-Clause
"""``touchless sweep``: parameter sweeps and Monte Carlo from the command line, and the
parsing of its ``--grid`` / ``--samples`` values."""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from typing import Any

from ..sweep.plan import _DISTRIBUTIONS
from ._common import EXIT_FAILED, add_progress_flags, guarded, progress_of

__all__ = ["parse_distribution", "parse_values", "register"]


def _scalar(token: str) -> Any:
    t = token.strip()
    low = t.lower()
    if low in ("true", "false"):
        return low == "true"
    for conv in (int, float):
        try:
            return conv(t)
        except ValueError:
            pass
    return t


def parse_values(text: str) -> list[Any]:
    """The values of ``--grid field=v1,v2,...``: a JSON list body when it parses
    (``[1,0,0],[0,1,0]`` gives two vectors, ``1e4,2e4`` two numbers), else comma-separated
    tokens as int, float, true/false or strings (``lead-follower,optimized``)."""
    try:
        values = json.loads(f"[{text}]")
    except json.JSONDecodeError:
        values = [_scalar(t) for t in text.split(",")]
    if not values:
        raise ValueError(f"{text!r}: no values")
    return list(values)


def _number_or_vector(token: str) -> Any:
    parts = [float(p) for p in token.split(",")]
    return parts[0] if len(parts) == 1 else parts


def parse_distribution(text: str) -> tuple[Any, ...]:
    """``kind:arg:arg`` of ``--samples field=...``: uniform:lo:hi, normal:mu:sigma,
    loguniform:lo:hi, ball:cx,cy,cz:radius, choice:a:b:c; an argument with commas is a
    vector (``uniform:-1,-1,-1:1,1,1``)."""
    kind, *args = text.split(":")
    if kind == "choice":
        return ("choice", [_scalar(a) for a in args])
    if kind not in _DISTRIBUTIONS:
        raise ValueError(f"{text!r}: unknown distribution {kind!r}; known: {', '.join(_DISTRIBUTIONS)}")
    try:
        return (kind, *(_number_or_vector(a) for a in args))
    except ValueError:
        raise ValueError(f"{text!r}: arguments must be numbers or comma-separated vectors") from None


def _assignments(items: Sequence[str] | None, what: str) -> list[tuple[str, str]]:
    out = []
    for item in items or []:
        field, sep, rest = item.partition("=")
        if not sep or not field or not rest:
            raise ValueError(f"{what} {item!r}: expected FIELD=VALUES")
        out.append((field.strip(), rest.strip()))
    return out


def _cmd_sweep(args: Any) -> int:
    tail = f"interrupted; finished runs are in {args.out} (rerun the same command to resume)"
    return guarded(lambda: _sweep(args), tail)


def _sweep(args: Any) -> int:
    from ..sweep import sweep

    grid = {f: parse_values(v) for f, v in _assignments(args.grid, "--grid")}
    samples = {f: parse_distribution(v) for f, v in _assignments(args.samples, "--samples")}
    if not grid and not samples:
        raise ValueError("nothing to sweep: give --grid and/or --samples")
    t0 = time.perf_counter()
    df = sweep(
        args.base,
        grid=grid or None,
        samples=samples or None,
        n=args.n if samples else None,
        seed=args.seed,
        client=args.scheduler,
        processes=args.processes,
        workers=args.workers,
        out=args.out,
        histories=args.histories,
        resume=not args.no_resume,
        progress=progress_of(args),
        hours=args.hours,
    )
    counts = df["status"].value_counts().to_dict() if len(df) else {}
    if df.attrs.get("resumed"):
        print(f"{args.out}: resumed: {df.attrs['resumed']} runs already in the table, ran {df.attrs['ran']}")
    print(
        f"{len(df)} runs ({', '.join(f'{k} {v}' for k, v in counts.items())}) in {time.perf_counter() - t0:.1f} s; "
        f"wrote {args.out}"
    )
    bad = df[df["status"] != "ok"] if len(df) else df
    for rec in bad.head(10).to_dict("records"):
        print(f"  {rec['status']}: {rec['params_json']}: {rec['error']}")
    return 0 if len(bad) == 0 else EXIT_FAILED


def register(sub: Any) -> None:
    """Adds ``touchless sweep`` to the command line's subparsers."""
    import argparse

    p = sub.add_parser(
        "sweep",
        help="parameter sweep / Monte Carlo on threads or dask (table of metrics per run)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Runs a grid (Cartesian product of every --grid) and/or --n random samples (every --samples)\n"
            "of a base scenario (threads of this process; dask workers with --scheduler or --processes)\n"
            "and writes one row of metrics per run to --out\n"
            "(.parquet or .csv), atomically after every batch; rerunning resumes (finished runs are\n"
            "skipped). Exit status: 0 every run ok, 1 some runs failed (recorded), 2 bad usage, 130 Ctrl-C.\n\n"
            "examples:\n"
            "  touchless sweep fig8 --grid control_spheres=1,2,3 --grid orbit=lead-follower,optimized \\\n"
            "      --hours 48 --out cs.parquet\n"
            "  touchless sweep fig8 --grid 'omega0_deg_s=[2,0,0],[0,2,0],[0,0,2]' --out dirs.csv\n"
            "  touchless sweep fig8 --samples believed_cm_B_m=ball:0,0.238,0.9775:0.5 --n 64 --seed 1 \\\n"
            "      --out cm.parquet --scheduler tcp://host:8786\n"
            "  touchless sweep fig8 --grid optimizer.r_star_m=12,17.5,25 \\\n"
            "      --samples phi_max_V=uniform:10e3:30e3 --n 8 --out levels.parquet"
        ),
    )
    p.add_argument("base", metavar="BASE", help="preset name or TOML scenario file")
    p.add_argument(
        "--grid",
        action="append",
        metavar="FIELD=V1,V2,...",
        help="values of one field (repeat for a Cartesian product); vectors as [x,y,z],[x,y,z]; "
        "optimizer settings as optimizer.r_star_m",
    )
    p.add_argument(
        "--samples",
        action="append",
        metavar="FIELD=DIST",
        help="uniform:lo:hi | normal:mu:sigma | loguniform:lo:hi | ball:cx,cy,cz:radius | choice:a:b; "
        "vector bounds as x,y,z",
    )
    p.add_argument("--n", type=int, default=16, help="number of samples (default 16)")
    p.add_argument("--seed", type=int, default=0, help="seed of numpy's default_rng (default 0)")
    p.add_argument("--out", required=True, metavar="TABLE", help="output table, .parquet or .csv")
    p.add_argument("--histories", metavar="DIR", help="also save every run's full result as DIR/<key>.h5")
    p.add_argument("--scheduler", metavar="ADDR", help="dask scheduler address (default: threads of this process)")
    p.add_argument("--processes", action="store_true", help="run on a dask LocalCluster of worker processes")
    p.add_argument("--workers", type=int, help="threads, or LocalCluster worker processes (default: all cores)")
    p.add_argument("--hours", type=float, help="duration of every run [h] (default: the base scenario's)")
    p.add_argument("--no-resume", action="store_true", help="rerun runs already in the table")
    add_progress_flags(p)
    p.set_defaults(func=_cmd_sweep)
