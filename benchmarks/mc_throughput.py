# SPDX-License-Identifier: BSD-3-Clause
"""Monte Carlo throughput on the tabulated field-accurate truth (docs/fields.md, "Scale").

The tumbles study's field-accurate configuration (fig8, truth ``tabulated:box-and-panel-gsmsm-400``
with the 32-sphere servicer, charging in sunlight, 5 % Gauss-Markov reading errors, the paper's
guidance), random 2 deg/s tumbles (rate direction and attitude uniform), run side by side:

1. the table: built (timed) or found in the cache;
2. ``--n-compare`` runs on a pool of ``--workers`` threads of this process, then the same runs
   on a Dask LocalCluster of ``--workers`` single-threaded worker processes (with nannies, as
   ``touchless.sweep(processes=True)``), ``--repeats`` times alternating;
3. ``--n`` runs on the threads (the campaign; 0 skips it).

Prints wall time, runs per minute and the Dask/threads throughput ratio, the per-run engine
wall time, the table's size and each worker's peak memory, and writes DIR/mc_throughput.json.
Every sweep writes its table in DIR (rerun to resume; ``--fresh`` starts over).

    .venv/bin/python benchmarks/mc_throughput.py --out /tmp/mc --n 1000 --n-compare 100 --repeats 3
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import time
from pathlib import Path

import numpy as np

import touchless
from touchless import tables
from touchless.studies.tumbles import CONFIGURATIONS, tumble_metrics, tumble_samples


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _timed_sweep(base: touchless.Scenario, out: Path, n: int, seed: int, **kw: object) -> dict[str, float]:
    samples = tumble_samples(2.0)
    t0 = time.perf_counter()
    df = touchless.sweep(base, samples=samples, n=n, seed=seed, metrics=tumble_metrics, out=out, progress=False,
                         **kw)  # fmt: skip
    wall = time.perf_counter() - t0
    ok = df[df["status"] == "ok"]
    return {
        "runs": len(df),
        "failed": int(len(df) - len(ok)),
        "wall_s": wall,
        "runs_per_min": 60.0 * len(df) / wall,
        "engine_wall_s_median": float(np.median(df["engine_wall_s"])),
        "success_1e-2": float((ok["t_1e-2_h"] <= base.hours).mean()) if len(ok) else float("nan"),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, help="directory of the sweep tables and the summary")
    p.add_argument("--n", type=int, default=1000, help="runs of the campaign on threads (0: none)")
    p.add_argument("--n-compare", type=int, default=100, help="runs of the threads / Dask comparison (0: none)")
    p.add_argument("--hours", type=float, default=240.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=20)
    p.add_argument("--repeats", type=int, default=3, help="threads / Dask pairs of the comparison")
    p.add_argument("--fresh", action="store_true", help="remove the sweep tables first")
    p.add_argument("--truth", help="another truth_model (a check of this script: a small table)")
    args = p.parse_args()
    out = Path(args.out)
    if args.fresh and out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    config = dict(CONFIGURATIONS["field-accurate"])
    if args.truth:
        config["truth_model"] = args.truth
    base = touchless.scenario("fig8", hours=args.hours, **config)
    table_s = time.perf_counter() - t0
    table = tables.load(base.truth_table)
    summary: dict[str, object] = {
        "configuration": "field-accurate",
        "truth_model": config["truth_model"],
        "hours": args.hours,
        "workers": args.workers,
        "table": {"file": base.truth_table, "ready_s": table_s, "nodes": table.nodes, "MB": table.nbytes / 1e6,
                  "accuracy": dict(table.accuracy)},
    }
    print(f"table: {table.nodes:,} nodes, {table.nbytes / 1e6:.1f} MB, ready in {table_s:.1f} s "
          f"(built or loaded), held-out |F| {table.accuracy['F_rel_max']:.2e}")  # fmt: skip

    if args.n_compare > 0:
        from dask.distributed import Client, LocalCluster

        # Alternating threads and Dask, each repeat on its own tables (no resume between them):
        # the machine's load drifts, and the ratio is taken within each pair.
        rounds = []
        for k in range(args.repeats):
            thr = _timed_sweep(base, out / f"compare_threads_{k}.parquet", args.n_compare, args.seed,
                               workers=args.workers)  # fmt: skip
            with LocalCluster(n_workers=args.workers, threads_per_worker=1, dashboard_address="127.0.0.1:0") as cluster, \
                    Client(cluster) as client:  # fmt: skip
                dsk = _timed_sweep(base, out / f"compare_dask_{k}.parquet", args.n_compare, args.seed, client=client)
                dsk["worker_peak_rss_mb"] = sorted(client.run(_peak_rss_mb).values())
            rounds.append({"threads": thr, "dask": dsk, "dask_over_threads": dsk["runs_per_min"] / thr["runs_per_min"]})
            for name, r in (("threads", thr), ("dask", dsk)):
                print(f"{name:8s} {r['runs']:5d} runs  {r['wall_s']:8.1f} s  {r['runs_per_min']:7.2f} runs/min  "
                      f"engine median {r['engine_wall_s_median']:.2f} s/run  failed {r['failed']}")  # fmt: skip
            print(f"dask / threads throughput: {rounds[-1]['dask_over_threads']:.3f}; "
                  f"dask worker peak RSS {dsk['worker_peak_rss_mb']} MB")  # fmt: skip
        ratios = [r["dask_over_threads"] for r in rounds]
        summary["compare"] = {"rounds": rounds, "dask_over_threads_median": float(np.median(ratios))}
        print(f"dask / threads throughput over {len(ratios)} pairs: median {np.median(ratios):.3f} "
              f"(min {min(ratios):.3f}, max {max(ratios):.3f})")  # fmt: skip

    if args.n > 0:
        camp = _timed_sweep(base, out / "campaign_threads.parquet", args.n, args.seed + 1, workers=args.workers)
        camp["driver_peak_rss_mb"] = _peak_rss_mb()
        summary["campaign"] = camp
        print(f"campaign {camp['runs']} runs of {args.hours:g} h on {args.workers} threads: {camp['wall_s'] / 60:.1f} min "
              f"({camp['runs_per_min']:.1f} runs/min, engine median {camp['engine_wall_s_median']:.2f} s/run, "
              f"failed {camp['failed']}, T/T0 <= 1e-2 in {camp['success_1e-2']:.0%}); peak RSS "
              f"{camp['driver_peak_rss_mb']:.0f} MB")  # fmt: skip
    (out / "mc_throughput.json").write_text(json.dumps(summary, indent=2, default=float))


if __name__ == "__main__":
    main()
