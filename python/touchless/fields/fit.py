# SPDX-License-Identifier: BSD-3-Clause
"""MSM models measured against and fitted to the boundary-element truth.

- ``sample_positions``: servicer positions over a range of distances and all directions.
- ``bem_dataset``: the BEM phi-decomposition of force and torque at those positions
  (``TargetResponse``; cached as .npz).
- ``msm_errors``: an MSM model's errors against the dataset (|F|, direction of F, |L|,
  direction of L) for both signs of the servicer potential.
- ``fit_volume``: k spheres, positions and radii least-squares fitted to the BEM force and
  torque (Stevenson & Schaub, ASR 2013, volume MSM).
- ``surface_msm``: n equal spheres on the surface, radius matched to the BEM
  self-capacitance (Stevenson & Schaub, IEEE TPS 2013, surface MSM).

Models are plain dicts (the format of ``touchless.models``, which also reads and writes them): ``name``, ``provenance``,
``radius_m`` (n,) and ``position_O_m`` (n, 3), positions in the target body frame B from
the origin O of the conductor's frame (the bus centre for the box-and-panel).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..physics import angle_deg
from .bem import K_COULOMB, _mesh_key
from .mesh import Conductor
from .response import TargetResponse

PHI_T_V = -20e3  #: [V] the paper's target potential
PHI_S_V = 20e3   #: [V] servicer potential magnitude
#: [m] servicer mesh of the datasets: with the capacitance calibration of TargetResponse
#: the force changes by 2e-6 between 0.4 and 0.2 m (docs/fields.md).
SERVICER_EDGE_M = 0.4


def sample_positions(
    n: int,
    r_min_m: float,
    r_max_m: float,
    about_B_m,
    seed: int = 1,
    target: Conductor | None = None,
    servicer_radius_m: float = 2.0,
    min_gap_m: float = 1.0,
) -> np.ndarray:
    """(n, 3) servicer centres [m] in B from O: distances uniform in [r_min, r_max] from
    ``about_B_m``, directions uniform on the sphere (seeded). With ``target``, positions
    whose servicer surface would come within ``min_gap_m`` of the target's mesh are
    redrawn (at 10 m the panel tip is only 9 m from the CM)."""
    rng = np.random.default_rng(seed)
    about = np.asarray(about_B_m, float)
    verts = target.mesh(0.5).vertices if target is not None else None
    out: list[np.ndarray] = []
    while len(out) < n:
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        p = about + d * rng.uniform(r_min_m, r_max_m)
        if verts is not None and np.linalg.norm(verts - p, axis=1).min() - servicer_radius_m < min_gap_m:
            continue
        out.append(p)
    return np.array(out)


@dataclass
class Dataset:
    """BEM phi-decomposition at servicer positions (target frame B, torques about ``about``)."""

    positions_B_m: np.ndarray  #: (n, 3) servicer centres from O
    about_B_m: np.ndarray
    F: np.ndarray              #: (n, 3, 3): [F_SS, F_ST, F_TT] [N/V^2]
    L: np.ndarray              #: (n, 3, 3): [L_SS, L_ST, L_TT] [N m/V^2]
    C: np.ndarray              #: (n, 2, 2) [F], servicer first
    servicer_radius_m: float
    k_c: float
    unknowns: int
    edge_length_m: float
    seconds: float
    extrapolated_from: tuple = ()  #: [m] edge lengths of the levels, when extrapolated

    def force(self, phi_S: float, phi_T: float) -> np.ndarray:
        return phi_S**2 * self.F[:, 0] + phi_S * phi_T * self.F[:, 1] + phi_T**2 * self.F[:, 2]

    def torque(self, phi_S: float, phi_T: float) -> np.ndarray:
        return phi_S**2 * self.L[:, 0] + phi_S * phi_T * self.L[:, 1] + phi_T**2 * self.L[:, 2]

    def save(self, path: str | Path) -> None:
        """Writes the dataset as .npz (a recorded BEM reference, e.g. for tests)."""
        with open(path, "wb") as f:  # a file object: np.savez would append ".npz" to a name
            np.savez(f, positions_B_m=self.positions_B_m, about_B_m=self.about_B_m, F=self.F, L=self.L, C=self.C,
                     servicer_radius_m=self.servicer_radius_m, k_c=self.k_c, unknowns=self.unknowns,
                     edge_length_m=self.edge_length_m, seconds=self.seconds,
                     extrapolated_from=np.asarray(self.extrapolated_from, float))

    @classmethod
    def load(cls, path: str | Path) -> Dataset:
        """Reads a dataset written by ``save``."""
        try:
            z = np.load(path)
            ds = cls(z["positions_B_m"], z["about_B_m"], z["F"], z["L"], z["C"], float(z["servicer_radius_m"]),
                     float(z["k_c"]), int(z["unknowns"]), float(z["edge_length_m"]), float(z["seconds"]))
            ds.extrapolated_from = tuple(float(h) for h in z["extrapolated_from"])
        except (OSError, KeyError, ValueError) as e:
            raise ValueError(f"{path}: not a BEM dataset written by Dataset.save ({e})") from e
        return ds


def bem_dataset(
    target: Conductor,
    positions_B_m: np.ndarray,
    about_B_m,
    servicer_radius_m: float = 2.0,
    edge_length_m: float = 0.3,
    k_c: float = K_COULOMB,
    cache: Path | None = None,
    progress=None,
    servicer_edge_length_m: float = SERVICER_EDGE_M,
) -> Dataset:
    """BEM decomposition at every position (cached in ``cache`` if given). The servicer
    sphere is meshed at ``servicer_edge_length_m`` and calibrated to its exact
    capacitance (``TargetResponse``), so only the target's mesh is refined."""
    pos = np.asarray(positions_B_m, float)
    about = np.asarray(about_B_m, float)
    key = None
    if cache is not None:
        import hashlib  # noqa: PLC0415

        h = hashlib.sha1()
        h.update(_mesh_key(target.mesh(edge_length_m)).encode())
        h.update(b"calibrated-servicer-v1")
        for a in (pos, about, np.array([servicer_radius_m, edge_length_m, k_c, servicer_edge_length_m])):
            h.update(np.ascontiguousarray(a).tobytes())
        key = Path(cache) / f"bem-dataset-{h.hexdigest()[:16]}.npz"
        if key.exists():
            z = np.load(key)
            return Dataset(pos, about, z["F"], z["L"], z["C"], servicer_radius_m, k_c, int(z["unknowns"]),
                           edge_length_m, float(z["seconds"]))
    t0 = time.perf_counter()
    R = TargetResponse(target, servicer_radius_m, edge_length_m, about_B_m=about, k_c=k_c,
                       servicer_edge_length_m=servicer_edge_length_m)
    F = np.empty((pos.shape[0], 3, 3))
    L = np.empty_like(F)
    C = np.empty((pos.shape[0], 2, 2))
    for i, p in enumerate(pos):
        d = R.evaluate(p)
        F[i] = [d.F_SS, d.F_ST, d.F_TT]
        L[i] = [d.L_SS, d.L_ST, d.L_TT]
        C[i] = d.C
        if progress is not None:
            progress(i + 1, pos.shape[0])
    secs = time.perf_counter() - t0
    if key is not None:
        from ..sweep.table import atomic_write  # noqa: PLC0415

        def write(tmp: Path) -> None:
            with open(tmp, "wb") as f:  # a file object: np.savez would append ".npz" to a name
                np.savez(f, F=F, L=L, C=C, unknowns=R.unknowns, seconds=secs)

        atomic_write(key, write)
    return Dataset(pos, about, F, L, C, servicer_radius_m, k_c, R.unknowns, edge_length_m, secs)


