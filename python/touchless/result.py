# SPDX-License-Identifier: BSD-3-Clause
"""Runs and their results: :func:`run`, :class:`Result`, HDF5 and CSV files."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import field, make_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from . import _core
from ._core import Scenario, SimulationError

__all__ = ["GeometryWarning", "Result", "ResultFileError", "load", "run"]

#: The arrays of a Result, from the engine's one list (visit_arrays in
#: include/touchless/simulator.hpp): (name, C++ name, rows, column labels, unit, description),
#: rows "sample" (one per output sample), "once" (X_r) or "transition" (charging_transition).
ARRAY_INFO: tuple[tuple[str, str, str, tuple[str, ...], str, str], ...] = tuple(_core.Result.array_info)

#: The arrays saved as datasets and CSV columns: name -> (units, description).
ARRAYS: dict[str, tuple[str, str]] = {n: (u, d) for n, _, rows, _, u, d in ARRAY_INFO if rows != "transition"}

#: The C++ names of the arrays (units in the name, as in the engine's Result), accepted
#: as attributes of :class:`Result`: C++ name -> the short name used here and in files.
UNIT_NAMES: dict[str, str] = {cpp: n for n, cpp, *_ in ARRAY_INFO if cpp != n}

#: Column labels of the matrices (name -> labels) and the rows of every array (name -> rows).
_LABELS: dict[str, tuple[str, ...]] = {n: tuple(cols) for n, _, _, cols, _, _ in ARRAY_INFO if cols}
_ROWS: dict[str, str] = {n: rows for n, _, rows, *_ in ARRAY_INFO}
#: Units and description of charging_transition, the one array with a row per transition.
(_TRANSITION,) = [(u, d) for n, _, rows, _, u, d in ARRAY_INFO if rows == "transition"]

#: Arrays that files written before they existed lack; load() fills them from the commanded values.
_OPTIONAL_ARRAYS = ("phi_S_achieved", "phi_T_achieved", "phi_S_read", "phi_T_read", "hold_N", "target_delta_a",
                    "target_dr_N", "target_dv_N")

_FORMAT = "touchless.Result"
_FORMAT_VERSION = 1

ProgressCallback = Callable[[float, float], Any]


class GeometryWarning(UserWarning):
    """The reference orbit comes close to contact with the target (within 25% of the
    contact distance: target bounding sphere plus servicer radius) but cannot touch it.
    :func:`run` issues one per engine warning; they are also in ``Result.warnings``."""


class _ResultBase:
    """Time histories of one run on the output grid (docs/model.md §3-§4).

    Arrays (numpy, one row per output sample; the list is ``ARRAYS``, from the engine): t [s],
    omega_BN_B [rad/s] (n, 3), quat_BN (n, 4), H_N [N m s] (n, 3), T [J], r_H [m] (n, 3), v_H
    [m/s] (n, 3), phi_S [V], phi_S_achieved, phi_T_achieved [V] (the potentials the charging
    dynamics reached; with charging off the commanded ones), phi_S_read, phi_T_read [V] (what
    the controller read: with sensing errors, docs/charging.md §11; else the achieved ones),
    dV [m/s], X [m] (n, 6) and the reference X_r [m] (6,); charging_transition [s], one per
    propagated transition (t = 0 and each switch; -1: not settled; empty with charging off).
    ``completed`` is False for a partial result (``error`` says why); ``stats`` holds the
    integrator statistics; ``warnings`` the engine's warnings about the run (a close contact
    geometry), saved with the result.
    """

    array_fields: ClassVar[tuple[str, ...]] = tuple(ARRAYS)

    if TYPE_CHECKING:  # the dataclass's fields, generated below from ARRAYS
        scenario: Scenario
        completed: bool
        error: str
        stats: dict[str, Any]
        warnings: list[str]
        charging_transition: np.ndarray

        def __init__(self, **fields: Any) -> None: ...
        def __getattr__(self, name: str) -> np.ndarray: ...  # an array of ARRAYS

    @classmethod
    def from_core(cls, r: _core.Result) -> Any:
        """Copies a ``touchless._core.Result`` into numpy arrays."""
        return cls(
            scenario=r.scenario,
            completed=bool(r.completed),
            error=str(r.error),
            stats=dict(r.stats),
            warnings=list(r.warnings),
            charging_transition=np.asarray(r.charging_transition, dtype=np.float64),
            **{name: np.asarray(getattr(r, name)) for name in ARRAYS},
        )

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def hours(self) -> np.ndarray:
        """[h] output times."""
        return self.t / 3600.0

    @property
    def omega_deg_s(self) -> np.ndarray:
        """[deg/s] body rates omega_BN_B."""
        return np.asarray(np.degrees(self.omega_BN_B))

    def _summary(self) -> dict[str, str]:
        """The run at a glance: name, horizon, T/T0, Delta-V, switches, wall time, state."""
        state = "completed" if self.completed else f"partial: {self.error}"
        out = {"name": repr(self.name), "samples": str(len(self))}
        if len(self):
            out["horizon"] = f"{self.hours[-1]:g} h"
            out["T/T0"] = f"{self.T[-1] / self.T[0]:.4g}" if self.T[0] > 0 else "-"
            out["ΔV"] = f"{self.dV[-1]:.4g} m/s"
        if "switches" in self.stats:
            out["switches"] = str(self.stats["switches"])
        if "wall_s" in self.stats:
            out["wall"] = f"{self.stats['wall_s']:.3g} s"
        out["state"] = state
        return out

    def __repr__(self) -> str:
        d = self._summary()
        name = d.pop("name")
        return f"Result({name}, " + ", ".join(v if k == "state" else f"{k} {v}" for k, v in d.items()) + ")"

    def _repr_html_(self) -> str:
        """A one-row table in a notebook."""
        import html

        d = self._summary()
        head = "".join(f"<th>{html.escape(k)}</th>" for k in d)
        row = "".join(f"<td>{html.escape(v)}</td>" for v in d.values())
        return f"<table><tr><th></th>{head}</tr><tr><td><b>Result</b></td>{row}</tr></table>"

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Writes the result to HDF5: one dataset per array with attributes ``units`` and
        ``description``; the scenario as the JSON attribute ``scenario_json`` (exact) and,
        for reading by eye, as attributes of the group ``scenario``; the statistics as
        attributes of the group ``stats``; ``completed`` and ``error`` as root attributes;
        ``warnings`` as a one-dimensional dataset of UTF-8 strings (empty for none).
        :func:`load` reads it back bit for bit."""
        import h5py

        path = Path(path)
        with h5py.File(path, "w") as f:
            f.attrs["format"] = _FORMAT
            f.attrs["format_version"] = _FORMAT_VERSION
            f.attrs["touchless_version"] = _core.__version__
            f.attrs["name"] = self.name
            f.attrs["completed"] = bool(self.completed)
            f.attrs["error"] = self.error
            scenario = self.scenario.to_dict()
            f.attrs["scenario_json"] = json.dumps(scenario)
            for name, (units, description) in ARRAYS.items():
                ds = f.create_dataset(name, data=np.asarray(getattr(self, name), dtype=np.float64))
                ds.attrs["units"] = units
                ds.attrs["description"] = description
            messages = np.array([str(w) for w in self.warnings], dtype=object).reshape(-1)
            f.create_dataset("warnings", data=messages, dtype=h5py.string_dtype())
            ds = f.create_dataset("charging_transition", data=np.asarray(self.charging_transition, dtype=np.float64))
            ds.attrs["units"], ds.attrs["description"] = _TRANSITION
            stats = f.create_group("stats")
            for key, value in self.stats.items():
                stats.attrs[key] = value
            group = f.create_group("scenario")
            for key, value in _flatten(scenario):
                if value is not None:
                    group.attrs[key] = value
        return path

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Writes the time histories as CSV, one row per sample, a header row naming each
        column with its units; values with 17 significant digits (exact)."""
        columns: list[str] = []
        blocks: list[np.ndarray] = []
        for name, (units, _) in ARRAYS.items():
            if _ROWS[name] == "once":
                continue
            a = np.asarray(getattr(self, name), dtype=np.float64)
            unit = "" if units == "1" else f" [{units}]"
            if a.ndim == 1:
                columns.append(name + unit)
                blocks.append(a[:, None])
            else:
                columns += [f"{name}_{s}{unit}" for s in _LABELS[name]]
                blocks.append(a)
        path = Path(path)
        data = np.hstack(blocks) if blocks else np.empty((0, 0))
        np.savetxt(path, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
        return path



if TYPE_CHECKING:
    Result = _ResultBase
else:
    # The dataclass's fields: the scenario, every array of the engine's list, then the rest.
    Result = make_dataclass(
        "Result",
        [
            ("scenario", Scenario),
            *[(name, np.ndarray) for name in ARRAYS],
            ("completed", bool, field(default=False)),
            ("error", str, field(default="")),
            ("stats", dict, field(default_factory=dict)),
            ("warnings", list, field(default_factory=list)),
            ("charging_transition", np.ndarray, field(default_factory=lambda: np.zeros(0))),
        ],
        bases=(_ResultBase,),
        eq=False,
        repr=False,  # _ResultBase's summary, not every array
        namespace={"__module__": __name__, "__doc__": _ResultBase.__doc__},
    )


def _flatten(d: dict[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    for key, value in d.items():
        if isinstance(value, dict):
            out += _flatten(value, f"{prefix}{key}.")
        else:
            out.append((prefix + key, value))
    return out


def _python_value(v: Any) -> Any:
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v


#: The 8-byte signature at the start of every HDF5 file.
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


class ResultFileError(ValueError):
    """A file that :func:`load` cannot read as a touchless result; the message names the
    file and says what is wrong."""


def load(path: str | os.PathLike[str]) -> Result:
    """Reads a result written by :meth:`Result.save`.

    Raises FileNotFoundError for a missing file and :class:`ResultFileError` (a
    ValueError) naming the file for one that is not HDF5, is truncated or damaged, is an
    HDF5 file but not a touchless result, or was written by a newer format version."""
    import h5py

    path = Path(path)
    try:
        with path.open("rb") as f:
            head = f.read(len(_HDF5_SIGNATURE))
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such result file") from None
    except IsADirectoryError:
        raise ResultFileError(f"{path}: is a directory, not a touchless result file") from None
    except OSError as e:
        raise ResultFileError(f"{path}: cannot read the result file: {e.strerror}") from None
    if head != _HDF5_SIGNATURE:
        what = "empty" if not head else "not an HDF5 file"
        raise ResultFileError(f"{path}: {what} (touchless results are HDF5 files written by Result.save)")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise ResultFileError(
            f"{path}: truncated or damaged HDF5 file (it starts like HDF5 but cannot be opened: {e})"
        ) from None
    try:
        with f:
            fmt = _python_value(f.attrs.get("format"))
            if fmt != _FORMAT:
                found = "no 'format' attribute" if fmt is None else f"format = {fmt!r}"
                raise ResultFileError(
                    f"{path}: an HDF5 file but not a touchless result ({found}, expected {_FORMAT!r})"
                )
            version = _python_value(f.attrs.get("format_version"))
            if not isinstance(version, int) or isinstance(version, bool):
                raise ResultFileError(f"{path}: format_version = {version!r}: expected an integer")
            if version > _FORMAT_VERSION:
                raise ResultFileError(
                    f"{path}: written by a newer touchless (format version {version}, written by touchless "
                    f"{_python_value(f.attrs.get('touchless_version'))}); this touchless {_core.__version__} "
                    f"reads format versions up to {_FORMAT_VERSION}"
                )
            if version < 1:
                raise ResultFileError(
                    f"{path}: format_version = {version}: unknown (this touchless reads 1..{_FORMAT_VERSION})"
                )
            required = [n for n in ARRAYS if n not in _OPTIONAL_ARRAYS]
            missing = [n for n in (*required, "stats") if n not in f] + [
                a for a in ("scenario_json", "completed", "error") if a not in f.attrs
            ]
            if missing:
                raise ResultFileError(f"{path}: damaged touchless result: missing {', '.join(missing)}")
            # Found by fuzzing (tests/fuzz/fuzz_result.py): members of the wrong kind or
            # type, or a damaged scenario_json, raised KeyError/TypeError/AttributeError.
            text = _python_value(f.attrs["scenario_json"])
            if not isinstance(text, str):
                raise ResultFileError(f"{path}: scenario_json = {text!r}: expected a JSON string")
            try:
                data = json.loads(text)
                if not isinstance(data, dict):
                    raise TypeError(f"expected a JSON object, not {type(data).__name__}")
                scenario = Scenario.from_dict(data)
            except (ValueError, TypeError) as e:
                raise ResultFileError(f"{path}: damaged touchless result: bad scenario_json: {e}") from None
            arrays = {name: _dataset(f, name, path) for name in ARRAYS if name in f or name not in _OPTIONAL_ARRAYS}
            n = arrays["t"].shape[0] if arrays["t"].ndim == 1 else -1
            # Files from before the achieved potentials (or the readings) were saved.
            no_achieved = "phi_S_achieved" not in arrays or "phi_T_achieved" not in arrays
            no_read = "phi_S_read" not in arrays or "phi_T_read" not in arrays
            if no_achieved and arrays["phi_S"].shape == (n,):
                arrays["phi_S_achieved"] = arrays["phi_S"].copy()
                arrays["phi_T_achieved"] = np.full(n, float(scenario.phi_T_V))
            if "hold_N" not in arrays and arrays["t"].ndim == 1:  # before the hold point was saved
                held = scenario.hold_N_m if scenario.hold_N_m is not None else [0.0, 0.0, 0.0]
                arrays["hold_N"] = np.tile(np.asarray(held, dtype=np.float64), (n, 1))
            for name in ("target_delta_a", "target_dr_N", "target_dv_N"):  # before Scenario.target_orbit
                if name not in arrays and arrays["t"].ndim == 1:
                    arrays[name] = np.zeros((n, 3) if _LABELS.get(name) else (n,))
            if no_read and "phi_S_achieved" in arrays and "phi_T_achieved" in arrays:
                arrays["phi_S_read"] = arrays["phi_S_achieved"].copy()
                arrays["phi_T_read"] = arrays["phi_T_achieved"].copy()
            for name, a in arrays.items():
                cols = len(_LABELS.get(name, ()))
                want = (cols,) if _ROWS[name] == "once" else (n, cols) if cols else (n,)
                if a.shape != want:
                    raise ResultFileError(f"{path}: dataset {name!r} has shape {a.shape}, expected {want}")
            if not isinstance(f["stats"], h5py.Group):
                raise ResultFileError(f"{path}: damaged touchless result: no group 'stats'")
            stats = {key: _python_value(value) for key, value in f["stats"].attrs.items()}
            completed = _python_value(f.attrs["completed"])
            if not isinstance(completed, (bool, int, np.bool_)):
                raise ResultFileError(f"{path}: completed = {completed!r}: expected a boolean")
            completed = bool(completed)
            error = _python_value(f.attrs["error"])
            if not isinstance(error, str):
                raise ResultFileError(f"{path}: error = {error!r}: expected a string")
            warnings = _warnings(f, path)
            sensing = scenario.sensing_bias != 0 or scenario.sensing_gm_std > 0 or scenario.sensing_white_std > 0
            if no_read and not no_achieved and sensing:
                warnings.append(
                    f"{path}: written before the readings were saved: phi_S_read and phi_T_read show the "
                    "achieved potentials"
                )
            if no_achieved and scenario.charging:
                warnings.append(
                    f"{path}: written before the achieved potentials were saved: phi_S_achieved and "
                    "phi_T_achieved show the commanded potentials"
                )
            transition = _dataset(f, "charging_transition", path) if "charging_transition" in f else np.zeros(0)
            if transition.ndim != 1:
                raise ResultFileError(
                    f"{path}: dataset 'charging_transition' has shape {transition.shape}, expected (k,)"
                )
    except ResultFileError:
        raise
    except (OSError, KeyError, RuntimeError, TypeError) as e:
        raise ResultFileError(f"{path}: truncated or damaged touchless result ({type(e).__name__}: {e})") from None
    return Result(
        scenario=scenario,
        completed=completed,
        error=error,
        stats=stats,
        warnings=warnings,
        charging_transition=transition,
        **arrays,
    )


def _unit_alias(short: str) -> property:
    unit = next(u for n, _, _, _, u, _ in ARRAY_INFO if n == short)
    return property(lambda self: getattr(self, short), doc=f"the array {short} ({unit}), C++ name")


for _cpp, _short in UNIT_NAMES.items():
    setattr(Result, _cpp, _unit_alias(_short))


def _dataset(f: Any, name: str, path: Path) -> np.ndarray:
    import h5py

    ds = f.get(name)
    if not isinstance(ds, h5py.Dataset):
        raise ResultFileError(f"{path}: damaged touchless result: no dataset {name!r}")
    if ds.dtype.kind not in "fiu":
        raise ResultFileError(f"{path}: dataset {name!r} has dtype {ds.dtype}, expected float64")
    return np.asarray(ds[()], dtype=np.float64)


def _warnings(f: Any, path: Path) -> list[str]:
    """The dataset ``warnings``: one string per engine warning. Absent in files written
    before warnings were saved (same format version): no warnings."""
    import h5py

    if "warnings" not in f:
        return []
    ds = f["warnings"]
    if not isinstance(ds, h5py.Dataset):
        raise ResultFileError(f"{path}: damaged touchless result: no dataset 'warnings'")
    if h5py.check_string_dtype(ds.dtype) is None:
        raise ResultFileError(f"{path}: dataset 'warnings' has dtype {ds.dtype}, expected strings")
    if ds.ndim != 1:
        raise ResultFileError(f"{path}: dataset 'warnings' has shape {ds.shape}, expected (n,)")
    try:
        return [str(w) for w in ds.asstr()[()]]
    except UnicodeDecodeError as e:
        raise ResultFileError(f"{path}: dataset 'warnings' is not UTF-8 text ({e})") from None


class _Progress:
    """The progress function handed to the engine: a tqdm bar over simulated hours and/or
    a user callback. Called with the GIL held (bindings/simulate.cpp)."""

    def __init__(self, progress: bool | str | ProgressCallback | None, scenario: Scenario) -> None:
        self.callback: ProgressCallback | None = progress if callable(progress) else None
        self.bar = None
        if progress is True or progress in ("force", "always"):
            from tqdm.auto import tqdm

            from ._progress import bar_disable

            self.bar = tqdm(
                total=float(scenario.hours),
                unit="h",
                desc=scenario.name,
                # True: only on a terminal or in a notebook (no bar in CI logs), for runs over ~2 s.
                disable=bar_disable(progress),
                delay=2.0 if progress is True else 0.0,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.0f} h [{elapsed}<{remaining}]",
            )
        elif not (progress is None or progress is False or self.callback is not None):
            raise ValueError(f"progress = {progress!r}: expected True, False, 'force' or a callable (t_s, t_final_s)")

    def __call__(self, t_s: float, t_final_s: float) -> Any:
        if self.bar is not None:
            self.bar.update(t_s / 3600.0 - self.bar.n)
        if self.callback is not None:
            return self.callback(t_s, t_final_s)
        return None

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run(
    scenario: Scenario | str | None = None,
    progress: bool | str | ProgressCallback | None = True,
    **overrides: Any,
) -> Result:
    """Runs a scenario (a Scenario, or a preset name with keyword overrides as for
    :func:`touchless.scenario`) and returns its :class:`Result`.

    progress: True shows a tqdm bar over simulated hours on a terminal for runs longer than
    ~2 s (never in a non-interactive log); 'force' always shows it; False shows nothing; a
    callable ``f(t_s, t_final_s)`` is called about every 0.1 s and may return False to
    cancel, in which case the partial result is returned with ``completed`` False.

    The GIL is released while the engine runs. Ctrl-C (KeyboardInterrupt) or an exception
    raised by the callback stops the run cleanly and propagates with the partial Result
    attached as its attribute ``partial``; a failed run raises touchless.SimulationError,
    whose ``partial`` is likewise a Result. Bad parameters raise ValueError, among them a
    reference orbit that can bring the servicer into contact with the target; a close but
    possible geometry issues a :class:`GeometryWarning` (and is in ``Result.warnings``).
    """
    from .scenarios import scenario as make_scenario

    if not isinstance(scenario, Scenario) or overrides:
        scenario = make_scenario(scenario, **overrides)
    reporter = _Progress(progress, scenario)
    try:
        core = _core.simulate(scenario, reporter if (reporter.bar or reporter.callback) else None)
    except SimulationError as e:
        e.partial = Result.from_core(e.partial)
        _warn(e.partial.warnings)
        raise
    except BaseException as e:
        partial = getattr(e, "partial", None)
        if isinstance(partial, _core.Result):
            e.partial = Result.from_core(partial)  # type: ignore[attr-defined]
        raise
    finally:
        reporter.close()
    result = Result.from_core(core)
    _warn(result.warnings)
    return result


def _warn(messages: list[str]) -> None:
    import warnings

    for message in messages:
        warnings.warn(message, GeometryWarning, stacklevel=3)
