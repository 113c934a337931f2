# SPDX-License-Identifier: BSD-3-Clause
"""Exact electrostatics of two conducting spheres by image charges (an independent
reference for the boundary-element solver).

A charge q at distance s from the centre of a grounded sphere of radius a has the image
-q a / s at a^2 / s from the centre towards q. Holding sphere 1 at 1 V and sphere 2 at
0 V starts with q0 = a / k_c at centre 1 and images bounce between the spheres; the sums
of charges in each sphere are the capacitance coefficients C11, C21 (and symmetrically
C22, C12). The images converge geometrically for separated spheres. The force on
sphere 2 is the Coulomb force between the two image sets (the field outside each sphere
is that of its images), for any pair of potentials by superposition.
"""

from __future__ import annotations

import math

import numpy as np

K_COULOMB = 8.99e9


def _images(a: float, b: float, d: float, k_c: float, tol: float = 1e-17, max_terms: int = 100000):
    """Image charges [C per V] and positions on the axis [m] (sphere 1 at 0, sphere 2 at
    d) for sphere 1 at 1 V, sphere 2 at 0 V: (z1, q1) inside sphere 1, (z2, q2) inside 2."""
    z1, q1, z2, q2 = [0.0], [a / k_c], [], []
    zq, q = 0.0, a / k_c
    for k in range(max_terms):
        if k % 2 == 0:  # image of (zq, q) in sphere 2 (centre d)
            s = d - zq
            q, zq = -q * b / s, d - b * b / s
            z2.append(zq)
            q2.append(q)
        else:  # image in sphere 1 (centre 0)
            s = zq
            q, zq = -q * a / s, a * a / s
            z1.append(zq)
            q1.append(q)
        if abs(q) < tol * q1[0]:
            break
    else:  # pragma: no cover - only for touching spheres
        raise ValueError(f"d = {d!r}: image series did not converge (spheres nearly touching)")
    return np.array(z1), np.array(q1), np.array(z2), np.array(q2)


def _check(a: float, b: float, d: float, k_c: float) -> None:
    for name, v in (("a", a), ("b", b), ("d", d), ("k_c", k_c)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r}: must be finite and > 0")
    if d <= a + b:
        raise ValueError(f"d = {d!r}: the spheres overlap (a + b = {a + b!r})")


def two_sphere_capacitance(a: float, b: float, d: float, k_c: float = K_COULOMB) -> np.ndarray:
    """[F] capacitance matrix of spheres of radii a, b [m] at centre distance d [m]."""
    _check(a, b, d, k_c)
    _, q11, _, q21 = _images(a, b, d, k_c)
    _, q22, _, q12 = _images(b, a, d, k_c)
    return np.array([[q11.sum(), q12.sum()], [q21.sum(), q22.sum()]])


def two_sphere_force(a: float, b: float, d: float, phi_1: float, phi_2: float, k_c: float = K_COULOMB) -> float:
    """[N] force on sphere 2 along the axis from 1 to 2 (positive: repulsion) with the
    spheres at potentials phi_1, phi_2 [V]."""
    _check(a, b, d, k_c)
    z11, q11, z21, q21 = _images(a, b, d, k_c)  # sphere 1 at 1 V
    w22, p22, w12, p12 = _images(b, a, d, k_c)  # sphere 2 at 1 V, in its own axis (centre 0)
    # Images of the second case, in the frame of the first: sphere 2's centre at d.
    z1 = np.concatenate([z11, d - w12])
    q1 = np.concatenate([phi_1 * q11, phi_2 * p12])
    z2 = np.concatenate([z21, d - w22])
    q2 = np.concatenate([phi_1 * q21, phi_2 * p22])
    sep = z2[:, None] - z1[None, :]
    return float(k_c * (q2[:, None] * q1[None, :] / sep**2).sum())
