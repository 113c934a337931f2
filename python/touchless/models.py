# SPDX-License-Identifier: BSD-3-Clause
"""MSM sphere models by name or file, for ``Scenario.truth_model`` / ``control_model``.

A model is a dict ``{name, radius_m (n), position_O_m (n x 3), provenance}``: radii [m]
and sphere centres [m] in the target body frame B, measured from the target's origin O
(the bus centre for the box-and-panel, as paper Table 3 gives them; the cylinder's centre
for the rocket body). The engine shifts them to the CM it uses them with.

Names:

* ``table3-1``, ``table3-2``, ``table3-3`` - paper Table 3 (box-and-panel);
* ``generated-N`` (10 <= N <= 400) - the generated lattice model of the box-and-panel
  (a heuristic stand-in, capacitance-matched to Table 3's 3-sphere model, not a field fit);
* ``cylinder-equal-N`` (N = 1..3) - equal spheres on the rocket body's axis,
  capacitance-matched to an empirical cylinder formula (exactly axisymmetric; the
  cylinder's defaults are the field-fitted ``cylinder-vmsm-N``);

Files are TOML::

    name = "table3-3"
    provenance = "paper Table 3"
    units = "m"
    frame = "B, origin O at the bus centre"
    radius_m = [2.03949, 1.323119, 1.120085]
    position_O_m = [[0.0, 0.0, 0.0], [-0.008373, 1.318888, 1.55456], [-0.166258, 4.583897, 8.971854]]

Floats are written with ``repr`` so that a save/load round trip is exact.

Basilisk's form (docs/basilisk.md §2): ``msmForceTorque.addSpacecraftToModel`` takes a list of
radii and a list of body-frame centres from the craft's body origin.
:func:`basilisk_spheres` gives them for any model, :func:`save_basilisk_csv` writes them as a
CSV of ``x_m,y_m,z_m,r_m`` (comment lines ``#`` state the model, the frame and the origin) and
:func:`load_basilisk_csv` (or :func:`load_model` with a ``.csv`` path, so also
``truth_model="spheres.csv"``) reads one back as a model. The centres are written from
``origin_B`` [m] (given in B from O; default O itself): pass the CM
(``touchless.box_and_panel().cm_B_m``) to make Basilisk's body origin the CM, about which
touchless takes the target torque.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from . import _core

__all__ = [
    "basilisk_spheres",
    "load_basilisk_csv",
    "load_model",
    "model_names",
    "save_basilisk_csv",
    "save_model",
    "validate_model",
]

FRAME_BOX = "B, origin O at the bus centre"
FRAME_CYLINDER = "B, origin O at the cylinder centre"
_KEYS = ("name", "provenance", "units", "frame", "radius_m", "position_O_m")


#: Models fitted to the boundary-element field, shipped with the package (written by
#: ``touchless study fidelity``; docs/fields.md): loadable by their file stem.
FITTED_DIR = Path(__file__).parent / "data" / "models"


def fitted_model_names() -> list[str]:
    """Names of the shipped field-fitted models (e.g. ``box-and-panel-vmsm-3``)."""
    return sorted(p.stem for p in FITTED_DIR.glob("*.toml"))


def model_names() -> list[str]:
    """Patterns of the built-in model names, then the shipped fitted models."""
    return ["table3-1", "table3-2", "table3-3", "generated-N (10..400)", "cylinder-equal-N (1..3)",
            *fitted_model_names()]


def _model(name: str, radii: Any, positions: Any, provenance: str) -> dict[str, Any]:
    return {
        "name": name,
        "radius_m": [float(r) for r in radii],
        "position_O_m": [[float(x) for x in row] for row in positions],
        "provenance": provenance,
    }


def _builtin(name: str) -> dict[str, Any] | None:
    m = re.fullmatch(r"table3-([123])", name)
    if m:
        n = int(m.group(1))
        r, p = _core.msm_model(n, cm=(0.0, 0.0, 0.0))  # positions from O
        return _model(name, r, p, f"paper Table 3, {n}-sphere MSM model of the box-and-panel")
    m = re.fullmatch(r"generated-(\d+)", name)
    if m:
        n = int(m.group(1))
        if not 10 <= n <= 400:
            raise ValueError(f"model {name!r}: a generated model has 10..400 spheres")
        r, p = _core.msm_model(n, cm=(0.0, 0.0, 0.0))
        return _model(
            name, r, p,
            f"touchless generated {n}-sphere lattice model of the box-and-panel, capacitance-matched to "
            "Table 3's 3-sphere model (heuristic, not a field fit)"
        )
    m = re.fullmatch(r"cylinder-equal-(\d+)", name)
    if m:
        n = int(m.group(1))
        if not 1 <= n <= 3:
            raise ValueError(f"model {name!r}: the equal-sphere cylinder model has 1..3 spheres")
        r, p = _core.cylinder_equal_sphere_model(n)
        return _model(
            name, r, p,
            f"{n} equal spheres on the axis of the 3 m x 9 m cylinder, capacitance-matched to "
            "C = eps0 a [8 + 4.1 (L/a)^0.76] (a comparison model, not a field fit)"
        )
    return None


def _finite_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def validate_model(model: Mapping[str, Any], source: str = "model") -> dict[str, Any]:
    """Checks the structure and values of a model dict; returns a clean copy with the
    engine's keys (name, radius_m, position_O_m, provenance). ValueError names ``source``
    and the key (e.g. ``radius_m[4]``)."""
    if not isinstance(model, Mapping):
        raise ValueError(f"{source}: expected a table/dict, not {type(model).__name__}")
    unknown = [k for k in model if k not in _KEYS]
    if unknown:
        raise ValueError(f"{source}: {unknown[0]} = {model[unknown[0]]!r}: unknown key; known: {', '.join(_KEYS)}")
    for key in ("radius_m", "position_O_m"):
        if key not in model:
            raise ValueError(f"{source}: missing key {key}")
    units = model.get("units", "m")
    if units != "m":
        raise ValueError(f"{source}: units = {units!r}: must be 'm'")
    for key in ("name", "provenance", "frame"):
        if key in model and not isinstance(model[key], str):
            raise ValueError(f"{source}: {key} = {model[key]!r}: expected a string")
    if "frame" in model and not model["frame"].startswith("B"):
        raise ValueError(f"{source}: frame = {model['frame']!r}: must be the body frame B ('B, origin O at ...')")
    radii = model["radius_m"]
    if isinstance(radii, (str, bytes)) or not hasattr(radii, "__len__"):
        raise ValueError(f"{source}: radius_m = {radii!r}: expected an array of radii [m]")
    radii = list(radii)
    if not radii:
        raise ValueError(f"{source}: radius_m = []: a model needs at least one sphere")
    for i, r in enumerate(radii):
        if not _finite_number(r) or not r > 0:
            raise ValueError(f"{source}: radius_m[{i}] = {r!r}: must be a finite number > 0")
    pos = model["position_O_m"]
    if isinstance(pos, (str, bytes)) or not hasattr(pos, "__len__"):
        raise ValueError(f"{source}: position_O_m = {pos!r}: expected an n x 3 array [m]")
    pos = [list(row) if hasattr(row, "__len__") and not isinstance(row, str) else row for row in pos]
    if len(pos) != len(radii):
        raise ValueError(
            f"{source}: position_O_m has {len(pos)} rows: must equal the number of radii ({len(radii)})"
        )
    for i, row in enumerate(pos):
        if not isinstance(row, list) or len(row) != 3:
            raise ValueError(f"{source}: position_O_m[{i}] = {row!r}: expected [x, y, z] [m]")
        for a, x in enumerate(row):
            if not _finite_number(x):
                raise ValueError(f"{source}: position_O_m[{i}][{a}] = {x!r}: must be a finite number")
    return {
        "name": model.get("name", "custom"),
        "radius_m": [float(r) for r in radii],
        "position_O_m": [[float(x) for x in row] for row in pos],
        "provenance": model.get("provenance", ""),
    }


def load_model(name_or_path: str | os.PathLike[str], base_dir: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """A model dict ``{name, radius_m, position_O_m, provenance}`` (what Scenario.truth_model
    takes) from a built-in name (see the module docstring), a TOML file or a Basilisk CSV
    (``.csv``, :func:`load_basilisk_csv`); relative paths are taken from ``base_dir`` when
    given. ValueError names the file and the key (or line)."""
    if isinstance(name_or_path, str):
        builtin = _builtin(name_or_path)
        if builtin is not None:
            return builtin
        if "/" not in name_or_path and (FITTED_DIR / f"{name_or_path}.toml").exists():
            name_or_path = FITTED_DIR / f"{name_or_path}.toml"
    path = Path(name_or_path)
    if base_dir is not None and not path.is_absolute():
        path = Path(base_dir) / path
    if not path.exists():
        raise ValueError(
            f"model {str(name_or_path)!r}: neither a built-in name ({', '.join(model_names())}) nor an existing file"
        )
    if path.suffix.lower() == ".csv":
        return load_basilisk_csv(path)
    data = read_toml(path, "model file")
    model = validate_model(data, str(path))
    if "name" not in data:
        model["name"] = path.stem
    return model


def read_toml(path: str | os.PathLike[str], what: str) -> dict[str, Any]:
    """The table of a TOML file; ValueError names the file and the fault (not TOML, not UTF-8,
    unreadable). ``what`` names the kind of file in the message."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: not valid TOML: {e}") from None
    except UnicodeDecodeError as e:  # TOML is UTF-8 (found by fuzzing: the message lacked the file)
        raise ValueError(f"{path}: not valid TOML: not UTF-8 ({e.reason} at byte {e.start})") from None
    except OSError as e:
        raise ValueError(f"{path}: cannot read {what}: {e.strerror}") from None


