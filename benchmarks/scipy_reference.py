# SPDX-License-Identifier: BSD-3-Clause
"""Independent NumPy/SciPy reference of the touchless engine for the preset "fig8-lf".

What it is: a from-scratch implementation of the model of docs/model.md (MSM
electrostatics, eqs 1-4; Euler's equations with Euler-parameter kinematics, §3; the
Clohessy-Wiltshire relative orbit held by the LROE feedback, eqs 12-17, with the
electrostatic feed-forward, §4; the Lyapunov-optimal potential switching, eqs 9-11, with
continuous timing and the minimum dwell, §5), integrated with
``scipy.integrate.solve_ivp(method="LSODA")`` at the engine's rtol and per-block atol.
The charges come from a direct solve of the full elastance system (the engine uses a
Schur complement). The switches are roots of the switching function found by solve_ivp
events; the integration is restarted at every switch and at every dwell end (β
renormalised there, as the engine does). The engine's code is not called for any physics:
``touchless`` is used only to read the scenario parameters, the mass properties and the
Table-3 sphere model, and to run the engine for the comparison.

Run it from the repository root with the project's venv:

    .venv/bin/python benchmarks/scipy_reference.py [--hours 6] [--rtol 1e-8]

--rtol sets the rtol of both codes and scales every atol_* by the same factor. At the
preset's rtol 1e-8 the difference (about 2e-7 at 6 h) is the reference's own LSODA error:
with --rtol 1e-11 both codes agree to about 1e-9.

It runs the reference (once, or the median of 3 runs if one takes under 10 s) and the
engine (median of 5 runs) over the same span and prints T(t_end) of both and their
relative difference, the largest relative difference of T over the common 60 s output
grid, the number of switches of each, both wall times and their ratio. The engine has
been validated against an independent implementation to 1e-6 relative in T over the
first hours; that is the agreement expected here. Exit status 1 if it is not reached.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

import touchless

PRESET = "fig8-lf"
AGREEMENT_REL = 1e-6  # [1] expected agreement of T with the engine
SLOW_RUN_S = 10.0  # [s] a reference run slower than this is timed once


class Msm:
    """Multi-Sphere-Method interaction of one servicer sphere with a rigid set of target
    spheres (docs/model.md §2, eqs 1-4), solved directly with the full elastance matrix."""

    def __init__(self, radii_m: np.ndarray, rho_B_m: np.ndarray, servicer_radius_m: float, k_c: float) -> None:
        self.rho_B_m = np.asarray(rho_B_m, dtype=float)
        self.k_c = k_c
        m = len(radii_m)
        dist_m = np.linalg.norm(self.rho_B_m[:, None, :] - self.rho_B_m[None, :, :], axis=2)
        np.fill_diagonal(dist_m, 1.0)
        self.S_per_m = np.empty((m + 1, m + 1))
        self.S_per_m[1:, 1:] = 1.0 / dist_m
        self.S_per_m[1:, 1:][np.diag_indices(m)] = 1.0 / np.asarray(radii_m)
        self.S_per_m[0, 0] = 1.0 / servicer_radius_m
        # Unit potential on the servicer (column a) and on every target sphere (column b).
        self.unit_potentials = np.zeros((m + 1, 2))
        self.unit_potentials[0, 0] = 1.0
        self.unit_potentials[1:, 1] = 1.0

    def coefficients(self, p_B_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Force on the target and torque about its CM as quadratic forms in (phi_S, phi_T):
        rows (SS, ST, TT) of F_coef [N/V^2] and L_coef [N m/V^2], servicer at p_B_m."""
        d_m = self.rho_B_m - p_B_m
        dist_m = np.sqrt(np.einsum("ij,ij->i", d_m, d_m))
        S = self.S_per_m.copy()
        S[0, 1:] = S[1:, 0] = 1.0 / dist_m
        x = np.linalg.solve(S, self.unit_potentials)  # k_c q = x (phi_S, phi_T)
        a_S, b_S = x[0]
        a_T, b_T = x[1:, 0], x[1:, 1]
        weights = np.array([a_S * a_T, a_S * b_T + b_S * a_T, b_S * b_T])
        f = d_m / (self.k_c * dist_m**3)[:, None]
        return weights @ f, weights @ cross(self.rho_B_m, f)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b along the last axis (np.cross costs ~30 us per call on 3-vectors)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1*b2 - a2*b1, a2*b0 - a0*b2, a0*b1 - a1*b0], axis=-1)


