# SPDX-License-Identifier: BSD-3-Clause
"""Guidance beyond the paper (docs/model.md §10): the reach map, the torque authority about
the principal axes, a relative-orbit planner on the current spin state, and the re-planned
run that flies it.

- :func:`reach_map` - the energy rate the potential law can extract on average, from the
  control model, as a function of the servicer's direction (in N) and distance, for a given
  spin state: the torque-free motion over ``window_s`` carries the body under a servicer held
  at each direction, and the greedy sign (eq 11) is taken at every instant.
- :func:`axis_authority` - the largest and the median switchable torque
  phi_max |phi_T| |e_i . L_ST| about each principal axis e_i, over directions at a distance.
- :func:`plan_orbit` - the natural CW orbit (LROE, no drift) that maximises the mean reach
  over one orbit, with every sampled |r| at or above the approach distance.
- :func:`plan_impulse` - the natural orbit through the servicer's position, one impulse
  away, with the largest mean reach among those that never enter the keep-out.
- :func:`replanned_run` - a run in segments, each starting where the previous one ended
  (Scenario.r0_H_m, v0_H_m_s): the servicer moved between natural orbits by impulses or by
  the LROE feedback. Delta-V, switches and the smallest separation are summed over the segments.

The held guidance (the servicer held by thrust at the direction of the largest reach, the
guidance that detumbles every tumble of the study, docs/model.md §10.5) is not here: it is
``Scenario.guidance = "hold"``, re-planned by the engine's own event loop (guidance.hpp), so
that nothing restarts at a re-plan and its Result is a whole one.

The control model's torque about the CM is what the maps use: they say what the controller
can do with what it believes, not what the truth would do.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _core
from ._core import Scenario

__all__ = [
    "Plan",
    "ReplannedResult",
    "axis_authority",
    "control_interaction",
    "dcm_BN",
    "dynamic_inertia_ratio",
    "minor_axis_part",
    "plan_orbit",
    "reach_map",
    "replanned_run",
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


def _quat_from_dcm(C: np.ndarray) -> np.ndarray:
    """Euler parameters (scalar first, b0 >= 0) of a DCM: the engine's (attitude.hpp)."""
    return np.asarray(_core.quat_from_dcm(np.asarray(C, dtype=float)))


def _dcm_NH(nt: float) -> np.ndarray:
    """[NH] at Hill angle n t (control.hpp dcm_NH): columns o_r, o_theta, o_h in N."""
    c, s = math.cos(nt), math.sin(nt)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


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


def _cw_matrices(n: float, t: np.ndarray) -> np.ndarray:
    """(k, 3, 6) maps from LROE X = [A1, A2, x_off, y_off, B1, B2] to r_H at times t (eq 12)."""
    c, s = np.cos(n * t), np.sin(n * t)
    M = np.zeros((t.size, 3, 6))
    M[:, 0, 0], M[:, 0, 1], M[:, 0, 2] = c, -s, 1.0
    M[:, 1, 0], M[:, 1, 1], M[:, 1, 2], M[:, 1, 3] = -2 * s, -2 * c, -1.5 * n * t, 1.0
    M[:, 2, 4], M[:, 2, 5] = c, -s
    return M


@dataclass
class Plan:
    """A planned orbit: X_r [m] (LROE), its mean reach [W] and the separations it keeps."""

    X_r_m: np.ndarray
    mean_reach_W: float
    min_separation_m: float
    max_separation_m: float
    candidates: int
    alternatives: list[np.ndarray] = field(default_factory=list)
    transfer_min_separation_m: float = math.nan  #: [m] on the checked transfer (replanned_run)
    dv_m_s: float = 0.0  #: [m/s] the impulse onto the orbit (plan_impulse)
    v_new_H_m_s: np.ndarray | None = None  #: [m/s] the velocity after the impulse (plan_impulse)


