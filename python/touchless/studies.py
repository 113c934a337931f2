"""Studies beyond the paper, each a :func:`touchless.sweep` with its table and figures
(``touchless study NAME --out DIR``):

- :func:`cone` - the momentum-cone trade: detumble over a Fibonacci grid of initial tumble
  directions in body axes at |omega0| = 2 deg/s, lead-follower vs optimized orbit, against
  the angle between the initial inertial momentum H and the orbit normal (and the
  along-track line of sight of the lead-follower). Paper conclusions: lead-follower below a
  cone angle of about 30-40 deg, optimized above.
- :func:`cm_error` - Monte Carlo of centre-of-mass knowledge error: the controller's
  believed CM uniform in a 0.5 m ball around the true CM, 3- and 2-sphere control (paper
  §3.1: knowing the CM offset is critical to the torque model).
- :func:`levels` - servicer potential phi_max 10-30 kV against separation r* 12-30 m
  (optimizer.r_star_m: the optimizer's minimum separation and the lead-follower y_off).
- :func:`scaling` - sweep throughput (runs per minute) with 1, 2, ... workers on one batch.

Every study writes DIR/<study>.parquet (resumable: rerunning skips finished runs),
DIR/<study>_*.png and DIR/<study>_summary.json with the key numbers, and returns the
summary dict. The defaults (48 h runs, small grids) take minutes on a laptop; the full
sizes are in each function's doc and ``touchless study --help``.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._core import Scenario
from .scenarios import scenario
from .sweep import read_table, sweep

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = ["STUDIES", "cm_error", "cone", "fibonacci_sphere", "levels", "scaling"]

_DPI = 110
_ORBITS = ("lead-follower", "optimized")
_ORBIT_COLORS = {"lead-follower": "tab:orange", "optimized": "tab:blue"}


def fibonacci_sphere(n: int) -> np.ndarray:
    """(n, 3) unit vectors spread evenly over the sphere (golden-angle spiral)."""
    if n < 1:
        raise ValueError(f"n = {n!r}: must be >= 1")
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (3.0 - math.sqrt(5.0)) * i
    out: np.ndarray = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    return out


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = np.atleast_2d(a)
    c = (a @ b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b))
    return np.asarray(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def _fold(deg: np.ndarray) -> np.ndarray:
    """Angle between two lines (0..90 deg) from the angle between two vectors."""
    return np.asarray(np.minimum(deg, 180.0 - deg))


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=_DPI)
    return path


def _write_summary(out: Path, name: str, summary: dict[str, Any]) -> Path:
    path = out / f"{name}_summary.json"
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(summary, indent=2, default=float) + "\n")
    os.replace(tmp, path)
    return path


def _f(x: Any) -> float | None:
    """A JSON-friendly float (None for NaN)."""
    v = float(x)
    return None if math.isnan(v) else v


def _corr(x: Any, y: Any) -> float | None:
    """Pearson correlation, None when undefined (fewer than 3 points or a constant)."""
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return None
    return _f(np.corrcoef(a, b)[0, 1])


def _linear_fit(x: Any, y: Any) -> tuple[float, float]:
    """(slope, intercept) of a least-squares line, NaN when undefined."""
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.size < 2 or np.ptp(a) == 0:
        return math.nan, math.nan
    slope, icpt = np.polyfit(a, b, 1)
    return float(slope), float(icpt)


def quat_BN_aligning(v_B: Any, d_N: Any) -> np.ndarray:
    """Euler parameters beta_BN (scalar first) of the smallest rotation that makes the
    body vector v_B point along the inertial direction d_N ([NB] v_B parallel to d_N)."""
    a = np.asarray(v_B, dtype=float) / np.linalg.norm(v_B)
    d = np.asarray(d_N, dtype=float) / np.linalg.norm(d_N)
    axis = np.cross(a, d)
    s, c = float(np.linalg.norm(axis)), float(np.clip(a @ d, -1.0, 1.0))
    theta = math.atan2(s, c)
    if s < 1e-12:
        if c > 0:
            return np.array([1.0, 0.0, 0.0, 0.0])
        axis = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])  # any axis normal to a
        s, theta = float(np.linalg.norm(axis)), math.pi
    return np.concatenate([[math.cos(theta / 2)], axis / s * math.sin(theta / 2)])


def _detumble_metric(df: pd.DataFrame) -> tuple[str, str]:
    """The column that ranks runs: time to 0.1 T0 when every run got there, else final T/T0."""
    if bool(df["reached_T0p1"].all()):
        return "t_T0p1_h", "time to T/T0 = 0.1 [h]"
    return "T_final_ratio", "final T/T0"


# --------------------------------------------------------------------------- cone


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
        w = np.linalg.solve(np.asarray(s0.mass_properties().inertia, dtype=float), dirs.T).T
        w /= np.linalg.norm(w, axis=1, keepdims=True)
        grid["omega0_deg_s"] = [list(map(float, omega_deg_s * d)) for d in w]
    elif directions == "attitude":
        w0 = np.asarray(s0.omega0_deg_s, dtype=float)
        s0 = scenario(s0, omega0_deg_s=(omega_deg_s * w0 / np.linalg.norm(w0)).tolist())
        h_B = np.asarray(s0.mass_properties().inertia, dtype=float) @ np.asarray(s0.omega0_BN_B_rad_s)
        grid["quat0_BN"] = [quat_BN_aligning(h_B, d).tolist() for d in dirs]
    else:
        raise ValueError(f"directions = {directions!r}: expected 'rate', 'momentum' or 'attitude'")
    df = sweep(
        s0,
        grid=grid,
        hours=hours,
        out=out / "cone.parquet",
        client=client,
        workers=workers,
        progress=progress,
    )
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
        "figures": [str(p) for p in paths],
        "table": str(out / "cone.parquet"),
    }
    _write_summary(out, "cone", summary)
    return summary


# --------------------------------------------------------------------------- CM error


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
    cm_true = np.asarray(s0.mass_properties().cm, dtype=float)  # from O
    common = {"hours": hours, "out": table, "client": client, "workers": workers, "progress": progress}
    ref = sweep(base, grid={"control_spheres": list(spheres)}, **common)
    mc = sweep(
        base,
        grid={"control_spheres": list(spheres)},
        samples={"believed_cm_B_m": ("ball", cm_true.tolist(), radius_m)},
        n=n,
        seed=seed,
        **common,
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
        "figures": [str(p) for p in paths],
        "table": str(table),
    }
    _write_summary(out, "cm_error", summary)
    return summary


# --------------------------------------------------------------------------- levels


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
    progress: bool | str = True,
) -> dict[str, Any]:
    """Potential level against separation: phi_max_V on ``n`` levels from 10 to 30 kV and
    optimizer.r_star_m on ``n`` levels from 12 to 30 m (the nominal 20 kV and 17.5 m are
    always included), for each orbit. Full size: ``hours=240, n=9`` (9 x 10 x 2 = 180
    runs, ~8 min on 2 cores)."""
    out = Path(out_dir)
    phis = sorted({*np.round(np.linspace(*phi_kV, n), 6).tolist(), 20.0})
    rs = sorted({*np.round(np.linspace(*r_star_m, n), 6).tolist(), 17.5})
    df = sweep(
        base,
        grid={"orbit": list(orbits), "phi_max_V": [p * 1e3 for p in phis], "optimizer.r_star_m": rs},
        hours=hours,
        out=out / "levels.parquet",
        client=client,
        workers=workers,
        progress=progress,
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
        "figures": [str(p) for p in paths],
        "table": str(out / "levels.parquet"),
    }
    _write_summary(out, "levels", summary)
    return summary


# --------------------------------------------------------------------------- scaling


def scaling(
    out_dir: str | os.PathLike[str],
    *,
    hours: float = 12.0,
    n: int = 16,
    worker_counts: Sequence[int] = (1, 2),
    base: str = "fig8",
    progress: bool | str = True,
    **_: Any,
) -> dict[str, Any]:
    """Sweep throughput: the same batch of ``n`` runs of ``hours`` (base preset, phi_max_V
    drawn uniformly in 19-21 kV so the runs are distinct but equally hard) on a fresh
    LocalCluster of each worker count, one after the other. Reports runs per minute over
    the whole call (cluster start included) and over the task makespan (first task start
    to last task end)."""
    out = Path(out_dir)
    rows = []
    for w in worker_counts:
        t0 = time.perf_counter()
        df = sweep(
            base,
            samples={"phi_max_V": ("uniform", 19e3, 21e3)},
            n=n,
            seed=0,
            hours=hours,
            workers=w,
            progress=progress,
            resume=False,
        )
        total = time.perf_counter() - t0
        ends = df["started_unix"] + df["wall_s"]
        makespan = float(ends.max() - df["started_unix"].min())
        rows.append(
            {
                "workers": int(w),
                "runs": len(df),
                "ok": int((df["status"] == "ok").sum()),
                "total_s": total,
                "makespan_s": makespan,
                "runs_per_min_total": 60.0 * len(df) / total,
                "runs_per_min_makespan": 60.0 * len(df) / makespan,
                "mean_task_s": float(df["wall_s"].mean()),
                "load_avg_1min": os.getloadavg()[0],
            }
        )
    base_rate = rows[0]["runs_per_min_makespan"]
    for r in rows:
        r["speedup_makespan"] = r["runs_per_min_makespan"] / base_rate
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.5, 4.2), layout="constrained")
    ax = fig.subplots()
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r["runs_per_min_makespan"] for r in rows], 0.4, label="task makespan")
    ax.bar(x + 0.2, [r["runs_per_min_total"] for r in rows], 0.4, label="whole call (cluster start incl.)")
    for i, r in enumerate(rows):
        ax.text(i - 0.2, r["runs_per_min_makespan"], f"{r['runs_per_min_makespan']:.1f}", ha="center", va="bottom")
        ax.text(i + 0.2, r["runs_per_min_total"], f"{r['runs_per_min_total']:.1f}", ha="center", va="bottom")
    ax.set_xticks(x, [f"{r['workers']} worker{'s' if r['workers'] > 1 else ''}" for r in rows])
    ax.set_ylabel("runs per minute")
    ax.set_title(
        f"Sweep throughput: {n} runs of {hours:g} h ({base}), LocalCluster on {os.cpu_count()} cores", fontsize=10
    )
    ax.legend(fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    path = _save(fig, out / "scaling.png")
    summary = {
        "study": "scaling",
        "hours": hours,
        "runs": n,
        "cpu_count": os.cpu_count(),
        "results": rows,
        "figures": [str(path)],
    }
    _write_summary(out, "scaling", summary)
    return summary


STUDIES: dict[str, Callable[..., dict[str, Any]]] = {
    "cone": cone,
    "cm-error": cm_error,
    "levels": levels,
    "scaling": scaling,
}


def table(out_dir: str | os.PathLike[str], name: str) -> pd.DataFrame:
    """The table of a finished study."""
    return read_table(Path(out_dir) / f"{name.replace('-', '_')}.parquet")


# --------------------------------------------------------------------------- command line

_FULL_SIZE = """\
studies (defaults take ~1 min each on 2 cores; full sizes in brackets):
  cone      2n runs: n tumble directions (Fibonacci sphere) at |omega0| = 2 deg/s, lead-follower
            vs optimized orbit; --directions rate (omega0 in body axes) | momentum (H evenly) |
            attitude (fig8 body tumble, initial attitude turned so that H spans the sphere)
                                                      default --n 24 --hours 48   [--n 200 --hours 240]
  cm-error  2n + 2 runs: believed CM uniform in a 0.5 m ball, 3- and 2-sphere control
                                                      default --n 16 --hours 48   [--n 200 --hours 240]
  levels    phi_max 10..30 kV x r* 12..30 m (n levels each, plus 20 kV and 17.5 m), both orbits
                                                      default --n 3 --hours 48    [--n 9 --hours 240]
  scaling   the same n runs with 1 and 2 workers: runs per minute
                                                      default --n 16 --hours 12
