# SPDX-License-Identifier: BSD-3-Clause
"""Potential level against separation (``touchless study levels``)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._common import _ORBIT_COLORS, _ORBITS, RunSettings, _f, _save, finish


def levels(
    out_dir: str | os.PathLike[str],
    *,
    hours: float = 48.0,
    n: int = 3,
    phi_kV: tuple[float, float] = (10.0, 30.0),
    r_star_m: tuple[float, float] = (12.0, 30.0),
    orbits: Sequence[str] = _ORBITS,
    base: str = "fig8",
    workers: int | None = None,
    client: Any = None,
    processes: bool = False,
    progress: bool | str = True,
) -> dict[str, Any]:
    """Potential level against separation: phi_max_V on ``n`` levels from 10 to 30 kV and
    optimizer.r_star_m on ``n`` levels from 12 to 30 m (the nominal 20 kV and 17.5 m are
    always included), for each orbit. Full size: ``hours=240, n=9`` (9 x 10 x 2 = 180
    runs, ~8 min on 2 cores)."""
    out = Path(out_dir)
    phis = sorted({*np.round(np.linspace(*phi_kV, n), 6).tolist(), 20.0})
    rs = sorted({*np.round(np.linspace(*r_star_m, n), 6).tolist(), 17.5})
    settings = RunSettings(hours=hours, workers=workers, client=client, processes=processes, progress=progress)
    df = settings.sweep(
        base,
        grid={"orbit": list(orbits), "phi_max_V": [p * 1e3 for p in phis], "optimizer.r_star_m": rs},
        out=out / "levels.parquet",
    )
    df["phi_kV"] = df["phi_max_V"] / 1e3
    ok = df[df["status"] == "ok"].copy()
    ok["rate_per_h"] = -np.log(ok["T_final_ratio"]) / hours

    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.2 * len(orbits) + 5.5, 4.4), layout="constrained")
    axes = fig.subplots(1, len(orbits) + 1)
    vals = np.log10(ok["T_final_ratio"])
    vmin, vmax = float(vals.min()), float(vals.max())
    for ax, orbit in zip(axes[:-1], orbits, strict=True):
        sub = ok[ok["orbit"] == orbit].pivot(index="phi_kV", columns="optimizer.r_star_m", values="T_final_ratio")
        sub = sub.reindex(index=phis, columns=rs)
        im = ax.imshow(np.log10(sub.to_numpy()), origin="lower", aspect="auto", cmap="viridis_r", vmin=vmin, vmax=vmax)
        ax.set_xticks(range(len(rs)), [f"{r:g}" for r in rs])
        ax.set_yticks(range(len(phis)), [f"{p:g}" for p in phis])
        for (i, j), v in np.ndenumerate(sub.to_numpy()):
            if np.isfinite(v):
                ax.text(
                    j,
                    i,
                    f"{v:.2g}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="w" if v > 10 ** ((vmin + vmax) / 2) else "k",
                )
        ax.set_xlabel("separation r* [m]")
        ax.set_ylabel(r"$\phi_{max}$ [kV]")
        ax.set_title(f"{orbit}: final T/T0 after {hours:g} h", fontsize=10)
    fig.colorbar(im, ax=axes[:-1], shrink=0.85, label="log10 final T/T0")
    d = axes[-1]
    for orbit in orbits:
        sub = ok[ok["orbit"] == orbit]
        for p in phis:
            s = sub[sub["phi_kV"] == p].sort_values("optimizer.r_star_m")
            d.plot(
                s["optimizer.r_star_m"],
                s["dV_m_s"],
                "-o",
                ms=3,
                color=_ORBIT_COLORS.get(orbit, "k"),
                alpha=0.35 + 0.65 * (p - phis[0]) / max(phis[-1] - phis[0], 1e-9),
                label=f"{orbit} {p:g} kV",
            )
    d.set_xlabel("separation r* [m]")
    d.set_ylabel(rf"$\Delta V$ after {hours:g} h [m/s]")
    d.set_yscale("log")
    d.grid(True, alpha=0.3)
    d.legend(fontsize=6, ncol=2)
    d.set_title("thrust Delta-V", fontsize=10)
    fig.suptitle(f"Potential level vs separation ({base}, target at -20 kV)")
    paths = [_save(fig, out / "levels.png")]

    fits: dict[str, Any] = {}
    for orbit in orbits:
        sub = ok[(ok["orbit"] == orbit) & (ok["rate_per_h"] > 0)]
        if len(sub) < 3:
            continue
        A = np.column_stack([np.ones(len(sub)), np.log(sub["phi_kV"]), np.log(sub["optimizer.r_star_m"])])
        coef, *_ = np.linalg.lstsq(A, np.log(sub["rate_per_h"]), rcond=None)
        pred = A @ coef
        resid = np.log(sub["rate_per_h"]) - pred
        best = sub.loc[sub["T_final_ratio"].idxmin()]
        worst = sub.loc[sub["T_final_ratio"].idxmax()]
        nominal = sub[(sub["phi_kV"] == 20.0) & (sub["optimizer.r_star_m"] == 17.5)]
        fits[orbit] = {
            "rate_fit": "-ln(T/T0)/h = C phi^a r*^-b",
            "a_phi": _f(coef[1]),
            "b_rstar": _f(-coef[2]),
            "rms_log_residual": _f(np.sqrt(np.mean(resid**2))),
            "best": {
                "phi_kV": _f(best["phi_kV"]),
                "r_star_m": _f(best["optimizer.r_star_m"]),
                "T_final_ratio": _f(best["T_final_ratio"]),
                "dV_m_s": _f(best["dV_m_s"]),
            },
            "worst": {
                "phi_kV": _f(worst["phi_kV"]),
                "r_star_m": _f(worst["optimizer.r_star_m"]),
                "T_final_ratio": _f(worst["T_final_ratio"]),
                "dV_m_s": _f(worst["dV_m_s"]),
            },
            "nominal_T_final_ratio": _f(nominal["T_final_ratio"].iloc[0]) if len(nominal) else None,
            "dV_range_m_s": [_f(sub["dV_m_s"].min()), _f(sub["dV_m_s"].max())],
        }
    summary = {
        "study": "levels",
        "hours": hours,
        "phi_kV": phis,
        "r_star_m": rs,
        "runs": len(df),
        "status_counts": df["status"].value_counts().to_dict(),
        "failures": df[df["status"] != "ok"][["orbit", "phi_max_V", "optimizer.r_star_m", "error"]].to_dict("records"),
        "per_orbit": fits,
    }
    return finish(out, "levels", summary, paths, out / "levels.parquet")
