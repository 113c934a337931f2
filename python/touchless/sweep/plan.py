# SPDX-License-Identifier: BSD-3-Clause
"""The plan of a sweep: the runs as override dicts (grid x samples), their full scenario
dicts and their keys (:func:`plan`, :func:`draw_samples`, :func:`run_key`)."""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core
from .._core import Scenario

__all__ = ["draw_samples", "plan", "run_key"]

_VECTOR_SUFFIXES = ("x", "y", "z")


def _plain(v: Any) -> Any:
    """v as JSON-able Python (numpy scalars and arrays to floats and lists)."""
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    return v


_DISTRIBUTIONS = ("uniform", "normal", "loguniform", "choice", "ball", "const")


def _draw_one(field: str, spec: Any, rng: np.random.Generator) -> Any:
    """One value of one field. spec: a callable(rng) -> value; a tuple (kind, *args) with
    kind one of uniform(lo, hi), normal(mu, sigma), loguniform(lo, hi) (lo, hi, mu, sigma
    scalars or vectors, broadcast), choice(values), ball(centre, radius) (uniform in the
    ball of len(centre) dimensions), const(value); or a list of such specs / constants, one
    per component of a vector field."""
    if callable(spec):
        return _plain(spec(rng))
    if isinstance(spec, tuple) and spec and isinstance(spec[0], str):
        kind, *args = spec
        try:
            if kind == "uniform":
                lo, hi = (np.asarray(a, dtype=float) for a in args)
                return _plain(rng.uniform(lo, hi, size=np.broadcast_shapes(lo.shape, hi.shape)))
            if kind == "normal":
                mu, sigma = (np.asarray(a, dtype=float) for a in args)
                return _plain(rng.normal(mu, sigma, size=np.broadcast_shapes(mu.shape, sigma.shape)))
            if kind == "loguniform":
                lo, hi = (np.asarray(a, dtype=float) for a in args)
                if np.any(lo <= 0) or np.any(hi <= 0):
                    raise ValueError("loguniform bounds must be > 0")
                shape = np.broadcast_shapes(lo.shape, hi.shape)
                return _plain(np.exp(rng.uniform(np.log(lo), np.log(hi), size=shape)))
            if kind == "choice":
                (values,) = args
                return _plain(values[int(rng.integers(0, len(values)))])
            if kind == "ball":
                centre, radius = np.atleast_1d(np.asarray(args[0], dtype=float)), float(args[1])
                d = rng.normal(size=centre.size)
                d /= np.linalg.norm(d)
                return _plain(centre + radius * rng.uniform() ** (1.0 / centre.size) * d)
            if kind == "const":
                (value,) = args
                return _plain(value)
            raise ValueError(f"unknown distribution {kind!r}; known: {', '.join(_DISTRIBUTIONS)}")
        except (TypeError, ValueError) as e:
            raise ValueError(f"samples[{field!r}] = {spec!r}: {e}") from None
    if isinstance(spec, list | tuple):
        return [_draw_one(f"{field}[{k}]", c, rng) for k, c in enumerate(spec)]
    if isinstance(spec, int | float | str | bool | np.generic):
        return _plain(spec)
    raise ValueError(f"samples[{field!r}] = {spec!r}: expected (kind, *args), a callable(rng) or a list of specs")