class _OrbitObjective:
    """Mean reach over one orbit of a batch of LROE sets, from a reach map on a Fibonacci grid
    of directions in N at distances d0 * (1, 1.5, 2.25, 3.375): linear in log distance between
    them (nearest direction), below d0 the d0 value, beyond the last falling as 1/d^4."""

    FACTORS = (1.0, 1.5, 2.25, 3.375)

    def __init__(self, s: Scenario, quat_BN: Any, omega_BN_B: Any, d0: float, directions: int, samples: int,
                 window_s: float = 1800.0, map_samples: int = 60) -> None:
        from .studies._common import fibonacci_sphere

        self.grid = fibonacci_sphere(directions)
        self.d0 = d0
        self.R = reach_map(s, self.grid, d0 * np.asarray(self.FACTORS), quat_BN, omega_BN_B, window_s=window_s,
                           samples=map_samples)
        n = float(s.mean_motion_rad_s)
        t = np.arange(samples) * (2 * math.pi / n) / samples
        self.M = _cw_matrices(n, t)
        self.NH = np.stack([_dcm_NH(n * ti) for ti in t])

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(mean reach [W], min |r| [m], max |r| [m]) of each row of X (c, 6)."""
        r = np.einsum("kij,cj->cki", self.M, X)  # (c, k, 3) in H
        d = np.linalg.norm(r, axis=2)
        u_N = np.einsum("kij,ckj->cki", self.NH, r) / np.maximum(d, 1e-300)[:, :, None]
        j = np.argmax(u_N @ self.grid.T, axis=2)  # nearest grid direction, (c, k)
        last = len(self.FACTORS) - 1
        x = np.log(np.maximum(d, self.d0) / self.d0) / math.log(1.5)
        lo = np.floor(np.minimum(x, last - 1e-9)).astype(int)
        f = np.minimum(x - lo, 1.0)
        val = (1 - f) * self.R[lo, j] + f * self.R[lo + 1, j]
        far = x > last
        if far.any():
            d_last = self.d0 * self.FACTORS[-1]
            val = np.where(far, self.R[last, j] * (d_last / np.maximum(d, d_last)) ** 4, val)
        return val.mean(axis=1), d.min(axis=1), d.max(axis=1)


def plan_orbit(
    s: Scenario,
    quat_BN: Any = None,
    omega_BN_B: Any = None,
    *,
    approach_m: float | None = None,
    directions: int = 160,
    candidates: int = 4000,
    seed: int = 0,
    samples: int = 72,
    alternatives: int = 6,
) -> Plan:
    """The drift-free natural CW orbit (x_off = 0) whose mean reach over one orbit is largest,
    scaled so that its smallest sampled |r| is approach_m (default: 1.02 times the keep-out
    distance): random LROE directions, then a shrinking local search around the best. The
    reach map (:class:`_OrbitObjective`) is on ``directions`` Fibonacci directions in N; the
    H frame of the plan is N at t = 0 (a segment of :func:`replanned_run`).

    alternatives: how many of the best random candidates are kept in Plan.alternatives, for
    a transfer that would come too close."""
    d0 = float(approach_m if approach_m is not None else 1.02 * s.keep_out_distance_m())
    if not (d0 >= s.keep_out_distance_m() and math.isfinite(d0)):
        raise ValueError(f"approach_m = {d0!r}: must be finite and >= the keep-out distance {s.keep_out_distance_m()}")
    obj = _OrbitObjective(s, quat_BN, omega_BN_B, d0, directions, samples)
    rng = np.random.default_rng(seed)
    free = [0, 1, 3, 4, 5]  # x_off = 0: no along-track drift

    def objective(U: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        X = np.zeros((U.shape[0], 6))
        X[:, free] = U
        _, dmin, _ = obj(X)
        X *= (d0 / dmin)[:, None]
        J, dmin, dmax = obj(X)
        return J, X, np.column_stack([dmin, dmax])

    U = rng.normal(size=(candidates, 5))
    J, X, _ = objective(U)
    best = int(np.argmax(J))
    u, Jb = U[best].copy(), float(J[best])
    step = 0.3
    for _ in range(40):
        trial = u + step * np.linalg.norm(u) * rng.normal(size=(64, 5))
        Jt, _, _ = objective(trial)
        k = int(np.argmax(Jt))
        if Jt[k] > Jb:
            u, Jb = trial[k].copy(), float(Jt[k])
        else:
            step *= 0.7
    J1, X1, d1 = objective(u[None, :])
    # Alternatives for a transfer that is not safe: the best distinct random candidates.
    order = np.argsort(-J)
    alts = [X[i] for i in order[: 4 * alternatives] if J[i] > 0][::4][:alternatives]
    return Plan(X1[0], float(J1[0]), float(d1[0, 0]), float(d1[0, 1]), candidates + 40 * 64, alts)


def plan_impulse(
    s: Scenario,
    quat_BN: Any,
    omega_BN_B: Any,
    r_H_m: Any,
    v_H_m_s: Any,
    *,
    directions: int = 120,
    candidates: int = 3000,
    seed: int = 0,
    samples: int = 144,
    margin: float = 1.01,
) -> Plan:
    """The natural, drift-free CW orbit through the servicer's position r_H_m now that has the
    largest mean reach and keeps |r| >= margin x the keep-out distance over its whole orbit
    (sampled ``samples`` times): reached by one impulse, Plan.dv_m_s = |v_new - v_H_m_s|. Every
    orbit flown is then passively safe: without further impulses it never enters the keep-out.
    The candidates are the velocities (v_x, -2 n x, v_z) (v_y fixed by x_off = 0) and the
    current orbit's with its drift removed; the current one is kept unless a candidate is better."""
    n = float(s.mean_motion_rad_s)
    r = np.asarray(r_H_m, dtype=float)
    v = np.asarray(v_H_m_s, dtype=float)
    keep = margin * s.keep_out_distance_m()
    if not (np.linalg.norm(r) >= s.keep_out_distance_m()):
        raise ValueError(f"r_H_m = {r.tolist()}: inside the keep-out distance {s.keep_out_distance_m()} m")
    obj = _OrbitObjective(s, quat_BN, omega_BN_B, s.keep_out_distance_m(), directions, samples, map_samples=45)
    rng = np.random.default_rng(seed)
    scale = n * max(float(np.linalg.norm(r)), keep) * 2.0
    V = np.column_stack([rng.uniform(-scale, scale, candidates), np.full(candidates, -2 * n * r[0]),
                         rng.uniform(-scale, scale, candidates)])
    V = np.vstack([[v[0], -2 * n * r[0], v[2]], V])  # first: the current orbit without its drift
    X = np.array([_lroe_at_zero(r, vi, n) for vi in V])
    J, dmin, dmax = obj(X)
    ok = dmin >= keep
    if not ok.any():  # not even the current orbit: keep it (the feedback holds it) and say so
        X0 = _lroe_at_zero(r, v, n)
        return Plan(X0, -math.inf, float(dmin[0]), float(dmax[0]), len(V), dv_m_s=0.0)
    Jm = np.where(ok, J, -np.inf)
    k = int(np.argmax(Jm))
    # A local refinement around the best velocity.
    best_v, best_J = V[k].copy(), float(Jm[k])
    step = 0.2 * scale
    for _ in range(25):
        trial = best_v + np.column_stack([rng.normal(0, step, 48), np.zeros(48), rng.normal(0, step, 48)])
        Xt = np.array([_lroe_at_zero(r, vi, n) for vi in trial])
        Jt, dt_min, _ = obj(Xt)
        Jt = np.where(dt_min >= keep, Jt, -np.inf)
        i = int(np.argmax(Jt))
        if Jt[i] > best_J:
            best_v, best_J = trial[i].copy(), float(Jt[i])
        else:
            step *= 0.7
    Xb = _lroe_at_zero(r, best_v, n)
    Jb, db_min, db_max = obj(Xb[None, :])
    return Plan(Xb, float(Jb[0]), float(db_min[0]), float(db_max[0]), len(V) + 25 * 48,
                dv_m_s=float(np.linalg.norm(best_v - v)), v_new_H_m_s=best_v)