def bem_dataset_extrapolated(
    target: Conductor,
    positions_B_m: np.ndarray,
    about_B_m,
    edge_lengths_m=(0.56, 0.4, 0.28),
    servicer_radius_m: float = 2.0,
    k_c: float = K_COULOMB,
    cache: Path | None = None,
    progress=None,
) -> tuple[Dataset, dict]:
    """The dataset on each mesh level (coarse to fine) and, per position, Richardson-
    extrapolated to zero element size (force, torque and capacitance each with its own
    fitted rate). Returns the extrapolated dataset and per-position relative error
    estimates {"F": (n,), "L": (n,), "C": (n,)} with the fitted rates."""
    from .bem import richardson  # noqa: PLC0415

    levels = [bem_dataset(target, positions_B_m, about_B_m, servicer_radius_m, h, k_c, cache,
                          (lambda i, n, h=h: progress(h, i, n)) if progress else None)
              for h in edge_lengths_m]
    n = levels[0].positions_B_m.shape[0]
    # The servicer is calibrated, so the refinement parameter is the target's element size.
    h_eff = [math.sqrt(target.mesh(h).areas.sum() / target.mesh(h).size) for h in edge_lengths_m]
    F = np.empty_like(levels[0].F)
    L = np.empty_like(levels[0].L)
    C = np.empty_like(levels[0].C)
    err = {"F": np.empty(n), "L": np.empty(n), "C": np.empty(n), "rate_F": np.empty(n), "rate_L": np.empty(n)}
    for i in range(n):
        ref = [lv.force(PHI_S_V, PHI_T_V)[i] for lv in levels]
        rf = richardson(h_eff, [lv.F[i] for lv in levels], [np.linalg.norm(v) for v in ref])
        ref = [lv.torque(PHI_S_V, PHI_T_V)[i] for lv in levels]
        rl = richardson(h_eff, [lv.L[i] for lv in levels], [np.linalg.norm(v) for v in ref])
        rc = richardson(h_eff, [lv.C[i] for lv in levels], [lv.C[i].sum() for lv in levels])
        F[i], L[i], C[i] = rf.value, rl.value, rc.value
        err["F"][i], err["L"][i], err["C"][i] = rf.error_estimate, rl.error_estimate, rc.error_estimate
        err["rate_F"][i], err["rate_L"][i] = rf.rate, rl.rate
    fine = levels[-1]
    ds = Dataset(fine.positions_B_m, fine.about_B_m, F, L, C, servicer_radius_m, k_c, fine.unknowns,
                 float(edge_lengths_m[-1]), sum(lv.seconds for lv in levels))
    ds.extrapolated_from = tuple(float(h) for h in edge_lengths_m)
    return ds, err


