# SPDX-License-Identifier: BSD-3-Clause
"""Monte Carlo of CM knowledge error (``touchless study cm-error``)."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..scenarios import scenario
from ._common import RunSettings, _corr, _f, _save, finish


def cm_error(
    out_dir: str | os.PathLike[str],
    *,
    hours: float = 48.0,
    n: int = 16,
    radius_m: float = 0.5,
    spheres: Sequence[int] = (3, 2),
    seed: int = 0,
    base: str = "fig8",
    workers: int | None = None,
    client: Any = None,
    processes: bool = False,
    progress: bool | str = True,
) -> dict[str, Any]:
    """Monte Carlo of CM knowledge error: believed_cm_B_m uniform in a ball of radius_m
    around the true CM (the same n draws for each control model), for 3- and 2-sphere
    control, plus the error-free reference of each. Full size: ``hours=240, n=200``
    (402 runs, ~15 min on 2 cores)."""
    import pandas as pd

    out = Path(out_dir)
    table = out / "cm_error.parquet"
    s0 = scenario(base)
    cm_true = np.asarray(s0.mass_properties().cm_B_m, dtype=float)  # from O
    settings = RunSettings(hours=hours, workers=workers, client=client, processes=processes, progress=progress)
    ref = settings.sweep(base, grid={"control_spheres": list(spheres)}, out=table)
    mc = settings.sweep(
        base,
        out=table,
        grid={"control_spheres": list(spheres)},
        samples={"believed_cm_B_m": ("ball", cm_true.tolist(), radius_m)},
        n=n,
        seed=seed,
    )
    err = mc[["believed_cm_B_m_x", "believed_cm_B_m_y", "believed_cm_B_m_z"]].to_numpy() - cm_true
    for k, ax in enumerate("xyz"):
        mc[f"err_{ax}_m"] = err[:, k]
    mc["err_m"] = np.linalg.norm(err, axis=1)
    ref_ratio = ref.set_index("control_spheres")["T_final_ratio"]
    ok = mc[mc["status"] == "ok"]

    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 4.0), layout="constrained")
    axes = fig.subplots(1, 4, sharey=True)
    colors = {3: "tab:blue", 2: "tab:green", 1: "tab:red"}
    for ns in spheres:
        sub = ok[ok["control_spheres"] == ns]
        for ax, xcol in zip(axes, ("err_m", "err_x_m", "err_y_m", "err_z_m"), strict=True):
            ax.scatter(sub[xcol], sub["T_final_ratio"], s=14, color=colors.get(ns, "k"), label=f"{ns}-sphere control")
            ax.axhline(float(ref_ratio.get(ns, math.nan)), color=colors.get(ns, "k"), ls="--", lw=0.8)
    if len(ok) and ok["T_final_ratio"].max() > 3 * ok["T_final_ratio"].min():
        axes[0].set_yscale("log")
    axes[0].set_ylabel(f"final T/T0 after {hours:g} h")
    for ax, xl in zip(axes, ("|CM error| [m]", "error x [m]", "error y [m]", "error z [m]"), strict=True):
        ax.set_xlabel(xl)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"CM knowledge error (uniform in a {radius_m:g} m ball, n = {n}); dashed: true CM ({base})")
    paths = [_save(fig, out / "cm_error.png")]

    per: dict[str, Any] = {}
    for ns in spheres:
        sub = ok[ok["control_spheres"] == ns]
        r0 = float(ref_ratio.get(ns, math.nan))
        rel = sub["T_final_ratio"] / r0
        lg = np.log(sub["T_final_ratio"].to_numpy())
        per[f"{ns}-sphere"] = {
            "reference_T_final_ratio": _f(r0),
            "median": _f(sub["T_final_ratio"].median()),
            "min": _f(sub["T_final_ratio"].min()),
            "max": _f(sub["T_final_ratio"].max()),
            "worst_over_reference": _f(rel.max()),
            "best_over_reference": _f(rel.min()),
            "within_10pct_of_reference": _f((np.abs(np.log(rel)) < math.log(1.1)).mean()),
            "worse_than_2x_reference": _f((rel > 2).mean()),
            "median_energy_injecting_fraction": _f(sub["energy_injecting_fraction"].median()),
            "corr_logT_vs": {c: _corr(sub[c], lg) for c in ("err_m", "err_x_m", "err_y_m", "err_z_m")},
        }
    summary = {
        "study": "cm-error",
        "hours": hours,
        "samples": n,
        "radius_m": radius_m,
        "true_cm_O_m": cm_true.tolist(),
        "runs": int(len(mc) + len(ref)),
        "status_counts": pd.concat([ref, mc])["status"].value_counts().to_dict(),
        "per_control_model": per,
    }
    return finish(out, "cm_error", summary, paths, table)
