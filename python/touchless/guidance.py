# SPDX-License-Identifier: BSD-3-Clause
"""Guidance beyond the paper (docs/model.md §10): the reach map, the torque authority about
the principal axes and the per-state bound.

- :func:`reach_map` - the energy rate the potential law can extract on average, from the
  control model, as a function of the servicer's direction (in N) and distance, for a given
  spin state: the torque-free motion over ``window_s`` carries the body under a servicer held
  at each direction, and the greedy sign (eq 11) is taken at every instant.
- :func:`axis_authority` - the largest and the median switchable torque
  phi_max |phi_T| |e_i . L_ST| about each principal axis e_i, over directions at a distance.

The guidances that re-plan on the current spin state are scenario fields, run by the
engine's own event loop (guidance.hpp), so that nothing restarts at a re-plan and the Result
is a whole one: ``Scenario.guidance = "hold"`` (held by thrust at the direction of the
largest reach, docs/model.md §10.5) and ``"replan"`` (natural orbits of the largest mean
reach, re-targeted by one passively safe impulse every replan_h, §10.4).

The control model's torque about the CM is what the maps use: they say what the controller
can do with what it believes, not what the truth would do.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _core
from ._core import Scenario

__all__ = [
    "axis_authority",
    "control_interaction",
    "dcm_BN",
    "dynamic_inertia_ratio",
    "minor_axis_part",
    "reach_map",
]


def dcm_BN(q: Any) -> np.ndarray:
    """[BN] from Euler parameters beta_BN (scalar first), as the engine's dcm_BN (attitude.hpp)."""
    b0, b1, b2, b3 = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [b0 * b0 + b1 * b1 - b2 * b2 - b3 * b3, 2 * (b1 * b2 + b0 * b3), 2 * (b1 * b3 - b0 * b2)],
            [2 * (b1 * b2 - b0 * b3), b0 * b0 - b1 * b1 + b2 * b2 - b3 * b3, 2 * (b2 * b3 + b0 * b1)],
            [2 * (b1 * b3 + b0 * b2), 2 * (b2 * b3 - b0 * b1), b0 * b0 - b1 * b1 - b2 * b2 + b3 * b3],
        ]
    )


def control_interaction(s: Scenario) -> _core.MsmInteraction:
    """The controller's MSM model of scenario s about the CM it believes in (one servicer sphere)."""
    cm = np.asarray(s.believed_cm_B_m if s.believed_cm_B_m is not None else s.mass_properties().cm_B_m, dtype=float)
    if s.control_model is not None:
        m = s.control_model
        radii = np.asarray(m["radius_m"], dtype=float)
        pos = np.asarray(m["position_O_m"], dtype=float) - cm
    else:
        if s.target != "box-and-panel":
            raise ValueError(f"target = {s.target!r}: give control_model for the reach map of this target")
        radii, pos = _core.msm_model(int(s.control_spheres), cm)
    return _core.MsmInteraction(np.asarray(radii), np.asarray(pos), float(s.servicer_radius_m), float(s.k_c))