# --- The re-planned run ----------------------------------------------------------------


def _safe_transfer(s: Scenario, plan: Plan, r0: Any, v0: Any, q: Any, w: Any, seg_s: float) -> np.ndarray | None:
    """The first of the plan and its alternatives whose transfer from (r0, v0), flown by the
    LROE feedback over the segment, keeps |r| >= keep_out_m at every output sample (10 s);
    else None (no safe plan). The check
    runs the engine with the potentials off: with the control model as the truth the
    feed-forward cancels the electrostatic acceleration, so the path is the same."""
    from .scenarios import scenario

    for X in (plan.X_r_m, *plan.alternatives):
        try:
            chk = _core.simulate(
                scenario(
                    s,
                    potentials_on=False,
                    orbit="custom",
                    X_r_m=[float(x) for x in X],
                    hours=seg_s / 3600.0,
                    output_dt_s=10.0,
                    quat0_BN=[float(x) for x in q],
                    omega0_BN_B_rad_s=[float(x) for x in w],
                    r0_H_m=[float(x) for x in r0],
                    v0_H_m_s=[float(x) for x in v0],
                )
            )
        except (ValueError, _core.SimulationError):
            continue
        sep = float(chk.stats["min_separation_m"])
        if sep >= s.keep_out_distance_m():
            plan.transfer_min_separation_m = sep
            return np.asarray(X, dtype=float)
    return None


