# SPDX-License-Identifier: BSD-3-Clause
"""The electrostatic tractor: the servicer tugs the target to a higher orbit (docs/tractor.md).

    >>> from touchless import tractor
    >>> r = tractor.run(hours=24.0)                     # Basilisk's reorbit scenario, engine law
    >>> 2400 < r.delta_a_m < 2500                       # [m] the target's rise in one day
    True

Settings are a ``TugSettings`` (every field with its unit in ``TugSettings.field_info``), a
dict of its fields, or a TOML file with a ``[tug]`` table; keywords override any of them.

A mission whose first phase has ``kind = "detumble"`` is a removal (docs/tractor.md §3.3): that
phase is a run of the detumble engine (``touchless.simulate``: any guidance, law, model,
charging, sensing), its ``scenario`` table the Scenario fields; the tug phases follow from the
state it left, and ``result.detumble`` holds its Result.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .models import read_toml
from ._core import TugPhase, TugSettings, et_spherical_reference, reference_tug_scenario, tug_thrust

__all__ = [
    "DetumblePhase",
    "TugPhase",
    "TugResult",
    "TugSettings",
    "et_spherical_reference",
    "gauss_rate_m_s",
    "load_mission",
    "load_settings",
    "mission",
    "reference_tug_scenario",
    "removal",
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


def _quat_from_mrp(where: str, sigma: Any) -> list[float]:
    """The quaternion (scalar first) of an MRP: ((1 - s^2), 2 sigma) / (1 + s^2)."""
    sig = np.asarray(sigma, dtype=float) if not isinstance(sigma, (str, bool)) else np.array([])
    if sig.shape != (3,) or not np.all(np.isfinite(sig)):
        raise ValueError(f"{where}sigma0_BN = {sigma!r}: expected 3 finite numbers (an MRP)")
    s2 = float(sig @ sig)
    return [(1 - s2) / (1 + s2), *(2 * sig / (1 + s2)).tolist()]


#: Old spellings of tug settings and phase fields that still load, converted here at the
#: edge: old -> (new, conversion): a factor (new = factor x old, numbers or vectors) or a
#: function. The tug settings share the detumble Scenario's names and units for the same
#: concept (a horizon in hours, a sample spacing, the tumble's rate and attitude).
RENAMED: dict[str, tuple[str, Any]] = {
    "output_step_s": ("output_dt_s", 1.0),
    "days": ("hours", 24.0),
    "max_days": ("max_hours", 24.0),
    "omega0_B_deg_s": ("omega0_BN_B_rad_s", math.pi / 180.0),
    "sigma0_BN": ("quat0_BN", _quat_from_mrp),
}


def _renamed(d: dict[str, Any], where: str = "") -> dict[str, Any]:
    out = dict(d)
    for old, (new, conv) in RENAMED.items():
        if old in out:
            if new in out:
                raise ValueError(f"{where}{old} and {where}{new} both given: {old} is the old name of {new}; "
                                 f"give {new}")
            v = out.pop(old)
            if callable(conv):
                v = conv(where, v)
                unit = " (converted)"
            elif conv != 1.0:
                vals = v if isinstance(v, (list, tuple, np.ndarray)) else [v]
                if any(isinstance(x, bool) or not isinstance(x, (int, float, np.floating, np.integer)) for x in vals):
                    raise TypeError(f"{where}{old} = {v!r}: expected numbers")
                v = [conv * float(x) for x in vals] if isinstance(v, (list, tuple, np.ndarray)) else conv * v
                unit = f" ({new} = {conv:g} x {old})"
            else:
                unit = ""
            warnings.warn(f"{where}{old} is now {new}{unit}", DeprecationWarning, stacklevel=3)
            out[new] = v
    return out


def settings(base: TugSettings | dict[str, Any] | str | None = None, **overrides: Any) -> TugSettings:
    """A validated ``TugSettings``: ``base`` (None: the defaults; "reference": the reference
    simulator's scenario; a dict or another TugSettings) with keyword overrides. An old
    spelling (:data:`RENAMED`) loads with a DeprecationWarning."""
    overrides = _renamed(overrides)
    if base is None or base == "default":
        s = TugSettings()
    elif base == "reference":
        s = reference_tug_scenario()
    elif isinstance(base, TugSettings):
        s = base.copy()
    elif isinstance(base, dict):
        s = TugSettings.from_dict(_renamed(base))
    elif isinstance(base, (str, Path)) and str(base).endswith(".toml"):
        s = load_settings(base)
    else:
        raise ValueError(f"base = {base!r}: expected None, 'reference', a dict, a TugSettings or a .toml path")
    d = s.to_dict()
    aliases = dict(TugSettings.aliases)  # omega0_deg_s: the Scenario's alias of omega0_BN_B_rad_s
    for k, v in overrides.items():
        if k in aliases:
            if aliases[k] in overrides:
                raise ValueError(f"{k} and {aliases[k]} both given: they set the same field")
            d.pop(aliases[k], None)
        elif k not in d:
            raise ValueError(f"{k} = {v!r}: unknown field; known: {', '.join(TugSettings.field_names)} "
                             f"(or {', '.join(aliases)})")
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
    #: a removal's detumble phase: the detumble engine's Result (every array; savable, viewable)
    detumble: Any = field(default=None, repr=False)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.series[name]

    # What a sweep reads of a run (touchless.sweep runner=...): a removal that does not
    # detumble or touches is a completed run with that status; only a numerical failure is not.
    @property
    def completed(self) -> bool:
        return self.status != "failed"

    @property
    def error(self) -> str:
        return self.message if self.status == "failed" else ""

    def __len__(self) -> int:
        return len(self.series["t_s"]) + (len(self.detumble) if self.detumble is not None else 0)

    def save(self, path: str | Path) -> Path:
        """A removal's detumble phase as an HDF5 Result (touchless.load); the tug engine's
        samples are in ``series`` (``touchless mission`` writes them as CSV)."""
        if self.detumble is None:
            raise ValueError("save: only a removal's detumble phase is saved as a Result file")
        return self.detumble.save(path)

    @property
    def days(self) -> np.ndarray:
        return self.series["t_s"] / 86400.0

    @property
    def hours(self) -> np.ndarray:
        return self.series["t_s"] / 3600.0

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
            "thrust_final_mN": float(self.series["thrust_N"][-1] * 1e3) if len(self.series["thrust_N"]) else 0.0,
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


@dataclass
class DetumblePhase:
    """A removal's first phase, run by the detumble engine (docs/tractor.md §3.3).

    ``scenario``: Scenario fields (``base``: the preset, default ``"fig8"``), e.g.
    ``{"guidance": "hold"}``. The mission fills what it owns: the tumble (the tug settings'
    ``omega0_BN_B_rad_s`` and ``quat0_BN``), the servicer's radius and mass, ``k_c``, ``hours``
    (``max_hours``) and ``stop_T_ratio`` (``T_ratio``); the scenario may repeat them only with
    the same values."""

    name: str = "detumble"
    T_ratio: float = 0.01
    max_hours: float = 720.0
    scenario: dict[str, Any] = field(default_factory=dict)

    KEYS = ("name", "kind", "T_ratio", "max_hours", "scenario")

    @classmethod
    def from_dict(cls, d: dict[str, Any], i: int = 0) -> "DetumblePhase":
        d = _renamed(d, f"phases[{i}].")
        for k in d:
            if k not in cls.KEYS:
                raise ValueError(f"phases[{i}].{k} = {d[k]!r}: unknown field of a detumble phase; known: "
                                 f"{', '.join(cls.KEYS)} (the detumble engine's fields go in its 'scenario' table)")
        if d.get("kind", "detumble") != "detumble":
            raise ValueError(f"phases[{i}].kind = {d['kind']!r}: a DetumblePhase has kind 'detumble'")
        sc = d.get("scenario", {})
        if not isinstance(sc, dict):
            raise TypeError(f"phases[{i}].scenario = {sc!r}: expected a table of Scenario fields")
        for k in ("T_ratio", "max_hours"):
            v = d.get(k, getattr(cls, k))
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"phases[{i}].{k} = {v!r}: must be a positive number")
        return cls(name=str(d.get("name", "detumble")), T_ratio=float(d.get("T_ratio", cls.T_ratio)),
                   max_hours=float(d.get("max_hours", cls.max_hours)), scenario=dict(sc))

    def build(self, s: TugSettings) -> Any:
        """The Scenario this phase runs, for the mission's settings ``s``."""
        from .scenarios import scenario

        sc = dict(self.scenario)
        base = sc.pop("base", "fig8")
        owned = {"name": self.name, "omega0_BN_B_rad_s": np.asarray(s.omega0_BN_B_rad_s).tolist(),
                 "quat0_BN": np.asarray(s.quat0_BN).tolist(),
                 "servicer_radius_m": s.servicer_radius_m, "servicer_mass_kg": s.servicer_mass_kg, "k_c": s.k_c,
                 "hours": self.max_hours, "stop_T_ratio": self.T_ratio}
        for k, v in owned.items():
            if k in sc and k != "name" and not np.array_equal(np.asarray(sc[k], dtype=float), np.asarray(v)):
                raise ValueError(f"phases[0].scenario.{k} = {sc[k]!r}: the mission sets it to {v!r} "
                                 "(from the tug settings or the phase); set it there")
        try:
            return scenario(base, **{**sc, **owned})
        except ValueError as e:
            raise ValueError(f"phases[0].scenario: {e}") from e


def _phase(p: TugPhase | DetumblePhase | dict[str, Any], i: int) -> TugPhase | DetumblePhase:
    detumble = isinstance(p, DetumblePhase) or (isinstance(p, dict) and p.get("kind") == "detumble")
    if detumble and i > 0:
        raise ValueError(f"phases[{i}].kind = 'detumble': only a removal's first phase detumbles "
                         "(the detumble engine's run)")
    if isinstance(p, (TugPhase, DetumblePhase)):
        return p
    if not isinstance(p, dict):
        raise TypeError(f"phases[{i}] = {p!r}: expected a TugPhase, a DetumblePhase or a dict of its fields")
    if detumble:
        return DetumblePhase.from_dict(p, i)
    try:
        return TugPhase.from_dict({"name": p.get("kind", "phase"), **_renamed(p, f"phases[{i}].")})  # unnamed: by kind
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
    if isinstance(ps[0], DetumblePhase):
        if len(ps) < 2:
            raise ValueError("phases: a removal needs phases after its detumble (a transfer or a tug)")
        return _removal(s, ps[0].build(s), ps[1:])
    return _result(s, _core.run_mission(s, ps))


def _removal(s: TugSettings, detumble: Any, phases: list[TugPhase | DetumblePhase]) -> TugResult:
    from .result import Result

    d = _core.run_removal(detumble, s, phases)
    core = d.pop("detumble")
    r = _result(s, d)
    r.detumble = Result.from_core(core)
    return r


def removal(mission_file: str | Path, detumble: Any) -> TugResult:
    """The removal of ``mission_file`` (a file whose first phase is a detumble) with its detumble
    phase's scenario replaced by ``detumble`` (a Scenario that already carries the mission's
    tumble, craft, ``hours`` and ``stop_T_ratio``: what the removal study samples and sweeps)."""
    s, phases = load_mission(mission_file)
    if not isinstance(phases[0], DetumblePhase):
        raise ValueError(f"{mission_file}: phases[0].kind: a removal's first phase is a detumble")
    return _removal(s, detumble, phases[1:])


def load_mission(path: str | Path) -> tuple[TugSettings, list[TugPhase | DetumblePhase]]:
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
