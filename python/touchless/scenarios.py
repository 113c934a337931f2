# SPDX-License-Identifier: BSD-3-Clause
"""Scenarios: presets, keyword overrides and TOML scenario files (docs/model.md §7).

A scenario is a :class:`touchless.Scenario` (the C++ struct, every parameter of docs/model.md
with its default). Field names carry their units (``hours``, ``phi_T_V``,
``omega0_BN_B_rad_s``); enums are strings. ``omega0_deg_s`` and ``omega_sat_deg_s`` are
accepted everywhere in place of the radian fields.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from . import _core
from ._core import OrbitOptimizerSettings, Scenario
from .models import read_toml

__all__ = ["load_scenario", "presets", "scenario"]

#: Names accepted in place of a stored field (value converted from deg/s), as bound in C++.
ALIASES: dict[str, str] = dict(Scenario.aliases)

#: One-line descriptions of the paper presets (docs/model.md §7), for ``touchless list``.
PRESET_DESCRIPTIONS = {
    "fig6": "Figs 6-7: omega0 (-1.374, 0.5, 1.374) deg/s, optimized orbit, 3-sphere control",
    "fig6-lf": "Figs 6-7: omega0 (-1.374, 0.5, 1.374) deg/s, lead-follower orbit, 3-sphere control",
    "fig8": "Figs 8-9: omega0 (0.9, 1.7, -0.6) deg/s, optimized orbit, 3-sphere control",
    "fig8-lf": "Figs 8-9: omega0 (0.9, 1.7, -0.6) deg/s, lead-follower orbit, 3-sphere control",
    "fig10": "Figs 10-11: as fig8 with 2-sphere control",
    "fig12": "Figs 12-13: as fig8 with 1-sphere control",
    "fig14": "Fig 14: as fig8 with the offset mass at the +x edge (inertia eq 6)",
    "cylinder": "as fig8 (orbit, tumble, potentials) for the 3 m x 9 m, 2000 kg cylindrical rocket body "
    "(field-fitted 3-sphere MSM models, docs/fields.md)",
}


def presets() -> list[str]:
    """Names of the paper presets (docs/model.md §7)."""
    return list(_core.preset_names())


#: Fields holding an MSM sphere model: a dict, None, or a model name / file (touchless.models).
MODEL_FIELDS = ("truth_model", "control_model")


def _merged(base: Scenario, overrides: Mapping[str, Any], base_dir: Path | None = None) -> dict[str, Any]:
    """base.to_dict() with overrides applied: aliases replace their field, a dict for
    ``optimizer`` is merged into the base settings, a string or path for truth_model /
    control_model is loaded with touchless.models.load_model (relative to base_dir)."""
    from . import tables  # noqa: PLC0415 (tables imports _core only)
    from .models import load_model  # noqa: PLC0415 (models imports _core only)

    d = base.to_dict()
    tabulated = None
    known = (*Scenario.field_names, *ALIASES)
    for key, value in overrides.items():
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(f"{key} = {value!r}: unknown field{hint}; known: {', '.join(known)}")
        if key in ALIASES and ALIASES[key] not in overrides:
            d.pop(ALIASES[key], None)
        if key == "optimizer" and isinstance(value, Mapping):
            value = {**d["optimizer"], **value}
        if key == "truth_model" and isinstance(value, str) and value.startswith(tables.PREFIX):
            tabulated = (value, *tables.parse_spec(value))  # built below, once every field is set
            if tabulated[1] == tables.BEM:
                continue  # the boundary-element table is the truth: no MSM truth model
            value = tabulated[1]
        if key in MODEL_FIELDS and isinstance(value, (str, os.PathLike)):
            try:
                value = load_model(value, base_dir)
            except ValueError as e:
                raise ValueError(f"{key} = {str(value)!r}: {e}") from None
        d[key] = value
    if tabulated is not None:  # issue 20: the table of this truth, servicer, k_c and CM
        spec, model, grid = tabulated
        ensure = _ensure_bem_table if model == tables.BEM else tables.ensure_table
        try:
            d["truth_table"] = str(ensure(Scenario.from_dict({**d, "truth_table": ""}), grid))
        except ValueError as e:
            raise ValueError(f"truth_model = {spec!r}: {e}") from None
    return d


def _ensure_bem_table(s: Scenario, grid: Mapping[str, Any]) -> Any:
    """touchless.fields.table.ensure, or a ValueError when the fields extra is missing."""
    try:
        from .fields import table as bem_table  # noqa: PLC0415 (needs the fields extra)
    except ImportError as e:
        raise ValueError(f"the boundary-element table needs the 'fields' extra (bempp-cl): {e}") from None
    return bem_table.ensure(s, grid)


def scenario(name: str | Scenario | None = None, /, **overrides: Any) -> Scenario:
    """A validated scenario: the preset ``name`` (or a copy of a Scenario, or the defaults
    for None) with ``overrides`` applied by field name, e.g.
    ``scenario("fig8", orbit="lead-follower", control_spheres=2, hours=24)``.

    Enums take strings ('lead-follower' | 'optimized' | 'custom', 'continuous' |
    'sampled', 'hill' | 'inertial', 'orbit' | 'fixed-inertial', offset_mass 'bus' |
    'x-edge'); ``omega0_deg_s=(wx, wy, wz)`` gives the initial rate in deg/s;
    ``optimizer={"starts": 4}`` changes optimizer settings; ``target="cylinder"`` selects the
    rocket body; ``truth_model`` / ``control_model`` take a model dict, a model name
    ('table3-3', 'generated-200', ...) or a model file (touchless.models); ``truth_model =
    'tabulated:<model>'`` selects the model's tabulated truth (touchless.tables). Unknown names and
    bad values raise ValueError naming the key and the value.
    """
    if name is None:
        base = Scenario()
    elif isinstance(name, Scenario):
        base = name
    elif isinstance(name, str):
        base = _core.preset(name)
    else:
        raise TypeError(f"scenario name must be a preset name, a Scenario or None, not {type(name).__name__}")
    if not overrides:
        base = base.copy()
        base.validate()
        return _checked(base)
    return _checked(Scenario.from_dict(_merged(base, overrides)))


def _checked(s: Scenario) -> Scenario:
    """s, its truth table (if any) read and checked against it (issue 20; validate() does not
    read files, so that a saved result stays loadable without its table)."""
    if s.truth_table:
        _core.check_truth_table(s)
    return s


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Reads a TOML scenario file.

    An optional ``preset = "fig8"`` key gives the starting point (default: the defaults);
    every other top-level key is a Scenario field (or an alias such as ``omega0_deg_s``);
    the table ``[optimizer]`` sets optimizer fields. ``truth_model`` / ``control_model`` are a
    model name, a model file (relative to this file) or a table ``{radius_m, position_O_m,
    ...}``. ``name`` defaults to the file's stem.
    Unknown keys and bad values raise ValueError naming the file, the key and the value.
    """
    path = Path(path)
    data = read_toml(path, "scenario file")
    preset = data.pop("preset", None)
    if preset is not None and not isinstance(preset, str):
        raise ValueError(f"{path}: preset = {preset!r}: expected a preset name, one of {', '.join(presets())}")
    if "optimizer" in data and not isinstance(data["optimizer"], Mapping):
        raise ValueError(f"{path}: optimizer = {data['optimizer']!r}: expected a table [optimizer]")
    data.setdefault("name", path.stem)
    try:
        base = _core.preset(preset) if preset is not None else Scenario()
        return _checked(Scenario.from_dict(_merged(base, data, path.parent)))
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


def optimizer_settings(**fields: Any) -> OrbitOptimizerSettings:
    """OrbitOptimizerSettings from keyword fields (r_star_m, upper_bound_m, samples,
    starts, seed, xtol_rel, max_evals); ValueError for unknown names or bad values."""
    return OrbitOptimizerSettings.from_dict(fields)


def _scenario_html(self: Scenario) -> str:
    """A notebook's view of a scenario: name, horizon, and every field that differs from the
    defaults (as the exact ``repr``, which lists the same fields), one row each."""
    import html

    d, d0 = self.to_dict(), Scenario().to_dict()
    rows = [("name", repr(self.name)), ("hours", f"{self.hours:g} h")]
    rows += [(k, repr(v)) for k, v in d.items() if k not in ("name", "hours") and v != d0[k]]
    body = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>" for k, v in rows)
    return f"<table><tr><th colspan=2>Scenario</th></tr>{body}</table>"


Scenario._repr_html_ = _scenario_html  # type: ignore[attr-defined]
