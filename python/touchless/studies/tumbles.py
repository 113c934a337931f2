# SPDX-License-Identifier: BSD-3-Clause
"""The tumble Monte Carlo (``touchless study tumbles``): does a guidance detumble any tumble?

N seeded random tumble states (|omega0| fixed or uniform in a range, its direction uniform
on the sphere in B, the initial attitude a uniform random unit quaternion), each run with
every guidance on the same states. docs/model.md §10 explains the guidances and the stall
they are judged on.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..guidance import dynamic_inertia_ratio
from ..scenarios import scenario
from ..sweep.metrics import first_crossing_h
from ..sweep.table import atomic_write
from ._common import RunSettings, _f, _save, finish

if TYPE_CHECKING:
    import pandas as pd

    from ..result import Result

#: The guidances compared: name -> scenario overrides. "paper" is the paper's law (eqs 9-11)
#: on its optimized orbit; "vp" the momentum-energy law V_p (docs/model.md §10).
GUIDANCES: dict[str, dict[str, Any]] = {
    "paper": {},
    "paper-hysteresis": {"switch_hysteresis": 0.05},
    "vp": {"potential_law": "momentum-energy", "law_p": 8.0, "law_energy_cap": 1.5},
    # Natural orbits of the largest mean reach, re-targeted every 6 h by one passively safe
    # impulse (docs/model.md §10.4): Scenario.guidance = "replan", planned by the event loop.
    "replan": {"guidance": "replan", "replan_h": 6.0},
    # The minor-axis weighted energy law on the paper's orbit.
    "axis-law": {"potential_law": "minor-axis-energy", "law_transverse_weight": 0.1},
    # Held by thrust at the direction of the largest reach, re-chosen every 4 h ("hold") or 8 h,
    # with the minor-axis law, or with the paper's law ("hold-energy"), docs/model.md §10.5:
    # Scenario.guidance = "hold", re-planned by the engine's event loop.
    "hold-energy": {"guidance": "hold", "replan_h": 8.0, "hold_distance_m": 12.75, "hold_stall_ratio": 2.0,
                    "hold_slew_h": 3.0},
    "hold": {"potential_law": "minor-axis-energy", "law_transverse_weight": 0.1, "guidance": "hold", "replan_h": 4.0,
             "hold_distance_m": 12.75, "hold_stall_ratio": 2.0, "hold_slew_h": 3.0},
    # The held guidance with a 60 s minimum hold per sign (the dwell): about 30 times fewer
    # beam transitions at the same extraction (docs/model.md §10.7).
    "hold-dwell": {"potential_law": "minor-axis-energy", "law_transverse_weight": 0.1, "guidance": "hold",
                   "replan_h": 4.0, "hold_distance_m": 12.75, "hold_stall_ratio": 2.0, "hold_slew_h": 3.0,
                   "dwell_s": 60.0},
    "hold-8h": {"potential_law": "minor-axis-energy", "law_transverse_weight": 0.1, "guidance": "hold",
                "replan_h": 8.0, "hold_distance_m": 12.75, "hold_stall_ratio": 2.0, "hold_slew_h": 3.0},
    # Variants for the Delta-V trade: held at 15 m; the paper's orbit until the spin is mostly
    # about the minor axis (I_d <= 2 I_min), then held.
    "hold-15": {"potential_law": "minor-axis-energy", "law_transverse_weight": 0.1, "guidance": "hold",
                "replan_h": 8.0, "hold_distance_m": 15.0, "hold_stall_ratio": 2.0, "hold_slew_h": 3.0},
    "hold-stall": {"potential_law": "minor-axis-energy", "law_transverse_weight": 0.1, "guidance": "hold",
                   "replan_h": 8.0, "replan_when": "stall", "hold_distance_m": 12.75, "hold_stall_ratio": 2.0,
                   "hold_slew_h": 3.0},
}

#: The energy levels T/T0 whose first crossing is timed, and the times T/T0 is read at [h].
LEVELS = {1e-2: "1e-2", 1e-3: "1e-3"}
READ_AT_H = (24.0, 120.0, 240.0, 720.0)

#: The study's configurations: name -> scenario overrides on the base preset.
CONFIGURATIONS: dict[str, dict[str, Any]] = {
    "table3": {},  # Table 3 3-sphere truth and control (fig8's set-up)
    # Realistic: the 5-sphere volume model fitted to the boundary-element field with the
    # polarisable (32-sphere) servicer as the truth, as the fidelity study's detumble runs
    # (the 400-sphere truth costs ~30 min per 240 h run), 3-sphere control, charging in
    # sunlight (the charging study's mid-range sunlit areas) and 5 % Gauss-Markov reading error.
    "realistic": {
        "truth_model": "box-and-panel-vmsm-5",
        "servicer_spheres": 32,
        "charging": True,
        "charging_sunlit_area_T_m2": 24.0,
        "charging_sunlit_area_S_m2": math.pi * 2.0**2,
        "sensing_gm_std": 0.05,
    },
    # The same with the field-accurate truth at the cost of a few spheres: the 400-sphere
    # graded surface model and the 32-sphere servicer, tabulated (docs/fields.md, "Tabulated
    # interactions"; the table is built once, about 5 min on 2 cores, and cached).
    "field-accurate": {
        "truth_model": "tabulated:box-and-panel-gsmsm-400",
        "servicer_spheres": 32,
        "charging": True,
        "charging_sunlit_area_T_m2": 24.0,
        "charging_sunlit_area_S_m2": math.pi * 2.0**2,
        "sensing_gm_std": 0.05,
    },
}


def wilson_interval(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval (95 % by default) of a binomial proportion k / n."""
    if n <= 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def tumble_metrics(r: Result) -> dict[str, Any]:
    """The study's row of one run: T/T0 at READ_AT_H, first times to LEVELS, Delta-V, the
    smallest separation on the output grid, switches, the final spin axis in B (unit
    omega_B/N, sign chosen with a non-negative largest component) and the final I_d / I_min."""
    hours = np.asarray(r.hours, dtype=float)
    T = np.asarray(r.T, dtype=float)
    ratio = T / T[0]
    out: dict[str, Any] = {"hours_simulated": float(hours[-1]), "T_final_ratio": float(ratio[-1])}
    for h in READ_AT_H:
        out[f"T_{h:g}h"] = float(np.interp(h, hours, ratio)) if hours[-1] >= h - 1e-9 else math.nan
    for level, tag in LEVELS.items():
        out[f"t_{tag}_h"] = first_crossing_h(hours, ratio, level)
    out["T_peak_ratio"] = float(ratio.max())
    out["dV_m_s"] = float(r.dV[-1])
    dV = np.asarray(r.dV, dtype=float)
    for tag in LEVELS.values():  # the Delta-V spent until the level was reached (a mission ends there)
        t = out[f"t_{tag}_h"]
        out[f"dV_to_{tag}_m_s"] = float(np.interp(t, hours, dV)) if math.isfinite(t) else math.nan
    # The target's own orbit (Scenario.target_orbit): how far the detumble's electrostatic
    # reaction raised (> 0) or lowered it, and the Delta-V a tug would have to give the target
    # for the same rise, n Delta-a / 2 (circular orbit): the part of the held guidance's thrust
    # a removal does not lose (docs/model.md §10.7).
    if getattr(r.scenario, "target_orbit", False):
        da = np.asarray(r.target_delta_a, dtype=float)
        out["target_delta_a_m"] = float(da[-1])
        t = out["t_1e-2_h"]
        out["target_delta_a_to_1e-2_m"] = float(np.interp(t, hours, da)) if math.isfinite(t) else math.nan
        out["target_dv_to_1e-2_m_s"] = 0.5 * float(r.scenario.mean_motion_rad_s) * out["target_delta_a_to_1e-2_m"]
    out["min_separation_m"] = float(
        r.stats.get("min_separation_m", np.linalg.norm(np.asarray(r.r_H, dtype=float), axis=1).min())
    )
    out["switches"] = int(r.stats.get("switches", 0))
    out["switches_per_h"] = out["switches"] / out["hours_simulated"] if out["hours_simulated"] > 0 else math.nan
    out["engine_wall_s"] = float(r.stats.get("wall_s", math.nan))
    w = np.asarray(r.omega_BN_B[-1], dtype=float)
    n = float(np.linalg.norm(w))
    axis = w / n if n > 0 else np.zeros(3)
    if n > 0 and axis[np.argmax(np.abs(axis))] < 0:
        axis = -axis
    for k, c in enumerate("xyz"):
        out[f"spin_axis_{c}"] = float(axis[k])
    out["I_d_ratio"] = dynamic_inertia_ratio(r.scenario, w)
    return out


