# SPDX-License-Identifier: BSD-3-Clause
"""Fidelity: MSM models against a boundary-element truth, and the detumble with a truth
that is not a sphere model (``touchless study fidelity --out DIR``; docs/fields.md).

1. Model errors. The paper's Table 3 models and models fitted to the BEM field (volume
   MSM with 1, 2, 3, 5 spheres fitted to force and torque; surface MSM with 50-400 equal
   spheres sized to the BEM self-capacitance) against the BEM force and torque at servicer
   positions 10-30 m from the CM in all directions (a set apart from the fitting set), for
   both signs of the servicer potential: |F|, direction of F, |L|, direction of L by
   distance band. For the box-and-panel and the cylindrical rocket body.
2. Detumble. fig8 and fig14 with the model closest to the BEM field as the truth and each
   reduced model as the controller's: T at 24 h and 120 h, the floor (T at the end), Delta-V.
3. Separation. The smallest r* (optimized orbit) at which each control model still
   detumbles (T(end) < T0 / 2), for both targets.

Fitted models are written to DIR/models/*.toml (loadable by path with touchless.models).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._common import _save, finish

BANDS_M = ((10.0, 15.0), (15.0, 20.0), (20.0, 25.0), (25.0, 30.0), (15.0, 30.0), (10.0, 30.0))
CM_BUS_B_M = (0.0, 0.238, 0.9775)  # eq (5) CM from O (docs/model.md §1)
LEVELS_FULL = (0.56, 0.4, 0.28)     # [m] finest ~4,900 unknowns for the box-and-panel
LEVELS_QUICK = (0.8, 0.56, 0.4)
# Servicer spheres of the polarisable servicer (Scenario.servicer_spheres): 32 on the surface
# bring the two-sphere force error at 15 m from 2.1 % (one sphere) to 0.07 % (docs/fields.md).
SERVICER_SPHERES = 32


def _targets(names: Sequence[str]) -> dict[str, tuple[Any, np.ndarray]]:
    from ..fields.table import conductor

    # The CMs: eq (5) for the box-and-panel; the cylinder's O is its centre = CM.
    cms = {"box-and-panel": np.array(CM_BUS_B_M), "cylinder": np.zeros(3)}
    out = {}
    for n in names:
        if n not in cms:
            raise ValueError(f"targets: unknown target {n!r} (known: {', '.join(cms)})")
        out[n] = (conductor(n), cms[n])
    return out


def _table3() -> dict[str, dict]:
    from ..models import load_model

    return {f"table3-{n}": load_model(f"table3-{n}") for n in (1, 2, 3)}


def _fit_key(target: str, ds_fit: Any, C_F: float, volume_k: Sequence[int], surface_n: Sequence[int],
             graded_n: Sequence[int], graded_band_m: tuple[float, float]) -> str:
    """Hash of everything the fitted models depend on: the fitting data, the field's
    capacitance, the model families and the fitting code itself (fields/fit.py's source)."""
    import hashlib
    import inspect

    from ..fields import fit

    h = hashlib.sha1()
    for a in (ds_fit.positions_B_m, ds_fit.F, ds_fit.L, ds_fit.C):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(json.dumps([target, C_F, list(volume_k), list(surface_n), list(graded_n), list(graded_band_m),
                         SERVICER_SPHERES]).encode())
    h.update(inspect.getsource(fit).encode())
    h.update(inspect.getsource(_fit_models).encode())
    return h.hexdigest()[:16]


def _load_fits(path: Path) -> dict[str, dict] | None:
    """The fitted models kept by an earlier run, or None (missing or unreadable: fit again)."""
    try:
        raw = json.loads(path.read_text())
        return {k: {**m, "radius_m": np.asarray(m["radius_m"], float),
                    "position_O_m": np.asarray(m["position_O_m"], float)} for k, m in raw.items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def _save_fits(path: Path, fitted: dict[str, dict]) -> None:
    from ..sweep.table import atomic_write

    data = {k: {kk: (np.asarray(v).tolist() if kk in ("radius_m", "position_O_m") else v) for kk, v in m.items()}
            for k, m in fitted.items()}
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda tmp: tmp.write_text(json.dumps(data)))


def _fit_models(target: Any, ds_fit: Any, C_F: float, known: dict[str, dict], volume_k: Sequence[int],
                surface_n: Sequence[int], graded_n: Sequence[int], graded_band_m: tuple[float, float]) -> dict[str, dict]:
    """The volume (vmsm-k), surface (smsm-n) and graded surface (gsmsm-n) models of one target,
    fitted to the field (known: Table 3's models, the volume fits' starting points). Kept in
    the study's cache (_save_fits): a rerun on the same data loads them."""
    from ..fields import fit

    models: dict[str, dict] = {}
    best_below: dict | None = None
    for k in volume_k:
        start = known.get(f"table3-{k}")
        refine = None
        if best_below is not None:  # the fit with fewer spheres plus new small ones along the body
            extra = k - np.size(best_below["radius_m"])
            span = np.linspace(0.3, 0.8, extra)
            lo, hi = target.center_m - [0, 0, target.bound_radius_m], target.center_m + [0, 0, target.bound_radius_m]
            refine = {"radius_m": np.r_[best_below["radius_m"], np.full(extra, 0.5)],
                      "position_O_m": np.vstack([best_below["position_O_m"], lo + np.outer(span, hi - lo)])}
        m = fit.fit_volume(k, ds_fit, start=start, capacitance_F=C_F, name=f"{target.name}-vmsm-{k}",
                           refine_from=refine)
        models[f"vmsm-{k}"] = m
        best_below = m
    for n in surface_n:
        models[f"smsm-{n}"] = fit.surface_msm(target, n, C_F, name=f"{target.name}-smsm-{n}")
    for n in graded_n:  # graded placement, patch-sized radii fitted with the polarisable servicer
        models[f"gsmsm-{n}"] = fit.graded_surface_msm(target, n, C_F, ds_fit, servicer_spheres=SERVICER_SPHERES,
                                                      band_m=graded_band_m, name=f"{target.name}-gsmsm-{n}")
    return models


def model_errors(
    target: Any,
    cm: np.ndarray,
    out: Path,
    n_positions: int,
    edge_lengths_m: Sequence[float],
    volume_k: Sequence[int] = (1, 2, 3, 5),
    surface_n: Sequence[int] = (50, 100, 200, 400),
    log: Callable[[str], None] = print,
    graded_n: Sequence[int] = (200, 400),
    graded_band_m: tuple[float, float] = (15.0, 30.0),
) -> tuple[dict[str, dict], list[dict], dict]:
    """Fits the models to one set of positions, measures them on another; returns
    (models, table rows, BEM info)."""
    from ..fields import capacitance, fit
    from ..models import save_model

    cache = out / "cache"
    t0 = time.perf_counter()
    pos_fit = fit.sample_positions(n_positions, 10.0, 30.0, cm, seed=1, target=target)
    pos_chk = fit.sample_positions(n_positions, 10.0, 30.0, cm, seed=2, target=target)
    ds_fit, _ = fit.bem_dataset_extrapolated(target, pos_fit, cm, edge_lengths_m, cache=cache)
    log(f"{target.name}: BEM fitting set, {n_positions} positions, {time.perf_counter() - t0:.0f} s")
    ds, est = fit.bem_dataset_extrapolated(target, pos_chk, cm, edge_lengths_m, cache=cache)
    log(f"{target.name}: BEM check set, {time.perf_counter() - t0:.0f} s")
    C = capacitance(target, edge_length_m=edge_lengths_m[-1], levels=len(edge_lengths_m),
                    ratio=edge_lengths_m[0] / edge_lengths_m[1])
    C_F = float(C.value)
    models: dict[str, dict] = _table3() if target.name == "box-and-panel" else {}
    fits_path = cache / f"fitted-models-{_fit_key(target.name, ds_fit, C_F, volume_k, surface_n, graded_n, graded_band_m)}.json"
    fitted = _load_fits(fits_path)
    if fitted is not None:
        log(f"{target.name}: {len(fitted)} fitted models from {fits_path.name}")
    else:
        fitted = _fit_models(target, ds_fit, C_F, models, volume_k, surface_n, graded_n, graded_band_m)
        _save_fits(fits_path, fitted)
        log(f"{target.name}: fitted {len(fitted)} models, {time.perf_counter() - t0:.0f} s")
    models.update(fitted)
    rows = []
    (out / "models").mkdir(parents=True, exist_ok=True)
    for name, m in models.items():
        cap = fit.self_capacitance(m)
        for ns in (1, SERVICER_SPHERES):  # the paper's one-sphere servicer, and one that polarises
            e = fit.msm_errors(m, ds, servicer_spheres=ns)
            for lo, hi in BANDS_M:
                sel = (e["r"] >= lo) & (e["r"] <= hi)
                if not np.any(sel):
                    continue
                row: dict[str, Any] = {"target": target.name, "model": name, "spheres": int(np.size(m["radius_m"])),
                                       "servicer_spheres": ns, "band_m": f"{lo:g}-{hi:g}", "samples": int(sel.sum()),
                                       "capacitance_error": cap / C_F - 1.0}
                for q in ("dF", "dL", "angF", "angL"):
                    row[f"{q}_median"] = float(np.median(e[q][sel]))
                    row[f"{q}_max"] = float(np.max(e[q][sel]))
                rows.append(row)
        if not name.startswith("table3"):
            save_model({k: m[k] for k in ("name", "radius_m", "position_O_m", "provenance")},
                       out / "models" / f"{m['name']}.toml")
    info = {
        "capacitance_F": C_F,
        "capacitance_error_estimate": C.error_estimate,
        "capacitance_rate": C.rate,
        "unknowns_finest": ds.unknowns,
        "edge_lengths_m": list(edge_lengths_m),
        "force_error_estimate_median": float(np.nanmedian(est["F"])),
        "force_error_estimate_max": float(np.nanmax(est["F"])),
        "torque_error_estimate_median": float(np.nanmedian(est["L"])),
        "torque_error_estimate_max": float(np.nanmax(est["L"])),
        "positions_fit": n_positions,
        "positions_check": n_positions,
        "seconds": time.perf_counter() - t0,
    }
    return models, rows, info


def _errors_figure(rows: list[dict], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    targets = sorted({r["target"] for r in rows})
    fig, axes = plt.subplots(len(targets), 2, figsize=(11, 4 * len(targets)), squeeze=False)
    for ti, tname in enumerate(targets):
        sub = [r for r in rows if r["target"] == tname and r["band_m"] in {f"{lo:g}-{hi:g}" for lo, hi in BANDS_M[:4]}]
        models = list(dict.fromkeys(r["model"] for r in sub))
        colours = plt.get_cmap("tab20")(np.linspace(0, 1, max(len(models), 2)))
        for qi, (q, label) in enumerate((("dF", "|F| error"), ("dL", "|L| error"))):
            ax = axes[ti, qi]
            for m, colour in zip(models, colours):
                for ns, style in ((1, "o-"), (SERVICER_SPHERES, "s--")):
                    rr = [r for r in sub if r["model"] == m and r.get("servicer_spheres", 1) == ns]
                    if not rr:
                        continue
                    mid = [np.mean([float(x) for x in r["band_m"].split("-")]) for r in rr]
                    ax.semilogy(mid, [max(r[f"{q}_median"], 1e-6) for r in rr], style, color=colour,
                                label=m if ns == 1 else f"{m}, {ns}-sphere servicer")
            ax.set_xlabel("servicer distance from CM [m]")
            ax.set_ylabel(f"median relative {label}")
            ax.set_title(f"{tname}: MSM vs BEM, {label} (dashed: polarisable servicer)")
            ax.grid(True, which="both", alpha=0.3)
        axes[ti, 1].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    out = _save(fig, path)
    plt.close(fig)
    return out


def _best_truth(rows: list[dict], target: str) -> str:
    """The fitted volume model (<= 5 spheres, cheap to run) with the smallest median
    |F| + |L| error over 10-30 m with the servicer that polarises: the stand-in for the
    field in the detumble runs, which give the truth that servicer."""
    cand = [r for r in rows if r["target"] == target and r["band_m"] == "10-30" and r["model"].startswith("vmsm")
            and r.get("servicer_spheres", 1) == SERVICER_SPHERES]
    return min(cand, key=lambda r: r["dF_median"] + r["dL_median"])["model"]


def _run(preset: str, hours: float, truth: dict | str, control: dict, tabulated: bool = False, **kw: Any) -> dict:
    """One run, the truth's servicer polarising (SERVICER_SPHERES spheres; the control model
    keeps one); a refused scenario or a failed run is reported, not raised (the partial
    history's numbers are kept). tabulated: the truth through its cached table
    (touchless.tables, docs/fields.md "Tabulated interactions"; built on first use). truth may
    also be a tabulated spec such as "tabulated:bem" (the boundary-element table)."""
    from .. import SimulationError, TableDomainError, _core, tables
    from ..result import Result
    from ..scenarios import scenario

    keys = ("name", "radius_m", "position_O_m", "provenance")
    try:
        truth_model = truth if isinstance(truth, str) else {k: truth[k] for k in keys}
        s = scenario(preset, hours=hours, truth_model=truth_model,
                     control_model={k: control[k] for k in keys}, servicer_spheres=SERVICER_SPHERES, **kw)
        if tabulated and not isinstance(truth, str):
            s.truth_table = str(tables.ensure_table(s, progress=False))
        r = Result.from_core(_core.simulate(s))
    except SimulationError as e:
        r = e.partial if isinstance(e.partial, Result) else Result.from_core(e.partial)
    except TableDomainError as e:
        return {"error": str(e).splitlines()[0], "outside_table": True}
    except ValueError as e:
        return {"error": str(e).splitlines()[0]}
    t = np.asarray(r.t) / 3600.0
    T = np.asarray(r.T)

    def at(h: float) -> float | None:
        return float(np.interp(h, t, T)) if t.size and t[-1] >= h - 1e-9 else None

    out = {"T0_J": float(T[0]), "T24_J": at(24.0), "T120_J": at(120.0), "T_end_J": float(T[-1]),
           "T_end_over_T0": float(T[-1] / T[0]), "dV_m_s": float(np.asarray(r.dV)[-1]),
           "hours": float(t[-1]), "completed": bool(r.completed), "wall_s": float(r.stats["wall_s"]),
           "switches": int(r.stats["switches"])}
    if not r.completed:
        out["error"] = str(r.error).splitlines()[0] if r.error else "incomplete"
    return out


def _outside_table(res: dict) -> bool:
    """Whether a tabulated run was refused because its servicer would leave the table (the
    reference motion is checked before the run: touchless.TableDomainError)."""
    return bool(res.get("outside_table"))


#: The detumble runs take the truth from its table (one build per truth and CM, cached; T(24 h)
#: within a few 1e-7 of the direct truth, docs/fields.md). The separation runs too, but a run
#: whose reference orbit grazes the table's 12.5 m (r* = 12.5 m) is run on the direct truth.
TABULATED_DETUMBLE = True


#: The truth with no MSM fitting error: the boundary-element table (docs/fields.md "The
#: boundary-element table"; built once, about an hour on 2 cores, and cached), for fig8.
BEM_TRUTH = "tabulated:bem"


def _in_threads(jobs: list[tuple[str, Callable[[], dict]]], workers: int | None,
                log: Callable[[str], None]) -> list[dict]:
    """Runs the jobs (label, call) on `workers` threads (default: the cores; the engine runs
    without the GIL) and returns their results in the jobs' order."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    def one(job: tuple[str, Callable[[], dict]]) -> dict:
        label, call = job
        t0 = time.perf_counter()
        res = call()
        log(f"{label}: {res.get('T_end_over_T0', res.get('error'))} ({time.perf_counter() - t0:.1f} s)")
        return res

    with ThreadPoolExecutor(max_workers=max(1, workers or os.cpu_count() or 1)) as pool:
        return list(pool.map(one, jobs))


def detumble(models: dict[str, dict[str, dict]], rows: list[dict], hours: float, log: Callable[[str], None],
             bem_truth: bool = False, workers: int | None = None) -> list[dict]:
    """fig8 and fig14 (box-and-panel) and the cylinder preset with the best fitted truth; with
    bem_truth, fig8 again with the boundary-element table as the truth."""
    cases: list[tuple[dict, Callable[[], dict]]] = []
    for preset, tname in (("fig8", "box-and-panel"), ("fig14", "box-and-panel"), ("cylinder", "cylinder")):
        if tname not in models:
            continue
        truth_name = _best_truth(rows, tname)
        truth = models[tname][truth_name]
        controls = [m for m in models[tname] if m.startswith("table3") or m in ("vmsm-1", "vmsm-2", "vmsm-3", "vmsm-5")]
        for c in [truth_name, *controls]:
            cases.append(({"preset": preset, "truth": truth_name, "control": c, "tabulated": TABULATED_DETUMBLE},
                          lambda p=preset, t=truth, m=models[tname][c]: _run(p, hours, t, m, tabulated=TABULATED_DETUMBLE)))
    if bem_truth and "box-and-panel" in models:
        m = models["box-and-panel"]
        for c in [_best_truth(rows, "box-and-panel"), *(k for k in m if k.startswith("table3") or
                                                        k in ("vmsm-1", "vmsm-2", "vmsm-3", "vmsm-5"))]:
            cases.append(({"preset": "fig8", "truth": "bem-table", "control": c, "tabulated": True},
                          lambda ctl=m[c]: _run("fig8", hours, BEM_TRUTH, ctl, tabulated=True)))
    labels = [f"detumble {k['preset']}: truth {k['truth']}, control {k['control']}" for k, _ in cases]
    res = _in_threads(list(zip(labels, [c for _, c in cases], strict=True)), workers, log)
    return [{**k, **r} for (k, _), r in zip(cases, res, strict=True)]


def separation(models: dict[str, dict[str, dict]], rows: list[dict], hours: float, r_stars: Sequence[float],
               log: Callable[[str], None], workers: int | None = None) -> list[dict]:
    """Smallest r* at which each control model still halves T, per target."""

    def one(preset: str, truth: dict, control: dict, rs: float) -> dict:
        # On the truth's table (the detumble runs built it) unless the run is refused up front
        # because its reference orbit comes within 1 % of the table's 12.5 m (r* = 12.5 m):
        # then directly.
        res = _run(preset, hours, truth, control, tabulated=True, optimizer={"r_star_m": rs})
        if _outside_table(res):
            return {"tabulated": False, **_run(preset, hours, truth, control, optimizer={"r_star_m": rs})}
        return {"tabulated": True, **res}

    keys, jobs = [], []
    for preset, tname in (("fig8", "box-and-panel"), ("cylinder", "cylinder")):
        if tname not in models:
            continue
        truth = models[tname][_best_truth(rows, tname)]
        for c in [m for m in models[tname] if m.startswith("table3") or m in ("vmsm-1", "vmsm-2", "vmsm-3")]:
            for rs in r_stars:
                keys.append({"preset": preset, "control": c, "r_star_m": rs})
                jobs.append((f"separation {preset} {c} r* = {rs:g} m",
                             lambda p=preset, t=truth, m=models[tname][c], r=rs: one(p, t, m, r)))
    # The direct runs (r* = 12.5 m) are the longest: start them first.
    order = sorted(range(len(jobs)), key=lambda i: keys[i]["r_star_m"])
    res = _in_threads([jobs[i] for i in order], workers, log)
    out: list[dict] = [{}] * len(jobs)
    for i, r in zip(order, res, strict=True):
        out[i] = {**keys[i], **r}
    return out


def fidelity(
    out: str | Path,
    *,
    n: int = 80,
    hours: float = 120.0,
    quick: bool = False,
    targets: Sequence[str] = ("box-and-panel", "cylinder"),
    r_stars: Sequence[float] = (12.5, 15.0, 17.5, 20.0, 25.0),
    log: Callable[[str], None] = print,
    workers: int | None = None,
    **_: Any,
) -> dict[str, Any]:
    """Runs the three parts; writes DIR/fidelity_errors.csv, fidelity_detumble.csv,
    fidelity_separation.csv, fidelity_errors.png, models/*.toml and the summary.

    n: servicer positions in each of the fitting and checking sets (full size 100);
    hours: each detumble run (full size 240); quick: coarse BEM meshes and fewer models, and
    no boundary-element-table truth (for tests); workers: threads of the runs (default: the
    cores)."""
    import csv

    from ..sweep.table import atomic_write

    outp = Path(out)
    outp.mkdir(parents=True, exist_ok=True)
    levels = LEVELS_QUICK if quick else LEVELS_FULL
    vk, sn = ((1, 2, 3), (50, 100)) if quick else ((1, 2, 3, 5), (50, 100, 200, 400))
    gn, band = ((60,), (10.0, 30.0)) if quick else ((200, 400), (15.0, 30.0))
    models: dict[str, dict[str, dict]] = {}
    rows: list[dict] = []
    info: dict[str, Any] = {}
    for tname, (target, cm) in _targets(targets).items():
        m, r, i = model_errors(target, cm, outp, n, levels, vk, sn, log, graded_n=gn, graded_band_m=band)
        models[tname], info[tname] = m, i
        rows += r
    det = detumble(models, rows, hours, log, bem_truth=not quick and "box-and-panel" in targets, workers=workers)
    sep = separation(models, rows, hours, r_stars if not quick else r_stars[:2], log, workers=workers)

    def write_csv(name: str, table: list[dict]) -> Path:
        keys = list(dict.fromkeys(k for row in table for k in row))

        def w(tmp: Path) -> None:
            with open(tmp, "w", newline="") as f:
                wr = csv.DictWriter(f, fieldnames=keys)
                wr.writeheader()
                wr.writerows(table)

        return atomic_write(outp / name, w)

    tables = [write_csv("fidelity_errors.csv", rows), write_csv("fidelity_detumble.csv", det),
              write_csv("fidelity_separation.csv", sep)]
    fig = _errors_figure(rows, outp / "fidelity_errors.png")
    threshold: dict[str, dict[str, float | None]] = {}
    for row in sep:
        key = f"{row['preset']}"
        ok = row.get("T_end_over_T0") is not None and row["T_end_over_T0"] < 0.5
        cur = threshold.setdefault(key, {}).get(row["control"])
        if ok and (cur is None or row["r_star_m"] < cur):
            threshold[key][row["control"]] = row["r_star_m"]
        threshold[key].setdefault(row["control"], None)
    summary = {
        "bem": info,
        "errors_15_30m": {f"{r['target']}/{r['model']}" + (f"/servicer-{r['servicer_spheres']}"
                                                                             if r["servicer_spheres"] > 1 else ""):
                          {k: r[k] for k in ("dF_median", "dF_max", "dL_median", "dL_max", "angF_median",
                                             "angL_median", "capacitance_error")}
                          for r in rows if r["band_m"] == "15-30"},
        "detumble": det,
        "smallest_detumbling_r_star_m": threshold,
        "tables": [str(t) for t in tables[1:]],
    }
    return finish(outp, "fidelity", summary, [fig], tables[0])