def dcm_BN(beta: np.ndarray) -> np.ndarray:
    """[BN] of the Euler parameters beta_BN (scalar first)."""
    b0, b1, b2, b3 = beta
    return np.array([
        [b0*b0 + b1*b1 - b2*b2 - b3*b3, 2*(b1*b2 + b0*b3), 2*(b1*b3 - b0*b2)],
        [2*(b1*b2 - b0*b3), b0*b0 - b1*b1 + b2*b2 - b3*b3, 2*(b2*b3 + b0*b1)],
        [2*(b1*b3 + b0*b2), 2*(b2*b3 - b0*b1), b0*b0 - b1*b1 - b2*b2 + b3*b3],
    ])


class Reference:
    """The fig8-lf model of docs/model.md with its state y = (beta_BN, omega_BN_B, r_H_m,
    v_H_m_s, dV_m_s) and the held servicer potential as a parameter of the right-hand side."""

    def __init__(self, sc: touchless.Scenario) -> None:
        d = sc.to_dict()
        implemented = {
            "target": "box-and-panel", "relative_motion": "orbit", "orbit": "lead-follower",
            "timing": "continuous", "rate_source": "hill", "saturated": False, "feedforward": True,
            "orbit_control": True, "potentials_on": True, "charging": False, "servicer_spheres": 1,
            "believed_cm_B_m": None, "truth_model": None, "control_model": None,
            "sensing_bias": 0.0, "sensing_gm_std": 0.0, "sensing_white_std": 0.0,
        }
        for key, value in implemented.items():
            if d[key] != value:
                raise ValueError(f"{sc.name}: {key} = {d[key]!r}: the reference implements only {value!r}")
        if d["control_spheres"] != d["truth_spheres"]:
            raise ValueError(f"{sc.name}: the reference implements control model = truth model only")
        self.hours = d["hours"]
        mass = sc.mass_properties()
        self.I_kg_m2 = np.asarray(mass.inertia)
        self.I_inv = np.linalg.inv(self.I_kg_m2)
        radii_m, rho_B_m = touchless.msm_model(d["truth_spheres"], mass.cm)
        self.msm = Msm(radii_m, rho_B_m, d["servicer_radius_m"], d["k_c"])
        target_mass_kg = d["target_mass_kg"] if d["target_mass_kg"] is not None else mass.mass
        self.inv_mass_sum_per_kg = 1.0 / d["servicer_mass_kg"] + 1.0 / target_mass_kg
        self.n_rad_s = d["mean_motion_rad_s"]
        self.phi_T_V = d["phi_T_V"]
        self.phi_max_V = d["phi_max_V"]
        self.dwell_s = d["dwell_s"]
        self.output_dt_s = d["output_dt_s"]
        self.quat_gain_per_s = d["quat_norm_gain_per_s"]
        self.X_r_m = np.asarray(d["X_r_m"], dtype=float)
        self.K = self.n_rad_s * d["lroe_gain_scale"] * np.diag([1.0, 1.0, 30.0, 1.0, 1.0, 1.0])
        self.rtol = d["rtol"]
        self.atol = np.array([d["atol_quat"]] * 4 + [d["atol_omega_rad_s"]] * 3 + [d["atol_r_m"]] * 3
                             + [d["atol_v_m_s"]] * 3 + [d["atol_dv_m_s"]])
        r0_H_m, v0_H_m_s = self.cw_state(self.X_r_m, 0.0)
        beta0 = np.asarray(d["quat0_BN"], dtype=float)
        omega0_BN_B = np.asarray(d["omega0_BN_B_rad_s"], dtype=float)
        self.y0 = np.concatenate([beta0 / np.linalg.norm(beta0), omega0_BN_B, r0_H_m, v0_H_m_s, [0.0]])

    # --- relative orbit, eqs (12)-(17) -----------------------------------------------------
    def cw_state(self, X_m: np.ndarray, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity in H of the unforced CW motion with elements X (eq 12)."""
        A1, A2, x_off, y_off, B1, B2 = X_m
        n = self.n_rad_s
        c, s = np.cos(n * t_s), np.sin(n * t_s)
        r_H_m = np.array([A1*c - A2*s + x_off, -2*A1*s - 2*A2*c - 1.5*n*t_s*x_off + y_off, B1*c - B2*s])
        v_H_m_s = n * np.array([-A1*s - A2*c, -2*A1*c + 2*A2*s - 1.5*x_off, -B1*s - B2*c])
        return r_H_m, v_H_m_s

    def lroe(self, r_H_m: np.ndarray, v_H_m_s: np.ndarray, c: float, s: float, t_s: float) -> np.ndarray:
        """Elements X = (A1, A2, x_off, y_off, B1, B2) of the state (inverse of eq 12)."""
        n = self.n_rad_s
        x, y, z = r_H_m
        xd, yd, zd = v_H_m_s / n
        x_off = 4*x + 2*yd
        A1 = c*(x - x_off) - s*xd
        A2 = -s*(x - x_off) - c*xd
        y_off = y + 2*A1*s + 2*A2*c + 1.5*n*t_s*x_off
        return np.array([A1, A2, x_off, y_off, c*z - s*zd, -s*z - c*zd])

    def feedback_m_s2(self, r_H_m: np.ndarray, v_H_m_s: np.ndarray, c: float, s: float, t_s: float) -> np.ndarray:
        """LROE pseudo-inverse feedback u_fb = -(B^T B)^-1 B^T K dX (eqs 14-17)."""
        n = self.n_rad_s
        B = np.array([[-s, -2*c, 0.0], [-c, 2*s, 0.0], [0.0, 2.0, 0.0],
                      [-2.0, 3*n*t_s, 0.0], [0.0, 0.0, -s], [0.0, 0.0, -c]]) / n
        dX_m = self.lroe(r_H_m, v_H_m_s, c, s, t_s) - self.X_r_m
        return -np.linalg.solve(B.T @ B, B.T @ (self.K @ dX_m))

    # --- right-hand side and switching function ----------------------------------------------
    def geometry(self, t_s: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
        """[BN], [BH] and cos, sin of n t."""
        c, s = np.cos(self.n_rad_s * t_s), np.sin(self.n_rad_s * t_s)
        BN = dcm_BN(y[0:4])
        NH = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return BN, BN @ NH, c, s

    def rhs(self, t_s: float, y: np.ndarray, phi_S_V: float) -> np.ndarray:
        beta, omega_BN_B, r_H_m, v_H_m_s = y[0:4], y[4:7], y[7:10], y[10:13]
        BN, BH, c, s = self.geometry(t_s, y)
        F_coef, L_coef = self.msm.coefficients(BH @ r_H_m)
        phis = np.array([phi_S_V * phi_S_V, phi_S_V * self.phi_T_V, self.phi_T_V * self.phi_T_V])
        F_T_B_N, L_B_N_m = phis @ F_coef, phis @ L_coef
        # Euler's equations and the kinematics beta' = 1/2 beta (x) (0, omega), §3.
        I_omega = self.I_kg_m2 @ omega_BN_B
        omega_dot = self.I_inv @ (L_B_N_m - cross(omega_BN_B, I_omega))
        b0, bv = beta[0], beta[1:]
        beta_dot = 0.5 * np.concatenate([[-bv @ omega_BN_B], b0 * omega_BN_B + cross(bv, omega_BN_B)])
        beta_dot -= self.quat_gain_per_s * (beta @ beta - 1.0) * beta
        # CW with the electrostatic acceleration, the feedback and the feed-forward, §4.
        a_es_H_m_s2 = BH.T @ (-F_T_B_N) * self.inv_mass_sum_per_kg
        u_H_m_s2 = self.feedback_m_s2(r_H_m, v_H_m_s, c, s, t_s) - a_es_H_m_s2  # control model = truth
        a_H_m_s2 = a_es_H_m_s2 + u_H_m_s2
        n = self.n_rad_s
        x, _, z = r_H_m
        xd, yd, _ = v_H_m_s
        v_dot = np.array([2*n*yd + 3*n*n*x, -2*n*xd, -n*n*z]) + a_H_m_s2
        return np.concatenate([beta_dot, omega_dot, v_H_m_s, v_dot, [np.linalg.norm(u_H_m_s2)]])

    def switching(self, t_s: float, y: np.ndarray) -> float:
        """s = phi_T omega_hat^T L_ST with omega_hat = omega_B/H (§5); phi_S = -C sign(s)."""
        BN, BH, _, _ = self.geometry(t_s, y)
        _, L_coef = self.msm.coefficients(BH @ y[7:10])
        omega_BH_B = y[4:7] - self.n_rad_s * BN[:, 2]
        return self.phi_T_V * (omega_BH_B @ L_coef[1])

    def optimal_sign(self, t_s: float, y: np.ndarray, held_sign: float) -> float:
        s = self.switching(t_s, y)
        return held_sign if s == 0.0 else -np.sign(s)

    def kinetic_energy_J(self, omega_BN_B: np.ndarray) -> np.ndarray:
        return 0.5 * np.einsum("...i,ij,...j->...", omega_BN_B, self.I_kg_m2, omega_BN_B)

    # --- event loop -----------------------------------------------------------------------
    def simulate(self) -> dict[str, object]:
        """Integrates to t_end with the switching of §5; returns the 60 s output grid."""
        t_end_s = self.hours * 3600.0
        grid_s = np.arange(0.0, t_end_s + 0.5 * self.output_dt_s, self.output_dt_s)
        out_y = np.empty((grid_s.size, self.y0.size))
        out_y[0] = self.y0
        t_s, y = 0.0, self.y0.copy()
        sign = self.optimal_sign(0.0, y, 1.0)
        dwell_end_s = self.dwell_s  # the choice at t = 0 starts a dwell like any switch
        switches = dwell_holds = rhs_evals = 0
        while t_s < t_end_s:
            in_dwell = t_s < dwell_end_s
            t_stop_s = min(dwell_end_s, t_end_s) if in_dwell else t_end_s

            def event(tt: float, yy: np.ndarray, _phi_S_V: float, held: float = sign) -> float:
                return -held * self.switching(tt, yy)

            event.terminal, event.direction = True, -1.0
            sol = solve_ivp(self.rhs, (t_s, t_stop_s), y, method="LSODA", dense_output=True,
                            events=None if in_dwell else [event], args=(sign * self.phi_max_V,),
                            rtol=self.rtol, atol=self.atol)
            if sol.status < 0:
                raise RuntimeError(f"solve_ivp failed after t = {sol.t[-1]} s: {sol.message}")
            rhs_evals += sol.nfev
            t_new_s, y = float(sol.t[-1]), sol.y[:, -1].copy()
            on_segment = (grid_s > t_s) & (grid_s <= t_new_s)
            if on_segment.any():
                out_y[on_segment] = sol.sol(grid_s[on_segment]).T
            t_s = t_new_s
            if sol.status == 1:  # a root of the switching function: switch and start a dwell
                sign, dwell_end_s = -sign, t_s + self.dwell_s
                switches += 1
            elif in_dwell and t_s < t_end_s:  # dwell end: switch at once if the sign is not optimal
                new_sign = self.optimal_sign(t_s, y, sign)
                if new_sign != sign:
                    sign, dwell_end_s = new_sign, t_s + self.dwell_s
                    switches += 1
                    dwell_holds += 1
            y[0:4] /= np.linalg.norm(y[0:4])
        return {"t_s": grid_s, "omega_BN_B": out_y[:, 4:7], "r_H_m": out_y[:, 7:10],
                "T_J": self.kinetic_energy_J(out_y[:, 4:7]), "switches": switches,
                "dwell_holds": dwell_holds, "rhs_evals": rhs_evals}


def timed(fn, runs: int):
    """(last result, median wall time [s]) of `runs` calls of fn."""
    walls = []
    for _ in range(runs):
        start = time.perf_counter()
        result = fn()
        walls.append(time.perf_counter() - start)
    return result, statistics.median(walls)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--hours", type=float, default=6.0, help="simulated span [h] (default 6)")
    parser.add_argument("--rtol", type=float, default=None,
                        help="rtol of both codes, every atol_* scaled by the same factor (default: the preset's)")
    args = parser.parse_args()

    sc = touchless.scenario(PRESET, hours=args.hours)
    if args.rtol is not None:
        d = sc.to_dict()
        scale = args.rtol / d["rtol"]
        sc = touchless.scenario(sc, rtol=args.rtol, **{k: d[k] * scale for k in d if k.startswith("atol_")})
    ref = Reference(sc)
    reference, ref_wall_s = timed(ref.simulate, 1)
    ref_runs = 1
    if ref_wall_s < SLOW_RUN_S:
        reference, ref_wall_s = timed(ref.simulate, 3)
        ref_runs = 3
    engine, engine_wall_s = timed(lambda: touchless.run(sc, progress=False), 5)

    T_ref_J, T_eng_J = reference["T_J"], np.asarray(engine.T_J)
    if T_ref_J.shape != T_eng_J.shape or not np.allclose(reference["t_s"], engine.t_s, rtol=0, atol=1e-6):
        raise RuntimeError(f"output grids differ: {T_ref_J.size} reference samples, {T_eng_J.size} engine samples")
    rel_end = abs(T_ref_J[-1] - T_eng_J[-1]) / T_eng_J[-1]
    rel_all = np.abs(T_ref_J - T_eng_J) / T_eng_J
    worst = int(np.argmax(rel_all))
    r_dev_m = float(np.max(np.linalg.norm(reference["r_H_m"] - np.asarray(engine.r_H_m), axis=1)))

    print(f"{PRESET}, {args.hours:g} h, rtol {ref.rtol:g}, {T_ref_J.size} samples every {ref.output_dt_s:g} s")
    print(f"  T(t_end)       reference {T_ref_J[-1]:.12g} J   engine {T_eng_J[-1]:.12g} J   rel diff {rel_end:.3e}")
    print(f"  max rel diff of T over the grid: {rel_all[worst]:.3e} at t = {reference['t_s'][worst]:g} s")
    print(f"  max |r_H| difference: {r_dev_m:.3e} m")
    print(f"  switches       reference {reference['switches']} ({reference['dwell_holds']} at dwell ends)   "
          f"engine {engine.stats['switches']} ({engine.stats['dwell_holds']} at dwell ends)")
    print(f"  wall time      reference {ref_wall_s:.3f} s (median of {ref_runs}, {reference['rhs_evals']} rhs)   "
          f"engine {engine_wall_s:.4f} s (median of 5)   ratio {ref_wall_s / engine_wall_s:.0f}x")
    agrees = rel_all[worst] <= AGREEMENT_REL and reference["switches"] == engine.stats["switches"]
    print(f"  agreement within {AGREEMENT_REL:g}: {'yes' if agrees else 'NO'}")
    return 0 if agrees else 1


if __name__ == "__main__":
    raise SystemExit(main())
