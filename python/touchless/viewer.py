# SPDX-License-Identifier: BSD-3-Clause
"""A self-contained 3-D viewer of one run: :func:`write_viewer` writes ONE HTML page that
animates the tumbling target and the servicer, drawn in the Hill frame (docs/model.md §1).

The page needs no network: the data, the style sheet and the drawing code (canvas 2-D
with its own perspective projection, in ``viewer_page.html`` beside this module) are all
inline. It shows

- the target to scale (docs/model.md §1): bus cube 3 m centred at O, panel 3 x 0.2 x 8.5 m
  centred at (0, 1.4, 5.75) m from O, drawn about the CM (the body-frame origin of every
  result) and turned by [HB] = [HN][NB], with [BN] from ``quat_BN`` and [NH] a rotation
  about the orbit normal by n t (H = N at t = 0);
- the servicer, a sphere of the scenario's radius at ``r_H`` (relative to the target CM, in
  H), coloured by the sign of its potential ``phi_S``; its path; the Hill axes, the body
  axes and the direction of the angular momentum H;
- the rotational kinetic energy T(t) (log scale) beside it with a cursor; a time slider,
  play/pause and speed.

Long runs are thinned to at most ``max_frames`` output samples (every k-th sample, the last
one always kept) so that the page stays small; the page says so, and says how far the
target turns between two frames (a fast tumble sampled once a minute looks stroboscopic).

For tests the page records script errors (``window.onerror``, unhandled rejections) in
``<pre id="tl-errors">`` and ``body[data-errors]``, the current frame in
``body[data-frame]``, and the number of drawn pixels of the first frame in
``body[data-drawn]``.
"""

from __future__ import annotations

import html
import json
import math
import os
import tempfile
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .result import Result, load

__all__ = ["DEFAULT_MAX_FRAMES", "viewer_html", "write_viewer"]

#: Default bound on the number of animation frames (about 250 kB of page for a long run).
DEFAULT_MAX_FRAMES = 2000

# Target geometry from the bus centre O [m] (docs/model.md §1; include/touchless/mass.hpp).
_BUS = {"centre_O_m": [0.0, 0.0, 0.0], "size_m": [3.0, 3.0, 3.0]}
_PANEL = {"centre_O_m": [0.0, 1.4, 5.75], "size_m": [3.0, 0.2, 8.5]}


def _frame_indices(n: int, max_frames: int) -> np.ndarray:
    """Every k-th sample index (k the smallest stride giving <= max_frames), last kept."""
    if n <= max_frames:
        return np.arange(n)
    stride = math.ceil((n - 1) / (max_frames - 1))
    idx = np.arange(0, n, stride)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def _rounded(a: np.ndarray, decimals: int) -> list[float]:
    return [float(x) for x in np.round(np.asarray(a, dtype=np.float64).ravel(), decimals)]


def _significant(a: np.ndarray, digits: int) -> list[float]:
    return [float(f"{x:.{digits}g}") for x in np.asarray(a, dtype=np.float64).ravel()]


def _attr(obj: Any, *names: str) -> Any:
    """The first of ``names`` that obj has (today's Python name first, then the C++ name
    with units, which the Python layer may adopt)."""
    for name in names:
        if hasattr(obj, name):
            return getattr(obj, name)
    raise AttributeError(f"{type(obj).__name__} has none of {', '.join(names)}")


#: Result arrays the page needs: key -> names accepted on a Result.
_ARRAYS = {
    "t": ("t", "t_s"),
    "quat_BN": ("quat_BN",),
    "omega_BN_B": ("omega_BN_B",),
    "r_H": ("r_H", "r_H_m"),
    "phi_S": ("phi_S", "phi_S_V"),
    "T": ("T", "T_J"),
}