def _torque_free(s: Scenario, quat_BN: Any, omega_BN_B: Any, window_s: float, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Attitudes and rates of the torque-free motion from (quat, omega) over window_s (the engine, potentials off)."""
    from .scenarios import scenario

    dt = window_s / samples
    r = _core.simulate(
        scenario(
            s,
            potentials_on=False,
            hours=window_s / 3600.0,
            output_dt_s=dt,
            quat0_BN=[float(x) for x in quat_BN],
            omega0_BN_B_rad_s=[float(x) for x in omega_BN_B],
            r0_H_m=None,
            v0_H_m_s=None,
            orbit="lead-follower",
        )
    )
    return np.asarray(r.quat_BN)[:samples], np.asarray(r.omega_BN_B)[:samples]


def reach_map(
    s: Scenario,
    directions_N: Any,
    distances_m: Any,
    quat_BN: Any = None,
    omega_BN_B: Any = None,
    *,
    window_s: float = 1800.0,
    samples: int = 90,
) -> np.ndarray:
    """[W] mean energy rate the paper's greedy sign extracts (positive: T falls), shape
    (len(distances_m), len(directions_N)): the servicer held at d u_N (u_N a row of
    directions_N, unit vectors in N, d in distances_m [m]) while the target turns torque-free
    from (quat_BN, omega_BN_B) (default: the scenario's initial state) over window_s, sampled
    ``samples`` times. At each instant the rate is -omega . (phi_max^2 L_SS + phi_T^2 L_TT)
    + phi_max |phi_T| |omega . L_ST| with the control model (docs/model.md §10.1)."""
    dirs = np.atleast_2d(np.asarray(directions_N, dtype=float))
    if dirs.shape[1] != 3 or not np.all(np.isfinite(dirs)):
        raise ValueError(f"directions_N: expected finite (k, 3) unit vectors, got shape {dirs.shape}")
    dirs = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    dists = np.atleast_1d(np.asarray(distances_m, dtype=float))
    if not np.all(np.isfinite(dists)) or np.any(dists <= 0):
        raise ValueError(f"distances_m = {dists.tolist()}: must be positive and finite")
    q0 = s.quat0_BN if quat_BN is None else quat_BN
    w0 = s.omega0_BN_B_rad_s if omega_BN_B is None else omega_BN_B
    if not (window_s > 0 and math.isfinite(window_s)):
        raise ValueError(f"window_s = {window_s!r}: must be positive")
    if samples < 1:
        raise ValueError(f"samples = {samples!r}: must be >= 1")
    quats, omegas = _torque_free(s, q0, w0, window_s, samples)
    it = control_interaction(s)  # the loops are the engine's (include/touchless/reach.hpp), without the GIL
    return np.asarray(it.reach_map(quats, omegas, dirs, dists, float(s.phi_max_V), float(s.phi_T_V)))


def axis_authority(s: Scenario, distance_m: float, directions: int = 400) -> dict[str, Any]:
    """Switchable torque phi_max |phi_T| |e_i . L_ST| [N m] about each principal axis e_i
    (ascending moments) of the control model, over ``directions`` servicer directions in B
    at distance_m: its maximum and median, with the principal moments and axes."""
    from .studies._common import fibonacci_sphere

    inertia = np.asarray(s.mass_properties().inertia_cm_B_kg_m2, dtype=float)
    lam, V = np.linalg.eigh(inertia)
    it = control_interaction(s)
    phi_S, phi_T = float(s.phi_max_V), float(s.phi_T_V)
    L = np.array([it.evaluate(distance_m * u, phi_S, phi_T).L_ST for u in fibonacci_sphere(directions)])
    about = np.abs(L @ V) * phi_S * abs(phi_T)
    return {
        "distance_m": float(distance_m),
        "principal_kg_m2": lam.tolist(),
        "axes_B": V.T.tolist(),
        "max_N_m": about.max(axis=0).tolist(),
        "median_N_m": np.median(about, axis=0).tolist(),
    }


# --- The orbit planner -----------------------------------------------------------------


def minor_axis_part(s: Scenario, omega_BN_B: Any) -> np.ndarray:
    """[rad/s] The component of a rate along the minor principal axis (the stalled spin)."""
    inertia = np.asarray(s.mass_properties().inertia_cm_B_kg_m2, dtype=float)
    e1 = np.linalg.eigh(inertia)[1][:, 0]
    w = np.asarray(omega_BN_B, dtype=float)
    return np.asarray((w @ e1) * e1)


def dynamic_inertia_ratio(s: Scenario, omega_BN_B: Any) -> float:
    """I_d / I_min = |H|^2 / (2 T I_min) of a rate: 1 for a pure minor-axis spin."""
    inertia = np.asarray(s.mass_properties().inertia_cm_B_kg_m2, dtype=float)
    w = np.asarray(omega_BN_B, dtype=float)
    H = inertia @ w
    two_T = float(w @ H)
    return float(H @ H / two_T / np.linalg.eigvalsh(inertia)[0]) if two_T > 0 else math.nan


# --- The per-state bound (docs/model.md §10.7) -------------------------------------------


def truth_interaction(s: Scenario) -> _core.MsmInteraction:
    """The truth's MSM model of scenario s about the true CM (one servicer sphere): the model
    the bound's torque authority is taken from. Explicit truth models and Table 3's 1-3
    spheres; other truths (generated, tabulated, a polarisable servicer) raise ValueError."""
    cm = np.asarray(s.mass_properties().cm_B_m, dtype=float)
    if int(s.servicer_spheres) != 1:
        raise ValueError(f"servicer_spheres = {s.servicer_spheres!r}: the bound needs the one-sphere servicer")
    if str(s.truth_table):
        raise ValueError(f"truth_table = {s.truth_table!r}: the bound needs an MSM truth")
    if s.truth_model is not None:
        radii = np.asarray(s.truth_model["radius_m"], dtype=float)
        pos = np.asarray(s.truth_model["position_O_m"], dtype=float) - cm
    elif s.target == "box-and-panel" and int(s.truth_spheres) <= 3:
        radii, pos = _core.msm_model(int(s.truth_spheres), cm)
    else:
        raise ValueError(f"truth_spheres = {s.truth_spheres!r}: the bound needs Table 3's model or truth_model")
    return _core.MsmInteraction(np.asarray(radii), np.asarray(pos), float(s.servicer_radius_m), float(s.k_c))


def torque_authority(s: Scenario, *, directions: int = 4000, radii: Sequence[float] = (1.0, 1.02, 1.05, 1.1, 1.2,
                                                                                          1.4, 1.7, 2.0, 3.0),
                     margin: float = 1.05) -> float:
    """[N m] An upper bound on |L_T|, the truth's torque on the target about its CM, for any
    servicer position at or beyond the keep-out distance d_k and any servicer potential
    |phi_S| <= phi_max (the target at phi_T_V): the largest |L_T| on ``directions`` Fibonacci
    directions in B at the distances radii x d_k and at phi_S = +-phi_max (|L| is convex in
    phi_S, so its maximum is at an end), times ``margin`` for the gaps of the grid. The
    torque falls with distance (checked: the largest value must lie well inside the radii)."""
    from .studies._common import fibonacci_sphere

    it = truth_interaction(s)
    d_k = float(s.keep_out_distance_m())
    phi_S, phi_T = float(s.phi_max_V), float(s.phi_T_V)
    grid = fibonacci_sphere(directions)
    best = np.zeros(len(radii))
    for a, f in enumerate(radii):
        for u in grid:
            e = it.evaluate(f * d_k * u, phi_S, phi_T)
            best[a] = max(best[a], float(np.linalg.norm(e.torque(phi_S, phi_T))),
                          float(np.linalg.norm(e.torque(-phi_S, phi_T))))
    if not best[-1] < 0.5 * best.max():
        raise ValueError(f"radii = {list(radii)}: the torque does not fall off within them ({best.tolist()})")
    return margin * float(best.max())


def detumble_time_bound_h(s: Scenario, omega_BN_B: Any, L_max_N_m: float, level: float = 1e-2) -> float:
    """[h] A lower bound on the time any guidance needs to bring T/T0 to ``level`` from the
    rate omega_BN_B [rad/s] (B) with torques |L| <= L_max_N_m (:func:`torque_authority`):
    d|H|/dt >= -|L| and |H| <= sqrt(2 T I_max) give t >= (|H0| - sqrt(2 level T0 I_max)) / L_max;
    dT/dt = omega . L >= -sqrt(2 T / I_min) |L| gives t >= (1 - sqrt(level)) sqrt(2 I_min T0) / L_max.
    The larger of the two (both hold for every run)."""
    if not (0 < level < 1):
        raise ValueError(f"level = {level!r}: must be in (0, 1)")
    if not (L_max_N_m > 0 and math.isfinite(L_max_N_m)):
        raise ValueError(f"L_max_N_m = {L_max_N_m!r}: must be positive and finite")
    inertia = np.asarray(s.mass_properties().inertia_cm_B_kg_m2, dtype=float)
    lam = np.linalg.eigvalsh(inertia)
    w = np.asarray(omega_BN_B, dtype=float)
    H0 = float(np.linalg.norm(inertia @ w))
    T0 = 0.5 * float(w @ inertia @ w)
    t_H = (H0 - math.sqrt(2 * level * T0 * lam[2])) / L_max_N_m
    t_T = (1 - math.sqrt(level)) * math.sqrt(2 * lam[0] * T0) / L_max_N_m
    return max(t_H, t_T) / 3600.0
