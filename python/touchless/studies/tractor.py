# SPDX-License-Identifier: BSD-3-Clause
"""The electrostatic tractor study (docs/tractor.md §5): how long a reorbit takes, and at what cost.

A grid of 300 km reorbits with the ideal (fixed, opposite-sign) potentials:
- tug distance L_r (12.5-30 m), potentials +-|phi| (10-30 kV) and target mass (1,000-3,000 kg);
- then, at the reference point, the same rise with every perturbation on (J2, Sun, Moon, SRP).

- the detumble-while-tugging trade: fig8's tumble on the box-and-panel target tugged for
  ``trade_days`` with the target's potential magnitude modulated to a depth 0-1 (0: fixed), at
  two tug distances: tug rate against the spin left;
- the whole removal of fig8's target (the shipped mission fig8-removal: detumble, transfer, tug
  300 km).

Each run is a :func:`touchless.tractor.run` (about 1 s for 118 days of the sphere pair, 0.4 s
per day with the tumbling box-and-panel); runs go on threads (the engine releases the GIL).
Writes DIR/tractor.parquet, DIR/tractor_trade.parquet, DIR/tractor_days.png,
DIR/tractor_trade.png and DIR/tractor_summary.json.
"""

from __future__ import annotations

import itertools
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from .. import tractor as tr
from ..sweep.table import atomic_write
from ._common import _save, finish

_DEFAULT_L = (12.5, 15.0, 20.0, 25.0, 30.0)
_DEFAULT_PHI = (10e3, 20e3, 30e3)
_DEFAULT_MASS = (1000.0, 2000.0, 3000.0)


def _one(case: dict[str, Any]) -> dict[str, Any]:
    kw = {k: v for k, v in case.items() if k != "case"}
    if kw.get("potentials") == "charging":
        kw["hours"] = 96000.0  # 1 mA in sunlight pulls at a few percent of the ideal rate
    r = tr.run(**kw)
    s = r.series
    return {
        **case,
        "status": r.status,
        "days": r.t_end_s / 86400.0,
        "delta_a_km": r.delta_a_m / 1e3,
        "rate_km_day": r.delta_a_m / 1e3 / (r.t_end_s / 86400.0),
        "dv_S_m_s": r.dv_S_m_s,
        "dv_T_m_s": r.dv_T_m_s,
        "propellant_kg": r.propellant_kg,
        "thrust_mean_mN": float(np.mean(s["thrust_N"]) * 1e3),
        "F_es_mean_mN": float(np.mean(s["F_es_N"]) * 1e3),
        "separation_min_m": r.min_separation_m,
        "separation_max_m": r.max_separation_m,
        "beam_power_mean_W": float(np.mean(s["beam_power_W"])),
        "wall_s": r.wall_s,
    }


#: The detumble-while-tugging trade: fig8's tumble on the box-and-panel, tugged at ±20 kV.
_TRADE_BASE = dict(target_model="box-and-panel", target_mass_kg=3000.0, servicer_radius_m=2.0, phi_S_V=20e3,
                   phi_T_V=-20e3, omega0_deg_s=[0.9, 1.7, -0.6], output_dt_s=3600.0, isp_s=3000.0)
_MISSION = Path(__file__).resolve().parent.parent / "data" / "missions" / "fig8-removal.toml"


def _trade(case: dict[str, Any]) -> dict[str, Any]:
    kw = {k: v for k, v in case.items() if k not in ("case",)}
    r = tr.run(**kw)
    T = r["T_rot_J"] / r["T_rot_J"][0]
    days = r.days

    def first(level: float) -> float:
        i = np.flatnonzero(T <= level)
        return float(days[i[0]]) if i.size else float("nan")

    return {**{k: v for k, v in case.items() if k in ("case", "L_r_m", "detumble_depth", "potential_law")},
            "days": r.t_end_s / 86400, "T_ratio_end": r.T_rot_ratio, "days_to_T_0.5": first(0.5),
            "days_to_T_0.1": first(0.1), "rate_km_day": r.delta_a_m / 1e3 / (r.t_end_s / 86400), "wall_s": r.wall_s}


