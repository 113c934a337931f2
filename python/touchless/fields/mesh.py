# SPDX-License-Identifier: BSD-3-Clause
"""Surface meshes of conductors, generated from primitives (no gmsh).

Every conductor is a closed, outward-oriented triangle surface in its body frame [m].
Meshes are made on demand for a target edge length ``h`` [m] so that refinement levels
(for Richardson extrapolation, see ``bem.py``) are the same generator at smaller ``h``.

- A union of axis-aligned boxes is meshed on one lattice made of every box face
  coordinate, each interval subdivided and graded towards its ends; the outer surface is
  the set of lattice faces between an inside and an outside cell. Faces of different
  boxes therefore share vertices (a conforming mesh) and there are no interior faces
  where two boxes meet (the panel on the bus).
- Spheres are equiangular cubed spheres (any resolution, well-shaped triangles).
- Cylinders are a graded lateral lattice and two graded polar caps, conforming at the rims.

Grading: the surface charge density of a conductor is singular at its edges (about
r^(-1/3) at a right-angled edge), so each interval that ends at an edge is subdivided
with points clustered towards that end: ``x(s) = s^g`` near each end, g = ``grading``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "Conductor",
    "Mesh",
    "box",
    "box_and_panel",
    "check_closed",
    "cylinder",
    "from_mesh",
    "sphere",
    "union_of_boxes",
]

DEFAULT_GRADING = 1.6  #: clustering exponent towards edges (1: uniform)


@dataclass(frozen=True)
class Mesh:
    """A closed triangle surface: ``vertices`` (n, 3) [m], ``triangles`` (m, 3) indices,
    counter-clockwise seen from outside (normals point out)."""

    vertices: np.ndarray
    triangles: np.ndarray

    @property
    def areas(self) -> np.ndarray:
        """[m^2] triangle areas."""
        v = self.vertices[self.triangles]
        return 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)

    @property
    def centroids(self) -> np.ndarray:
        return self.vertices[self.triangles].mean(axis=1)

    @property
    def normals(self) -> np.ndarray:
        v = self.vertices[self.triangles]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        return n / np.linalg.norm(n, axis=1)[:, None]

    @property
    def size(self) -> int:
        return int(self.triangles.shape[0])

    def translated(self, offset_m: np.ndarray) -> Mesh:
        return Mesh(self.vertices + np.asarray(offset_m, float), self.triangles)

    def enclosed_volume(self) -> float:
        """[m^3] signed volume (positive for an outward-oriented closed surface)."""
        v = self.vertices[self.triangles]
        return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


@dataclass(frozen=True)
class Conductor:
    """A conducting body: a mesh generator ``h [m] -> Mesh`` in its body frame, plus
    what the solver needs to know about it without meshing (bounding sphere)."""

    name: str
    make: Callable[[float], Mesh] = field(repr=False)
    center_m: np.ndarray = field(repr=False)  #: bounding-sphere centre [m]
    bound_radius_m: float = 0.0               #: bounding-sphere radius [m]
    area_m2: float = 0.0                      #: exact surface area [m^2]
    params: dict = field(default_factory=dict)

    def mesh(self, edge_length_m: float) -> Mesh:
        h = float(edge_length_m)
        if not (math.isfinite(h) and h > 0):
            raise ValueError(f"edge_length_m = {edge_length_m!r}: must be finite and > 0")
        return self.make(h)


# ----------------------------------------------------------------------------- helpers
def _graded(a: float, b: float, h: float, grading: float, grade_lo: bool = True, grade_hi: bool = True) -> np.ndarray:
    """Points from a to b, mean spacing about h, clustered towards the graded ends."""
    length = b - a
    n = max(2, math.ceil(length / h))
    s = np.linspace(0.0, 1.0, n + 1)
    if grade_lo and grade_hi:
        t = np.where(s < 0.5, 0.5 * (2 * s) ** grading, 1 - 0.5 * (2 * (1 - s)) ** grading)
    elif grade_lo:
        t = s**grading
    elif grade_hi:
        t = 1 - (1 - s) ** grading
    else:
        t = s
    return a + length * t


def _check_positive(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} = {value!r}: must be finite and > 0")
    return v


def _check_vec3(name: str, value: Sequence[float] | np.ndarray) -> np.ndarray:
    v = np.asarray(value, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} = {value!r}: must be 3 finite numbers [m]")
    return v


# ------------------------------------------------------------------------ box unions
def _mesh_box_union(boxes: list[tuple[np.ndarray, np.ndarray]], h: float, grading: float) -> Mesh:
    axes = []
    for d in range(3):
        cuts = sorted({float(b[0][d]) for b in boxes} | {float(b[1][d]) for b in boxes})
        pts = [np.array([cuts[0]])]
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            pts.append(_graded(a, b, h, grading)[1:])
        axes.append(np.concatenate(pts))
    x, y, z = axes
    cx, cy, cz = (0.5 * (a[1:] + a[:-1]) for a in axes)
    inside = np.zeros((cx.size, cy.size, cz.size), dtype=bool)
    for lo, hi in boxes:
        inside |= (
            ((cx > lo[0]) & (cx < hi[0]))[:, None, None]
            & ((cy > lo[1]) & (cy < hi[1]))[None, :, None]
            & ((cz > lo[2]) & (cz < hi[2]))[None, None, :]
        )
    pad = np.pad(inside, 1)
    shape = (x.size, y.size, z.size)
    vid = -np.ones(shape, dtype=np.int64)
    quads: list[np.ndarray] = []
    # For each axis d, a face at lattice plane k between cells k-1 and k (padded index k, k+1).
    for d in range(3):
        a = np.moveaxis(pad, d, 0)
        lo_in, hi_in = a[:-1], a[1:]
        for sign, mask in ((+1, lo_in & ~hi_in), (-1, ~lo_in & hi_in)):
            # mask index (k, i, j): plane k along d, cell (i-1, j-1) in the other two (padded).
            idx = np.argwhere(mask[:, 1:-1, 1:-1])
            if idx.size == 0:
                continue
            k, i, j = idx.T
            e1, e2 = (ax for ax in range(3) if ax != d)  # moveaxis keeps the others in order
            corners = []
            for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
                c = np.empty((idx.shape[0], 3), dtype=np.int64)
                c[:, d] = k
                c[:, e1] = i + di
                c[:, e2] = j + dj
                corners.append(c)
            q = np.stack(corners, axis=1)  # (n, 4, 3): ccw about e1 x e2
            handed = 1 if d != 1 else -1   # e1 x e2 = +e_d for d = 0, 2; -e_d for d = 1
            if sign * handed < 0:
                q = q[:, ::-1]
            quads.append(q)
    q = np.concatenate(quads)
    flat = q.reshape(-1, 3)
    used = np.unique(np.ravel_multi_index(flat.T, shape))
    vid.flat[used] = np.arange(used.size)
    ii, jj, kk = np.unravel_index(used, shape)
    vertices = np.stack([x[ii], y[jj], z[kk]], axis=1)
    qi = vid[flat[:, 0], flat[:, 1], flat[:, 2]].reshape(-1, 4)
    # Split each quad along the diagonal of its corner pair (0, 2).
    tris = np.concatenate([qi[:, [0, 1, 2]], qi[:, [0, 2, 3]]])
    return Mesh(vertices, tris)


def union_of_boxes(
    boxes: Sequence[tuple[Sequence[float], Sequence[float]]],
    name: str = "boxes",
    grading: float = DEFAULT_GRADING,
) -> Conductor:
    """One conductor: the union of axis-aligned boxes given as (lo, hi) corners [m].
    The boxes must form one connected body (faces may touch or overlap)."""
    if len(boxes) == 0:
        raise ValueError("boxes = []: need at least one box")
    bs = []
    for k, (lo, hi) in enumerate(boxes):
        lo_v, hi_v = _check_vec3(f"boxes[{k}].lo", lo), _check_vec3(f"boxes[{k}].hi", hi)
        if np.any(hi_v <= lo_v):
            raise ValueError(f"boxes[{k}] = ({list(lo_v)}, {list(hi_v)}): every hi must exceed lo")
        bs.append((lo_v, hi_v))
    _check_positive("grading", grading)
    lo = np.min([b[0] for b in bs], axis=0)
    hi = np.max([b[1] for b in bs], axis=0)
    c = 0.5 * (lo + hi)
    probe = _mesh_box_union(bs, float(np.max(hi - lo)) / 2, 1.0)
    area = float(probe.areas.sum())  # exact: lattice faces tile the outer surface
    return Conductor(
        name=name,
        make=lambda h: _mesh_box_union(bs, h, grading),
        center_m=c,
        bound_radius_m=float(np.linalg.norm(hi - lo) / 2),
        area_m2=area,
        params={"kind": "boxes", "boxes": [(b[0].tolist(), b[1].tolist()) for b in bs], "grading": grading},
    )


def box(size_m: Sequence[float], center_m: Sequence[float] = (0, 0, 0), name: str = "box") -> Conductor:
    s = np.asarray(size_m, float)
    c = _check_vec3("center_m", center_m)
    if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError(f"size_m = {size_m!r}: must be 3 finite lengths > 0 [m]")
    return union_of_boxes([(c - s / 2, c + s / 2)], name=name)


def box_and_panel() -> Conductor:
    """The target conductor of docs/model.md §1: a 3 m bus cube centred at the origin O
    and the 3 x 0.2 x 8.5 m panel centred at (0, 1.4, 5.75) m, one conductor, body
    frame B with origin at the bus centre O. The panel is flush with the bus's +y face
    and stands on its top face: the union is an L-shaped prism."""
    bus = ((-1.5, -1.5, -1.5), (1.5, 1.5, 1.5))
    panel = ((-1.5, 1.3, 1.5), (1.5, 1.5, 10.0))
    return union_of_boxes([bus, panel], name="box-and-panel")


# --------------------------------------------------------------------------- spheres
def _cubed_sphere(radius: float, center: np.ndarray, h: float) -> Mesh:
    # Equiangular cube-to-sphere map: each face an m x m lattice in angle.
    m = max(2, math.ceil((math.pi / 2) * radius / h))
    a = np.tan(np.linspace(-math.pi / 4, math.pi / 4, m + 1))
    U, V = np.meshgrid(a, a, indexing="ij")
    verts = []
    tris = []
    offset = 0
    for d in range(3):
        for s in (+1.0, -1.0):
            p = np.empty((m + 1, m + 1, 3))
            e1, e2 = (d + 1) % 3, (d + 2) % 3
            p[..., d] = s
            p[..., e1] = U
            p[..., e2] = V
            p = p.reshape(-1, 3)
            p /= np.linalg.norm(p, axis=1)[:, None]
            verts.append(p)
            i, j = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
            v00 = offset + i * (m + 1) + j
            v10, v11, v01 = v00 + (m + 1), v00 + (m + 2), v00 + 1
            q = np.stack([v00, v10, v11, v01], axis=-1).reshape(-1, 4)  # ccw about +e_d
            if s < 0:
                q = q[:, ::-1]
            tris.append(np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]))
            offset += (m + 1) ** 2
    vs = np.concatenate(verts)
    ts = np.concatenate(tris)
    # Merge the duplicated vertices on the cube edges.
    key = np.round(vs * 1e9).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    vs = vs[first]
    ts = inverse.reshape(-1)[ts]
    return Mesh(center + radius * vs, ts)


def sphere(radius_m: float, center_B_m: Sequence[float] = (0, 0, 0), name: str = "sphere") -> Conductor:
    """A conducting sphere of radius ``radius_m`` centred at ``center_B_m`` [m]."""
    r = _check_positive("radius_m", radius_m)
    c = _check_vec3("center_B_m", center_B_m)
    return Conductor(
        name=name,
        make=lambda h: _cubed_sphere(r, c, h),
        center_m=c,
        bound_radius_m=r,
        area_m2=4 * math.pi * r * r,
        params={"kind": "sphere", "radius_m": r, "center_B_m": c.tolist()},
    )


# ------------------------------------------------------------------------- cylinders
def _cylinder_mesh(radius: float, length: float, center: np.ndarray, h: float, grading: float) -> Mesh:
    # Angular count: a multiple of 2^k so that the cap rings can halve towards the axis.
    n_theta = max(16, 8 * math.ceil(2 * math.pi * radius / h / 8))
    z = _graded(-length / 2, length / 2, h, grading)
    # Cap radii from the rim (clustered at the rim) to the axis.
    rr = _graded(0.0, radius, h, grading, grade_lo=False, grade_hi=True)[::-1]  # R ... 0
    verts: list[np.ndarray] = []
    tris: list[list[int]] = []

    def ring(r: float, zz: float, n: int) -> list[int]:
        th = np.arange(n) * 2 * math.pi / n
        start = sum(v.shape[0] for v in verts)
        verts.append(np.stack([r * np.cos(th), r * np.sin(th), np.full(n, zz)], axis=1))
        return list(range(start, start + n))

    rings = [ring(radius, zz, n_theta) for zz in z]
    for lo, hi in zip(rings[:-1], rings[1:], strict=True):
        for k in range(n_theta):
            a, b = lo[k], lo[(k + 1) % n_theta]
            c, d = hi[(k + 1) % n_theta], hi[k]
            tris += [[a, b, c], [a, c, d]]  # outward: (theta, z) is ccw about +r

    def cap(rim: list[int], zz: float, flip: bool) -> None:
        outer = rim
        for r in rr[1:-1]:
            n_out = len(outer)
            halve = n_out >= 16 and 2 * math.pi * r / n_out < 0.5 * h
            n_in = n_out // 2 if halve else n_out
            inner = ring(r, zz, n_in)
            new: list[list[int]] = []
            if n_in == n_out:
                for k in range(n_out):
                    a, b = outer[k], outer[(k + 1) % n_out]
                    c, d = inner[(k + 1) % n_in], inner[k]
                    new += [[a, b, c], [a, c, d]]
            else:
                for j in range(n_in):
                    f0, f1, f2 = outer[2 * j], outer[2 * j + 1], outer[(2 * j + 2) % n_out]
                    c0, c1 = inner[j], inner[(j + 1) % n_in]
                    new += [[f0, f1, c0], [f1, c1, c0], [f1, f2, c1]]
            for t in new:
                tris.append(t[::-1] if flip else t)
            outer = inner
        centre = sum(v.shape[0] for v in verts)
        verts.append(np.array([[0.0, 0.0, zz]]))
        n_out = len(outer)
        for k in range(n_out):
            t = [outer[k], outer[(k + 1) % n_out], centre]
            tris.append(t[::-1] if flip else t)

    # (outer k, outer k+1, inner) with theta increasing is oriented along +z: right for
    # the top cap, reversed for the bottom one (and opposite to the lateral rim edges).
    cap(rings[0], z[0], flip=True)
    cap(rings[-1], z[-1], flip=False)
    vs = np.concatenate(verts) + center
    return Mesh(vs, np.asarray(tris, dtype=np.int64))


def cylinder(
    radius_m: float,
    length_m: float,
    center_B_m: Sequence[float] = (0, 0, 0),
    name: str = "cylinder",
    grading: float = DEFAULT_GRADING,
) -> Conductor:
    """A closed conducting cylinder (lateral surface and flat end caps), axis along z."""
    r = _check_positive("radius_m", radius_m)
    length = _check_positive("length_m", length_m)
    c = _check_vec3("center_B_m", center_B_m)
    _check_positive("grading", grading)
    return Conductor(
        name=name,
        make=lambda h: _cylinder_mesh(r, length, c, h, grading),
        center_m=c,
        bound_radius_m=math.hypot(r, length / 2),
        area_m2=2 * math.pi * r * length + 2 * math.pi * r * r,
        params={"kind": "cylinder", "radius_m": r, "length_m": length, "center_B_m": c.tolist(), "grading": grading},
    )


# ---------------------------------------------------------------------- user meshes
def check_closed(mesh: Mesh, name: str = "mesh") -> None:
    """Raises ValueError unless every edge is shared by exactly two triangles with
    opposite orientations (a closed, consistently oriented, manifold surface), no
    triangle is degenerate, the enclosed volume is positive, and no two non-adjacent
    triangles intersect."""
    v, t = mesh.vertices, mesh.triangles
    if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(v)):
        raise ValueError(f"{name}.vertices: must be an (n, 3) array of finite numbers [m]")
    if t.ndim != 2 or t.shape[1] != 3 or t.size == 0 or t.min() < 0 or t.max() >= v.shape[0]:
        raise ValueError(f"{name}.triangles: must be an (m, 3) array of vertex indices in [0, {v.shape[0]})")
    areas = mesh.areas
    if np.any(areas <= 1e-14 * max(1.0, float(areas.max()))):
        k = int(np.argmin(areas))
        raise ValueError(f"{name}.triangles[{k}]: degenerate triangle (area {areas[k]:.3g} m^2)")
    directed = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    keys = directed[:, 0] * v.shape[0] + directed[:, 1]
    uniq, counts = np.unique(keys, return_counts=True)
    if np.any(counts > 1):
        e = uniq[counts > 1][0]
        raise ValueError(f"{name}: edge ({e // v.shape[0]}, {e % v.shape[0]}) used twice in the same direction "
                         "(non-manifold or inconsistently oriented)")
    rev = directed[:, 1] * v.shape[0] + directed[:, 0]
    missing = ~np.isin(rev, uniq)
    if np.any(missing):
        a, b = directed[np.argmax(missing)]
        raise ValueError(f"{name}: not closed, edge ({a}, {b}) has no opposite triangle")
    vol = mesh.enclosed_volume()
    if not vol > 0:
        raise ValueError(f"{name}: enclosed volume {vol:.3g} m^3 is not positive (normals point inwards?)")
    _check_self_intersection(mesh, name)


def _check_self_intersection(mesh: Mesh, name: str) -> None:
    """Edge-triangle intersection test between non-adjacent pairs, pre-filtered by
    bounding boxes on a uniform grid. Any crossing surface shows up as an edge of one
    triangle piercing another."""
    v, t = mesh.vertices, mesh.triangles
    tv = v[t]
    lo, hi = tv.min(axis=1), tv.max(axis=1)
    cell = float(np.median(np.linalg.norm(hi - lo, axis=1))) * 2 + 1e-12
    gmin = lo.min(axis=0)
    buckets: dict[tuple[int, int, int], list[int]] = {}
    ilo = np.floor((lo - gmin) / cell).astype(int)
    ihi = np.floor((hi - gmin) / cell).astype(int)
    for k in range(t.shape[0]):
        for a in range(ilo[k, 0], ihi[k, 0] + 1):
            for b in range(ilo[k, 1], ihi[k, 1] + 1):
                for c in range(ilo[k, 2], ihi[k, 2] + 1):
                    buckets.setdefault((a, b, c), []).append(k)
    pairs = set()
    for ks in buckets.values():
        if len(ks) < 2:
            continue
        arr = np.array(ks)
        i, j = np.triu_indices(arr.size, 1)
        for p, q in zip(arr[i], arr[j], strict=True):
            pairs.add((int(p), int(q)))
    if not pairs:
        return
    P = np.array(sorted(pairs))
    P = P[np.all(lo[P[:, 0]] <= hi[P[:, 1]], axis=1) & np.all(lo[P[:, 1]] <= hi[P[:, 0]], axis=1)]
    shared = (t[P[:, 0], :, None] == t[P[:, 1], None, :]).any(axis=(1, 2))
    P = P[~shared]
    if P.size == 0:
        return
    for a, b in ((0, 1), (1, 0)):
        tri, edg = P[:, a], P[:, b]
        A, B, C = tv[tri, 0], tv[tri, 1], tv[tri, 2]
        for e0, e1 in ((0, 1), (1, 2), (2, 0)):
            p0, p1 = tv[edg, e0], tv[edg, e1]
            d = p1 - p0
            e_1, e_2 = B - A, C - A
            pv = np.cross(d, e_2)
            det = np.einsum("ij,ij->i", e_1, pv)
            ok = np.abs(det) > 1e-14
            inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
            s = p0 - A
            u = np.einsum("ij,ij->i", s, pv) * inv
            qv = np.cross(s, e_1)
            w = np.einsum("ij,ij->i", d, qv) * inv
            tt = np.einsum("ij,ij->i", e_2, qv) * inv
            eps = 1e-9
            hit = ok & (u > eps) & (w > eps) & (u + w < 1 - eps) & (tt > eps) & (tt < 1 - eps)
            if np.any(hit):
                k = int(np.argmax(hit))
                raise ValueError(f"{name}: self-intersecting, triangles {tri[k]} and {edg[k]} cross")


def from_mesh(vertices: np.ndarray, triangles: np.ndarray, name: str = "mesh") -> Conductor:
    """A conductor from a user mesh (fixed: refinement levels are not available, so no
    Richardson extrapolation). Checked closed, oriented and not self-intersecting."""
    m = Mesh(np.asarray(vertices, float), np.asarray(triangles, np.int64))
    check_closed(m, name)
    c = 0.5 * (m.vertices.min(axis=0) + m.vertices.max(axis=0))
    return Conductor(
        name=name,
        make=lambda h: m,
        center_m=c,
        bound_radius_m=float(np.linalg.norm(m.vertices - c, axis=1).max()),
        area_m2=float(m.areas.sum()),
        params={"kind": "mesh", "fixed": True},
    )
