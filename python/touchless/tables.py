# SPDX-License-Identifier: BSD-3-Clause
"""Tabulated truths (docs/fields.md "Tabulated interactions"): build once, keep, reuse.

A table holds the 21 coefficients of the truth's potential decomposition and capacitance on
a shell around the target (``touchless._core.Table``). Tables are cached on disk under
:func:`cache_dir` (``$TOUCHLESS_CACHE_DIR``, else ``$XDG_CACHE_HOME/touchless/tables``, else
``~/.cache/touchless/tables``), one file per key: a hash of the truth model (from the true
CM), the servicer model, k_c, the domain and the resolution. A file that does not load
(truncated, corrupted, another format version) or carries another key is rebuilt, never
used. Table files can be shipped: a run names one in ``Scenario.truth_table``.

Selecting a tabulated truth::

    touchless.scenario("fig8", truth_model="tabulated:box-and-panel-gsmsm-400", servicer_spheres=32)

builds the table on first use (parallel, with progress) and sets ``truth_table``. Grid
options follow the model name: ``"tabulated:box-and-panel-gsmsm-400;n_face=32;r_min_m=14"``.

``"tabulated:bem"`` selects the boundary-element truth of the scenario's target
(:func:`touchless.fields.table.ensure`; needs the ``fields`` extra): the field-fitted MSM table plus
the boundary-element correction on a coarse grid (8 x 6 by default, ``"tabulated:bem;coarse=4x6"``
for a coarser one), built once in about an hour on two cores, resumable, and cached like the others.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import sys
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from . import _core

__all__ = ["BEM", "DEFAULT_GRID", "PREFIX", "build", "cache_dir", "ensure_table", "load", "parse_spec", "table_path"]

#: Prefix of a tabulated truth_model value.
PREFIX = "tabulated:"
#: Default domain and resolution (docs/fields.md: the accuracy of this grid is measured there).
DEFAULT_GRID: dict[str, Any] = {"r_min_m": 12.5, "r_max_m": 40.0, "n_face": 48, "n_radial": 24,
                                "radial_focus": 0.5}
_GRID_TYPES = {"r_min_m": float, "r_max_m": float, "n_face": int, "n_radial": int, "radial_focus": float}
SUFFIX = ".tltab"
#: The model name of the boundary-element truth ("tabulated:bem").
BEM = "bem"


def cache_dir() -> Path:
    """The table cache directory (created on demand)."""
    env = os.environ.get("TOUCHLESS_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "touchless" / "tables"


def parse_spec(value: str) -> tuple[str, dict[str, Any]]:
    """``"tabulated:<model>[;key=value...]"`` -> (model, grid); ValueError naming the option.
    For ``bem`` the grid may also hold ``coarse`` = (n_face, n_radial) of the correction."""
    if not value.startswith(PREFIX):
        raise ValueError(f"{value!r}: a tabulated truth is spelled '{PREFIX}<model>[;n_face=24;...]'")
    model, *opts = value[len(PREFIX):].split(";")
    if not model:
        raise ValueError(f"{value!r}: no model after '{PREFIX}'")
    grid = dict(DEFAULT_GRID)
    for opt in opts:
        key, eq, text = opt.partition("=")
        key = key.strip()
        if model == BEM and key == "coarse" and eq:
            try:
                nf, nr = (int(x) for x in text.lower().split("x"))
            except ValueError:
                raise ValueError(f"{value!r}: coarse = {text!r}: expected <n_face>x<n_radial>, e.g. 8x6") from None
            grid["coarse"] = (nf, nr)
            continue
        if not eq or key not in _GRID_TYPES:
            raise ValueError(f"{value!r}: option {opt!r}: expected key=value with key one of {', '.join(_GRID_TYPES)}")
        try:
            grid[key] = _GRID_TYPES[key](text)
        except ValueError:
            raise ValueError(f"{value!r}: {key} = {text!r}: not a {_GRID_TYPES[key].__name__}") from None
    return model, grid


def _grid(grid: Mapping[str, Any] | None) -> dict[str, Any]:
    g = dict(DEFAULT_GRID)
    for k, v in (grid or {}).items():
        if k not in _GRID_TYPES:
            raise ValueError(f"table grid: {k} = {v!r}: unknown key; known: {', '.join(_GRID_TYPES)}")
        g[k] = v
    return g


def _direct(scenario: _core.Scenario) -> _core.Scenario:
    """The scenario with its truth evaluated directly (the model a table replaces)."""
    s = scenario.copy()
    s.truth_table = ""
    return s


def table_path(scenario: _core.Scenario, grid: Mapping[str, Any] | None = None) -> Path:
    """Where the cache keeps the table of the scenario's truth with this grid."""
    return cache_dir() / f"{_core.table_key(_direct(scenario), **_grid(grid))}{SUFFIX}"


class _Progress:
    """Progress of a build on stderr, at most once a second."""

    def __init__(self, label: str) -> None:
        self.label, self.t0, self.last = label, time.monotonic(), 0.0

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if now - self.last < 1.0 and done < total:
            return
        self.last = now
        end = "\n" if done >= total else ""
        print(f"\r{self.label}: {done:,} / {total:,} nodes ({100 * done / max(total, 1):.0f} %), "
              f"{now - self.t0:.0f} s", end=end, file=sys.stderr, flush=True)


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    """One builder of a table at a time across processes (sweep workers share the cache)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_suffix(".lock"), "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def build(scenario: _core.Scenario, grid: Mapping[str, Any] | None = None, *, threads: int = 0,
          progress: bool = True, heldout: int = 2000) -> _core.Table:
    """Builds the table of the scenario's truth (not cached; see :func:`ensure_table`)."""
    s = _direct(scenario)
    g = _grid(grid)
    cb = _Progress(f"table {_core.table_key(s, **g)}") if progress else None
    return _core.build_table(s, **g, threads=threads, progress=cb, heldout=heldout)


def _valid(path: Path, key: str) -> bool:
    try:
        t = _core.load_table(str(path))
    except ValueError as e:
        print(f"touchless.tables: {e}; rebuilding", file=sys.stderr)
        return False
    if t.key != key:
        print(f"touchless.tables: {path}: key {t.key}, expected {key}; rebuilding", file=sys.stderr)
        return False
    return True


def ensure_table(scenario: _core.Scenario, grid: Mapping[str, Any] | None = None, *, threads: int = 0,
                 progress: bool = True) -> Path:
    """The cached table file of the scenario's truth with this grid: found, or built (when
    missing, unreadable or of another key) and saved. Returns its path."""
    s = _direct(scenario)
    g = _grid(grid)
    key = _core.table_key(s, **g)
    path = cache_dir() / f"{key}{SUFFIX}"
    if path.exists() and _valid(path, key):
        return path
    with _locked(path):
        if path.exists() and _valid(path, key):  # another process built it meanwhile
            return path
        build(s, g, threads=threads, progress=progress).save(str(path))
    return path


def load(path: str | os.PathLike[str]) -> _core.Table:
    """A table file (ValueError naming the file and the fault if it is not a valid table)."""
    return _core.load_table(str(path))