def draw_samples(samples: Mapping[str, Any], n: int, seed: int | None = 0) -> list[dict[str, Any]]:
    """n sample dicts {field: value} from one ``numpy.random.default_rng(seed)``, sample by
    sample, the fields of a sample in the mapping's order: the same seed and specs give the
    same samples, and the first n samples do not change when n grows (so a resumed Monte
    Carlo with a larger n runs only the new samples)."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"n = {n!r}: the number of samples must be an integer >= 1")
    rng = np.random.default_rng(seed)
    return [{field: _draw_one(field, spec, rng) for field, spec in samples.items()} for _ in range(int(n))]


def _check_field(field: str) -> None:
    known = (*Scenario.field_names, *Scenario.aliases)
    head, _, tail = field.partition(".")
    if tail:
        if head != "optimizer" or tail not in _core.OrbitOptimizerSettings.field_names:
            names = "|".join(_core.OrbitOptimizerSettings.field_names)
            raise ValueError(f"{field!r}: unknown field; dotted names are optimizer.<{names}>")
        return
    if field not in known:
        import difflib

        close = difflib.get_close_matches(field, known, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"{field!r}: unknown scenario field{hint}")


def plan(
    grid: Mapping[str, Iterable[Any]] | None = None,
    samples: Mapping[str, Any] | None = None,
    n: int | None = None,
    seed: int | None = 0,
) -> list[dict[str, Any]]:
    """The runs of a sweep as override dicts {field: value}: every point of the Cartesian
    product of ``grid`` (last field fastest), each crossed with the ``n`` ``samples`` (the
    same draws for every grid point). Field names are Scenario fields, the aliases
    ``omega0_deg_s`` / ``omega_sat_deg_s``, or ``optimizer.<setting>``. Unknown names raise
    ValueError here; bad values are left to the runs (recorded as 'invalid')."""
    grid = dict(grid or {})
    samples = dict(samples or {})
    for field in (*grid, *samples):
        _check_field(field)
    both = set(grid) & set(samples)
    if both:
        raise ValueError(f"fields both in grid and samples: {sorted(both)}")
    if samples and n is None:
        raise ValueError("samples given without n (the number of samples)")
    axes = []
    for field, values in grid.items():
        if isinstance(values, str | bytes) or not isinstance(values, Iterable):
            raise ValueError(f"grid[{field!r}] = {values!r}: expected a list of values")
        vals = [_plain(v) for v in values]
        if not vals:
            raise ValueError(f"grid[{field!r}]: empty list of values")
        axes.append([(field, v) for v in vals])
    points = [dict(p) for p in itertools.product(*axes)] if axes else [{}]
    draws = draw_samples(samples, int(n), seed) if samples else [{}]  # type: ignore[arg-type]
    return [{**p, **d} for p in points for d in draws]


def _nest(overrides: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in overrides.items():
        head, _, tail = k.partition(".")
        if tail:
            out.setdefault(head, {})[tail] = v
        else:
            out[k] = v
    return out


def _canonical(d: Mapping[str, Any]) -> dict[str, Any]:
    """The scenario dict as Scenario.to_dict() gives it when valid (aliases resolved,
    every field present); the raw merged dict when not (the run will record why)."""
    try:
        return dict(Scenario.from_dict(dict(d)).to_dict())
    except (ValueError, TypeError):
        return _plain(dict(d))  # type: ignore[no-any-return]


def run_key(scenario_dict: Mapping[str, Any]) -> str:
    """Stable key of a run: SHA-256 (16 hex digits) of its scenario dict without ``name``,
    serialised as sorted JSON (floats round-trip exactly)."""
    d = {k: v for k, v in _plain(dict(scenario_dict)).items() if k != "name"}
    text = json.dumps(d, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _base(base_scenario: Scenario | str | Mapping[str, Any] | os.PathLike[str] | None) -> Scenario:
    from ..scenarios import load_scenario, presets, scenario

    if isinstance(base_scenario, Scenario):
        return base_scenario.copy()
    if isinstance(base_scenario, Mapping):
        return Scenario.from_dict(dict(base_scenario))
    if isinstance(base_scenario, os.PathLike) or (
        isinstance(base_scenario, str)
        and (base_scenario.endswith(".toml") or (base_scenario not in presets() and Path(base_scenario).is_file()))
    ):
        return load_scenario(base_scenario)
    return scenario(base_scenario)


def _param_columns(overrides: Mapping[str, Any]) -> dict[str, Any]:
    cols: dict[str, Any] = {}
    for k, v in overrides.items():
        if isinstance(v, list):
            if len(v) == 3 and all(isinstance(x, int | float) for x in v):
                for s, x in zip(_VECTOR_SUFFIXES, v, strict=True):
                    cols[f"{k}_{s}"] = float(x)
            elif all(isinstance(x, int | float) for x in v):
                for i, x in enumerate(v):
                    cols[f"{k}_{i}"] = float(x)
            else:
                cols[k] = json.dumps(v)
        elif isinstance(v, dict):
            cols[k] = json.dumps(v, sort_keys=True)
        else:
            cols[k] = v
    return cols


def _specs(base: Scenario, runs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    from ..scenarios import _merged

    base_name = base.name
    specs = []
    for i, ov in enumerate(runs):
        ov = _plain(dict(ov))
        d = _canonical(_merged(base, _nest(ov)))
        key = run_key(d)
        d["name"] = f"{base_name}-{key[:8]}"
        specs.append({"index": i, "key": key, "overrides": ov, "scenario": d})
    return specs