@dataclass
class ReplannedResult:
    """A run of :func:`replanned_run`: the histories joined over the segments (t [s] from the
    start, T [J], omega_BN_B [rad/s] in B, r_H [m] in the Hill frame of each segment, dV
    [m/s] summed), the plans and the totals."""

    t: np.ndarray
    T: np.ndarray
    omega_BN_B: np.ndarray
    r_H: np.ndarray
    dV: np.ndarray
    plans: list[Plan] = field(default_factory=list)
    plan_times_h: list[float] = field(default_factory=list)  #: [h] when each plan was adopted
    switches: int = 0
    impulse_dv_m_s: float = 0.0  #: [m/s] of the Delta-V, the impulses of the plans
    min_separation_m: float = math.inf
    wall_s: float = 0.0
    completed: bool = True
    error: str = ""
    scenario: Scenario | None = None

    @property
    def hours(self) -> np.ndarray:
        return self.t / 3600.0

    @property
    def stats(self) -> dict[str, Any]:
        """The totals under the names of Result.stats."""
        return {"switches": self.switches, "min_separation_m": self.min_separation_m, "wall_s": self.wall_s}


def _lroe_at_zero(r: np.ndarray, v: np.ndarray, n: float) -> np.ndarray:
    """LROE at t = 0 of (r_H [m], v_H [m/s]) (orbit.hpp rv_to_lroe with c = 1, s = 0)."""
    xo = 4 * r[0] + 2 * v[1] / n
    A1, A2 = r[0] - xo, -v[0] / n
    return np.array([A1, A2, xo, r[1] + 2 * A2, r[2], -v[2] / n])


def _shift_lroe(X: np.ndarray, n: float, tau: float) -> np.ndarray:
    """The LROE, in a frame whose t = 0 is tau, of the natural orbit X (eq 12 at tau)."""
    A1, A2, xo, yo, B1, B2 = X
    c, s_ = math.cos(n * tau), math.sin(n * tau)
    r = np.array([A1 * c - A2 * s_ + xo, -2 * A1 * s_ - 2 * A2 * c - 1.5 * n * tau * xo + yo, B1 * c - B2 * s_])
    v = np.array([-n * A1 * s_ - n * A2 * c, -2 * n * A1 * c + 2 * n * A2 * s_ - 1.5 * n * xo, -n * B1 * s_ - n * B2 * c])
    return _lroe_at_zero(r, v, n)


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


