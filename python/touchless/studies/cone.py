# SPDX-License-Identifier: BSD-3-Clause
"""The momentum-cone trade (``touchless study cone``)."""

from __future__ import annotations

import itertools
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .._core import Scenario
from ..scenarios import scenario
from ..physics import angle_deg as _angle_deg
from ._common import (
    _ORBIT_COLORS,
    _ORBITS,
    RunSettings,
    _corr,
    _detumble_metric,
    _f,
    _fold,
    _linear_fit,
    _save,
    fibonacci_sphere,
    finish,
    quat_BN_aligning,
)


def cone(
    out_dir: str | os.PathLike[str],
    *,
    hours: float = 48.0,
    n: int = 24,
    omega_deg_s: float = 2.0,
    directions: str = "rate",
    base: str = "fig8",
    workers: int | None = None,
    client: Any = None,
    processes: bool = False,
    progress: bool | str = True,
) -> dict[str, Any]:
    """Momentum-cone trade: ``n`` initial tumble directions from a Fibonacci sphere at
    |omega0| = omega_deg_s, each with the lead-follower and the optimized orbit (2n runs of
    ``hours``; base preset fig8: 3-sphere control, nominal mass; B = N = H at t = 0 unless
    'attitude'). ``directions``:

    - 'rate' (default): omega0 along each direction in body axes. With I_zz ~ I_xx / 4
      most H = I omega0 then lie within 30 deg of the orbit plane (cone angle > 60 deg).
    - 'momentum': H spread evenly (omega0 along I^-1 d): even cone angles, but H near the
      orbit normal means a spin about the panel axis (body z), the axis with the least
      lever; spin axis and cone angle are confounded.
    - 'attitude': one body tumble (the base preset's omega0 direction, scaled) and the
      initial attitude quat0_BN rotated (smallest rotation) so that H_N points along each
      direction: the cone angle varies with the body tumble fixed.

    Full size: ``hours=240, n=200`` (400 runs, ~30 min on 2 cores)."""
    out = Path(out_dir)
    dirs = fibonacci_sphere(n)
    s0 = scenario(base)
    grid: dict[str, Any] = {"orbit": list(_ORBITS)}
    if directions == "rate":
        grid["omega0_deg_s"] = [list(map(float, omega_deg_s * d)) for d in dirs]
    elif directions == "momentum":
        w = np.linalg.solve(np.asarray(s0.mass_properties().inertia_cm_B_kg_m2, dtype=float), dirs.T).T
        w /= np.linalg.norm(w, axis=1, keepdims=True)
        grid["omega0_deg_s"] = [list(map(float, omega_deg_s * d)) for d in w]
    elif directions == "attitude":
        w0 = np.asarray(s0.omega0_deg_s, dtype=float)
        s0 = scenario(s0, omega0_deg_s=(omega_deg_s * w0 / np.linalg.norm(w0)).tolist())
        h_B = np.asarray(s0.mass_properties().inertia_cm_B_kg_m2, dtype=float) @ np.asarray(s0.omega0_BN_B_rad_s)
        grid["quat0_BN"] = [quat_BN_aligning(h_B, d).tolist() for d in dirs]
    else:
        raise ValueError(f"directions = {directions!r}: expected 'rate', 'momentum' or 'attitude'")
    settings = RunSettings(hours=hours, workers=workers, client=client, processes=processes, progress=progress)
    df = settings.sweep(s0, grid=grid, out=out / "cone.parquet")
    # Geometry of each run's initial inertial momentum (H = N at t = 0).
    H0 = np.array([Scenario.from_dict(json.loads(j)).initial_momentum_N() for j in df["scenario_json"]])
    df["direction"] = df["index"] % n
    df["cone_deg"] = _angle_deg(H0, np.array([0.0, 0.0, 1.0]))
    df["cone_fold_deg"] = _fold(df["cone_deg"].to_numpy())
    df["track_fold_deg"] = _fold(_angle_deg(H0, np.array([0.0, 1.0, 0.0])))
    df["H_azimuth_deg"] = np.degrees(np.arctan2(H0[:, 1], H0[:, 0]))
    df["H_elevation_deg"] = 90.0 - df["cone_deg"]
    ok = df[df["status"] == "ok"]
    col, label = _detumble_metric(ok)
    wide = ok.pivot(index="direction", columns="orbit", values=col)
    geo = ok.drop_duplicates("direction").set_index("direction").loc[wide.index]
    log_ratio = np.log10(wide["lead-follower"] / wide["optimized"])  # > 0: optimized better

    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.4), layout="constrained")
    a, b, c = fig.subplots(1, 3)
    for orbit in _ORBITS:
        sub = ok[ok["orbit"] == orbit]
        a.scatter(sub["cone_fold_deg"], sub[col], s=14, color=_ORBIT_COLORS[orbit], label=orbit)
    a.set_yscale("log")
    a.set_xlabel("cone angle: H to orbit normal [deg] (0-90)")
    a.set_ylabel(label)
    a.set_title(f"(a) detumble after {hours:g} h, |$\\omega_0$| = {omega_deg_s:g} deg/s", fontsize=10)
    a.legend(fontsize=8)
    for ax, x, xl in (
        (b, geo["cone_fold_deg"], "cone angle: H to orbit normal [deg]"),
        (c, geo["track_fold_deg"], "H to along-track (LF line of sight) [deg]"),
    ):
        ax.scatter(x, log_ratio, s=14, color="k")
        ax.axhline(0.0, color="0.5", lw=0.8)
        edges = np.linspace(0, 90, 7)
        mids, med = [], []
        for lo, hi in itertools.pairwise(edges):
            m = (x >= lo) & (x < hi if hi < 90 else x <= hi)
            if m.any():
                mids.append(0.5 * (lo + hi))
                med.append(float(np.median(log_ratio[m])))
        ax.plot(mids, med, "-o", color="tab:red", ms=4, label="15-deg bin median")
        ax.set_xlabel(xl)
        ax.set_ylabel(f"log10 ({label} LF / opt)  (> 0: optimized better)")
        ax.legend(fontsize=8)
    b.set_title("(b) orbit trade vs cone angle", fontsize=10)
    c.set_title("(c) orbit trade vs H to line of sight", fontsize=10)
    for ax in (a, b, c):
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Momentum-cone trade: {n} initial {directions} directions, lead-follower vs optimized orbit ({base})")
    paths = [_save(fig, out / "cone_trade.png")]

    fig = Figure(figsize=(12, 4.2), layout="constrained")
    axes = fig.subplots(1, 3)
    vmin, vmax = np.log10(ok[col].min()), np.log10(ok[col].max())
    for ax, orbit in zip(axes[:2], _ORBITS, strict=True):
        sub = ok[ok["orbit"] == orbit]
        sc = ax.scatter(
            sub["H_azimuth_deg"],
            sub["H_elevation_deg"],
            c=np.log10(sub[col]),
            s=40,
            cmap="viridis",
            vmin=vmin,
            vmax=vmax,
        )
        ax.set_title(f"{orbit}: log10 {label}", fontsize=10)
    fig.colorbar(sc, ax=axes[:2], shrink=0.85)
    lim = float(np.nanmax(np.abs(log_ratio))) or 1.0
    sc = axes[2].scatter(
        geo["H_azimuth_deg"], geo["H_elevation_deg"], c=log_ratio, s=40, cmap="RdBu_r", vmin=-lim, vmax=lim
    )
    fig.colorbar(sc, ax=axes[2], shrink=0.85, label="log10 LF / opt (red: optimized better)")
    axes[2].set_title("orbit trade", fontsize=10)
    for ax in axes:
        ax.set_xlabel("H azimuth in the orbit plane from radial [deg]")
        ax.set_ylabel("H elevation above the orbit plane [deg]")
        ax.set_xlim(-180, 180)
        ax.set_ylim(-90, 90)
        ax.grid(True, alpha=0.3)
    fig.suptitle("Initial inertial momentum direction (Hill frame at t = 0)")
    paths.append(_save(fig, out / "cone_map.png"))

    x = geo["cone_fold_deg"].to_numpy()
    y = log_ratio.to_numpy()
    slope, icpt = _linear_fit(x, y)
    bins: dict[str, Any] = {}
    for lo, hi in ((0, 30), (30, 60), (60, 90.01)):
        m = (x >= lo) & (x < hi)
        bins[f"{lo}-{min(hi, 90):.0f}"] = {
            "directions": int(m.sum()),
            "optimized_better": int((y[m] > 0).sum()),
            "median_log10_LF_over_opt": _f(np.median(y[m])) if m.any() else None,
        }
    summary = {
        "study": "cone",
        "hours": hours,
        "directions": n,
        "direction_grid": directions,
        "runs": len(df),
        "status_counts": df["status"].value_counts().to_dict(),
        "metric": col,
        "per_orbit": {
            o: {
                "median": _f(wide[o].median()),
                "min": _f(wide[o].min()),
                "max": _f(wide[o].max()),
                "reached_0.1": int(ok[ok["orbit"] == o]["reached_T0p1"].sum()),
            }
            for o in _ORBITS
        },
        "optimized_better_fraction": _f((y > 0).mean()),
        "median_log10_LF_over_opt": _f(np.median(y)),
        "by_cone_angle_deg": bins,
        "linear_fit_log10_ratio_vs_cone": {
            "slope_per_deg": _f(slope),
            "intercept": _f(icpt),
            "zero_crossing_deg": _f(-icpt / slope) if slope and math.isfinite(slope) else None,
        },
        "corr_log_ratio_vs_cone": _corr(x, y),
        "corr_log_ratio_vs_track_angle": _corr(geo["track_fold_deg"], y),
    }
    return finish(out, "cone", summary, paths, out / "cone.parquet")