def _uniform_quaternion(rng: np.random.Generator) -> list[float]:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return [float(x) for x in (q if q[0] >= 0 else -q)]


def _tumble_sampler(omega_deg_s: float | tuple[float, float]) -> Any:
    lo, hi = (omega_deg_s, omega_deg_s) if isinstance(omega_deg_s, int | float) else omega_deg_s
    if not (0 < lo <= hi and math.isfinite(hi)):
        raise ValueError(f"omega_deg_s = {omega_deg_s!r}: must be > 0 (or a range 0 < lo <= hi)")

    def draw(rng: np.random.Generator) -> list[float]:
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        mag = lo if lo == hi else float(rng.uniform(lo, hi))
        return [float(x) for x in math.radians(mag) * d]

    return draw


def tumble_samples(omega_deg_s: float | tuple[float, float] = 2.0) -> dict[str, Any]:
    """The study's samplers of the initial state, by Scenario field: attitude uniform on SO(3),
    rate direction uniform with the magnitude ``omega_deg_s`` [deg/s] (or uniform in a range).
    Attitude first, then the rate: the same seed gives the same states in every sweep that
    uses them (touchless.sweep ``samples=``)."""
    return {"quat0_BN": _uniform_quaternion, "omega0_BN_B_rad_s": _tumble_sampler(omega_deg_s)}


