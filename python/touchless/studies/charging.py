# SPDX-License-Identifier: BSD-3-Clause
"""What the +-20 kV switching costs with charging dynamics (``touchless study charging``,
docs/charging.md §9).

For each plasma (quiet, disturbed), light (sunlit, eclipse) and beam current limit:

* the charging side, at the fig8 geometry (servicer 17.5 m along-track, MSM two-body
  capacitance) with the tracking loop of touchless.charging: the potentials it achieves in
  the paper's two states (phi_S = +-20 kV, phi_T = -20 kV), the switch transition times, the
  beam and emitter power and the energy of a switch;
* the detumble, run by the engine with the charging dynamics in the loop (Scenario.charging,
  docs/charging.md §10: every switch propagated at the frozen geometry, the achieved
  potentials in the right-hand side), against the ideal-potential run: T at 24/120/240 h, the
  longest transition, the beam and emitter energy over the run;
* sensing: the strongest beam in each plasma and light, with the controller reading both
  potentials with a relative error of each ``sensing_levels`` value (Gauss-Markov std, 60 s
  correlation time, and white std of that size; Scenario.sensing_*): T and Delta-V against
  exact readings (table charging_sensing.csv).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import charging as ch
from .._core import msm_model
from ._common import RunSettings, _f, _save, finish

#: Target craft as the current laws see it: total area of the box-and-panel (bus 54 m^2,
#: panel faces and edges 55.6 m^2, less the panel foot on the bus top); a mid-range sunlit area
#: (9-41 m^2 over a tumble).
TARGET_AREA_M2 = 108.4  # bus 6 x 9 + panel 2 x 25.5 + panel edges 2 x (1.7 + 0.6) - 2 x 0.6 contact [m^2]
SUNLIT_T_M2 = 24.0
SERVICER_R_M = 2.0
GEO_SPEED_M_S = 3074.66


def _craft(radius_m: float, area_m2: float, sunlit_m2: float) -> Any:
    return ch.Craft(capacitance_F=ch.sphere_capacitance_F(radius_m), area_m2=area_m2, sunlit_area_m2=sunlit_m2,
                    speed_m_s=GEO_SPEED_M_S)


def _transition_s(t: np.ndarray, phi: np.ndarray, final: float, swing: float) -> float:
    """First time after which phi stays within 1 % of the swing of its final value."""
    off = np.abs(phi - final) > 0.01 * abs(swing)
    if not off.any():
        return float(t[0])
    last = int(np.nonzero(off)[0][-1])
    return float(t[min(last + 1, t.size - 1)])


def charging_cases(
    beam_currents_A: Sequence[float], plasmas: Sequence[str], lights: Sequence[str], *, phi_max_V: float = 20e3,
    phi_T_V: float = -20e3, beam_energy_eV: float = 45e3, alpha: float = 0.9, emitter_max_A: float = 2e-3,
    tau_s: float = 1e-3, r_m: float = 17.5,
) -> list[dict[str, Any]]:
    """The charging side of the study: one row per (plasma, light, beam limit)."""
    R, P = msm_model(3)
    C = ch.msm_capacitance(R, P, SERVICER_R_M, [0.0, r_m, 0.0])
    rows = []
    for pl in plasmas:
        env = ch.plasma(pl)
        for light in lights:
            lit = light == "sunlit"
            s = _craft(SERVICER_R_M, 4 * math.pi * SERVICER_R_M**2, math.pi * SERVICER_R_M**2 if lit else 0.0)
            t = _craft(1.0, TARGET_AREA_M2, SUNLIT_T_M2 if lit else 0.0)
            # Emitted beam electrons land on the target with alpha; the rest are lost to the plasma.
            for I_max in beam_currents_A:
                k = {sgn: ch.Tracking(on=True, phi_S_cmd_V=sgn * phi_max_V, phi_T_cmd_V=phi_T_V,
                                      beam_energy_eV=beam_energy_eV, beam_current_max_A=I_max,
                                      emitter_current_max_A=emitter_max_A, tau_s=tau_s) for sgn in (+1, -1)}
                # Beam alpha enters through the Beam struct of the loop's system.
                beam = ch.Beam(energy_eV=beam_energy_eV, current_A=0.0, alpha=alpha)
                eq = {sgn: ch.propagate(env, s, t, beam, 0.0, 0.0, [5.0], tracking=k[sgn], capacitance_F=C,
                                        rtol=1e-8) for sgn in (+1, -1)}
                ach = {sgn: (float(eq[sgn]["phi_S_V"][-1]), float(eq[sgn]["phi_T_V"][-1])) for sgn in (+1, -1)}
                # Switch - -> + and back: transition times, peak power, energy of one switch.
                times = np.concatenate([np.geomspace(1e-6, 1.0, 600)])
                sw = {}
                for sgn in (+1, -1):
                    start = ach[-sgn]
                    p = ch.propagate(env, s, t, beam, start[0], start[1], times, tracking=k[sgn], capacitance_F=C,
                                     rtol=1e-8)
                    sw[sgn] = dict(
                        t_S=_transition_s(times, p["phi_S_V"], ach[sgn][0], 2 * phi_max_V),
                        t_T=_transition_s(times, p["phi_T_V"], ach[sgn][1], 2 * phi_max_V),
                        peak_W=max(p["stats"]["beam_power_peak_W"], 0.0),
                        peak_em_W=p["stats"]["emitter_power_peak_W"],
                        energy_J=p["stats"]["beam_energy_J"] + p["stats"]["emitter_energy_J"],
                    )
                held = {sgn: ch.currents(env, s, t, beam, *ach[sgn], tracking=k[sgn]) for sgn in (+1, -1)}
                hold_beam_W = 0.5 * (held[1]["beam_power_W"] + held[-1]["beam_power_W"])
                hold_em_W = 0.5 * (held[1]["emitter_power_W"] + held[-1]["emitter_power_W"])
                rows.append(dict(
                    plasma=pl, light=light, beam_current_max_uA=round(I_max * 1e6, 6),
                    phi_S_plus_V=ach[1][0], phi_T_plus_V=ach[1][1], phi_S_minus_V=ach[-1][0], phi_T_minus_V=ach[-1][1],
                    transition_S_up_ms=sw[1]["t_S"] * 1e3, transition_S_down_ms=sw[-1]["t_S"] * 1e3,
                    transition_T_ms=max(sw[1]["t_T"], sw[-1]["t_T"]) * 1e3,
                    beam_power_mean_W=hold_beam_W, beam_power_peak_W=max(sw[1]["peak_W"], sw[-1]["peak_W"]),
                    emitter_power_mean_W=hold_em_W, emitter_power_peak_W=max(sw[1]["peak_em_W"], sw[-1]["peak_em_W"]),
                    switch_energy_J=0.5 * (sw[1]["energy_J"] + sw[-1]["energy_J"]),
                ))
    return rows


def _charging_grid(light: str, plasmas: Sequence[str]) -> dict[str, list[Any]]:
    """The sweep grid of charging runs in one light (it sets two fields) over the plasmas."""
    lit = light == "sunlit"
    return {
        "charging": [True],
        "charging_sunlit_area_T_m2": [SUNLIT_T_M2 if lit else 0.0],
        "charging_sunlit_area_S_m2": [math.pi * SERVICER_R_M**2 if lit else 0.0],
        "charging_plasma": list(plasmas),
    }


def _T_at(hours: np.ndarray, ratio: np.ndarray, h: float) -> float:
    return float(np.interp(h, hours, ratio)) if hours[-1] >= h - 1e-9 else math.nan


def charging(
    out_dir: str | os.PathLike[str],
    *,
    hours: float = 24.0,
    n: int | None = None,
    beam_currents_uA: Sequence[float] = (100.0, 250.0, 500.0, 600.0, 750.0, 1000.0),
    plasmas: Sequence[str] = ("quiet", "disturbed"),
    lights: Sequence[str] = ("sunlit", "eclipse"),
    sensing_levels: Sequence[float] = (0.0, 0.05, 0.10),
    base: str = "fig8",
    truth_model: str | None = None,
    servicer_spheres: int | None = None,
    workers: int | None = None,
    client: Any = None,
    processes: bool = False,
    progress: bool | str = True,
) -> dict[str, Any]:
    """The charging study. Default 24 h detumble runs; full size ``hours=240`` (T at 24/120/240 h).
    ``n`` (if given) keeps the first n beam current limits; ``sensing_levels``: relative reading
    errors (0.05 = 5 %) of the sensing runs (empty: none). ``truth_model`` and
    ``servicer_spheres`` (if given) set the detumble runs' truth, for example
    ``truth_model="tabulated:box-and-panel-gsmsm-400", servicer_spheres=32`` (the field-accurate
    truth, tabulated; the charging loop then takes that truth's capacitance)."""
    import pandas as pd

    from ..scenarios import scenario

    truth = {k: v for k, v in (("truth_model", truth_model), ("servicer_spheres", servicer_spheres)) if v is not None}
    base_s = scenario(base, **truth)  # a bad model or sphere count is refused here, naming the field

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    currents_A = [c * 1e-6 for c in (beam_currents_uA[:n] if n else beam_currents_uA)]
    rows = charging_cases(currents_A, plasmas, lights)
    df = pd.DataFrame(rows)
    # The mean settled target potential of the two states (for the figure and the table).
    df["phi_T_eff_V"] = (0.5 * (df["phi_T_plus_V"] + df["phi_T_minus_V"])).round(0)
    settings = RunSettings(hours=hours, workers=workers, client=client, processes=processes, progress=progress)
    det_table = out / "charging_runs.parquet"
    marks = [h for h in (24.0, 120.0, 240.0) if h <= hours + 1e-9] or [float(hours)]

    def metrics(r: Any) -> dict[str, Any]:
        hh = np.asarray(r.hours, dtype=float)
        T = np.asarray(r.T, dtype=float)
        st = r.stats
        return {f"T_{h:g}h_ratio": _T_at(hh, T / T[0], h) for h in marks} | {
            "T_final_ratio": float(T[-1] / T[0]),
            "engine_wall_s": float(st.get("wall_s", math.nan)),
            "engine_transition_max_ms": 1e3 * float(st.get("charging_transition_max_s", 0.0)),
            "engine_unsettled": int(st.get("charging_unsettled", 0)),
            "engine_beam_energy_MJ": 1e-6 * float(st.get("charging_beam_energy_J", 0.0)),
            "engine_emitter_energy_MJ": 1e-6 * float(st.get("charging_emitter_energy_J", 0.0)),
            "dV_m_s": float(np.asarray(r.dV)[-1]),
        }

    # The ideal-potential run, then the engine's coupling: one sweep per light (the light sets
    # two fields), over plasma x beam limit.
    ideal = settings.sweep(base_s, grid={"charging": [False]}, out=det_table, metrics=metrics).iloc[0].to_dict()
    engine = []
    for light in lights:
        d = settings.sweep(
            base_s,
            grid={**_charging_grid(light, plasmas), "charging_I_beam_max_A": currents_A},
            out=det_table,
            metrics=metrics,
        )
        d["light"] = light
        engine.append(d)
    eng = pd.concat(engine, ignore_index=True)
    eng["plasma"] = eng["charging_plasma"]
    eng["beam_current_max_uA"] = (eng["charging_I_beam_max_A"] * 1e6).round(6)
    keep = ["plasma", "light", "beam_current_max_uA", *[f"T_{h:g}h_ratio" for h in marks], "T_final_ratio",
            "engine_wall_s", "engine_transition_max_ms", "engine_unsettled", "engine_beam_energy_MJ",
            "engine_emitter_energy_MJ"]
    df = df.merge(eng[keep], on=["plasma", "light", "beam_current_max_uA"], how="left", validate="one_to_one")
    for h in marks:
        df[f"T_{h:g}h_ideal"] = ideal[f"T_{h:g}h_ratio"]
    table = out / "charging.csv"
    df.to_csv(table, index=False)

    # Sensing: the strongest beam, each plasma and light, each reading error level.
    levels = [float(x) for x in sensing_levels]
    sensing_rows = []
    if levels:
        I_top = max(currents_A)
        for light in lights:
            for level in levels:
                d = settings.sweep(
                    base_s,
                    grid={**_charging_grid(light, plasmas), "charging_I_beam_max_A": [I_top],
                          "sensing_gm_std": [level], "sensing_white_std": [level]},
                    out=det_table,
                    metrics=metrics,
                )
                for _, row in d.iterrows():
                    sensing_rows.append(dict(
                        plasma=row["charging_plasma"], light=light, beam_current_max_uA=round(I_top * 1e6, 6),
                        sensing_error=level,
                        **{k: row[k] for k in (*[f"T_{h:g}h_ratio" for h in marks], "T_final_ratio", "dV_m_s")},
                    ))
    sens = pd.DataFrame(sensing_rows)
    sensing_table = out / "charging_sensing.csv"
    if levels:
        sens.to_csv(sensing_table, index=False)

    # Which beam current is enough: T within 10 % of the ideal run at 120 h (else at the last mark).
    mark = 120.0 if 120.0 in marks else marks[-1]
    key = f"T_{mark:g}h_ratio"
    enough: dict[str, Any] = {}
    for (pl, light), g in df.groupby(["plasma", "light"]):
        ok = g[np.abs(g[key] - ideal[key]) <= 0.1 * ideal[key]]
        enough[f"{pl}/{light}"] = _f(ok["beam_current_max_uA"].min()) if len(ok) else None

    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.2), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    for (pl, light), g in df.groupby(["plasma", "light"]):
        ax1.plot(g["beam_current_max_uA"], g["phi_T_eff_V"] / 1e3, "o-", label=f"{pl}, {light}")
        ax2.plot(g["beam_current_max_uA"], g[key], "o-", label=f"{pl}, {light}")
    ax1.axhline(-20, color="k", lw=0.8, ls=":")
    ax1.set(xlabel="beam current limit [uA]", ylabel="achieved phi_T [kV]", title="target potential held")
    ax2.axhline(ideal[key], color="k", lw=0.8, ls=":", label="ideal potentials")
    ax2.set(xlabel="beam current limit [uA]", ylabel=f"T/T0 at {mark:g} h", title="detumble with charging")
    ax1.legend(fontsize=8)
    ax2.legend(fontsize=8)
    figs = [_save(fig, out / "charging.png")]

    summary = dict(
        hours=hours,
        truth_model=truth_model or "Table 3",
        servicer_spheres=int(base_s.servicer_spheres),
        ideal={k: _f(v) for k, v in ideal.items() if k.startswith("T_")},
        beam_current_enough_uA=enough,
        criterion=f"T/T0 at {mark:g} h within 10 % of the ideal-potential run",
        transition_ms_max=_f(df[["transition_S_up_ms", "transition_S_down_ms", "transition_T_ms"]].to_numpy().max()),
        beam_power_mean_W_max=_f(df["beam_power_mean_W"].max()),
        beam_power_peak_W_max=_f(df["beam_power_peak_W"].max()),
        rows=df.round(6).to_dict(orient="records"),
        coupling="engine: Scenario.charging (every switch propagated at the frozen geometry, docs/charging.md §10)",
        engine_wall_s_total=_f(df["engine_wall_s"].sum()),
        engine_unsettled_max=int(df["engine_unsettled"].max()),
        sensing=sens.round(6).to_dict(orient="records"),
    )
    return finish(out, "charging", summary, figs, table)
