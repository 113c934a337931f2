# SPDX-License-Identifier: BSD-3-Clause
"""The removal study (``touchless study removal``): does the whole removal complete for any
tumble, in how long and at what cost?

N seeded random tumbles (the tumbles study's states: attitude uniform, rate direction uniform,
|omega0| fixed or uniform in a range), each run through the whole removal of a mission file
(default the shipped ``fig8-removal``: the held detumble on the detumble engine, the walk to the
tug point, the 300 km tug; docs/tractor.md §3.3), on the sweep machinery (threads or Dask,
resumable). The configurations are the tumbles study's (table3, realistic, field-accurate): they
set the detumble phase's truth, charging and sensing; the tug phases run on the tug engine's
Table 3 model with ideal potentials.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..scenarios import scenario
from ..sweep.table import atomic_write
from ._common import RunSettings, _f, _save, finish
from .tumbles import CONFIGURATIONS, tumble_samples, wilson_interval

if TYPE_CHECKING:
    import pandas as pd

    from ..tractor import TugResult

#: The shipped mission the study removes by default.
MISSION = Path(__file__).resolve().parent.parent / "data" / "missions" / "fig8-removal.toml"


def _run_one(mission_file: str, detumble: Any) -> TugResult:
    """One removal (module level: a dask task pickles it)."""
    from ..tractor import removal as run_removal

    return run_removal(mission_file, detumble)


def removal_metrics(r: TugResult) -> dict[str, Any]:
    """The study's row of one removal: success, the phases' days, Delta-V and propellant, the
    minimum separation, the detumble's sign switches and beam energy, and the tumble's rate."""
    row: dict[str, Any] = {
        "success": r.status == "completed",
        "mission_status": r.status,
        "mission_days": r.t_end_s / 86400.0,
        "dv_S_m_s": r.dv_S_m_s,
        "propellant_kg": r.propellant_kg,
        "delta_a_km": r.delta_a_m / 1e3,
        "min_separation_m": r.min_separation_m,
    }
    for p in r.phases:
        k = p["kind"]
        row[f"{k}_exit"] = p["exit"]
        row[f"{k}_days"] = (p["t_end_s"] - p["t_start_s"]) / 86400.0
        row[f"{k}_dv_m_s"] = p["dv_S_m_s"]
        row[f"{k}_propellant_kg"] = p["propellant_kg"]
    det = r.phases[0]
    row["switches"] = det["switches"]
    row["beam_energy_J"] = det["beam_energy_J"]
    if r.detumble is not None:
        row["omega0_deg_s"] = math.degrees(float(np.linalg.norm(r.detumble.scenario.omega0_BN_B_rad_s)))
    return row


def removal(
    out_dir: str | os.PathLike[str],
    *,
    n: int = 20,
    omega_deg_s: float | tuple[float, float] = 2.0,
    seed: int = 19,
    configuration: str = "table3",
    mission: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    client: Any = None,
    processes: bool = False,
    progress: bool | str = True,
    hours: float | None = None,
) -> dict[str, Any]:
    """The removal of ``n`` random tumbles (seed ``seed``, the tumbles study's states) by the
    mission file ``mission`` (default fig8-removal) in ``configuration``. Writes
    DIR/removal.parquet (resumable), DIR/removal_success.png (fraction removed and fraction
    detumbled against time), DIR/removal_days.png (the phases' days against the tumble rate)
    and DIR/removal_summary.json (success with its Wilson 95 % interval, medians and 90th
    percentiles per phase). ``hours`` is not an option of this study (each phase has its own
    time limit in the mission file). Full size: ``n=200``."""
    from ..tractor import DetumblePhase, load_mission

    if hours is not None:
        raise ValueError(f"hours = {hours!r}: the removal's phases have their own limits (the mission file)")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n = {n!r}: must be an integer >= 1")
    if configuration not in CONFIGURATIONS:
        raise ValueError(f"configuration = {configuration!r}: one of {sorted(CONFIGURATIONS)}")
    path = Path(mission) if mission is not None else MISSION
    settings, phases = load_mission(path)
    if not isinstance(phases[0], DetumblePhase):
        raise ValueError(f"mission = {str(path)!r}: its first phase is not a detumble (kind 'detumble')")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table_path = out / "removal.parquet"
    # The runs read a copy of the mission (the file may change while they run), and the sweep's
    # key is the detumble scenario's: its name carries the mission's text and the configuration.
    text = path.read_text()
    tag = hashlib.sha256((text + configuration).encode()).hexdigest()[:10]
    path = out / f"removal_mission_{tag}.toml"
    if not path.exists() or path.read_text() != text:
        atomic_write(path, lambda tmp: tmp.write_text(text))
    base = scenario(phases[0].build(settings), **CONFIGURATIONS[configuration], name=f"removal-{tag}")
    run_settings = RunSettings(hours=None, workers=workers, client=client, processes=processes, progress=progress)
    df = run_settings.sweep(base, out=table_path, samples=tumble_samples(omega_deg_s), n=n, seed=seed,
                            metrics=removal_metrics, runner=functools.partial(_run_one, str(path)))
    atomic_write(out / "removal_runs.csv", lambda tmp: df.to_csv(tmp, index=False))

    ok = df[df["status"] == "ok"]
    k = int(ok["success"].sum()) if len(ok) else 0
    lo, hi = wilson_interval(k, len(df))

    def stats(col: str, rows: pd.DataFrame) -> dict[str, float | None]:
        if col not in rows or not len(rows):
            return {"median": None, "p90": None, "max": None}
        v = rows[col].astype(float)
        return {"median": _f(v.median()), "p90": _f(v.quantile(0.9)), "max": _f(v.max())}

    done = ok[ok["success"].astype(bool)] if len(ok) else ok
    summary: dict[str, Any] = {
        "mission": str(mission if mission is not None else MISSION),
        "mission_copy": str(path),
        "configuration": configuration,
        "n": n,
        "seed": seed,
        "omega_deg_s": omega_deg_s,
        "runs": int(len(df)),
        "failed_runs": int(len(df) - len(ok)),
        "success": {"k": k, "fraction": k / max(len(df), 1), "wilson95": [lo, hi]},
        "statuses": {str(s): int(c) for s, c in ok["mission_status"].value_counts().items()} if len(ok) else {},
        "min_separation_m": _f(ok["min_separation_m"].min()) if len(ok) else None,
        "wall_s": stats("wall_s", df),
        "completed_removals": {
            c: stats(c, done)
            for c in ("mission_days", "detumble_days", "transfer_days", "tug_days", "dv_S_m_s", "detumble_dv_m_s",
                      "tug_dv_m_s", "propellant_kg", "switches", "beam_energy_J")
        },
    }
    paths = _figures(out, df, n, omega_deg_s)
    return finish(out, "removal", summary, paths, table_path)


def _figures(out: Path, df: pd.DataFrame, n: int, omega_deg_s: Any) -> list[Path]:
    from matplotlib.figure import Figure

    ok = df[df["status"] == "ok"] if len(df) else df
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.subplots()
    if len(ok):
        end = np.where(ok["success"].astype(bool), ok["mission_days"].astype(float), np.inf)
        det = np.where(ok["detumble_exit"] == "detumbled", ok["detumble_days"].astype(float), np.inf)
        t = np.linspace(0.0, float(np.nanmax(ok["mission_days"].astype(float))) * 1.02, 400)
        ax.plot(t, [(det <= x).sum() / len(df) for x in t], label="detumbled (T/T0 <= 1e-2)")
        ax.plot(t, [(end <= x).sum() / len(df) for x in t], label="removed (the whole mission)")
    ax.set_xlabel("mission time [d]")
    ax.set_ylabel("fraction of tumbles")
    ax.set_ylim(0, 1.02)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"removal of {n} random tumbles at {omega_deg_s} deg/s")
    paths = [_save(fig, out / "removal_success.png")]

    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.subplots()
    if len(ok) and "omega0_deg_s" in ok:
        w = ok["omega0_deg_s"].astype(float)
        for col, lab in (("detumble_days", "detumble"), ("tug_days", "tug"), ("mission_days", "whole removal")):
            if col in ok:
                ax.scatter(w, ok[col].astype(float), s=12, label=lab)
    ax.set_yscale("log")
    ax.set_xlabel("initial tumble rate |omega0| [deg/s]")
    ax.set_ylabel("days")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize=8)
    paths.append(_save(fig, out / "removal_days.png"))
    return paths