# ------------------------------------------------------------------------ MSM side
def _msm(model: dict, about: np.ndarray, servicer_radius_m: float, k_c: float, servicer_spheres: int = 1):
    from .. import _core  # noqa: PLC0415

    radii = np.asarray(model["radius_m"], float)
    pos = np.asarray(model["position_O_m"], float).reshape(-1, 3) - about
    if servicer_spheres == 1:
        return _core.MsmInteraction(radii, pos, servicer_radius_m, k_c)
    rs, ps = _core.servicer_surface_model(servicer_radius_m, servicer_spheres)
    return _core.MsmSystem(radii, pos, rs, ps, k_c)


def msm_decomposition(model: dict, ds: Dataset, servicer_spheres: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """MSM (F, L) in the dataset's layout for a sphere model; the servicer as one sphere
    (the paper's MSM) or as ``servicer_spheres`` spheres on its surface, which polarise."""
    inter = _msm(model, ds.about_B_m, ds.servicer_radius_m, ds.k_c, servicer_spheres)
    n = ds.positions_B_m.shape[0]
    F = np.empty((n, 3, 3))
    L = np.empty_like(F)
    for i, p in enumerate(ds.positions_B_m):
        e = inter.evaluate(p - ds.about_B_m, 1.0, 1.0)
        F[i] = [e.F_SS, e.F_ST, e.F_TT]
        L[i] = [e.L_SS, e.L_ST, e.L_TT]
    return F, L


def msm_errors(model: dict, ds: Dataset, phi_T: float = PHI_T_V, phi_S: float = PHI_S_V,
               servicer_spheres: int = 1) -> dict:
    """Errors of ``model`` against the BEM dataset for phi_S = +-phi_S: arrays over
    (sign, position) of relative |F| and |L| errors and direction errors [deg]."""
    F, L = msm_decomposition(model, ds, servicer_spheres)
    out: dict[str, list] = {"dF": [], "dL": [], "angF": [], "angL": [], "vecF": [], "vecL": [], "r": [], "sign": []}
    dist = np.linalg.norm(ds.positions_B_m - ds.about_B_m, axis=1)
    for s in (+1.0, -1.0):
        pS = s * phi_S
        Fm = pS**2 * F[:, 0] + pS * phi_T * F[:, 1] + phi_T**2 * F[:, 2]
        Lm = pS**2 * L[:, 0] + pS * phi_T * L[:, 1] + phi_T**2 * L[:, 2]
        Fb, Lb = ds.force(pS, phi_T), ds.torque(pS, phi_T)
        nFb, nLb = np.linalg.norm(Fb, axis=1), np.linalg.norm(Lb, axis=1)
        out["dF"].append(np.abs(np.linalg.norm(Fm, axis=1) - nFb) / nFb)
        out["dL"].append(np.abs(np.linalg.norm(Lm, axis=1) - nLb) / nLb)
        out["vecF"].append(np.linalg.norm(Fm - Fb, axis=1) / nFb)
        out["vecL"].append(np.linalg.norm(Lm - Lb, axis=1) / nLb)
        out["angF"].append(angle_deg(Fm, Fb))
        out["angL"].append(angle_deg(Lm, Lb))
        out["r"].append(dist)
        out["sign"].append(np.full(dist.size, s))
    return {k: np.concatenate(v) for k, v in out.items()}


def summarize(err: dict) -> dict:
    """Median and worst of each error."""
    return {f"{k}_{stat}": float(f(err[k])) for k in ("dF", "dL", "angF", "angL", "vecF", "vecL")
            for stat, f in (("median", np.median), ("max", np.max))}


# ------------------------------------------------------------------------- fitting
def self_capacitance(model: dict, k_c: float = K_COULOMB) -> float:
    """[F] self-capacitance 1^T S^-1 1 / k_c of a sphere model alone (the engine's factored
    target block, validated in C++: overlapping spheres are a ValueError)."""
    from .. import _core  # noqa: PLC0415

    r = np.asarray(model["radius_m"], float)
    p = np.asarray(model["position_O_m"], float).reshape(-1, 3)
    return float(_core.MsmInteraction(r, p, 1.0, k_c).target_unit_charges_m.sum() / k_c)


class _FieldResidual:
    """The fits' residual against the BEM field: for phi_S = +-|phi_S|, the MSM force and
    torque vector errors at every position of ``ds``, relative to |F_BEM| and to
    max(|L_BEM|, torque_floor x median |L_BEM|), as one flat array (F+, L+, F-, L-)."""

    def __init__(self, ds: Dataset, phi_S: float, phi_T: float, servicer_spheres: int = 1,
                 torque_floor: float = 0.0) -> None:
        self.ds, self.phi_T, self.servicer_spheres = ds, phi_T, servicer_spheres
        self.phis = [s * phi_S for s in (+1.0, -1.0)]
        self.Fb = [ds.force(pS, phi_T) for pS in self.phis]
        self.Lb = [ds.torque(pS, phi_T) for pS in self.phis]
        self.nF = [np.linalg.norm(v, axis=1) for v in self.Fb]
        self.nL = [np.maximum(np.linalg.norm(v, axis=1), torque_floor * np.median(np.linalg.norm(v, axis=1)))
                   for v in self.Lb]  # fmt: skip
        self.size = 2 * 6 * ds.positions_B_m.shape[0]

    def __call__(self, model: dict) -> np.ndarray:
        F, L = msm_decomposition(model, self.ds, self.servicer_spheres)
        pT, out = self.phi_T, []
        for j, pS in enumerate(self.phis):
            Fm = pS**2 * F[:, 0] + pS * pT * F[:, 1] + pT**2 * F[:, 2]
            Lm = pS**2 * L[:, 0] + pS * pT * L[:, 1] + pT**2 * L[:, 2]
            out += [((Fm - self.Fb[j]) / self.nF[j][:, None]).ravel(), ((Lm - self.Lb[j]) / self.nL[j][:, None]).ravel()]
        return np.concatenate(out)


def fit_volume(
    k: int,
    ds: Dataset,
    start: dict | None = None,
    symmetric_x: bool = True,
    phi_T: float = PHI_T_V,
    phi_S: float = PHI_S_V,
    capacitance_F: float | None = None,
    max_nfev: int = 4000,
    name: str | None = None,
    refine_from: dict | None = None,
) -> dict:
    """Least-squares volume MSM with k spheres: positions and radii minimising the BEM
    force and torque errors (each sample's vector error relative to its magnitude, both
    potential signs), plus the self-capacitance if given. ``symmetric_x``: centres in the
    plane x = 0 (the box-and-panel is mirror-symmetric in x). ``refine_from``: a second
    start (e.g. a fit with fewer spheres plus new ones); the better of the two is kept."""
    from scipy.optimize import least_squares  # noqa: PLC0415

    if start is None:
        span = ds.about_B_m + np.outer(np.linspace(-1.0, 1.0, k), [0.0, 0.5, 4.5])
        start = {"radius_m": np.full(k, 1.5), "position_O_m": span}
    r0 = np.asarray(start["radius_m"], float)
    p0 = np.asarray(start["position_O_m"], float).reshape(-1, 3)
    if r0.size != k:
        raise ValueError(f"start: has {r0.size} spheres, k = {k}")
    cols = [1, 2] if symmetric_x else [0, 1, 2]

    def unpack(x: np.ndarray) -> dict:
        rad = np.exp(x[:k])
        pos = np.zeros((k, 3))
        pos[:, cols] = x[k:].reshape(k, len(cols))
        if not symmetric_x:
            pos[:, cols] = x[k:].reshape(k, 3)
        return {"radius_m": rad, "position_O_m": pos}

    x0 = np.concatenate([np.log(r0), p0[:, cols].ravel()])
    field_residual = _FieldResidual(ds, phi_S, phi_T)

    def resid(x: np.ndarray) -> np.ndarray:
        m = unpack(x)
        try:
            res = field_residual(m)
        except (ValueError, RuntimeError):
            return np.full(field_residual.size + 1, 10.0)  # overlapping spheres: far off
        c = 0.0
        if capacitance_F is not None:
            c = (self_capacitance(m, ds.k_c) / capacitance_F - 1.0) * math.sqrt(ds.positions_B_m.shape[0])
        return np.concatenate([res, [c]])

    sol = least_squares(resid, x0, method="trf", x_scale="jac", max_nfev=max_nfev, xtol=1e-12, ftol=1e-12)
    m = unpack(sol.x)
    if refine_from is not None:  # a second start: the best fit so far, as given
        other = fit_volume(k, ds, start=refine_from, symmetric_x=symmetric_x, phi_T=phi_T, phi_S=phi_S,
                           capacitance_F=capacitance_F, max_nfev=max_nfev, name=name)
        if other["cost"] < sol.cost:
            return other
    m["name"] = name or f"box-and-panel-vmsm-{k}"
    m["provenance"] = (
        f"volume MSM, {k} spheres least-squares fitted to BEM force and torque at {ds.positions_B_m.shape[0]} "
        f"servicer positions, both potential signs (phi_T = {phi_T:g} V, |phi_S| = {phi_S:g} V), servicer "
        f"radius {ds.servicer_radius_m:g} m, BEM {ds.unknowns} unknowns (finest edge {ds.edge_length_m:g} m"
        + (f", Richardson-extrapolated over {', '.join(f'{h:g}' for h in ds.extrapolated_from)} m" if ds.extrapolated_from else "")
        + "); "
        f"rms residual {math.sqrt(np.mean(sol.fun**2)):.3g}; touchless.fields.fit.fit_volume"
    )
    m["cost"] = float(sol.cost)
    return m


def farthest_points(points: np.ndarray, n: int, seed: int = 0) -> np.ndarray:
    """n of the points spread evenly (greedy farthest-point sampling)."""
    if n > points.shape[0]:
        raise ValueError(f"n = {n}: only {points.shape[0]} candidate points")
    first = int(np.random.default_rng(seed).integers(points.shape[0]))
    return points[_weighted_fps(points, np.ones(points.shape[0]), n, first)]


def surface_msm(target: Conductor, n: int, capacitance_F: float, k_c: float = K_COULOMB, name: str | None = None) -> dict:
    """Surface MSM: n equal spheres centred on the target surface (evenly spread), the
    common radius chosen so that the model's self-capacitance equals ``capacitance_F``."""
    if not isinstance(n, int) or n < 2:
        raise ValueError(f"n = {n!r}: need at least 2 spheres")
    area = target.area_m2
    m = target.mesh(math.sqrt(area / (20 * n)))  # ~10 candidates per sphere
    pts = farthest_points(m.centroids, n)
    dmin = np.linalg.norm(pts[:, None] - pts[None, :], axis=2)
    np.fill_diagonal(dmin, np.inf)
    # Up to the radius at which a sphere reaches its nearest neighbour's centre (equal spheres
    # of a surface model overlap their neighbours).
    try:
        R = float(_scale_to_capacitance(pts, np.ones(n), capacitance_F, k_c, s_hi=0.999 * float(dmin.min()))[0])
    except ValueError as e:
        raise ValueError(f"n = {n}: {e}") from None
    return {
        "name": name or f"{target.name}-smsm-{n}",
        "radius_m": np.full(n, R),
        "position_O_m": pts,
        "provenance": (
            f"surface MSM, {n} equal spheres on the surface (farthest-point spread), radius {R:.6g} m matched to the "
            f"BEM self-capacitance {capacitance_F:.6g} F (k_c = {k_c:g}); touchless.fields.fit.surface_msm"
        ),
    }


# ------------------------------------------------------------ graded surface MSM
def convex_edges(mesh) -> tuple[np.ndarray, np.ndarray]:
    """The convex feature edges of a closed outward-oriented mesh as segments (a, b), each
    (k, 3) [m]: edges whose two triangles meet at more than 45 deg and where the body is
    convex (the neighbour lies behind the triangle's plane). Re-entrant edges (where the
    panel meets the bus) carry no charge singularity and are left out."""
    tri = mesh.triangles
    nrm, cen = mesh.normals, mesh.centroids
    owner: dict[tuple[int, int], list[int]] = {}
    for t, (i, j, k) in enumerate(tri):
        for a, b in ((i, j), (j, k), (k, i)):
            owner.setdefault((min(a, b), max(a, b)), []).append(t)
    seg_a, seg_b = [], []
    for (a, b), ts in owner.items():
        if len(ts) != 2:
            continue
        t1, t2 = ts
        if nrm[t1] @ nrm[t2] > math.cos(math.radians(45.0)):
            continue
        if (cen[t2] - cen[t1]) @ nrm[t1] < 0:  # the neighbour behind the plane: convex
            seg_a.append(mesh.vertices[a])
            seg_b.append(mesh.vertices[b])
    return np.array(seg_a).reshape(-1, 3), np.array(seg_b).reshape(-1, 3)


def distance_to_segments(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[m] distance of each point (n, 3) to the nearest of the segments (a_k, b_k)."""
    d = np.full(points.shape[0], np.inf)
    if a.shape[0] == 0:
        return d
    for s in range(0, a.shape[0], 64):
        aa, ab = a[s:s + 64], b[s:s + 64] - a[s:s + 64]
        rel = points[:, None, :] - aa[None]
        t = np.clip(np.einsum("nkj,kj->nk", rel, ab) / np.einsum("kj,kj->k", ab, ab), 0.0, 1.0)
        d = np.minimum(d, np.linalg.norm(rel - t[..., None] * ab[None], axis=2).min(axis=1))
    return d


def _weighted_fps(points: np.ndarray, w: np.ndarray, n: int, first: int) -> np.ndarray:
    """Farthest-point sampling in the metric |x - y| w(x): denser where w is large."""
    idx = [first]
    d = np.linalg.norm(points - points[first], axis=1) * w
    for _ in range(n - 1):
        j = int(np.argmax(d))
        idx.append(j)
        d = np.minimum(d, np.linalg.norm(points - points[j], axis=1) * w)
    return np.array(idx)


def _patch_areas(centres: np.ndarray, points: np.ndarray, areas: np.ndarray) -> np.ndarray:
    """[m^2] the candidate area nearest to each centre."""
    lab = np.empty(points.shape[0], int)
    for s in range(0, points.shape[0], 4000):
        lab[s:s + 4000] = np.linalg.norm(points[s:s + 4000, None] - centres[None], axis=2).argmin(axis=1)
    return np.bincount(lab, weights=areas, minlength=centres.shape[0])


def _scale_to_capacitance(pos: np.ndarray, rel: np.ndarray, capacitance_F: float, k_c: float,
                          s_hi: float | None = None) -> np.ndarray:
    """Radii s rel with s in (1e-4 s_hi, s_hi] such that the model's self-capacitance is
    capacitance_F (the one capacitance match of the surface models). s_hi: by default the
    largest scale at which no two spheres touch."""
    from scipy.optimize import brentq  # noqa: PLC0415

    if s_hi is None:
        D = np.linalg.norm(pos[:, None] - pos[None], axis=2)
        np.fill_diagonal(D, np.inf)
        s_hi = 0.999 * float((D / (rel[:, None] + rel[None, :])).min())

    def f(s: float) -> float:
        try:
            return self_capacitance({"radius_m": s * rel, "position_O_m": pos}, k_c) / capacitance_F - 1.0
        except ValueError:  # overlapping so much that the elastance is refused: too large
            return 1.0

    if f(s_hi) < 0:
        raise ValueError("even the largest spheres give too little capacitance; use more spheres")
    return brentq(f, 1e-4 * s_hi, s_hi, xtol=1e-14, rtol=1e-13) * rel


def graded_surface_msm(
    target: Conductor,
    n: int,
    capacitance_F: float,
    ds_fit: Dataset,
    servicer_spheres: int = 32,
    seeds: int = 4,
    band_m: tuple[float, float] = (15.0, 30.0),
    grading: float = 0.35,
    edge_offset_m: float = 0.15,
    edge_decay_m: float = 0.3,
    torque_floor: float = 0.25,
    candidate_edge_m: float = 0.06,
    k_c: float = K_COULOMB,
    name: str | None = None,
) -> dict:
    """Graded surface MSM (docs/fields.md): n spheres centred on the surface, denser toward
    the convex edges where the charge density is singular, each sized by the surface area
    it stands for, with two radius parameters fitted to the BEM force and torque.

    1. Candidates: the centroids and areas of ``target.mesh(candidate_edge_m)``.
    2. Placement: farthest-point sampling in the metric |dx| (d_e + edge_offset)^-grading,
       d_e the distance to the nearest convex edge (``convex_edges``).
    3. Radii r_i = s sqrt(a_i) exp(x0 ln(a_i / median a) + x1 exp(-d_e,i / edge_decay)), a_i the
       candidate area nearest to sphere i, s such that the self-capacitance is
       ``capacitance_F``, (x0, x1) least squares on ``ds_fit`` in ``band_m``, both potential
       signs, with ``servicer_spheres`` servicer spheres: force and torque vector errors
       relative to |F| and to max(|L|, torque_floor x median |L|) (the floor keeps the few
       positions of near-zero torque from dominating).
    4. ``seeds`` start points of the sampling; the lowest fit cost is kept (never the check set).
    """
    from scipy.optimize import least_squares  # noqa: PLC0415

    if not isinstance(n, int) or n < 2:
        raise ValueError(f"n = {n!r}: need at least 2 spheres")
    if not isinstance(seeds, int) or seeds < 1:
        raise ValueError(f"seeds = {seeds!r}: need at least 1")
    m = target.mesh(candidate_edge_m)
    P, A = m.centroids, m.areas
    ea, eb = convex_edges(target.mesh(0.5))
    d_edge = distance_to_segments(P, ea, eb)
    w = (d_edge + edge_offset_m) ** (-grading)
    r = np.linalg.norm(ds_fit.positions_B_m - ds_fit.about_B_m, axis=1)
    sel = (r >= band_m[0]) & (r <= band_m[1])
    if not np.any(sel):
        raise ValueError(f"band_m = {band_m}: no fitting positions in the band")
    ds = Dataset(ds_fit.positions_B_m[sel], ds_fit.about_B_m, ds_fit.F[sel], ds_fit.L[sel], ds_fit.C[sel],
                 ds_fit.servicer_radius_m, ds_fit.k_c, ds_fit.unknowns, ds_fit.edge_length_m, ds_fit.seconds)
    resid = _FieldResidual(ds, PHI_S_V, PHI_T_V, servicer_spheres, torque_floor)

    best = None
    for seed in range(seeds):
        first = int(np.argmax(w)) if seed == 0 else int(np.random.default_rng(seed).integers(P.shape[0]))
        pos = P[_weighted_fps(P, w, n, first)]
        pa = _patch_areas(pos, P, A)
        feats = np.c_[np.log(pa / np.median(pa)), np.exp(-distance_to_segments(pos, ea, eb) / edge_decay_m)]
        base = np.sqrt(pa)

        def f(x: np.ndarray, pos=pos, base=base, feats=feats) -> np.ndarray:
            try:
                radii = _scale_to_capacitance(pos, base * np.exp(feats @ x), capacitance_F, k_c)
                return resid({"radius_m": radii, "position_O_m": pos})
            except ValueError:
                return np.full(resid.size, 10.0)

        sol = least_squares(f, np.zeros(2), diff_step=1e-3, max_nfev=60, xtol=1e-8, ftol=1e-8)
        if best is None or sol.cost < best[0]:
            best = (float(sol.cost), seed, sol.x, pos, _scale_to_capacitance(pos, base * np.exp(feats @ sol.x),
                                                                              capacitance_F, k_c))
    cost, seed, x, pos, radii = best
    return {
        "name": name or f"{target.name}-gsmsm-{n}",
        "radius_m": radii,
        "position_O_m": pos,
        "provenance": (
            f"graded surface MSM, {n} spheres on the surface: farthest-point sampling (seed {seed} of {seeds}) of the "
            f"centroids of mesh({candidate_edge_m:g} m) in the metric |dx| (d_edge + {edge_offset_m:g} m)^-{grading:g}; "
            f"radii s sqrt(patch area) exp({x[0]:.5f} ln(a / a_median) + {x[1]:.5f} exp(-d_edge / {edge_decay_m:g} m)), "
            f"(x0, x1) least squares on {ds.positions_B_m.shape[0]} BEM positions in {band_m[0]:g}-{band_m[1]:g} m "
            f"(both signs, {servicer_spheres}-sphere servicer, BEM {ds.unknowns} unknowns), s matched to the BEM "
            f"self-capacitance {capacitance_F:.6g} F (k_c = {k_c:g}); touchless.fields.fit.graded_surface_msm"
        ),
        "cost": cost,
    }
