# SPDX-License-Identifier: BSD-3-Clause
"""Sweep throughput against the worker count (``touchless study scaling``)."""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._common import RunSettings, _save, finish


def scaling(
    out_dir: str | os.PathLike[str],
    *,
    hours: float = 12.0,
    n: int = 16,
    worker_counts: Sequence[int] = (1, 2),
    base: str = "fig8",
    progress: bool | str = True,
    processes: bool = False,
    **_: Any,
) -> dict[str, Any]:
    """Sweep throughput: the same batch of ``n`` runs of ``hours`` (base preset, phi_max_V
    drawn uniformly in 19-21 kV so the runs are distinct but equally hard) on a thread pool
    (or, with ``processes``, a fresh LocalCluster) of each worker count, one after the other.
    Reports runs per minute over
    the whole call (cluster start included) and over the task makespan (first task start
    to last task end)."""
    out = Path(out_dir)
    rows = []
    for w in worker_counts:
        t0 = time.perf_counter()
        settings = RunSettings(hours=hours, workers=w, processes=processes, progress=progress)
        df = settings.sweep(base, samples={"phi_max_V": ("uniform", 19e3, 21e3)}, n=n, seed=0, resume=False)
        total = time.perf_counter() - t0
        ends = df["started_unix"] + df["wall_s"]
        makespan = float(ends.max() - df["started_unix"].min())
        rows.append(
            {
                "workers": int(w),
                "runs": len(df),
                "ok": int((df["status"] == "ok").sum()),
                "total_s": total,
                "makespan_s": makespan,
                "runs_per_min_total": 60.0 * len(df) / total,
                "runs_per_min_makespan": 60.0 * len(df) / makespan,
                "mean_task_s": float(df["wall_s"].mean()),
                "load_avg_1min": os.getloadavg()[0],
            }
        )
    base_rate = rows[0]["runs_per_min_makespan"]
    for r in rows:
        r["speedup_makespan"] = r["runs_per_min_makespan"] / base_rate
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.5, 4.2), layout="constrained")
    ax = fig.subplots()
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r["runs_per_min_makespan"] for r in rows], 0.4, label="task makespan")
    ax.bar(x + 0.2, [r["runs_per_min_total"] for r in rows], 0.4, label="whole call (cluster start incl.)")
    for i, r in enumerate(rows):
        ax.text(i - 0.2, r["runs_per_min_makespan"], f"{r['runs_per_min_makespan']:.1f}", ha="center", va="bottom")
        ax.text(i + 0.2, r["runs_per_min_total"], f"{r['runs_per_min_total']:.1f}", ha="center", va="bottom")
    ax.set_xticks(x, [f"{r['workers']} worker{'s' if r['workers'] > 1 else ''}" for r in rows])
    ax.set_ylabel("runs per minute")
    ax.set_title(
        f"Sweep throughput: {n} runs of {hours:g} h ({base}), "
        f"{'processes' if processes else 'threads'} on {os.cpu_count()} cores",
        fontsize=10,
    )
    ax.legend(fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    path = _save(fig, out / "scaling.png")
    summary = {
        "study": "scaling",
        "hours": hours,
        "runs": n,
        "cpu_count": os.cpu_count(),
        "results": rows,
        "pool": "processes" if processes else "threads",
    }
    return finish(out, "scaling", summary, [path])