def _default_frame(model: Any, clean: Mapping[str, Any]) -> str:
    """The frame a model file states: the model's own, else the cylinder's for names starting
    'cylinder', else the box-and-panel's."""
    given = model.get("frame") if isinstance(model, Mapping) else None
    return given or (FRAME_CYLINDER if clean["name"].startswith("cylinder") else FRAME_BOX)


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def save_model(model: Mapping[str, Any], path: str | os.PathLike[str], frame: str | None = None) -> Path:
    """Writes a model dict (as load_model returns, or Scenario.truth_model) as a TOML model
    file; floats with repr, so load_model(save_model(m, p)) reproduces the values exactly.
    ``frame`` describes B and O (default: the cylinder's for names starting 'cylinder', else
    the box-and-panel's)."""
    path = Path(path)
    clean = validate_model(model, f"save_model({str(path)!r})")
    frame = frame or _default_frame(model, clean)
    lines = [
        f"name = {_toml_str(clean['name'])}",
        f"provenance = {_toml_str(clean['provenance'])}",
        'units = "m"',
        f"frame = {_toml_str(frame)}",
        "radius_m = [" + ", ".join(repr(r) for r in clean["radius_m"]) + "]",
        "position_O_m = [",
        *("  [" + ", ".join(repr(x) for x in row) + "]," for row in clean["position_O_m"]),
        "]",
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


#: The column header of a Basilisk sphere CSV: centre x, y, z and radius, in metres.
BASILISK_HEADER = "x_m,y_m,z_m,r_m"
_CSV_KEYS = ("name", "provenance", "frame", "origin_B_m")


def _origin(origin_B: Any, source: str) -> list[float]:
    if isinstance(origin_B, (str, bytes)) or not hasattr(origin_B, "__len__") or len(origin_B) != 3:
        raise ValueError(f"{source}: origin_B = {origin_B!r}: expected [x, y, z] [m] in B, from O")
    out = []
    for a, x in enumerate(origin_B):
        try:
            v = float(x) if not isinstance(x, (bool, str, bytes)) else math.nan
        except (TypeError, ValueError):
            v = math.nan
        if not math.isfinite(v):
            raise ValueError(f"{source}: origin_B[{a}] = {x!r}: must be a finite number")
        out.append(v)
    return out


def basilisk_spheres(
    model: Mapping[str, Any] | str | os.PathLike[str], origin_B: Any = (0.0, 0.0, 0.0)
) -> tuple[list[float], list[list[float]]]:
    """The radii [m] and body-frame centres [m] that Basilisk's
    ``msmForceTorque.addSpacecraftToModel`` takes, for a model dict, name or file: centres in
    the target body frame B measured from ``origin_B`` [m] (given in B from the model's origin
    O), i.e. ``position_O_m - origin_B``. Basilisk takes the torque about this point."""
    m = load_model(model) if isinstance(model, (str, os.PathLike)) else validate_model(model)
    o = _origin(origin_B, "basilisk_spheres")
    return list(m["radius_m"]), [[p[a] - o[a] for a in range(3)] for p in m["position_O_m"]]


def _csv_text(s: str) -> str:
    return s.replace("\n", " ")


def save_basilisk_csv(
    model: Mapping[str, Any] | str | os.PathLike[str],
    path: str | os.PathLike[str],
    origin_B: Any = (0.0, 0.0, 0.0),
    frame: str | None = None,
) -> Path:
    """Writes a model as a Basilisk sphere CSV: comment lines (``# name = ...``,
    ``# provenance = ...``, ``# frame = ...``, ``# origin_B_m = x, y, z``), the header
    ``x_m,y_m,z_m,r_m``, then one sphere a line, centres from ``origin_B`` [m] (in B from O)
    as :func:`basilisk_spheres`. Floats with repr: :func:`load_basilisk_csv` reads the
    model back exactly (up to the subtraction of origin_B)."""
    path = Path(path)
    source = f"save_basilisk_csv({str(path)!r})"
    m = load_model(model) if isinstance(model, (str, os.PathLike)) else validate_model(model, source)
    o = _origin(origin_B, source)
    radii, centres = basilisk_spheres(m, o)
    frame = frame or _default_frame(model, m)
    lines = [
        "# touchless sphere model for Basilisk msmForceTorque.addSpacecraftToModel (radii, r_SB_B)",
        f"# name = {_csv_text(m['name'])}",
        f"# provenance = {_csv_text(m['provenance'])}",
        f"# frame = {_csv_text(frame)}",
        "# centres x_m, y_m, z_m [m] in B from the body origin origin_B_m (given in B from O); radius r_m [m]",
        "# origin_B_m = " + ", ".join(repr(x) for x in o),
        BASILISK_HEADER,
        *(",".join(repr(v) for v in (*c, r)) for c, r in zip(centres, radii, strict=True)),
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


def load_basilisk_csv(
    path: str | os.PathLike[str], origin_B: Any = None, name: str | None = None
) -> dict[str, Any]:
    """A model dict (usable as Scenario.truth_model / control_model) from a Basilisk sphere
    CSV: lines ``x,y,z,r`` [m] after the header ``x_m,y_m,z_m,r_m``; ``#`` lines are comments,
    of which ``# name = ``, ``# provenance = ``, ``# frame = `` and ``# origin_B_m = x, y, z``
    are read. The centres are taken from ``origin_B`` [m] (in B from O; default: the
    file's origin_B_m line, else O), so position_O_m = row + origin_B. ValueError names the
    file, the line and the fault."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ValueError(f"{path}: cannot read sphere CSV: {e.strerror}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text file") from None
    meta: dict[str, str] = {}
    radii: list[float] = []
    centres: list[list[float]] = []
    header_seen = False
    file_origin: list[float] | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
        where = f"{path}:{number}"
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            body = line[1:].strip()
            key, eq, value = body.partition("=")
            key = key.strip()
            if eq and key in _CSV_KEYS:
                if key in meta:
                    raise ValueError(f"{where}: {key} given twice")
                meta[key] = value.strip()
                if key == "origin_B_m":
                    parts = [v.strip() for v in value.split(",")]
                    try:
                        file_origin = [float(v) for v in parts]
                    except ValueError:
                        raise ValueError(f"{where}: origin_B_m = {value.strip()!r}: expected x, y, z [m]") from None
                    if len(file_origin) != 3 or not all(math.isfinite(v) for v in file_origin):
                        raise ValueError(
                            f"{where}: origin_B_m = {value.strip()!r}: expected 3 finite numbers x, y, z [m]"
                        )
            continue
        if not header_seen:
            if line.replace(" ", "") != BASILISK_HEADER:
                raise ValueError(f"{where}: expected the header {BASILISK_HEADER!r}, got {line!r}")
            header_seen = True
            continue
        fields = [f.strip() for f in line.split(",")]
        if len(fields) != 4:
            raise ValueError(f"{where}: expected 4 values x_m, y_m, z_m, r_m, got {len(fields)}: {line!r}")
        values = []
        for col, f in zip(("x_m", "y_m", "z_m", "r_m"), fields, strict=True):
            try:
                v = float(f)
            except ValueError:
                raise ValueError(f"{where}: {col} = {f!r}: not a number") from None
            if not math.isfinite(v):
                raise ValueError(f"{where}: {col} = {f!r}: must be finite")
            values.append(v)
        if not values[3] > 0:
            raise ValueError(f"{where}: r_m = {fields[3]!r}: a radius must be > 0")
        centres.append(values[:3])
        radii.append(values[3])
    if not header_seen:
        raise ValueError(f"{path}: no header line {BASILISK_HEADER!r}")
    if not radii:
        raise ValueError(f"{path}: no spheres after the header: a model needs at least one sphere")
    if "frame" in meta and not meta["frame"].startswith("B"):
        raise ValueError(f"{path}: frame = {meta['frame']!r}: must be the body frame B ('B, origin O at ...')")
    o = _origin(origin_B, str(path)) if origin_B is not None else (file_origin or [0.0, 0.0, 0.0])
    model = validate_model(
        {
            "name": name or meta.get("name") or path.stem,
            "provenance": meta.get("provenance", f"Basilisk sphere CSV {path.name}"),
            "radius_m": radii,
            "position_O_m": [[c[a] + o[a] for a in range(3)] for c in centres],
        },
        str(path),
    )
    return model