def _removal_arrays(r: Any) -> dict[str, np.ndarray]:
    """A removal's samples as the page's arrays: the detumble engine's, then the tug engine's
    after the hand-over, written in the page's frames: the tug columns give the target's
    attitude relative to its own Hill frame (q_BH) and the servicer in it (r_H); the page turns
    [BN] into [BH] with [NH] = R3(n t) (H = N at t = 0), so the tug's [BN] is [BH] R3(n t)^T."""
    from . import _core
    from .guidance import dcm_BN

    det = r.detumble
    n = float(det.scenario.mean_motion_rad_s)
    s = r.series
    t_tug = np.asarray(s["t_s"], dtype=float)[1:]  # the first tug sample is the detumble's last
    quat = []
    for k, tt in enumerate(t_tug, start=1):
        C_BH = dcm_BN([s[f"q_BH_{i}"][k] for i in range(4)])
        c, sn = math.cos(n * tt), math.sin(n * tt)
        C_NH = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
        quat.append(_core.quat_from_dcm(C_BH @ C_NH.T))
    tug = {
        "t": t_tug,
        "quat_BN": np.asarray(quat, dtype=float).reshape(-1, 4),
        "omega_BN_B": np.radians(np.stack([s[f"omega_{c}_deg_s"][1:] for c in "xyz"], axis=1)),
        "r_H": np.stack([s[f"r_H_{c}_m"][1:] for c in "xyz"], axis=1),
        "phi_S": np.asarray(s["phi_S_V"], dtype=float)[1:],
        "T": np.asarray(s["T_rot_J"], dtype=float)[1:],
        "phi_T": np.asarray(s["phi_T_V"], dtype=float)[1:],
    }
    det_arrays = {k: np.asarray(_attr(det, *_ARRAYS[k]), dtype=np.float64) for k in _ARRAYS}
    det_arrays["phi_T"] = np.asarray(det.phi_T_achieved, dtype=np.float64)
    out = {k: np.concatenate([det_arrays[k], v]) for k, v in tug.items()}
    # A phase boundary is two tug samples at one time (the end of one phase, the start of the
    # next): the page keeps the later of each such pair.
    keep = np.append(np.diff(out["t"]) > 0, True)
    return {k: v[keep] for k, v in out.items()}


def _page_data(r: Any, max_frames: int, source: str) -> dict[str, Any]:
    from . import _core

    removal = not isinstance(r, Result)
    raw = _removal_arrays(r) if removal else {k: _attr(r, *names) for k, names in _ARRAYS.items()}
    n = len(raw["t"])
    if n == 0:
        raise ValueError(f"{source}: the result has no samples; nothing to show")
    arrays: dict[str, np.ndarray] = {}
    for key, names in _ARRAYS.items():
        a = np.asarray(raw[key], dtype=np.float64)
        if a.shape[0] != n:
            raise ValueError(f"{source}: {names[0]} has {a.shape[0]} rows, t has {n}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{source}: {names[0]} holds non-finite values")
        arrays[key] = a
    phi_T_frames = np.asarray(raw["phi_T"], dtype=np.float64) if removal else None
    if removal:
        name = f"{r.settings.name}: " + " → ".join(p["name"] for p in r.phases)
        completed, error, r = r.status == "completed", (r.message if r.status != "completed" else ""), r.detumble
    else:
        name, completed, error = r.name, bool(r.completed), r.error
    d = r.scenario.to_dict()
    mp = _core.box_and_panel(d["offset_mass"])
    cm = [float(x) for x in np.asarray(_attr(mp, "cm", "cm_B_m"), dtype=np.float64)]
    inertia = np.asarray(_attr(mp, "inertia", "inertia_cm_B"), dtype=np.float64)
    deep_space = d.get("relative_motion") == "fixed-inertial"
    idx = _frame_indices(n, max_frames)
    t = arrays["t"][idx]
    q = arrays["quat_BN"][idx]
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    # Largest attitude change between two frames, in N (the Hill frame adds n dt, negligible).
    if len(idx) > 1:
        dots = np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=1)), 0.0, 1.0)
        max_turn_deg = float(np.degrees(2.0 * np.arccos(dots)).max())
    else:
        max_turn_deg = 0.0
    try:
        radii, pos = _core.msm_model(int(d["control_spheres"]), cm)
        spheres = {"radius_m": _rounded(radii, 6), "position_B_m": _rounded(pos, 6)}
    except (ValueError, TypeError):  # a model the viewer cannot ask for: draw none
        spheres = {"radius_m": [], "position_B_m": []}
    stride = int(idx[1] - idx[0]) if len(idx) > 1 else 1
    extra = {} if phi_T_frames is None else {"phi_T_frames": _significant(phi_T_frames[idx], 4)}
    return {
        **extra,
        "name": name,
        "source": source,
        "completed": completed,
        "error": error,
        "samples": n,
        "frames": len(idx),
        "stride": stride,
        "output_dt_s": 0.0 if removal else float(d.get("output_dt_s", 0.0)),  # 0: phases differ
        "max_turn_deg": round(max_turn_deg, 1),
        "n_rad_s": 0.0 if deep_space else float(d["mean_motion_rad_s"]),
        "frame_name": "N (deep space: fixed inertial offset)" if deep_space else "Hill frame H",
        "servicer_radius_m": float(d["servicer_radius_m"]),
        "phi_T_V": float(d.get("phi_T_V", 0.0)),
        "cm_O_m": cm,
        "inertia_B": _rounded(inertia, 4),
        "bus": _BUS,
        "panel": _PANEL,
        "control_spheres": spheres,
        "t_s": _rounded(t, 3),
        "quat_BN": _rounded(q, 6),
        "r_H_m": _rounded(arrays["r_H"][idx], 4),
        "phi_S_V": _significant(arrays["phi_S"][idx], 4),
        "T_J": _significant(arrays["T"][idx], 6),
        "omega_BN_B": _significant(arrays["omega_BN_B"][idx], 6),
    }