def replanned_run(
    s: Scenario,
    *,
    replan_h: float = 24.0,
    approach_m: float | Sequence[float] | None = None,
    when: str = "always",
    transfer: str = "impulse",
    segment_h: float = 12.0,
    stall_ratio: float = 1.1,
    seed: int = 0,
    progress: Callable[[float, float], Any] | None = None,
) -> ReplannedResult:
    """Runs s in segments; each starts where the previous one ended (r0_H_m, v0_H_m_s), in
    the Hill frame at its start as its inertial frame (the dynamics are invariant under that
    rotation on a circular orbit; the attitude is carried over as [B N'] = [B N] [N H](n tau)).

    when = 'always': every replan_h hours :func:`plan_orbit` on the current state chooses X_r.
    when = 'stall': the scenario's own orbit (the paper's guidance) is flown, in segments of
    segment_h hours, until the state is a minor-axis spin (I_d / I_min <= stall_ratio); then,
    and every replan_h hours after, the orbit is planned on the current state.
    transfer = 'impulse' (default): each plan after the first is :func:`plan_impulse`, one
    impulse onto a natural orbit through the servicer's position that never enters the
    keep-out (passively safe; the impulse is added to the Delta-V). transfer = 'feedback':
    :func:`plan_orbit` at approach_m (one distance, or several to try: the best mean reach
    whose transfer is safe wins), flown by the LROE feedback and checked first with the engine
    over the next 48 h (potentials off: the same path when the control model is the truth); a
    plan none of whose candidates is safe keeps the orbit. The paper's LROE feedback moves
    between orbits slowly and with in-plane excursions (docs/model.md §10.4). The held
    guidance is Scenario.guidance = 'hold' (the engine re-plans it), not a transfer here."""
    import time

    from .scenarios import scenario

    for name, v in (("replan_h", replan_h), ("segment_h", segment_h)):
        if not (isinstance(v, int | float) and v > 0 and math.isfinite(v)):
            raise ValueError(f"{name} = {v!r}: must be positive and finite")
    if when not in ("always", "stall"):
        raise ValueError(f"when = {when!r}: 'always' or 'stall'")
    if transfer == "hold":
        raise ValueError("transfer = 'hold': the held guidance is a scenario field now, "
                         "touchless.scenario(..., guidance='hold'), re-planned by the engine's event loop")
    if transfer not in ("impulse", "feedback"):
        raise ValueError(f"transfer = {transfer!r}: 'impulse' or 'feedback'")
    if not (stall_ratio >= 1 and math.isfinite(stall_ratio)):
        raise ValueError(f"stall_ratio = {stall_ratio!r}: must be >= 1")
    if s.relative_motion != "orbit":
        raise ValueError(f"relative_motion = {s.relative_motion!r}: the re-planned run needs 'orbit'")
    if s.guidance != "orbit":
        raise ValueError(f"guidance = {s.guidance!r}: the re-planned run flies natural orbits ('orbit')")
    approaches: list[float | None] = (
        [None] if approach_m is None else [float(approach_m)] if isinstance(approach_m, int | float) else
        [float(a) for a in approach_m]
    )
    t0 = time.perf_counter()
    total_s = float(s.hours) * 3600.0
    n = float(s.mean_motion_rad_s)
    q = np.asarray(s.quat0_BN, dtype=float)
    w = np.asarray(s.omega0_BN_B_rad_s, dtype=float)
    r0 = v0 = None
    X_ref: np.ndarray | None = None  # the reference in the current segment's frame
    last_plan_s = -math.inf
    t_done, dv_done = 0.0, 0.0
    out = ReplannedResult(np.zeros(0), np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), scenario=s)
    ts, Ts, ws, rs, dvs = [], [], [], [], []
    k = 0
    while t_done < total_s * (1 - 1e-12):
        stalled = dynamic_inertia_ratio(s, w) <= stall_ratio
        due = t_done - last_plan_s >= replan_h * 3600.0 * (1 - 1e-9)
        plan_now = due and (when == "always" or stalled)
        seg_s = min((replan_h if when == "always" else segment_h) * 3600.0, total_s - t_done)
        if plan_now and transfer == "impulse" and r0 is not None:
            plan = plan_impulse(s, q, w, r0, v0, seed=seed + k)
            if plan.v_new_H_m_s is not None:  # an impulse onto a better, passively safe orbit
                v0 = plan.v_new_H_m_s
                dv_done += plan.dv_m_s
                out.impulse_dv_m_s += plan.dv_m_s
                X_ref = plan.X_r_m
                out.plans.append(plan)
                out.plan_times_h.append(t_done / 3600.0)
        elif plan_now:
            best: Plan | None = None
            for a in approaches:
                plan = plan_orbit(s, q, w, approach_m=a, seed=seed + k)
                X_ok = plan.X_r_m if r0 is None else _safe_transfer(s, plan, r0, v0, q, w, 48 * 3600.0)
                if X_ok is not None and (best is None or plan.mean_reach_W > best.mean_reach_W):
                    plan.X_r_m = X_ok
                    best = plan
            if best is not None:
                out.plans.append(best)
                X_ref = best.X_r_m
                out.plan_times_h.append(t_done / 3600.0)
            last_plan_s = t_done
        overrides: dict[str, Any] = {
            "hours": seg_s / 3600.0,
            "quat0_BN": q.tolist(),
            "omega0_BN_B_rad_s": w.tolist(),
            "r0_H_m": None if r0 is None else r0.tolist(),
            "v0_H_m_s": None if v0 is None else v0.tolist(),
        }
        if X_ref is not None:
            overrides.update(orbit="custom", X_r_m=X_ref.tolist())
        try:
            seg = scenario(s, **overrides)
        except ValueError as e:  # e.g. the servicer ended a segment inside the contact distance
            out.completed, out.error = False, f"segment {k} at t = {t_done:.0f} s: {e}"
            break
        try:
            r = _core.simulate(seg)
        except _core.SimulationError as e:
            r = e.partial
            out.completed, out.error = False, f"segment {k} at t = {t_done:.0f} s: {e}"
        first = 0 if k == 0 else 1  # the segment's first sample is the previous one's last
        ts.append(t_done + np.asarray(r.t)[first:])
        Ts.append(np.asarray(r.T)[first:])
        ws.append(np.asarray(r.omega_BN_B)[first:])
        rs.append(np.asarray(r.r_H)[first:])
        dvs.append(dv_done + np.asarray(r.dV)[first:])
        out.switches += int(r.stats["switches"])
        out.min_separation_m = min(out.min_separation_m, float(r.stats["min_separation_m"]))
        if not out.completed or len(r.t) < 2:
            break
        tau = float(r.t[-1])
        X_ref = _shift_lroe(np.asarray(r.X_r, dtype=float), n, tau)  # the same orbit, next frame
        C_BN = dcm_BN(np.asarray(r.quat_BN)[-1]) @ _dcm_NH(n * tau)
        q, w = _quat_from_dcm(C_BN), np.asarray(r.omega_BN_B)[-1].copy()
        r0, v0 = np.asarray(r.r_H)[-1].copy(), np.asarray(r.v_H)[-1].copy()
        t_done += tau
        dv_done = float(dvs[-1][-1])
        k += 1
        if progress is not None and progress(t_done, total_s) is False:
            out.completed, out.error = False, f"cancelled at t = {t_done:.0f} s"
            break
    if not ts:
        raise ValueError(out.error)
    out.t, out.T = np.concatenate(ts), np.concatenate(Ts)
    out.omega_BN_B, out.r_H, out.dV = np.concatenate(ws), np.concatenate(rs), np.concatenate(dvs)
    out.wall_s = time.perf_counter() - t0
    return out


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