Each writes DIR/<study>.parquet (rerun to resume), DIR/<study>*.png and DIR/<study>_summary.json.
"""


def _cmd_study(args: Any) -> int:
    from .cli import EXIT_INTERRUPTED, EXIT_USAGE, _err

    fn = STUDIES[args.study]
    kwargs: dict[str, Any] = {"progress": "force" if args.progress else not args.no_progress}
    if args.hours is not None:
        kwargs["hours"] = args.hours
    if args.n is not None:
        kwargs["n"] = args.n
    if args.directions is not None:
        if args.study != "cone":
            _err("--directions is an option of the cone study")
            return EXIT_USAGE
        kwargs["directions"] = args.directions
    if args.study == "scaling":
        if args.workers is not None:
            kwargs["worker_counts"] = tuple(range(1, args.workers + 1))
    else:
        kwargs["workers"] = args.workers
        kwargs["client"] = args.scheduler
    t0 = time.perf_counter()
    try:
        summary = fn(args.out, **kwargs)
    except KeyboardInterrupt:
        _err(f"interrupted; finished runs are in {args.out} (rerun the same command to resume)")
        return EXIT_INTERRUPTED
    except (ValueError, OSError) as e:
        _err(str(e))
        return EXIT_USAGE
    print(json.dumps(summary, indent=2, default=float))
    print(f"study {args.study} done in {time.perf_counter() - t0:.1f} s; wrote {args.out}")
    return 0


def register_cli(sub: Any) -> None:
    """Adds ``touchless study`` to the command line's subparsers."""
    import argparse

    p = sub.add_parser(
        "study",
        help="studies beyond the paper (cone, cm-error, levels, scaling) with tables and figures",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=_FULL_SIZE,
    )
    p.add_argument("study", choices=list(STUDIES))
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--hours", type=float, help="duration of every run [h] (default 48; scaling 12)")
    p.add_argument("--n", type=int, help="directions / samples / levels per axis / runs (see above)")
    p.add_argument("--workers", type=int, help="LocalCluster worker processes (default all cores; scaling: 1..N)")
    p.add_argument("--directions", choices=["rate", "momentum", "attitude"], help="cone: the direction grid")
    p.add_argument("--scheduler", metavar="ADDR", help="dask scheduler address (default: a LocalCluster)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--progress", action="store_true", help="always show the progress bar")
    g.add_argument("--no-progress", action="store_true", help="never show the progress bar")
    p.set_defaults(func=_cmd_study)