def viewer_html(result: Any, max_frames: int = DEFAULT_MAX_FRAMES, source: str = "") -> str:
    """The viewer page of ``result`` as a string (see :func:`write_viewer`): a
    :class:`touchless.Result`, or a removal's TugResult (touchless.tractor.mission with a
    detumble phase: the detumble and the tug phases on one time line)."""
    from .tractor import TugResult

    if isinstance(result, TugResult):
        if result.detumble is None:
            raise TypeError("result: a TugResult without a detumble phase (the viewer draws a removal, not a bare tug)")
        source = source or result.settings.name
    elif not isinstance(result, Result):
        raise TypeError(f"result: expected a touchless.Result or a removal's TugResult, got {type(result).__name__}")
    if isinstance(max_frames, bool) or not isinstance(max_frames, int | np.integer):
        raise TypeError(f"max_frames: expected an integer, got {type(max_frames).__name__} {max_frames!r}")
    if max_frames < 2:
        raise ValueError(f"max_frames = {max_frames}: must be >= 2")
    data = _page_data(result, int(max_frames), source or getattr(result, "name", ""))
    # JSON inside <script>: "</" must not close the element.
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    title = html.escape(f"touchless view: {data['name']}")
    template = resources.files(__package__ or "touchless").joinpath("viewer_page.html").read_text(encoding="utf-8")
    return template.replace("@@TITLE@@", title).replace("@@DATA@@", payload)


def write_viewer(
    result_or_path: Result | str | os.PathLike[str],
    out_html: str | os.PathLike[str] | None = None,
    max_frames: int = DEFAULT_MAX_FRAMES,
) -> Path:
    """Writes the self-contained viewer page of a result and returns its path.

    result_or_path: a :class:`touchless.Result` or the path of a result file (read with
    :func:`touchless.load`). out_html: the page to write; default the result file with the
    suffix ``.html`` (required when a Result is given). max_frames (>= 2): runs with more
    output samples are thinned to every k-th sample. The page is written atomically
    (temporary file, then rename).
    """
    from .tractor import TugResult

    if isinstance(result_or_path, Result | TugResult):
        r = result_or_path
        source = r.name if isinstance(r, Result) else r.settings.name
        if out_html is None:
            raise ValueError("out_html: required when a Result (not a file) is given")
    elif isinstance(result_or_path, str | os.PathLike):
        path = Path(result_or_path)
        r = load(path)
        source = path.name
        if out_html is None:
            out_html = path.with_suffix(".html")
    else:
        raise TypeError(f"result_or_path: expected a touchless.Result or a path, got {type(result_or_path).__name__}")
    page = viewer_html(r, max_frames=max_frames, source=source)
    out = Path(out_html)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(page)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; a page is for reading
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out
