# SPDX-License-Identifier: BSD-3-Clause
"""The electrostatic tractor: the servicer tugs the target to a higher orbit (docs/tractor.md).

    >>> from touchless import tractor
    >>> r = tractor.run(days=1.0)                       # Basilisk's reorbit scenario, engine law
    >>> 2400 < r.delta_a_m < 2500                       # [m] the target's rise in one day
    True

Settings are a ``TugSettings`` (every field with its unit in ``TugSettings.field_info``), a
dict of its fields, or a TOML file with a ``[tug]`` table; keywords override any of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .models import read_toml
from ._core import TugPhase, TugSettings, et_spherical_reference, reference_tug_scenario, tug_thrust

__all__ = [
    "TugPhase",
    "TugResult",
    "TugSettings",
    "et_spherical_reference",
    "gauss_rate_m_s",
    "load_mission",
    "load_settings",
    "mission",
    "reference_tug_scenario",
    "run",
    "settings",
    "steady_thrust_N",
    "tug_thrust",
]

COLUMNS: tuple[str, ...] = tuple(_core.tug_columns)


def load_settings(path: str | Path) -> TugSettings:
    """A ``TugSettings`` from a TOML file: the fields at top level or in a ``[tug]`` table.

    ``base = "reference"`` starts from the reference simulator's scenario instead of the defaults.
    Errors name the file and the field."""
    p = Path(path)
    data = read_toml(p, "tug settings file")
    data = dict(data.get("tug", data))
    try:
        return settings(data.pop("base", None), **data)
    except ValueError as e:
        raise ValueError(f"{p}: {e}") from e


def settings(base: TugSettings | dict[str, Any] | str | None = None, **overrides: Any) -> TugSettings:
    """A validated ``TugSettings``: ``base`` (None: the defaults; "reference": the reference
    simulator's scenario; a dict or another TugSettings) with keyword overrides."""
    if base is None or base == "default":
        s = TugSettings()
    elif base == "reference":
        s = reference_tug_scenario()
    elif isinstance(base, TugSettings):
        s = base.copy()
    elif isinstance(base, dict):
        s = TugSettings.from_dict(base)
    elif isinstance(base, (str, Path)) and str(base).endswith(".toml"):
        s = load_settings(base)
    else:
        raise ValueError(f"base = {base!r}: expected None, 'reference', a dict, a TugSettings or a .toml path")
    d = s.to_dict()
    for k, v in overrides.items():
        if k not in d:
            raise ValueError(f"{k} = {v!r}: unknown field; known: {', '.join(TugSettings.field_names)}")
        d[k] = v
    return TugSettings.from_dict(d)


@dataclass
class TugResult:
    """One tug run: the summary, and the samples as arrays (``series[name]``, names in COLUMNS)."""

    settings: TugSettings
    status: str
    message: str
    series: dict[str, np.ndarray] = field(repr=False)
    t_end_s: float
    delta_a_m: float
    dv_S_m_s: float
    dv_T_m_s: float
    propellant_kg: float
    min_separation_m: float
    max_separation_m: float
    T_rot_ratio: float
    steps: int
    rhs_evals: int
    wall_s: float
    phases: list[dict[str, Any]] = field(default_factory=list)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.series[name]

    @property
    def days(self) -> np.ndarray:
        return self.series["t_s"] / 86400.0

    def summary(self) -> dict[str, float | str]:
        """The run in one dict (what ``touchless tug`` prints and the study tabulates)."""
        return {
            "name": self.settings.name,
            "status": self.status,
            "days": self.t_end_s / 86400.0,
            "delta_a_km": self.delta_a_m / 1e3,
            "dv_S_m_s": self.dv_S_m_s,
            "dv_T_m_s": self.dv_T_m_s,
            "propellant_kg": self.propellant_kg,
            "separation_min_m": self.min_separation_m,
            "separation_max_m": self.max_separation_m,
            "T_rot_ratio": self.T_rot_ratio,
            "thrust_final_mN": float(self.series["thrust_N"][-1] * 1e3),
            "wall_s": self.wall_s,
        }

    def __repr__(self) -> str:
        return (f"TugResult({self.settings.name!r}, {self.status}, {self.t_end_s / 86400:.2f} d, "
                f"da = {self.delta_a_m / 1e3:.3f} km, dV_S = {self.dv_S_m_s:.3f} m/s, "
                f"propellant = {self.propellant_kg:.3g} kg, wall = {self.wall_s:.3g} s)")


def run(base: TugSettings | dict[str, Any] | str | None = None, **overrides: Any) -> TugResult:
    """Runs the tug (docs/tractor.md §3). A run that fails numerically returns its samples up to
    the failure with ``status == "failed"`` and the message; bad settings raise ValueError."""
    s = settings(base, **overrides)
    return _result(s, _core.run_tug(s))


def _result(s: TugSettings, d: dict[str, Any]) -> TugResult:
    samples = np.asarray(d.pop("samples"))
    cols = d.pop("columns")
    series = {c: samples[:, i].copy() for i, c in enumerate(cols)}
    return TugResult(settings=s, series=series, **d)


def _phase(p: TugPhase | dict[str, Any], i: int) -> TugPhase:
    if isinstance(p, TugPhase):
        return p
    if not isinstance(p, dict):
        raise TypeError(f"phases[{i}] = {p!r}: expected a TugPhase or a dict of its fields")
    try:
        return TugPhase.from_dict(p)
    except ValueError as e:
        raise ValueError(f"phases[{i}].{e}") from e


def mission(base: TugSettings | dict[str, Any] | str | None = None,
            phases: list[TugPhase | dict[str, Any]] | None = None, **overrides: Any) -> TugResult:
    """Runs a mission: the phases in order in one integration (docs/tractor.md §3.2). ``base``
    and ``overrides`` give the craft, orbit, gains and perturbations as for :func:`run` (a
    mission TOML file gives the phases too, as ``[[phase]]`` tables); each phase its set-point,
    potentials, law and exits. ``result.phases`` has each phase's span, exit, Delta-a,
    Delta-V and propellant."""
    if isinstance(base, (str, Path)) and str(base).endswith(".toml"):
        s, file_phases = load_mission(base)
        s = settings(s, **overrides)
        phases = phases if phases is not None else file_phases
    else:
        s = settings(base, **overrides)
    if not phases:
        raise ValueError("phases = []: a mission needs at least one phase")
    ps = [_phase(p, i) for i, p in enumerate(phases)]
    return _result(s, _core.run_mission(s, ps))


def load_mission(path: str | Path) -> tuple[TugSettings, list[TugPhase]]:
    """A mission file: the settings in ``[tug]`` (as :func:`load_settings`) and the phases as
    ``[[phase]]`` tables of TugPhase fields. Errors name the file, the phase and the field."""
    p = Path(path)
    data = read_toml(p, "mission file")
    tug = dict(data.get("tug", {}))
    raw = data.get("phase", [])
    if not isinstance(raw, list) or not raw:
        raise ValueError(f"{p}: a mission file needs at least one [[phase]] table")
    try:
        s = settings(tug.pop("base", None), **tug)
        return s, [_phase(q, i) for i, q in enumerate(raw)]
    except (ValueError, TypeError) as e:
        raise ValueError(f"{p}: {e}") from e


def gauss_rate_m_s(F_t_N: float, m_T_kg: float, a_m: float, mu: float = 3.986004418e14) -> float:
    """[m/s] da/dt of a circular orbit under a tangential force F_t (Gauss): 2 F_t / (m n)."""
    n = math.sqrt(mu / a_m**3)
    return 2.0 * F_t_N / (m_T_kg * n)


def steady_thrust_N(F_es_N: float, m_S_kg: float, m_T_kg: float) -> float:
    """[N] the thrust that holds the pair in formation against the attraction F_es:
    (m_S + m_T)/m_T F_es (both craft then share the acceleration F_es/m_T)."""
    return (m_S_kg + m_T_kg) / m_T_kg * F_es_N