def tumbles(
    out_dir: str | os.PathLike[str],
    *,
    hours: float = 240.0,
    n: int = 20,
    omega_deg_s: float | tuple[float, float] = 2.0,
    seed: int = 19,
    guidances: Sequence[str] | Mapping[str, Mapping[str, Any]] = ("paper", "axis-law", "hold"),
    configuration: str = "table3",
    base: str = "fig8",
    workers: int | None = None,
    client: Any = None,
    processes: bool = False,
    progress: bool | str = True,
) -> dict[str, Any]:
    """Tumble Monte Carlo: ``n`` random tumbles (seed ``seed``) on ``base`` (fig8: the optimized
    orbit, Table 3 3-sphere truth and control, +-20 kV, 1 s dwell), each run for ``hours`` with
    every guidance (names of :data:`GUIDANCES`, or a mapping name -> overrides). Writes
    DIR/tumbles.parquet (resumable), DIR/tumbles_success.png (fraction at T/T0 <= 1e-2 and
    1e-3 against time), DIR/tumbles_axes.png (final spin axes in B) and
    DIR/tumbles_summary.json (success fractions with Wilson 95 % intervals, median times,
    Delta-V). Full size: ``n=200, hours=240``."""
    import pandas as pd

    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n = {n!r}: must be an integer >= 1")
    if not (isinstance(hours, int | float) and 0 < hours <= 24 * 365):
        raise ValueError(f"hours = {hours!r}: must be in (0, 8760]")
    if configuration not in CONFIGURATIONS:
        raise ValueError(f"configuration = {configuration!r}: one of {sorted(CONFIGURATIONS)}")
    if isinstance(guidances, Mapping):
        chosen = {str(k): dict(v) for k, v in guidances.items()}
    else:
        unknown = [g for g in guidances if g not in GUIDANCES]
        if unknown:
            raise ValueError(f"guidances: unknown {unknown}; known: {sorted(GUIDANCES)}")
        chosen = {g: GUIDANCES[g] for g in guidances}
    if not chosen:
        raise ValueError("guidances: at least one")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table_path = out / "tumbles.parquet"
    # target_orbit: the target's orbit is observed (Delta-a), the run itself unchanged.
    base_s = scenario(base, target_orbit=True, **CONFIGURATIONS[configuration])
    samples = tumble_samples(omega_deg_s)  # the same seed: the same states for every guidance
    settings = RunSettings(hours=hours, workers=workers, client=client, processes=processes, progress=progress)
    frames = []
    for name, overrides in chosen.items():
        df = settings.sweep(
            scenario(base_s, **overrides), out=table_path, samples=samples, n=n, seed=seed, metrics=tumble_metrics
        )
        df.insert(0, "guidance", name)
        df["state"] = np.arange(len(df))
        frames.append(df)
    runs = pd.concat(frames, ignore_index=True)
    # The per-state bound (docs/model.md §10.7): a time no guidance can beat, where the truth
    # is an MSM model the torque authority can be taken from.
    from ..guidance import detumble_time_bound_h, torque_authority

    try:
        L_max: float | None = torque_authority(base_s)
    except ValueError:
        L_max = None
    if L_max is not None:
        w0 = runs[[f"omega0_BN_B_rad_s_{c}" for c in "xyz"]].to_numpy(dtype=float)
        runs["t_bound_h"] = [detumble_time_bound_h(base_s, w, L_max) for w in w0]
        runs["t_over_bound"] = runs["t_1e-2_h"] / runs["t_bound_h"]
    atomic_write(out / "tumbles_runs.csv", lambda tmp: runs.to_csv(tmp, index=False))

    summary: dict[str, Any] = {
        "base": base,
        "configuration": configuration,
        "n": n,
        "seed": seed,
        "omega_deg_s": omega_deg_s,
        "hours": hours,
        "guidances": {k: dict(v) for k, v in chosen.items()},
        "results": {},
    }
    for name in chosen:
        sub = runs[runs["guidance"] == name]
        ok = sub[sub["status"] == "ok"]
        res: dict[str, Any] = {"runs": int(len(sub)), "failed_runs": int(len(sub) - len(ok))}
        for level, tag in LEVELS.items():
            for h in sorted({h for h in READ_AT_H if h <= hours + 1e-9} | {float(hours)}):
                k = int((sub[f"t_{tag}_h"] <= h).sum())
                lo, hi = wilson_interval(k, len(sub))
                res[f"success_{tag}_{h:g}h"] = {"k": k, "fraction": k / len(sub), "wilson95": [lo, hi]}
            t = sub[f"t_{tag}_h"].to_numpy(dtype=float)
            t = np.where(np.isnan(t), np.inf, t)  # not reached: later than any time
            med = float(np.median(t)) if len(t) else math.nan
            res[f"median_t_{tag}_h"] = None if not math.isfinite(med) else med
        res["median_T_final_ratio"] = _f(np.median(sub["T_final_ratio"]))
        res["max_T_final_ratio"] = _f(sub["T_final_ratio"].max())
        res["median_T_peak_ratio"] = _f(np.median(sub["T_peak_ratio"]))
        res["max_T_peak_ratio"] = _f(sub["T_peak_ratio"].max())
        res["dV_m_s"] = {q: _f(sub["dV_m_s"].quantile(x)) for q, x in (("median", 0.5), ("p90", 0.9), ("max", 1.0))}
        if "dV_to_1e-2_m_s" in sub:
            res["dV_to_1e-2_m_s"] = {
                q: _f(sub["dV_to_1e-2_m_s"].quantile(x)) for q, x in (("median", 0.5), ("p90", 0.9), ("max", 1.0))
            }
        res["min_separation_m"] = _f(sub["min_separation_m"].min())
        if "target_delta_a_to_1e-2_m" in sub:
            res["target_delta_a_to_1e-2_m"] = {q: _f(sub["target_delta_a_to_1e-2_m"].quantile(x))
                                               for q, x in (("min", 0.0), ("median", 0.5), ("max", 1.0))}
            res["target_dv_to_1e-2_m_s"] = {q: _f(sub["target_dv_to_1e-2_m_s"].quantile(x))
                                            for q, x in (("min", 0.0), ("median", 0.5), ("max", 1.0))}
        res["median_switches"] = _f(np.median(sub["switches"]))
        if "switches_per_h" in sub:
            res["median_switches_per_h"] = _f(np.median(sub["switches_per_h"]))
        if "t_over_bound" in sub:  # not reached: beyond any ratio
            ratio = np.where(np.isnan(sub["t_over_bound"]), np.inf, sub["t_over_bound"])
            fin = lambda v: float(v) if math.isfinite(v) else None  # noqa: E731 (inf: not reached)
            res["t_over_bound"] = {"median": fin(np.median(ratio)), "p90": fin(np.quantile(ratio, 0.9, method="higher")),
                                   "min": fin(ratio.min()), "L_max_N_m": L_max}
        stalled = sub[sub["T_final_ratio"] > 1e-2]
        res["stalled_minor_axis"] = int((stalled["I_d_ratio"] < 1.2).sum())
        summary["results"][name] = res
    if "paper" in chosen and len(chosen) > 1:
        ref = runs[runs["guidance"] == "paper"].set_index("state")["dV_m_s"]
        for name in chosen:
            if name == "paper":
                continue
            r = runs[runs["guidance"] == name].set_index("state")["dV_m_s"] / ref
            summary["results"][name]["dV_over_paper"] = {
                "median": _f(r.median()),
                "max": _f(r.max()),
                "fraction_within_2x": _f((r <= 2.0).mean()),
            }
            sub = runs[runs["guidance"] == name].set_index("state")
            if "dV_to_1e-2_m_s" in sub:
                r2 = sub["dV_to_1e-2_m_s"] / ref  # until 1e-2, against the paper's whole run
                summary["results"][name]["dV_to_1e-2_over_paper_240h"] = {
                    "median": _f(r2.median()),
                    "max": _f(r2.max()),
                    "fraction_within_2x": _f((r2 <= 2.0).mean()),
                }
    paths = _figures(out, runs, list(chosen), hours, n, omega_deg_s)
    return finish(out, "tumbles", summary, paths, table_path)


