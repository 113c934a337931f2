# SPDX-License-Identifier: BSD-3-Clause
"""The boundary-element table: a tabulated truth with the field's accuracy (docs/fields.md
"The boundary-element table").

A table needs its 21 coefficients at every node: 390,150 nodes at the default grid. The
boundary-element solution costs about 0.25 s per position and core on three meshes, so a
direct table would take a day on two cores. The field is instead written as

    BEM(p) = MSM(p) + [BEM(p) - MSM(p)],

with MSM the field-fitted model closest to the field (the target's ``gsmsm-400`` with the
32-sphere servicer). The first term is the MSM table at full resolution (cheap, cached); the
second is the model's error, small (tenths of a percent) and smooth, sampled by boundary
elements on a coarse grid of the same domain (default 8 x 6: 5,082 nodes) and interpolated
to the fine grid's nodes (``_core.compose_table``). Every coarse node is the Richardson
extrapolation of three target meshes (0.56, 0.4, 0.28 m), as the fidelity study's data.

The build is resumable: coarse nodes are solved in chunks by a pool of worker processes, and
every finished chunk is kept on disk (``<cache>/<key>.parts/``) until the table is saved, so a
killed build goes on where it stopped. The held-out check solves the field at random points of
the domain that are not nodes and records the table's error against it (``Table.accuracy``);
the sidecar ``<key>.json`` adds the base MSM table's error at the same points and the
boundary-element solution's own error estimates.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
import time
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core
from .bem import K_COULOMB

__all__ = ["BASE_MODELS", "DEFAULT_COARSE", "LEVELS_M", "SERVICER_EDGE_M", "bem_coefficients", "build",
           "conductor", "ensure", "heldout_errors", "source"]

#: [m] target meshes of every coarse node, coarse to fine, extrapolated to zero element size.
LEVELS_M = (0.56, 0.4, 0.28)
#: [m] the servicer sphere's mesh (calibrated; 0.56 against 0.4 m changes |F| by 5e-6).
SERVICER_EDGE_M = 0.56
#: (n_face, n_radial) of the boundary-element correction's grid.
DEFAULT_COARSE = (8, 6)
#: The correction's grid keeps u = r_min / r (radial focus 0): the model error it carries is
#: smooth, and its nodes (the boundary-element solves) stay put when the base grid's focus changes.
CORRECTION_FOCUS = 0.0
#: The MSM model under the correction, per target, with the 32-sphere polarisable servicer.
BASE_MODELS = {"box-and-panel": "box-and-panel-gsmsm-400", "cylinder": "cylinder-gsmsm-400"}
BASE_SERVICER_SPHERES = 32
PHI_S_V, PHI_T_V = 20e3, -20e3  # [V] potentials of the recorded errors (both servicer signs)
CHUNK_NODES = 48


def _defaults(coarse, levels_m, servicer_edge_m) -> tuple[tuple[int, int], tuple[float, ...], float]:
    return (tuple(int(c) for c in (DEFAULT_COARSE if coarse is None else coarse)),  # type: ignore[return-value]
            tuple(float(h) for h in (LEVELS_M if levels_m is None else levels_m)),
            float(SERVICER_EDGE_M if servicer_edge_m is None else servicer_edge_m))


def _target_name(scenario: _core.Scenario) -> str:
    return str(scenario.to_dict()["target"])


def conductor(name: str):
    """The boundary-element geometry of a scenario target (also the fidelity study's)."""
    from . import box_and_panel, cylinder  # noqa: PLC0415

    if name == "box-and-panel":
        return box_and_panel()
    if name == "cylinder":
        return cylinder(1.5, 9.0, name="cylinder")  # the cylinder preset's rocket body, O = centre
    raise ValueError(f"target = {name!r}: no boundary-element geometry (known: {', '.join(BASE_MODELS)})")


def _base_scenario(scenario: _core.Scenario) -> _core.Scenario:
    """The scenario with the MSM truth under the correction (direct: no truth_table)."""
    from ..models import load_model  # noqa: PLC0415

    d = scenario.to_dict()
    d.update(truth_model=load_model(BASE_MODELS[_target_name(scenario)]), servicer_spheres=BASE_SERVICER_SPHERES,
             truth_table="")
    return _core.Scenario.from_dict(d)


def source(scenario: _core.Scenario, grid: Mapping[str, Any], coarse: Sequence[int] | None = None,
           levels_m: Sequence[float] | None = None, servicer_edge_m: float | None = None) -> str:
    """The table's source string: everything the values depend on beyond the scenario's target,
    CM, servicer radius, k_c and grid (which the key adds). None: the module's defaults."""
    coarse, levels_m, servicer_edge_m = _defaults(coarse, levels_m, servicer_edge_m)
    base = _base_scenario(scenario)
    return (f"bem-corrected;target={_target_name(scenario)};levels_m={','.join(f'{h:g}' for h in levels_m)};"
            f"servicer_edge_m={servicer_edge_m:g};coarse={int(coarse[0])}x{int(coarse[1])};"
            f"base={BASE_MODELS[_target_name(scenario)]}+{BASE_SERVICER_SPHERES};"
            f"base_key={_core.table_key(base, **grid)}")


# ------------------------------------------------------------------ the field at positions
_RESPONSES: dict[tuple, Any] = {}


def _responses(target: str, radius: float, k_c: float, levels: tuple, h_s: float, about: tuple) -> list:
    """The TargetResponse of every level, built once per process (assembly is cached on disk)."""
    from .response import TargetResponse  # noqa: PLC0415

    key = (target, radius, k_c, levels, h_s, about)
    if key not in _RESPONSES:
        cond = conductor(target)
        _RESPONSES.clear()
        _RESPONSES[key] = [TargetResponse(cond, radius, h, about_B_m=about, k_c=k_c, servicer_edge_length_m=h_s)
                           for h in levels]
    return _RESPONSES[key]


def bem_coefficients(target: str, positions_from_cm_m: np.ndarray, cm_B_m: Sequence[float], servicer_radius_m: float,
                     k_c: float = K_COULOMB,
                     levels_m: Sequence[float] = LEVELS_M,
                     servicer_edge_m: float = SERVICER_EDGE_M) -> tuple[np.ndarray, np.ndarray]:
    """(n, 21) extrapolated boundary-element coefficients (Table.coefficients' order) at servicer
    positions from the true CM, and (n, 3) relative error estimates of F, L and C."""
    from .bem import richardson  # noqa: PLC0415

    about = tuple(float(c) for c in cm_B_m)
    rs = _responses(target, float(servicer_radius_m), float(k_c), tuple(float(h) for h in levels_m),
                    float(servicer_edge_m), about)
    h_eff = [math.sqrt(r.mesh_T.areas.sum() / r.mesh_T.size) for r in rs]
    P = np.asarray(positions_from_cm_m, float).reshape(-1, 3)
    out = np.empty((P.shape[0], 21))
    err = np.empty((P.shape[0], 3))
    for i, p in enumerate(P):
        ds = [r.evaluate(p + np.asarray(about)) for r in rs]
        F = [np.array([d.F_SS, d.F_ST, d.F_TT]) for d in ds]
        L = [np.array([d.L_SS, d.L_ST, d.L_TT]) for d in ds]
        C = [d.C for d in ds]
        rf = richardson(h_eff, F, [np.linalg.norm(d.force_target(PHI_S_V, PHI_T_V)) for d in ds])
        rl = richardson(h_eff, L, [np.linalg.norm(d.torque_target(PHI_S_V, PHI_T_V)) for d in ds])
        rc = richardson(h_eff, C, [c.sum() for c in C])
        c = np.asarray(rc.value)
        out[i, :9] = np.asarray(rf.value).ravel()
        out[i, 9:18] = np.asarray(rl.value).ravel()
        out[i, 18:] = (c[0, 0], 0.5 * (c[0, 1] + c[1, 0]), c[1, 1])  # reciprocity: C_ST = C_TS
        err[i] = (rf.error_estimate, rl.error_estimate, rc.error_estimate)
    return out, err


def _chunk_job(args: tuple) -> tuple[int, np.ndarray, np.ndarray]:
    index, target, P, cm, radius, k_c, levels, h_s = args
    vals, err = bem_coefficients(target, P, cm, radius, k_c, levels, h_s)
    return index, vals, err


@contextlib.contextmanager
def _single_threaded_children() -> Iterator[None]:
    """One thread for any thread pool a worker starts itself (the pool is the parallelism). A
    BLAS the parent had already loaded keeps its setting in the forked workers; the field
    solves are dominated by memory traffic, and 2 workers give 1.5 positions/s on 2 cores."""
    names = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
    old = {n: os.environ.get(n) for n in names}
    os.environ.update({n: "1" for n in names})
    try:
        yield
    finally:
        for n, v in old.items():
            if v is None:
                os.environ.pop(n, None)
            else:
                os.environ[n] = v


def _solve_chunks(label: str, parts: Path, prefix: str, P: np.ndarray, job: tuple, workers: int,
                  progress: bool) -> tuple[np.ndarray, np.ndarray, int]:
    """The field at every row of P, in chunks kept in ``parts`` (a rerun solves only the missing)."""
    from ..sweep.table import atomic_write  # noqa: PLC0415

    parts.mkdir(parents=True, exist_ok=True)
    n = P.shape[0]
    chunks = [(i, slice(i * CHUNK_NODES, min(n, (i + 1) * CHUNK_NODES))) for i in range(-(-n // CHUNK_NODES))]
    vals, err = np.empty((n, 21)), np.empty((n, 3))
    todo = []
    for i, sl in chunks:
        f = parts / f"{prefix}-{i:05d}.npz"
        try:
            with open(f, "rb") as fh, np.load(fh) as z:  # closed even when np.load refuses it
                if z["values"].shape == (sl.stop - sl.start, 21) and np.array_equal(z["positions"], P[sl]):
                    vals[sl], err[sl] = z["values"], z["errors"]
                    continue
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):
            pass  # unreadable or of other positions: solved again
        todo.append((i, sl))
    done = n - sum(sl.stop - sl.start for _, sl in todo)
    t0, last = time.monotonic(), 0.0
    kept = done

    def report(final: bool = False) -> None:
        nonlocal last
        now = time.monotonic()
        if not progress or (now - last < 2.0 and not final):
            return
        last = now
        rate = (done - kept) / max(now - t0, 1e-9)
        eta = f", about {(n - done) / rate:.0f} s to go" if rate > 0 and done < n else ""
        print(f"\r{label}: {done:,} / {n:,} positions ({100 * done / max(n, 1):.0f} %, {kept:,} kept from an "
              f"earlier build), {now - t0:.0f} s{eta}", end="\n" if final else "", file=sys.stderr, flush=True)

    if todo:
        import multiprocessing  # noqa: PLC0415

        # fork: a user's script needs no __main__ guard (spawn would re-run it in every worker).
        with _single_threaded_children(), ProcessPoolExecutor(
                max_workers=max(1, workers), mp_context=multiprocessing.get_context("fork")) as pool:
            futs = [pool.submit(_chunk_job, (i, *job[:1], P[sl], *job[1:])) for i, sl in todo]
            for fut in as_completed(futs):
                i, v, e = fut.result()
                sl = chunks[i][1]
                vals[sl], err[sl] = v, e

                def write(tmp: Path, i: int = i, sl: slice = sl, v: np.ndarray = v, e: np.ndarray = e) -> None:
                    with open(tmp, "wb") as f:
                        np.savez(f, positions=P[sl], values=v, errors=e)

                atomic_write(parts / f"{prefix}-{i:05d}.npz", write)
                done += sl.stop - sl.start
                report()
    report(final=True)
    return vals, err, kept


def _random_positions(n: int, r_min: float, r_max: float, seed: int) -> np.ndarray:
    """Uniform in direction and in r over the shell (as the MSM tables' held-out points)."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    return d * rng.uniform(r_min, r_max, size=(n, 1))


def heldout_errors(table: _core.Table, reference: np.ndarray, P: np.ndarray, phi_S_V: float = PHI_S_V,
                   phi_T_V: float = PHI_T_V) -> dict[str, float]:
    """The table's error against reference coefficients (n, 21) at positions P (n, 3), with the
    MSM tables' measures (``_core.table_errors``, the engine's held-out check): |F| relative to
    |F|, |L| relative to max(|L|, 1 % of the median |L|), both at (+-phi_S, phi_T), and the
    capacitance entries relative to the largest entry; the record's fields and the medians."""
    e = _core.table_errors(table, P, reference, phi_S_V, phi_T_V)
    return {**e["accuracy"], "F_rel_median": float(np.median(e["F"])), "L_rel_median": float(np.median(e["L"]))}


def _contact_m(target: str, cm: np.ndarray, servicer_radius_m: float) -> float:
    """[m] The target's farthest surface point from the CM plus the servicer radius."""
    v = conductor(target).mesh(0.5).vertices
    return float(np.linalg.norm(v - cm, axis=1).max() + servicer_radius_m)


def build(scenario: _core.Scenario, grid: Mapping[str, Any] | None = None, *, coarse: Sequence[int] | None = None,
          workers: int = 2, heldout: int = 200, progress: bool = True, parts: Path | None = None,
          levels_m: Sequence[float] | None = None, servicer_edge_m: float | None = None,
          report: dict | None = None) -> _core.Table:
    """Builds the boundary-element table of the scenario's target (not cached: see
    :func:`ensure`). ``parts`` keeps finished chunks (default: beside the cached table), so a
    killed build resumes. ``report`` (a dict) receives the held-out comparison and timings."""
    from .. import tables  # noqa: PLC0415

    g = tables._grid(grid)
    coarse, levels_m, servicer_edge_m = _defaults(coarse, levels_m, servicer_edge_m)
    nf, nr = coarse
    if not (4 <= nf <= 256 and 3 <= nr <= 1024):
        raise ValueError(f"coarse = {nf}x{nr}: the correction's grid needs n_face in 4..256 and n_radial in 3..1024")
    target = _target_name(scenario)
    if target not in BASE_MODELS:
        raise ValueError(f"target = {target!r}: no boundary-element geometry (known: {', '.join(BASE_MODELS)})")
    mp = scenario.mass_properties()
    cm = np.asarray(mp.cm_B_m, float)
    R, k_c = float(scenario.servicer_radius_m), float(scenario.k_c)
    contact = _contact_m(target, cm, R)
    if not g["r_min_m"] > contact:
        raise ValueError(f"table.r_min_m = {g['r_min_m']!r}: inside contact: the servicer touches the {target} at "
                         f"|r| <= {contact:.4g} m from the CM")
    src = source(scenario, g, coarse, levels_m, servicer_edge_m)
    key = _core.source_table_key(scenario, src, **g)
    parts = Path(parts) if parts is not None else tables.cache_dir() / f"{key}.parts"
    t_start = time.monotonic()
    base = tables.load(tables.ensure_table(_base_scenario(scenario), g, progress=progress))
    t_base = time.monotonic() - t_start
    job = (target, cm, R, k_c, tuple(levels_m), float(servicer_edge_m))
    Pc = _core.table_node_positions(g["r_min_m"], g["r_max_m"], nf, nr, radial_focus=CORRECTION_FOCUS)
    t0 = time.monotonic()
    bem, bem_err, kept = _solve_chunks(f"bem table {key}: coarse nodes", parts, "nodes", Pc, job, workers, progress)
    t_nodes = time.monotonic() - t0
    msm = _core.truth_coefficients(_base_scenario(scenario), Pc)
    desc = (f"boundary-element truth of the {target} (target meshes {', '.join(f'{h:g}' for h in levels_m)} m "
            f"extrapolated; servicer sphere R = {R:g} m calibrated, mesh {servicer_edge_m:g} m) = the "
            f"{BASE_MODELS[target]} table with the {BASE_SERVICER_SPHERES}-sphere servicer + the boundary-element "
            f"correction on a {nf} x {nr} grid; k_c {k_c:g}")
    table = _core.compose_table(scenario, base, bem - msm, nf, nr, CORRECTION_FOCUS, src, desc, contact)
    out: dict[str, Any] = {"key": key, "source": src, "coarse_nodes": int(Pc.shape[0]), "base_s": t_base,
                           "coarse_nodes_s": t_nodes, "coarse_nodes_kept": kept, "workers": workers,
                           "bem_error_estimate_median": {k: float(np.median(bem_err[:, i]))
                                                         for i, k in enumerate("FLC")},
                           "bem_error_estimate_max": {k: float(bem_err[:, i].max()) for i, k in enumerate("FLC")}}
    if heldout > 0:
        Ph = _random_positions(heldout, g["r_min_m"], g["r_max_m"], seed=20)
        t0 = time.monotonic()
        ref, ref_err, _ = _solve_chunks(f"bem table {key}: held-out points", parts, "heldout", Ph, job, workers,
                                     progress)
        out["heldout_s"] = time.monotonic() - t0
        acc = heldout_errors(table, ref, Ph)
        out["heldout"] = acc
        out["heldout_base_msm"] = heldout_errors(base, ref, Ph)
        out["heldout_bem_error_estimate_median"] = {k: float(np.median(ref_err[:, i])) for i, k in enumerate("FLC")}
        table = table.with_accuracy({k: v for k, v in acc.items() if not k.endswith("_median")})
    out["total_s"] = time.monotonic() - t_start
    if report is not None:
        report.update(out)
    return table


def ensure(scenario: _core.Scenario, grid: Mapping[str, Any] | None = None, *, coarse: Sequence[int] | None = None,
           workers: int = 2, progress: bool = True, heldout: int = 200) -> Path:
    """The cached boundary-element table of the scenario's target with this grid: found, or
    built (resuming from kept chunks) and saved, with its report beside it (``<key>.json``).
    ``grid`` may carry ``coarse`` = (n_face, n_radial), as a "tabulated:bem;coarse=8x6" spec."""
    import shutil  # noqa: PLC0415

    from .. import tables  # noqa: PLC0415
    from ..sweep.table import atomic_write  # noqa: PLC0415

    g = dict(grid or {})
    coarse = g.pop("coarse", coarse)
    g = tables._grid(g)
    src = source(scenario, g, coarse)
    key = _core.source_table_key(scenario, src, **g)
    path = tables.cache_dir() / f"{key}{tables.SUFFIX}"
    if path.exists() and tables._valid(path, key):
        return path
    with tables._locked(path):
        if path.exists() and tables._valid(path, key):
            return path
        rep: dict[str, Any] = {}
        table = build(scenario, g, coarse=coarse, workers=workers, progress=progress, report=rep, heldout=heldout)
        table.save(str(path))
        atomic_write(path.with_suffix(".json"), lambda tmp: tmp.write_text(json.dumps(rep, indent=1)))
        shutil.rmtree(tables.cache_dir() / f"{key}.parts", ignore_errors=True)
    return path
