# SPDX-License-Identifier: BSD-3-Clause
"""The paper's figure set (Figs 6-14, docs/model.md §7) in one call: :func:`reproduce`.

Runs the seven presets (fig6 and fig8 with optimized and lead-follower orbits, fig10
2-sphere control, fig12 1-sphere control, fig14 x-edge offset mass), saves each result as
<preset>.h5 and draws:

=========  ==========================================================================
fig6.png   rates and inertial H, fig6 optimized (top) vs lead-follower (bottom)
fig7.png   kinetic energy and sign of Delta-T for the same two runs
fig8.png   rates and inertial H, fig8 optimized vs lead-follower
fig9.png   kinetic energy, fig8 optimized vs lead-follower
fig10.png  rates and inertial H, 3-sphere (fig8) vs 2-sphere (fig10) control
fig11.png  kinetic energy, 3-sphere vs 2-sphere control
fig12.png  rates and inertial H, 1-sphere control
fig13.png  kinetic energy, 1-sphere control
fig14.png  kinetic energy, x-edge offset mass (inertia eq 6)
=========  ==========================================================================

plus compare_orbits_fig6.png, compare_orbits_fig8.png (lead-follower vs optimized),
compare_spheres.png (3 vs 2 vs 1 control spheres), compare_offset_mass.png,
orbit_<preset>.png for every run and summary.json.

It runs on the machinery of the studies: the shared run settings
(:class:`touchless.studies.RunSettings`: duration, parallel runs on threads, progress) and
the shared :func:`touchless.studies.finish` (summary written atomically; results and
figures are written atomically as they are made).

(The paper's Fig 7 caption repeats Fig 9's initial rates; its text makes Fig 7 the energy
of the Fig 6 runs, which is what is drawn here.)
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from . import plotting
from ._core import SimulationError
from .result import Result, run
from .scenarios import scenario
from .studies import RunSettings, finish
from .sweep.table import atomic_write

__all__ = ["FIGURES", "RUNS", "reproduce"]

RUNS = ("fig6", "fig6-lf", "fig8", "fig8-lf", "fig10", "fig12", "fig14")

_W68 = r"$\omega_0$ = [0.9, 1.7, -0.6] deg/s"
_W6 = r"$\omega_0$ = [-1.374, 0.5, 1.374] deg/s"

#: figure file stem -> (kind, [(run, label), ...], title)
FIGURES: dict[str, tuple[str, list[tuple[str, str]], str]] = {
    "fig6": ("rates", [("fig6", "Optimal"), ("fig6-lf", "Lead-Follower")], f"Fig 6: {_W6}"),
    "fig7": ("energy", [("fig6", "Optimal"), ("fig6-lf", "Lead-Follower")], f"Fig 7: {_W6}"),
    "fig8": ("rates", [("fig8", "Optimal"), ("fig8-lf", "Lead-Follower")], f"Fig 8: {_W68}"),
    "fig9": ("energy", [("fig8", "Optimal"), ("fig8-lf", "Lead-Follower")], f"Fig 9: {_W68}"),
    "fig10": ("rates", [("fig8", "3-sphere control"), ("fig10", "2-sphere control")], f"Fig 10: {_W68}"),
    "fig11": ("energy", [("fig8", "3-sphere control"), ("fig10", "2-sphere control")], f"Fig 11: {_W68}"),
    "fig12": ("rates", [("fig12", "1-sphere control")], f"Fig 12: {_W68}, one sphere target"),
    "fig13": ("energy", [("fig12", "1-sphere control")], f"Fig 13: {_W68}, one sphere target"),
    "fig14": ("energy", [("fig14", "x-edge offset mass")], f"Fig 14: {_W68}, offset mass at +x"),
    "compare_orbits_fig6": (
        "compare",
        [("fig6", "optimized"), ("fig6-lf", "lead-follower")],
        f"Lead-follower vs optimized orbit, {_W6}",
    ),
    "compare_orbits_fig8": (
        "compare",
        [("fig8", "optimized"), ("fig8-lf", "lead-follower")],
        f"Lead-follower vs optimized orbit, {_W68}",
    ),
    "compare_spheres": (
        "compare",
        [("fig8", "3-sphere control"), ("fig10", "2-sphere control"), ("fig12", "1-sphere control")],
        f"Control MSM model: 3 vs 2 vs 1 sphere (truth 3-sphere), {_W68}",
    ),
    "compare_offset_mass": (
        "compare",
        [("fig8", "offset mass in bus (eq 5)"), ("fig14", "offset mass at +x edge (eq 6)")],
        f"Offset mass, {_W68}",
    ),
}

_DRAW: dict[str, Callable[..., Any]] = {
    "rates": plotting.rates_momentum,
    "energy": plotting.energy,
    "compare": plotting.compare,
}


def draw(results: dict[str, Result], out_dir: str | os.PathLike[str]) -> list[Path]:
    """Draws every paper figure whose runs are in ``results`` into out_dir."""
    out = Path(out_dir)
    paths = []
    for stem, (kind, runs, title) in FIGURES.items():
        if not all(name in results for name, _ in runs):
            continue
        path = out / f"{stem}.png"
        _DRAW[kind]([results[n] for n, _ in runs], labels=[label for _, label in runs], path=path, title=title)
        paths.append(path)
    for name, r in results.items():
        path = out / f"orbit_{name}.png"
        plotting.orbit(r, path=path)
        paths.append(path)
    return paths


def summary(results: dict[str, Result]) -> dict[str, dict[str, Any]]:
    """Per run: final over initial kinetic energy, Delta-V, switches, wall time."""
    out = {}
    for name, r in results.items():
        out[name] = {
            "completed": r.completed,
            "error": r.error,
            "hours": float(r.hours[-1]) if len(r) else 0.0,
            "T0_J": float(r.T[0]) if len(r) else None,
            "T_final_J": float(r.T[-1]) if len(r) else None,
            "T_final_over_T0": float(r.T[-1] / r.T[0]) if len(r) else None,
            "omega_final_deg_s": r.omega_deg_s[-1].tolist() if len(r) else None,
            "dV_m_s": float(r.dV[-1]) if len(r) else None,
            "X_r_m": r.X_r.tolist(),
            "switches": r.stats.get("switches"),
            "wall_s": r.stats.get("wall_s"),
        }
    return out


def reproduce(
    out_dir: str | os.PathLike[str],
    hours: float | None = None,
    jobs: int = 2,
    progress: bool = True,
    cancel: threading.Event | None = None,
    log: Callable[[str], None] | None = print,
) -> dict[str, Result]:
    """Runs the seven paper presets (``hours`` overrides the 240 h default) on ``jobs``
    threads (the engine releases the GIL), saves <preset>.h5 and every figure in out_dir.

    Setting ``cancel`` (or Ctrl-C in the main thread, which sets it) stops all runs; the
    partial results are saved and KeyboardInterrupt is raised afterwards.
    """
    settings = RunSettings(hours=hours, workers=jobs, progress=progress)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cancel = cancel or threading.Event()
    overrides: dict[str, Any] = {} if hours is None else {"hours": settings.hours}
    bars: dict[str, Any] = {}
    if settings.progress:
        from tqdm.auto import tqdm

        from ._progress import bar_disable

        for i, name in enumerate(RUNS):
            h = overrides.get("hours", scenario(name).hours)
            bars[name] = tqdm(
                total=float(h),
                unit="h",
                desc=f"{name:8s}",
                position=i,
                disable=bar_disable(True),
                leave=True,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.0f} h [{elapsed}]",
            )

    def one(name: str) -> Result:
        bar = bars.get(name)

        def report(t_s: float, _t_final_s: float) -> bool:
            if bar is not None:
                bar.update(t_s / 3600.0 - bar.n)
            return not cancel.is_set()

        if cancel.is_set():
            raise KeyboardInterrupt
        try:
            r = run(scenario(name, **overrides), progress=report)
        except SimulationError as e:
            r = e.partial
        atomic_write(out / f"{name}.h5", r.save)
        return r

    results: dict[str, Result] = {}
    interrupted = False
    with ThreadPoolExecutor(max_workers=max(1, settings.workers or 1)) as pool:
        futures = {name: pool.submit(one, name) for name in RUNS}
        for name, fut in futures.items():
            try:
                while True:
                    try:
                        results[name] = fut.result(timeout=0.2)
                        break
                    except TimeoutError:
                        continue
            except KeyboardInterrupt:
                interrupted = True
                cancel.set()
                with contextlib.suppress(KeyboardInterrupt):
                    results[name] = fut.result()
    for bar in bars.values():
        bar.close()
    paths = draw(results, out)
    finish(out, "paper", summary(results), paths, summary_file="summary.json", record_files=False)
    if log is not None:
        for name, s in summary(results).items():
            state = "completed" if s["completed"] else f"partial ({s['error']})"
            log(
                f"{name:8s} {s['hours']:7.1f} h  T/T0 = {s['T_final_over_T0'] or 0:.3e}"
                f"  dV = {s['dV_m_s'] or 0:.3f} m/s  switches = {s['switches']}  wall = {s['wall_s']:.1f} s  {state}"
            )
        log(f"wrote {len(results)} results and figures to {out}")
    if interrupted or cancel.is_set():
        raise KeyboardInterrupt
    return results