def _figures(
    out: Path, runs: pd.DataFrame, names: list[str], hours: float, n: int, omega_deg_s: Any
) -> list[Path]:
    from matplotlib.figure import Figure

    colors = dict(zip(names, ("tab:gray", "tab:blue", "tab:green", "tab:red", "tab:purple", "tab:orange"), strict=False))
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.subplots()
    t = np.linspace(0.0, hours, 400)
    for name in names:
        sub = runs[runs["guidance"] == name]
        for (level, tag), ls in zip(LEVELS.items(), ("-", "--"), strict=True):
            tt = sub[f"t_{tag}_h"].to_numpy(dtype=float)
            frac = [(tt <= x).sum() / max(len(tt), 1) for x in t]
            ax.plot(t, frac, ls, color=colors[name], label=f"{name}, T/T0 <= {level:g}")
    ax.set_xlabel("time [h]")
    ax.set_ylabel("fraction of tumbles detumbled")
    ax.set_ylim(0, 1.02)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{n} random tumbles at {omega_deg_s} deg/s")
    paths = [_save(fig, out / "tumbles_success.png")]

    fig = Figure(figsize=(4.2 * len(names), 4.0), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(names), sharex=True, sharey=True))
    for ax, name in zip(axes, names, strict=True):
        sub = runs[runs["guidance"] == name]
        ok = sub["T_final_ratio"] <= 1e-2
        ax.add_patch(__import__("matplotlib.patches", fromlist=["Circle"]).Circle((0, 0), 1, fill=False, lw=0.6))
        for mask, c, lab in ((ok, "tab:green", "T/T0 <= 1e-2"), (~ok, "tab:red", "T/T0 > 1e-2")):
            ax.scatter(sub["spin_axis_y"][mask], sub["spin_axis_z"][mask], s=14, color=c, label=lab)
        ax.scatter([0.197], [0.98], marker="x", color="k", label="minor axis")
        ax.set_aspect("equal")
        ax.set_xlabel("spin axis y (B)")
        ax.set_title(name)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("spin axis z (B)")
    axes[0].legend(fontsize=7, loc="lower left")
    fig.suptitle("final spin axes in B (y-z plane; the panel's long axis is z)")
    paths.append(_save(fig, out / "tumbles_axes.png"))
    return paths
