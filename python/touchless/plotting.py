# SPDX-License-Identifier: BSD-3-Clause
"""Figures mirroring the paper (Figs 6-14), drawn with matplotlib's object-oriented API on
the Agg canvas (no pyplot, no display needed). Each function returns the
:class:`matplotlib.figure.Figure` and, given ``path``, saves it as PNG.

- :func:`rates_momentum`: body rates [deg/s] and inertial H components vs hours, one row
  per run (paper Figs 6, 8, 10, 12).
- :func:`energy`: rotational kinetic energy T on a log scale and the sign of Delta-T between
  output samples, one row per run (Figs 7, 9, 11, 13, 14).
- :func:`orbit`: the servicer's relative orbit in the Hill frame, its separation, the
  potential history and the Delta-V of one run.
- :func:`compare`: T and |H| of several runs on shared axes (lead-follower vs optimized,
  3 vs 2 vs 1 control spheres).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .result import Result
from .sweep.table import atomic_write

__all__ = ["compare", "energy", "orbit", "rates_momentum", "save_run_figures"]

_AXIS_COLORS = ("tab:blue", "tab:orange", "tab:green")
_DPI = 110


def _labels(results: Sequence[Result], labels: Sequence[str] | None) -> list[str]:
    if labels is None:
        return [r.name for r in results]
    if len(labels) != len(results):
        raise ValueError(f"labels: {len(labels)} labels for {len(results)} results")
    return list(labels)


def _finish(fig: Figure, path: str | os.PathLike[str] | None) -> Figure:
    if path is not None:
        suffix = Path(path).suffix.lstrip(".") or "png"
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=_DPI, format=suffix))
    return fig


def _as_list(results: Result | Sequence[Result]) -> list[Result]:
    return [results] if isinstance(results, Result) else list(results)


def rates_momentum(
    results: Result | Sequence[Result],
    labels: Sequence[str] | None = None,
    path: str | os.PathLike[str] | None = None,
    title: str | None = None,
) -> Figure:
    """Body rates omega_BN_B [deg/s] (left) and inertial angular momentum components H_N
    [N m s] (right) vs time [h], one row per result (paper Figs 6, 8, 10, 12)."""
    runs = _as_list(results)
    names = _labels(runs, labels)
    fig = Figure(figsize=(11, 3.2 * len(runs) + 0.6), layout="constrained")
    axes = fig.subplots(len(runs), 2, squeeze=False)
    for row, (r, name) in enumerate(zip(runs, names, strict=True)):
        a, b = axes[row]
        for i, c in enumerate(_AXIS_COLORS):
            a.plot(r.hours, r.omega_deg_s[:, i], color=c, lw=0.8, label=f"$\\omega_{i + 1}$")
            b.plot(r.hours, r.H_N[:, i], color=c, lw=0.8, label=f"$H_{i + 1}$")
        a.set_title(f"({chr(97 + 2 * row)}) Angular velocities, {name}", fontsize=10)
        b.set_title(f"({chr(98 + 2 * row)}) Inertial $H_i$, {name}", fontsize=10)
        a.set_ylabel(r"$\omega_{B/N}$ [deg/s]")
        b.set_ylabel(r"$H_N$ [N m s]")
        for ax in (a, b):
            ax.set_xlabel("time [h]")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
    if title:
        fig.suptitle(title)
    return _finish(fig, path)


def energy(
    results: Result | Sequence[Result],
    labels: Sequence[str] | None = None,
    path: str | os.PathLike[str] | None = None,
    title: str | None = None,
) -> Figure:
    """Rotational kinetic energy T [J] on a log scale (left) and the sign of the change of T
    between consecutive output samples (right) vs time [h], one row per result (paper
    Figs 7, 9, 11, 13, 14)."""
    runs = _as_list(results)
    names = _labels(runs, labels)
    fig = Figure(figsize=(11, 3.0 * len(runs) + 0.6), layout="constrained")
    axes = fig.subplots(len(runs), 2, squeeze=False)
    for row, (r, name) in enumerate(zip(runs, names, strict=True)):
        a, b = axes[row]
        a.semilogy(r.hours, np.maximum(r.T, np.finfo(float).tiny), color="k", lw=0.8)
        a.set_ylabel("T [J]")
        a.set_title(f"({chr(97 + 2 * row)}) Rotational kinetic energy, {name}", fontsize=10)
        if len(r) > 1:
            b.plot(r.hours[1:], np.sign(np.diff(r.T)), ".", color="k", ms=1.0)
        b.set_ylim(-1.3, 1.3)
        b.set_yticks([-1, 0, 1])
        b.set_ylabel(r"sign $\Delta T$")
        b.set_title(f"({chr(98 + 2 * row)}) Change in rot. kin. energy, {name}", fontsize=10)
        for ax in (a, b):
            ax.set_xlabel("time [h]")
            ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    return _finish(fig, path)


def _running_mean(x: np.ndarray, n: int) -> np.ndarray:
    if n <= 1 or x.size < n:
        return x.astype(float)
    c = np.cumsum(np.insert(x.astype(float), 0, 0.0))
    m = (c[n:] - c[:-n]) / n
    pad = n // 2
    return np.concatenate([np.full(pad, m[0]), m, np.full(x.size - m.size - pad, m[-1])])


def orbit(result: Result, path: str | os.PathLike[str] | None = None, title: str | None = None) -> Figure:
    """The servicer's relative orbit r_H in the Hill frame (3D, first orbit highlighted),
    its separation |r| - r* [mm], the servicer potential phi_S [kV] (samples and a 1 h running
    mean) and the accumulated Delta-V [m/s], all vs time [h]."""
    r = result
    fig = Figure(figsize=(11, 8), layout="constrained")
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    axes = [fig.add_subplot(2, 2, k) for k in (2, 3, 4)]
    if len(r):
        period_h = 2 * np.pi / r.scenario.mean_motion_rad_s / 3600.0
        first = r.hours <= period_h
        ax3.plot(r.r_H[:, 0], r.r_H[:, 1], r.r_H[:, 2], lw=0.5, color="0.6", label="whole run")
        ax3.plot(r.r_H[first, 0], r.r_H[first, 1], r.r_H[first, 2], lw=1.2, color="tab:blue", label="first orbit")
        ax3.scatter([0], [0], [0], color="k", marker="s", s=20, label="target CM")
        ax3.legend(fontsize=8, loc="upper left")
        ax3.set_aspect("equal")
    ax3.set_xlabel(r"$x$ ($\hat o_r$) [m]")
    ax3.set_ylabel(r"$y$ ($\hat o_\theta$) [m]")
    ax3.set_zlabel(r"$z$ ($\hat o_h$) [m]")
    ax3.set_title("Relative orbit in the Hill frame", fontsize=10)
    sep, pot, dv = axes
    r_star = r.scenario.optimizer.r_star_m
    separation = np.linalg.norm(r.r_H, axis=1) if len(r) else r.hours
    sep.plot(r.hours, (separation - r_star) * 1e3, color="k", lw=0.8)
    sep.axhline(0.0, color="tab:red", ls="--", lw=0.8, label=f"r* = {r_star:g} m")
    sep.set_ylabel("|r| - r* [mm]")
    sep.set_title("Separation from the target CM", fontsize=10)
    sep.legend(fontsize=8)
    pot.plot(r.hours, r.phi_S / 1e3, ".", ms=0.8, color="0.6", label="samples")
    if len(r) > 1:
        per_hour = max(1, round(3600.0 / r.scenario.output_dt_s))
        pot.plot(r.hours, _running_mean(r.phi_S, per_hour) / 1e3, color="tab:blue", lw=1.0, label="1 h mean")
    pot.set_ylabel(r"$\phi_S$ [kV]")
    pot.set_title("Servicer potential", fontsize=10)
    pot.legend(fontsize=8, loc="upper right")
    dv.plot(r.hours, r.dV, color="k", lw=0.8)
    dv.set_ylabel(r"$\Delta V$ [m/s]")
    dv.set_title("Accumulated thrust Delta-V", fontsize=10)
    for ax in axes:
        ax.set_xlabel("time [h]")
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or f"{r.name}: servicer relative motion and potential")
    return _finish(fig, path)


def compare(
    results: Sequence[Result],
    labels: Sequence[str] | None = None,
    path: str | os.PathLike[str] | None = None,
    title: str | None = None,
) -> Figure:
    """Rotational kinetic energy T [J] (log scale) and |H| [N m s] of several runs on shared
    axes vs time [h]: lead-follower vs optimized, 3 vs 2 vs 1 control spheres."""
    runs = list(results)
    names = _labels(runs, labels)
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    a, b = fig.subplots(1, 2)
    for r, name in zip(runs, names, strict=True):
        a.semilogy(r.hours, np.maximum(r.T, np.finfo(float).tiny), lw=0.9, label=name)
        b.plot(r.hours, np.linalg.norm(r.H_N, axis=1) if len(r) else r.hours, lw=0.9, label=name)
    a.set_ylabel("T [J]")
    a.set_title("Rotational kinetic energy", fontsize=10)
    b.set_ylabel("|H| [N m s]")
    b.set_title("Angular momentum magnitude", fontsize=10)
    for ax in (a, b):
        ax.set_xlabel("time [h]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return _finish(fig, path)


def save_run_figures(result: Result, out_dir: str | os.PathLike[str]) -> list[Path]:
    """The figures of one run: <name>_rates.png, <name>_energy.png, <name>_orbit.png."""
    out = Path(out_dir)
    name = result.name
    paths = [out / f"{name}_rates.png", out / f"{name}_energy.png", out / f"{name}_orbit.png"]
    rates_momentum(result, path=paths[0], title=f"{name}: body rates and inertial momentum")
    energy(result, path=paths[1], title=f"{name}: rotational kinetic energy")
    orbit(result, path=paths[2])
    return paths
