# SPDX-License-Identifier: BSD-3-Clause
"""Shared by the studies: the run settings, the common :func:`finish` (summary, figures,
table written atomically) and small geometry and statistics helpers."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..sweep import sweep
from ..sweep.table import atomic_write

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

_DPI = 110
_ORBITS = ("lead-follower", "optimized")
_ORBIT_COLORS = {"lead-follower": "tab:orange", "optimized": "tab:blue"}


def fibonacci_sphere(n: int) -> np.ndarray:
    """(n, 3) unit vectors spread evenly over the sphere (golden-angle spiral)."""
    if n < 1:
        raise ValueError(f"n = {n!r}: must be >= 1")
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (3.0 - math.sqrt(5.0)) * i
    out: np.ndarray = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    return out


def _fold(deg: np.ndarray) -> np.ndarray:
    """Angle between two lines (0..90 deg) from the angle between two vectors."""
    return np.asarray(np.minimum(deg, 180.0 - deg))


def _save(fig: Figure, path: Path) -> Path:
    """Saves a figure atomically (the format from the suffix)."""
    return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=_DPI, format=path.suffix.lstrip(".") or "png"))


def finish(
    out: str | os.PathLike[str],
    name: str,
    summary: dict[str, Any],
    figures: Sequence[Path] = (),
    table: str | os.PathLike[str] | None = None,
    *,
    summary_file: str | None = None,
    record_files: bool = True,
) -> dict[str, Any]:
    """The common end of a study: records its figures and table in the summary (unless
    ``record_files`` is False) and writes OUT/<name>_summary.json (or OUT/<summary_file>)
    atomically (figures, tables and results are written atomically as they are made);
    returns the summary."""
    if record_files:
        summary["figures"] = [str(p) for p in figures]
        if table is not None:
            summary["table"] = str(table)
    text = json.dumps(summary, indent=2, default=float) + "\n"
    atomic_write(Path(out) / (summary_file or f"{name}_summary.json"), lambda tmp: tmp.write_text(text))
    return summary


@dataclass(frozen=True)
class RunSettings:
    """How the runs of a study go: duration, where they run and the progress bar.

    hours: duration of every run [h] (None: the scenario's own); workers: threads (or worker processes) in parallel,
    default all cores; client: a dask scheduler address / Client (default: threads of this
    process); processes: a dask LocalCluster of worker processes; progress: as for
    :func:`touchless.sweep`."""

    hours: float | None = 48.0
    workers: int | None = None
    client: Any = None
    processes: bool = False
    progress: bool | str = True

    def sweep(self, base: Any, **kwargs: Any) -> pd.DataFrame:
        """:func:`touchless.sweep` of base with these settings (kwargs override them)."""
        args: dict[str, Any] = {
            "hours": self.hours,
            "workers": self.workers,
            "client": self.client,
            "processes": self.processes,
            "progress": self.progress,
        }
        args.update(kwargs)
        return sweep(base, **args)


def _f(x: Any) -> float | None:
    """A JSON-friendly float (None for NaN)."""
    v = float(x)
    return None if math.isnan(v) else v


def _corr(x: Any, y: Any) -> float | None:
    """Pearson correlation, None when undefined (fewer than 3 points or a constant)."""
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return None
    return _f(np.corrcoef(a, b)[0, 1])


def _linear_fit(x: Any, y: Any) -> tuple[float, float]:
    """(slope, intercept) of a least-squares line, NaN when undefined."""
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.size < 2 or np.ptp(a) == 0:
        return math.nan, math.nan
    slope, icpt = np.polyfit(a, b, 1)
    return float(slope), float(icpt)


def quat_BN_aligning(v_B: Any, d_N: Any) -> np.ndarray:
    """Euler parameters beta_BN (scalar first) of the smallest rotation that makes the
    body vector v_B point along the inertial direction d_N ([NB] v_B parallel to d_N)."""
    a = np.asarray(v_B, dtype=float) / np.linalg.norm(v_B)
    d = np.asarray(d_N, dtype=float) / np.linalg.norm(d_N)
    axis = np.cross(a, d)
    s, c = float(np.linalg.norm(axis)), float(np.clip(a @ d, -1.0, 1.0))
    theta = math.atan2(s, c)
    if s < 1e-12:
        if c > 0:
            return np.array([1.0, 0.0, 0.0, 0.0])
        axis = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])  # any axis normal to a
        s, theta = float(np.linalg.norm(axis)), math.pi
    return np.concatenate([[math.cos(theta / 2)], axis / s * math.sin(theta / 2)])


def _detumble_metric(df: pd.DataFrame) -> tuple[str, str]:
    """The column that ranks runs: time to 0.1 T0 when every run got there, else final T/T0."""
    if bool(df["reached_T0p1"].all()):
        return "t_T0p1_h", "time to T/T0 = 0.1 [h]"
    return "T_final_ratio", "final T/T0"
