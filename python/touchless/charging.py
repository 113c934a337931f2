# SPDX-License-Identifier: BSD-3-Clause
"""Charging dynamics of the servicer and the target (docs/charging.md).

The plain model, for comparisons with the reference simulator and for the charging study::

    from touchless import charging
    env = charging.Plasma(n_e_m3=1e6, T_e_eV=1e3, n_i_m3=1e6, T_i_eV=5e2, ion_bulk_speed_m_s=0.0,
                          photo_current_A_m2=2e-5, T_photo_eV=2.0)
    s = charging.Craft(capacitance_F=2.2253e-10, area_m2=50.27, sunlit_area_m2=12.57, speed_m_s=3074.66)
    t = charging.Craft(capacitance_F=2.78e-10, area_m2=64.0, sunlit_area_m2=24.0, speed_m_s=3074.66)
    beam = charging.Beam(energy_eV=20e3, current_A=250e-6, alpha=0.9)   # or None
    charging.currents(env, s, t, beam, phi_S_V=0.0, phi_T_V=0.0)
    charging.propagate(env, s, t, beam, phi0_S_V=0.0, phi0_T_V=0.0, t_s=[1e-6, 1e-3, 1.0, 100.0])
    charging.equilibrium(env, s, t, beam)

Currents are positive when they raise the potential. Without ``capacitance_F`` the potentials
follow the self-capacitances (the reference simulator's model); with a 2 x 2 capacitance matrix
(``msm_capacitance``) the mutual term is included. Invalid input raises ``ValueError`` naming the
field and the value.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from touchless import _core

_c = _core.charging

Plasma = _c.Plasma
Craft = _c.Craft
Beam = _c.Beam
Emitter = _c.Emitter
Tracking = _c.Tracking

elementary_charge_C: float = _c.elementary_charge_C

__all__ = [
    "PRESETS",
    "Beam",
    "Craft",
    "Emitter",
    "Plasma",
    "Tracking",
    "VoltageEstimator",
    "box_and_panel_sunlit_area_m2",
    "currents",
    "cylinder_sunlit_area_m2",
    "eclipse_duration_h",
    "equilibrium",
    "in_eclipse",
    "msm_capacitance",
    "plasma",
    "propagate",
    "sphere_capacitance_F",
]


def _finite(name: str, value: Any) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected a number") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} = {value!r}: must be finite")
    return x


def _check_types(env: Any, servicer: Any, target: Any, beam: Any) -> None:
    for name, v, cls in (("env", env, Plasma), ("servicer", servicer, Craft), ("target", target, Craft)):
        if not isinstance(v, cls):
            raise ValueError(f"{name} = {v!r}: expected a charging.{cls.__name__}")
    if beam is not None and not isinstance(beam, Beam):
        raise ValueError(f"beam = {beam!r}: expected a charging.Beam or None")


def currents(
    env: Plasma,
    servicer: Craft,
    target: Craft,
    beam: Beam | None,
    phi_S_V: float,
    phi_T_V: float,
    *,
    emitter: Emitter | None = None,
    tracking: Tracking | None = None,
    ion_law: str = "reference",
) -> dict[str, Any]:
    """Every current [A] on both craft at the potentials [V]:
    ``{"servicer": {"plasma_electron", "plasma_ion", "photoelectric", "electron_beam"}, "target": {...}}``
    (plus ``"emitter"`` when an emitter or the tracking loop is given)."""
    _check_types(env, servicer, target, beam)
    phi_S = _finite("phi_S_V", phi_S_V)
    phi_T = _finite("phi_T_V", phi_T_V)
    return dict(_c.currents(env, servicer, target, beam, phi_S, phi_T, emitter, tracking, None, ion_law))


def propagate(
    env: Plasma,
    servicer: Craft,
    target: Craft,
    beam: Beam | None,
    phi0_S_V: float,
    phi0_T_V: float,
    t_s: Sequence[float] | np.ndarray,
    *,
    emitter: Emitter | None = None,
    tracking: Tracking | None = None,
    capacitance_F: np.ndarray | None = None,
    ion_law: str = "reference",
    rtol: float = 1e-10,
    atol_V: float = 1e-9,
) -> dict[str, Any]:
    """Potentials at the times ``t_s`` [s] (from t = 0), integrated by an L-stable implicit method
    with error control, so any output spacing is stable. Returns ``{"t_s", "phi_S_V", "phi_T_V",
    "stats"}`` (arrays; stats: steps, beam/emitter energy [J] and peak power [W])."""
    _check_types(env, servicer, target, beam)
    phi_S = _finite("phi0_S_V", phi0_S_V)
    phi_T = _finite("phi0_T_V", phi0_T_V)
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    if t.ndim != 1:
        raise ValueError(f"t_s = {t_s!r}: expected a sequence of times")
    C = None if capacitance_F is None else np.asarray(capacitance_F, dtype=float).reshape(2, 2)
    return dict(_c.propagate(env, servicer, target, beam, phi_S, phi_T, t, emitter, tracking, C, ion_law, rtol, atol_V))


def equilibrium(
    env: Plasma,
    servicer: Craft,
    target: Craft,
    beam: Beam | None = None,
    *,
    emitter: Emitter | None = None,
    tracking: Tracking | None = None,
    ion_law: str = "reference",
) -> dict[str, Any]:
    """Settled potentials ``{"found": True, "phi_S_V", "phi_T_V"}``, or ``{"found": False, "reason"}``
    when no finite potential balances the currents (e.g. eclipse with ram ions)."""
    _check_types(env, servicer, target, beam)
    return dict(_c.equilibrium(env, servicer, target, beam, emitter, tracking, None, ion_law))


def sphere_capacitance_F(radius_m: float, k_c: float = _core.k_coulomb) -> float:
    """[F] self-capacitance R / k_c of an isolated sphere."""
    return _finite("radius_m", radius_m) / k_c


def msm_capacitance(
    target_radius_m: Sequence[float],
    target_position_B_m: np.ndarray,
    servicer_radius_m: float,
    r_ST_B_m: Sequence[float],
    k_c: float = _core.k_coulomb,
) -> np.ndarray:
    """Two-body capacitance matrix [F] (Q = C phi; index 0 servicer, 1 target) of an MSM model:
    target spheres at ``target_position_B_m`` (n x 3, from its CM), one servicer sphere at r_ST_B_m.
    Column j: the body charges at unit potential on body j and zero on the other."""
    R = np.asarray(target_radius_m, dtype=float).reshape(-1)
    P = np.asarray(target_position_B_m, dtype=float).reshape(-1, 3)
    return np.asarray(_c.msm_capacitance(R, P, float(servicer_radius_m), np.asarray(r_ST_B_m, dtype=float), k_c))


def _sun_unit(sun_B: Sequence[float]) -> np.ndarray:
    s = np.asarray(sun_B, dtype=float).reshape(3)
    n = float(np.linalg.norm(s))
    if not (n > 0 and math.isfinite(n)):
        raise ValueError(f"sun_B = {list(s)!r}: must be a finite non-zero direction")
    return s / n


def box_and_panel_sunlit_area_m2(sun_B: Sequence[float]) -> float:
    """[m^2] projected area seen from the Sun of the box-and-panel target (docs/model.md §1),
    ``sun_B`` the Sun direction in B: the engine's own law (``charging::projected_area_m2`` of
    the bus and panel face areas, docs/charging.md §6), sum_k |s_k| A_k over the two boxes'
    face pairs. The overlap of the two silhouettes is ignored (a bound on the lit area that
    errs by at most the 3 m x 0.2 m footprint)."""
    return float(_c.projected_area_m2(_c.box_and_panel_face_areas_m2(), _sun_unit(sun_B)))


def cylinder_sunlit_area_m2(sun_B: Sequence[float]) -> float:
    """[m^2] projected area seen from the Sun of the cylindrical rocket body (docs/fields.md),
    axis along z in B: the engine's ``charging::cylinder_projected_area_m2``,
    D L sin(angle to the axis) + pi D^2 / 4 |cos|."""
    return float(_c.cylinder_projected_area_m2(_sun_unit(sun_B)))


# --- GEO plasma presets (docs/charging.md §6 gives the sources) ---
PRESETS: dict[str, dict[str, float]] = {
    # Quiet GEO (plasmasheet absent): cool, dense plasma; no significant charging in eclipse.
    "quiet": dict(n_e_m3=1e6, T_e_eV=1e3, n_i_m3=1e6, T_i_eV=5e2, ion_bulk_speed_m_s=0.0,
                  photo_current_A_m2=2e-5, T_photo_eV=2.0),
    # Moderate substorm injection.
    "disturbed": dict(n_e_m3=1e6, T_e_eV=5e3, n_i_m3=1e6, T_i_eV=1e4, ion_bulk_speed_m_s=0.0,
                      photo_current_A_m2=2e-5, T_photo_eV=2.0),
    # Severe (NASA worst-case GEO environment: n = 1.12 cm^-3, T_e = 12 keV, T_i = 29.5 keV).
    "severe": dict(n_e_m3=1.12e6, T_e_eV=1.2e4, n_i_m3=2.36e5, T_i_eV=2.95e4, ion_bulk_speed_m_s=0.0,
                   photo_current_A_m2=2e-5, T_photo_eV=2.0),
}


def plasma(name: str) -> Plasma:
    """A GEO plasma preset by name: 'quiet', 'disturbed' or 'severe' (docs/charging.md §6)."""
    if name not in PRESETS:
        raise ValueError(f"plasma = {name!r}: unknown preset; known: {', '.join(PRESETS)}")
    return Plasma(**PRESETS[name])


class VoltageEstimator:
    """What a potential sensor reports (as the reference simulator's ``simpleVoltEstimator``):
    truth + bias + a first-order Gauss-Markov error (stationary std ``gm_std_V``, correlation time
    ``gm_tau_s``) + white noise (std ``white_std_V``), deterministic for a seed. ``relative=True``
    scales all three by |truth| (a sensing error of x % of the potential)."""

    def __init__(self, bias_V: float = 0.0, gm_std_V: float = 0.0, gm_tau_s: float = 60.0, white_std_V: float = 0.0,
                 seed: int = 0, relative: bool = False):
        self.bias_V = _finite("bias_V", bias_V)
        self.gm_std_V = _finite("gm_std_V", gm_std_V)
        self.gm_tau_s = _finite("gm_tau_s", gm_tau_s)
        self.white_std_V = _finite("white_std_V", white_std_V)
        if self.gm_std_V < 0 or self.white_std_V < 0:
            raise ValueError(f"gm_std_V, white_std_V = {gm_std_V!r}, {white_std_V!r}: must be >= 0")
        if not self.gm_tau_s > 0:
            raise ValueError(f"gm_tau_s = {gm_tau_s!r}: must be > 0")
        self.relative = bool(relative)
        self._rng = np.random.default_rng(seed)
        self._gm = self.gm_std_V * float(self._rng.standard_normal())  # stationary start
        self._t: float | None = None

    def measure(self, t_s: float, phi_V: float) -> float:
        """The sensed potential at time t_s (non-decreasing) for the true phi_V."""
        t = _finite("t_s", t_s)
        phi = _finite("phi_V", phi_V)
        if self._t is not None:
            if t < self._t:
                raise ValueError(f"t_s = {t_s!r}: must not decrease (last {self._t!r})")
            a = math.exp(-(t - self._t) / self.gm_tau_s)  # exact discretisation of the GM process
            self._gm = a * self._gm + self.gm_std_V * math.sqrt(1.0 - a * a) * float(self._rng.standard_normal())
        self._t = t
        err = self.bias_V + self._gm + self.white_std_V * float(self._rng.standard_normal())
        return phi + (abs(phi) * err if self.relative else err)


#: [m] Earth's equatorial radius (the engine's one value, orbit.hpp) and the GEO radius (for the
#: shadow of eclipse_fraction).
R_EARTH_M = _core.earth_radius_m
R_GEO_M = 4.2164e7


def in_eclipse(orbit_angle_rad: float | np.ndarray, sun_declination_deg: float,
               r_m: float = R_GEO_M) -> np.ndarray:
    """Whether a craft on the equatorial circular orbit of radius r_m is in the Earth's shadow
    (cylindrical shadow, docs/charging.md §6). ``orbit_angle_rad``: the craft's angle from the
    anti-Sun meridian (0 = local midnight); ``sun_declination_deg``: the Sun's declination
    (0 at the equinoxes, +-23.44 at the solstices)."""
    th = np.asarray(orbit_angle_rad, dtype=float)
    d = math.radians(_finite("sun_declination_deg", sun_declination_deg))
    # Sun direction s = (cos d, 0, sin d) in a frame with x to the Sun's meridian; craft at
    # r (-cos th, -sin th, 0): behind the Earth (r.s < 0) and within R_E of the Sun line.
    along = -np.cos(th) * math.cos(d)
    perp2 = 1.0 - along**2
    out: np.ndarray = (along < 0) & (r_m * r_m * perp2 < R_EARTH_M**2)
    return out


def eclipse_duration_h(sun_declination_deg: float, r_m: float = R_GEO_M, period_h: float = 23.9345) -> float:
    """[h] time per orbit in the cylindrical shadow: 0 outside the eclipse seasons (|declination|
    above asin(R_E/r) = 8.7 deg at GEO), at most 1.16 h at the equinoxes."""
    d = math.radians(_finite("sun_declination_deg", sun_declination_deg))
    c = math.sqrt(max(0.0, 1.0 - (R_EARTH_M / r_m) ** 2)) / math.cos(d)  # cos of the half-angle in orbit
    if c >= 1.0:
        return 0.0
    return period_h * math.acos(c) / math.pi
