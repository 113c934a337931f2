# SPDX-License-Identifier: BSD-3-Clause
"""Metrics of one run of a sweep: :func:`default_metrics` (one table row per run)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ..result import Result

__all__ = ["LEVELS", "MetricsFn", "default_metrics", "first_crossing_h"]

#: Energy levels T/T0 whose first crossing time is reported: level -> column tag.
LEVELS = {0.1: "0p1", 0.01: "0p01"}

MetricsFn = Callable[["Result"], Mapping[str, Any]]


def first_crossing_h(hours: np.ndarray, ratio: np.ndarray, level: float) -> float:
    """[h] first time ratio <= level, linearly interpolated between output samples; NaN
    when it never gets there."""
    below = np.flatnonzero(ratio <= level)
    if below.size == 0:
        return math.nan
    i = int(below[0])
    if i == 0:
        return float(hours[0])
    r0, r1 = float(ratio[i - 1]), float(ratio[i])
    f = (r0 - level) / (r0 - r1) if r0 != r1 else 1.0
    return float(hours[i - 1] + f * (hours[i] - hours[i - 1]))


def default_metrics(r: Result) -> dict[str, Any]:
    """The standard metrics of one run (its output samples):

    - ``t_T0p1_h``, ``t_T0p01_h`` [h]: first time T/T0 <= 0.1 and 0.01 (NaN if not
      reached, see ``reached_T0p1``, ``reached_T0p01``);
    - ``T_final_ratio``: final T/T0; ``T0_J``: initial kinetic energy;
    - ``omega_final_deg_s``: final |omega_B/N| [deg/s];
    - ``dV_m_s``: accumulated thrust Delta-V; ``switches``: potential switches;
    - ``energy_injecting_fraction``: fraction of output intervals where T increased;
    - ``hours_simulated``; ``engine_wall_s``; ``cone_deg``: angle between the initial
      inertial momentum H and the orbit normal (0..180 deg).
    """
    hours = np.asarray(r.hours, dtype=float)
    T = np.asarray(r.T, dtype=float)
    T0 = float(T[0])
    ratio = T / T0 if T0 > 0 else np.full_like(T, math.nan)
    out: dict[str, Any] = {}
    for level, tag in LEVELS.items():
        t = first_crossing_h(hours, ratio, level)
        out[f"t_T{tag}_h"] = t
        out[f"reached_T{tag}"] = bool(not math.isnan(t))
    H0 = np.asarray(r.H_N[0], dtype=float)
    h = float(np.linalg.norm(H0))
    out.update(
        T0_J=T0,
        T_final_ratio=float(ratio[-1]),
        omega_final_deg_s=float(np.degrees(np.linalg.norm(r.omega_BN_B[-1]))),
        dV_m_s=float(r.dV[-1]),
        switches=int(r.stats.get("switches", 0)),
        energy_injecting_fraction=float(np.mean(np.diff(T) > 0)) if T.size > 1 else math.nan,
        hours_simulated=float(hours[-1]),
        engine_wall_s=float(r.stats.get("wall_s", math.nan)),
        cone_deg=float(np.degrees(np.arccos(np.clip(H0[2] / h, -1.0, 1.0)))) if h > 0 else math.nan,
    )
    return out
