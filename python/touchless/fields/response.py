# SPDX-License-Identifier: BSD-3-Clause
"""Target response to a servicer sphere at many positions (one mesh level, fast).

The servicer sphere's polyhedron is calibrated: scaled so that its own discrete
capacitance is exactly 4 pi eps0 R. An inscribed polyhedron has O(h^2) too little
capacitance and that error dominated the force (0.2 % at 0.28 m elements); calibrated,
the force changes by 2e-6 between servicer meshes of 0.4 and 0.2 m, and only the target's
mesh needs refining.

The target's and the servicer's own Galerkin blocks do not depend on where the
servicer is (the servicer is a sphere: its block is translation invariant), so both are
assembled by bempp and factored once. Only the coupling block changes; for separated
bodies its entries are regular integrals, computed with the same three-point rule on
both triangles. The coupled system is solved by conjugate gradients preconditioned by
the two factored diagonal blocks (it is symmetric positive definite), which converges in
a few iterations because the coupling is weak at servicer distances of several radii.

One evaluation gives the phi-decomposition used by the engine: for potentials
(phi_S, phi_T) the force on the target is phi_S^2 F_SS + phi_S phi_T F_ST + phi_T^2 F_TT,
and the same for the torque, so both potential signs come from one solve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from scipy.linalg import cho_factor, cho_solve

from .bem import K_COULOMB, _quadrature, epsilon0, single_layer_matrix
from .mesh import Conductor, Mesh, _cubed_sphere


@numba.njit(cache=True, fastmath=False)
def _coupling_kernel(xT, wT, xS, wS, out):  # pragma: no cover - compiled
    nT, nS = out.shape
    for i in range(nT):
        for j in range(nS):
            acc = 0.0
            for a in range(3):
                pa = 3 * i + a
                for b in range(3):
                    pb = 3 * j + b
                    dx = xT[pa, 0] - xS[pb, 0]
                    dy = xT[pa, 1] - xS[pb, 1]
                    dz = xT[pa, 2] - xS[pb, 2]
                    acc += wT[pa] * wS[pb] / np.sqrt(dx * dx + dy * dy + dz * dz)
            out[i, j] = acc / (4.0 * np.pi)


@numba.njit(cache=True, fastmath=False)
def _force_kernel(xT, qT, xS, qS, about, G, Lg):  # pragma: no cover - compiled
    # G[a, b]: force (without k_c) on the target charges of case a from the servicer
    # charges of case b; Lg the torque about ``about``.
    for i in range(xT.shape[0]):
        e0 = np.zeros(3)
        e1 = np.zeros(3)
        for j in range(xS.shape[0]):
            dx = xT[i, 0] - xS[j, 0]
            dy = xT[i, 1] - xS[j, 1]
            dz = xT[i, 2] - xS[j, 2]
            r2 = dx * dx + dy * dy + dz * dz
            inv3 = 1.0 / (r2 * np.sqrt(r2))
            e0[0] += qS[j, 0] * inv3 * dx
            e0[1] += qS[j, 0] * inv3 * dy
            e0[2] += qS[j, 0] * inv3 * dz
            e1[0] += qS[j, 1] * inv3 * dx
            e1[1] += qS[j, 1] * inv3 * dy
            e1[2] += qS[j, 1] * inv3 * dz
        rx = xT[i, 0] - about[0]
        ry = xT[i, 1] - about[1]
        rz = xT[i, 2] - about[2]
        for a in range(2):
            q = qT[i, a]
            for b in range(2):
                e = e0 if b == 0 else e1
                fx, fy, fz = q * e[0], q * e[1], q * e[2]
                G[a, b, 0] += fx
                G[a, b, 1] += fy
                G[a, b, 2] += fz
                Lg[a, b, 0] += ry * fz - rz * fy
                Lg[a, b, 1] += rz * fx - rx * fz
                Lg[a, b, 2] += rx * fy - ry * fx


@dataclass
class Decomposition:
    """One servicer position. Frame B of the target; torques about ``about_B_m``."""

    r_S_B_m: np.ndarray
    F_SS: np.ndarray  #: [N/V^2] force on the target
    F_ST: np.ndarray
    F_TT: np.ndarray
    L_SS: np.ndarray  #: [N m/V^2] torque on the target
    L_ST: np.ndarray
    L_TT: np.ndarray
    C: np.ndarray     #: [F] 2x2 capacitance matrix, servicer first
    iterations: int

    def force_target(self, phi_S: float, phi_T: float) -> np.ndarray:
        return phi_S * phi_S * self.F_SS + phi_S * phi_T * self.F_ST + phi_T * phi_T * self.F_TT

    def torque_target(self, phi_S: float, phi_T: float) -> np.ndarray:
        return phi_S * phi_S * self.L_SS + phi_S * phi_T * self.L_ST + phi_T * phi_T * self.L_TT


class TargetResponse:
    """BEM response of ``target`` to a servicer sphere of ``servicer_radius_m`` at any
    position, on one mesh of edge length ``edge_length_m``; torques about ``about_B_m``."""

    def __init__(
        self,
        target: Conductor,
        servicer_radius_m: float,
        edge_length_m: float,
        about_B_m=(0.0, 0.0, 0.0),
        k_c: float = K_COULOMB,
        tol: float = 1e-12,
        servicer_edge_length_m: float | None = None,
        calibrate_servicer: bool = True,
    ) -> None:
        if not isinstance(target, Conductor):
            raise TypeError(f"target = {target!r}: must be a touchless.fields conductor")
        for name, v in (("servicer_radius_m", servicer_radius_m), ("edge_length_m", edge_length_m), ("k_c", k_c)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r}: must be finite and > 0")
        self.target = target
        self.radius = float(servicer_radius_m)
        self.h = float(edge_length_m)
        self.k_c = float(k_c)
        self.about = np.asarray(about_B_m, float)
        self.tol = tol
        self.mesh_T: Mesh = target.mesh(self.h)
        self.h_S = self.h if servicer_edge_length_m is None else float(servicer_edge_length_m)
        self.mesh_S0: Mesh = _cubed_sphere(self.radius, np.zeros(3), self.h_S)
        self.A_TT = single_layer_matrix(self.mesh_T)
        self.A_SS = single_layer_matrix(self.mesh_S0)
        self.servicer_scale = 1.0
        if calibrate_servicer:
            # A polyhedron inscribed in the sphere has O(h^2) too little capacitance, and
            # that error dominates the force at these separations. Scale the polyhedron
            # so that its discrete capacitance alone is the sphere's exact 4 pi eps0 R:
            # the matrix scales as s^3 and the areas as s^2, so nothing is reassembled.
            u = np.linalg.solve(self.A_SS, self.mesh_S0.areas)
            c_h = float(u @ self.mesh_S0.areas)  # capacitance / eps0 of the mesh
            s_ = 4.0 * math.pi * self.radius / c_h
            self.servicer_scale = s_
            self.mesh_S0 = Mesh(self.mesh_S0.vertices * s_, self.mesh_S0.triangles)
            self.A_SS = self.A_SS * s_**3
        self.cT = cho_factor(self.A_TT, check_finite=False)
        self.cS = cho_factor(self.A_SS, check_finite=False)
        self.aT, self.aS = self.mesh_T.areas, self.mesh_S0.areas
        self.xT, self.wT = _quadrature(self.mesh_T)
        self.xS0, self.wS = _quadrature(self.mesh_S0)

    @property
    def unknowns(self) -> int:
        return self.mesh_T.size + self.mesh_S0.size

    def coupling(self, r_S_B: np.ndarray) -> np.ndarray:
        """Galerkin coupling block (target rows, servicer columns) for the servicer at r_S_B."""
        out = np.empty((self.mesh_T.size, self.mesh_S0.size))
        _coupling_kernel(self.xT, self.wT, self.xS0 + r_S_B, self.wS, out)
        return out

    def evaluate(self, r_S_B_m) -> Decomposition:
        """Solves the coupled system for the servicer centre at r_S_B_m [m] (frame B)."""
        r = np.asarray(r_S_B_m, float)
        if r.shape != (3,) or not np.all(np.isfinite(r)):
            raise ValueError(f"r_S_B_m = {r_S_B_m!r}: must be 3 finite numbers [m]")
        gap = np.linalg.norm(self.mesh_T.vertices - r, axis=1).min() - self.radius
        if gap < 2 * self.h:
            raise ValueError(
                f"r_S_B_m = {r.tolist()}: servicer surface {gap:.3g} m from the target, closer than two "
                f"elements ({2 * self.h:.3g} m); use touchless.fields.interaction for close geometry"
            )
        K = self.coupling(r)
        nT = self.mesh_T.size
        # Right-hand sides: servicer at 1 V (column 0), target at 1 V (column 1).
        b = np.zeros((nT + self.mesh_S0.size, 2))
        b[nT:, 0] = self.aS
        b[:nT, 1] = self.aT

        def matvec(x: np.ndarray) -> np.ndarray:
            y = np.empty_like(x)
            y[:nT] = self.A_TT @ x[:nT] + K @ x[nT:]
            y[nT:] = K.T @ x[:nT] + self.A_SS @ x[nT:]
            return y

        def precond(x: np.ndarray) -> np.ndarray:
            return np.concatenate([cho_solve(self.cT, x[:nT]), cho_solve(self.cS, x[nT:])])

        x = precond(b)
        res = b - matvec(x)
        z = precond(res)
        p = z.copy()
        rz = (res * z).sum(axis=0)
        bnorm = np.linalg.norm(b, axis=0)
        it = 0
        for it in range(1, 200):  # noqa: B007 - iteration count is reported
            Ap = matvec(p)
            alpha = rz / (p * Ap).sum(axis=0)
            x += p * alpha
            res -= Ap * alpha
            if np.all(np.linalg.norm(res, axis=0) <= self.tol * bnorm):
                break
            z = precond(res)
            rz_new = (res * z).sum(axis=0)
            p = z + p * (rz_new / rz)
            rz = rz_new
        else:  # pragma: no cover
            raise RuntimeError(f"r_S_B_m = {r.tolist()}: the coupled solve did not converge")
        e0 = epsilon0(self.k_c)
        uS, uT = x[nT:], x[:nT]  # rows: elements; columns: (servicer 1 V, target 1 V)
        # Charges per element per volt, at the quadrature points.
        qT = np.repeat(uT * self.aT[:, None], 3, axis=0) / 3.0 * e0  # (3 nT, 2)
        qS = np.repeat(uS * self.aS[:, None], 3, axis=0) / 3.0 * e0
        xS = self.xS0 + r
        C = np.array([[qS[:, 0].sum(), qS[:, 1].sum()], [qT[:, 0].sum(), qT[:, 1].sum()]])
        G = np.zeros((2, 2, 3))
        Lg = np.zeros((2, 2, 3))
        _force_kernel(self.xT, np.ascontiguousarray(qT), xS, np.ascontiguousarray(qS), self.about, G, Lg)
        G *= self.k_c
        Lg *= self.k_c
        # Case 0 = servicer at 1 V, case 1 = target at 1 V.
        return Decomposition(
            r_S_B_m=r,
            F_SS=G[0, 0], F_ST=G[0, 1] + G[1, 0], F_TT=G[1, 1],
            L_SS=Lg[0, 0], L_ST=Lg[0, 1] + Lg[1, 0], L_TT=Lg[1, 1],
            C=C, iterations=it,
        )