def tractor(
    out: str | os.PathLike[str],
    *,
    trade_days: float = 20.0,
    trade_separations_m: tuple[float, ...] = (15.0, 20.0),
    trade_depths: tuple[float, ...] = (0.0, 0.25, 0.5, 1.0),
    mission: bool = True,
    separations_m: tuple[float, ...] = _DEFAULT_L,
    potentials_V: tuple[float, ...] = _DEFAULT_PHI,
    target_masses_kg: tuple[float, ...] = _DEFAULT_MASS,
    delta_a_m: float = 300e3,
    isp_s: float = 3000.0,
    workers: int | None = None,
    progress: bool | str = True,
    **_: Any,
) -> dict[str, Any]:
    """Runs the grid; returns the summary (also written to DIR/tractor_summary.json)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    base = dict(delta_a_target_m=delta_a_m, hours=48000.0, output_dt_s=3600.0, isp_s=isp_s)
    cases: list[dict[str, Any]] = []
    for L, phi, m in itertools.product(separations_m, potentials_V, target_masses_kg):
        cases.append(dict(case="grid", L_r_m=L, phi_S_V=phi, phi_T_V=-phi, target_mass_kg=m, **base))
    ref_point = dict(L_r_m=30.0, phi_S_V=25e3, phi_T_V=-25e3, target_mass_kg=2000.0, **base)
    cases.append(dict(case="reference point", **ref_point))
    cases.append(dict(case="reference point, J2 + Sun + Moon + SRP", j2=True, sun=True, moon=True, srp=True,
                      **ref_point))
    for I in (1e-3, 5e-3, 2e-2):  # the charging model's potentials (beam/emitter limits), eclipse season
        cases.append(dict(case=f"reference point, charging {I * 1e3:g} mA", potentials="charging", beam_current_max_A=I,
                          emitter_current_max_A=I, epoch_mjd=60754.0, **ref_point))
    n_workers = workers or os.cpu_count() or 1
    rows: list[dict[str, Any]] = []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(cases), desc="tractor", unit="run")
    with ThreadPoolExecutor(max_workers=n_workers) as pool:
        for row in pool.map(_one, cases):
            rows.append(row)
            if bar is not None:
                bar.update()
    if bar is not None:
        bar.close()
    trade_cases: list[dict[str, Any]] = []
    for L, depth in itertools.product(trade_separations_m, trade_depths):
        law = "fixed" if depth == 0 else "detumble"
        trade_cases.append(dict(case="trade", L_r_m=L, detumble_depth=depth, potential_law=law, hours=24 * trade_days,
                                **_TRADE_BASE))
    with ThreadPoolExecutor(max_workers=n_workers) as pool:
        trade = pd.DataFrame(list(pool.map(_trade, trade_cases)))
    trade_table = outdir / "tractor_trade.parquet"
    atomic_write(trade_table, lambda tmp: trade.to_parquet(tmp))
    mission_summary: dict[str, Any] | None = None
    if mission:
        m = tr.mission(str(_MISSION))
        mission_summary = {"result": m.summary(), "phases": m.phases}
    df = pd.DataFrame(rows)
    table = outdir / "tractor.parquet"
    atomic_write(table, lambda tmp: df.to_parquet(tmp))

    grid = df[df["case"] == "grid"]
    fig, axes = plt.subplots(1, len(target_masses_kg), figsize=(4.2 * len(target_masses_kg), 3.6), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, m in zip(axes, target_masses_kg, strict=True):
        for phi in potentials_V:
            g = grid[(grid["target_mass_kg"] == m) & (grid["phi_S_V"] == phi)].sort_values("L_r_m")
            ax.plot(g["L_r_m"], g["days"], "o-", label=f"±{phi / 1e3:.0f} kV")
        ax.set_title(f"target {m:.0f} kg")
        ax.set_xlabel("tug distance L_r [m]")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel(f"days to raise the target {delta_a_m / 1e3:.0f} km")
    axes[0].legend()
    fig.tight_layout()
    figs = [_save(fig, outdir / "tractor_days.png")]
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for L in trade_separations_m:
        g = trade[trade["L_r_m"] == L].sort_values("detumble_depth")
        ax.plot(g["rate_km_day"], g["T_ratio_end"], "o-", label=f"L_r = {L:g} m")
        for _, row in g.iterrows():
            ax.annotate(f"{row['detumble_depth']:g}", (row["rate_km_day"], row["T_ratio_end"]), fontsize=7,
                        xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("tug rate [km/day]")
    ax.set_ylabel(f"T_rot/T_rot0 after {trade_days:g} days")
    ax.set_yscale("log")
    ax.set_title("detumble while tugging (labels: modulation depth)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    figs.append(_save(fig, outdir / "tractor_trade.png"))
    plt.close(fig)

    def row_of(case: str) -> dict[str, Any]:
        r = df[df["case"] == case].iloc[0]
        return {k: (float(r[k]) if isinstance(r[k], (int, float, np.floating)) else r[k])
                for k in ("status", "days", "dv_S_m_s", "dv_T_m_s", "propellant_kg", "thrust_mean_mN")}

    summary: dict[str, Any] = {
        "study": "tractor",
        "delta_a_km": delta_a_m / 1e3,
        "isp_s": isp_s,
        "runs": len(df),
        "all_reached": bool((grid["status"] == "target-reached").all()),  # the ideal grid
        "days_range": [float(grid["days"].min()), float(grid["days"].max())],
        "reference_point": row_of("reference point"),
        "reference_point_perturbed": row_of("reference point, J2 + Sun + Moon + SRP"),
        "reference_point_charging": {f"{I * 1e3:g} mA": row_of(f"reference point, charging {I * 1e3:g} mA")
                                     for I in (1e-3, 5e-3, 2e-2)},
        "dv_T_over_ideal": float(grid["dv_T_m_s"].median()
                                 / (np.sqrt(3.986004418e14 / 42164e3) - np.sqrt(3.986004418e14 / (42164e3 + delta_a_m)))),
        "trade": trade.drop(columns=["case"]).to_dict(orient="records"),
        "mission": mission_summary,
        "wall_s_total": float(df["wall_s"].sum() + trade["wall_s"].sum()),
        "wall_s_max": float(df["wall_s"].max()),
    }
    return finish(outdir, "tractor", summary, figs, table)
