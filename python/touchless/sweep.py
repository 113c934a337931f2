"""Parameter sweeps and Monte Carlo studies on dask.distributed: :func:`sweep`.

A sweep is a list of runs, each a base scenario with a few fields overridden: the
Cartesian product of a ``grid`` (field -> list of values), crossed with ``n`` random
``samples`` (field -> distribution) drawn with ``numpy.random.default_rng(seed)``. Every run
goes to a dask worker as a plain dict, is built there with ``Scenario.from_dict`` and run
with ``touchless.run(progress=False)``; the worker returns one row of metrics
(:func:`default_metrics`). Bad parameters (ValueError) and integrator failures
(touchless.SimulationError) are recorded in the row (``status``, ``error``) and do not stop
the sweep; a task whose worker dies is rescheduled by dask (up to the scheduler's
``distributed.scheduler.allowed-failures``), one that raises anything else is retried
(``retries``) and finally recorded with status ``"error"``.

The table (Parquet for ``.parquet``/``.pq``, CSV for ``.csv``) is rewritten atomically
(temporary file in the same directory, then ``os.replace``) after every batch of completed
runs, so a killed sweep loses at most one batch; rerunning the same sweep with
``resume=True`` skips every run whose key (a hash of its full scenario dict, the name
excepted) is already in the table, except rows with status ``"error"``.

Columns: ``key``, ``index`` (position in this sweep), ``name``, ``status`` ('ok' |
'failed' (SimulationError, metrics of the partial result) | 'invalid' (ValueError) |
'error' (anything else, e.g. a worker killed too often)), ``completed``, ``error``, one
column per swept field (3-vectors split into ``<field>_x``, ``_y``, ``_z``), the metrics,
``wall_s`` (task wall time incl. the orbit optimizer), ``started_unix``, ``worker``,
``history`` (HDF5 path or ""), ``params_json`` (the overrides), ``scenario_json`` (the full
scenario dict: ``touchless.Scenario.from_dict(json.loads(row.scenario_json))`` rebuilds
the run exactly) and ``touchless_version``.

dask, distributed and pandas are imported only when a sweep runs (extra ``sweep``). The
LocalCluster starts its workers with multiprocessing's *spawn*, which re-imports the main
module: a script that calls :func:`sweep` without a ``client`` needs the usual
``if __name__ == "__main__":`` guard.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import logging
import math
import os
import socket
import tempfile
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _core
from ._core import Scenario, SimulationError

if TYPE_CHECKING:
    import pandas as pd

    from .result import Result

__all__ = [
    "STATUS",
    "default_metrics",
    "draw_samples",
    "plan",
    "read_table",
    "run_key",
    "sweep",
    "write_table",
]

#: Row status values.
STATUS = ("ok", "failed", "invalid", "error")

#: Energy levels T/T0 whose first crossing time is reported: level -> column tag.
LEVELS = {0.1: "0p1", 0.01: "0p01"}

MetricsFn = Callable[["Result"], Mapping[str, Any]]

_VECTOR_SUFFIXES = ("x", "y", "z")


# --------------------------------------------------------------------------- metrics


def first_crossing_h(hours: np.ndarray, ratio: np.ndarray, level: float) -> float:
    """[h] first time ratio <= level, linearly interpolated between output samples; NaN
    when it never gets there."""
    below = np.flatnonzero(ratio <= level)
    if below.size == 0:
        return math.nan
    i = int(below[0])
    if i == 0:
        return float(hours[0])
    r0, r1 = float(ratio[i - 1]), float(ratio[i])
    f = (r0 - level) / (r0 - r1) if r0 != r1 else 1.0
    return float(hours[i - 1] + f * (hours[i] - hours[i - 1]))


def default_metrics(r: Result) -> dict[str, Any]:
    """The standard metrics of one run (its output samples):

    - ``t_T0p1_h``, ``t_T0p01_h`` [h]: first time T/T0 <= 0.1 and 0.01 (NaN if not
      reached, see ``reached_T0p1``, ``reached_T0p01``);
    - ``T_final_ratio``: final T/T0; ``T0_J``: initial kinetic energy;
    - ``omega_final_deg_s``: final |omega_B/N| [deg/s];
    - ``dV_m_s``: accumulated thrust Delta-V; ``switches``: potential switches;
    - ``energy_injecting_fraction``: fraction of output intervals where T increased;
    - ``hours_simulated``; ``engine_wall_s``; ``cone_deg``: angle between the initial
      inertial momentum H and the orbit normal (0..180 deg).
    """
    hours = np.asarray(r.hours, dtype=float)
    T = np.asarray(r.T, dtype=float)
    T0 = float(T[0])
    ratio = T / T0 if T0 > 0 else np.full_like(T, math.nan)
    out: dict[str, Any] = {}
    for level, tag in LEVELS.items():
        t = first_crossing_h(hours, ratio, level)
        out[f"t_T{tag}_h"] = t
        out[f"reached_T{tag}"] = bool(not math.isnan(t))
    H0 = np.asarray(r.H_N[0], dtype=float)
    h = float(np.linalg.norm(H0))
    out.update(
        T0_J=T0,
        T_final_ratio=float(ratio[-1]),
        omega_final_deg_s=float(np.degrees(np.linalg.norm(r.omega_BN_B[-1]))),
        dV_m_s=float(r.dV[-1]),
        switches=int(r.stats.get("switches", 0)),
        energy_injecting_fraction=float(np.mean(np.diff(T) > 0)) if T.size > 1 else math.nan,
        hours_simulated=float(hours[-1]),
        engine_wall_s=float(r.stats.get("wall_s", math.nan)),
        cone_deg=float(np.degrees(np.arccos(np.clip(H0[2] / h, -1.0, 1.0)))) if h > 0 else math.nan,
    )
    return out


# --------------------------------------------------------------------------- the plan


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
    from .scenarios import ALIASES

    known = (*Scenario.field_names, *ALIASES)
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
    from .scenarios import load_scenario, presets, scenario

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
    from .scenarios import _merged

    base_name = base.name
    specs = []
    for i, ov in enumerate(runs):
        ov = _plain(dict(ov))
        d = _canonical(_merged(base, _nest(ov)))
        key = run_key(d)
        d["name"] = f"{base_name}-{key[:8]}"
        specs.append({"index": i, "key": key, "overrides": ov, "scenario": d})
    return specs


# --------------------------------------------------------------------------- the task


def _atomic_path(path: Path) -> Path:
    return path.with_name(f".{path.name}.{uuid.uuid4().hex[:12]}.tmp")


def _save_history(result: Result, path: Path) -> None:
    tmp = _atomic_path(path)
    try:
        result.save(tmp)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def execute(
    scenario_dict: Mapping[str, Any],
    metrics: MetricsFn | None = default_metrics,
    history_path: str | None = None,
) -> dict[str, Any]:
    """One run of a sweep (what a dask task executes): builds the scenario from the plain
    dict, runs it without a progress bar and returns its outcome row (status, completed,
    error, metrics, wall_s, started_unix, worker, history). ValueError and SimulationError
    are caught and recorded; anything else propagates (dask retries it)."""
    from .result import run

    started = time.time()
    t0 = time.perf_counter()
    row: dict[str, Any] = {"status": "ok", "completed": False, "error": ""}
    result = None
    try:
        s = Scenario.from_dict(dict(scenario_dict))
        result = run(s, progress=False)
        row["completed"] = bool(result.completed)
        if not result.completed:
            row["status"], row["error"] = "failed", result.error
    except ValueError as e:
        row["status"], row["error"] = "invalid", f"ValueError: {e}"
    except SimulationError as e:
        row["status"], row["error"] = "failed", f"SimulationError: {e}"
        result = e.partial
    if result is not None and len(result) > 0:
        if metrics is not None:
            row.update(metrics(result))
        if history_path:
            _save_history(result, Path(history_path))
            row["history"] = history_path
    row["wall_s"] = time.perf_counter() - t0
    row["started_unix"] = started
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row


# --------------------------------------------------------------------------- the table


def _format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix in (".parquet", ".pq"):
        return "parquet"
    if suffix == ".csv":
        return "csv"
    raise ValueError(f"out = {str(path)!r}: expected a .parquet, .pq or .csv file")


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _temp_prefix(path: Path, pid: int | None = None) -> str:
    return f".{path.name}.{socket.gethostname()}.{os.getpid() if pid is None else pid}."


def remove_stale_temps(path: str | os.PathLike[str]) -> list[Path]:
    """Removes the temporary files that writers of the table ``path`` on this host left
    behind when they were killed mid-write (their process no longer exists)."""
    path = Path(path)
    removed: list[Path] = []
    if not path.parent.is_dir():
        return removed
    head = f".{path.name}.{socket.gethostname()}."
    for p in path.parent.glob(f".{path.name}.*.tmp"):
        if not p.name.startswith(head):
            continue
        pid_text = p.name[len(head) :].split(".", 1)[0]
        if not pid_text.isdigit():
            continue
        try:
            os.kill(int(pid_text), 0)
            continue  # its writer is alive
        except ProcessLookupError:
            pass
        except PermissionError:
            continue
        with contextlib.suppress(FileNotFoundError):
            p.unlink()
            removed.append(p)
    return removed


def write_table(df: pd.DataFrame, path: str | os.PathLike[str]) -> Path:
    """Writes df atomically: to a temporary file in the same directory, flushed and
    fsynced, then ``os.replace``d onto path (readers see the old or the new table, never
    a partial one). Parquet (pyarrow) or CSV by extension."""
    path = Path(path)
    fmt = _format(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=_temp_prefix(path), suffix=".tmp")
    tmp = Path(tmp_name)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; give the table ordinary permissions
        with os.fdopen(fd, "wb") as f:
            if fmt == "parquet":
                df.to_parquet(f, engine="pyarrow", index=False)
            else:
                f.write(df.to_csv(index=False).encode())
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    return path


def read_table(path: str | os.PathLike[str]) -> pd.DataFrame:
    """Reads a sweep table written by :func:`sweep` (Parquet or CSV by extension)."""
    import pandas as pd

    path = Path(path)
    if _format(path) == "parquet":
        df = pd.read_parquet(path, engine="pyarrow")
    else:
        df = pd.read_csv(path, dtype={"key": str, "error": str, "history": str, "name": str})
    for col in ("error", "history"):
        if col in df.columns:
            df[col] = df[col].fillna("").astype(str)
    return df


#: Columns placed last in the table, in this order.
_TRAILING = ("wall_s", "started_unix", "worker", "history", "params_json", "scenario_json", "touchless_version")


def _frame(rows: Sequence[Mapping[str, Any]]) -> pd.DataFrame:
    import pandas as pd

    df = pd.DataFrame(list(rows))
    df = df[[c for c in df.columns if c not in _TRAILING] + [c for c in _TRAILING if c in df.columns]]
    for col in df.columns:
        if col == "completed" or col.startswith("reached_"):
            df[col] = df[col].fillna(False).astype(bool)
    if "switches" in df.columns:
        df["switches"] = df["switches"].astype("Int64")
    for col in ("error", "history"):
        if col in df.columns:
            df[col] = df[col].fillna("").astype(str)
    return df


# --------------------------------------------------------------------------- the sweep


def _open_client(client: Any, workers: int | None) -> tuple[Any, list[Any]]:
    """(client, objects to close): an existing Client as is; an address string or a
    cluster object connected to; None: a LocalCluster of ``workers`` (default all cores)
    single-threaded worker processes, quiet (HTTP server on a random local port, error-only
    logs)."""
    from distributed import Client, LocalCluster

    if isinstance(client, Client):
        return client, []
    if client is not None:
        c = Client(client)  # type: ignore[no-untyped-call]
        return c, [c]
    n = int(workers or os.cpu_count() or 1)
    if n < 1:
        raise ValueError(f"workers = {workers!r}: must be >= 1")
    cluster = LocalCluster(  # type: ignore[no-untyped-call]
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        # The scheduler's HTTP server always starts (dashboard_address=None still means port
        # 8787, with a UserWarning when that port is taken): a random local port instead.
        dashboard_address="127.0.0.1:0",
        silence_logs=logging.ERROR,
    )
    c = Client(cluster)  # type: ignore[no-untyped-call]
    return c, [c, cluster]


def _progress_bar(progress: bool | str, total: int, initial: int) -> Any:
    if progress is False or progress is None:
        return None
    from tqdm.auto import tqdm

    return tqdm(
        total=total,
        initial=initial,
        unit="run",
        desc="sweep",
        disable=None if progress is True else False,  # True: only on a terminal
        smoothing=0.05,
    )


def sweep(
    base_scenario: Scenario | str | Mapping[str, Any] | os.PathLike[str] | None,
    grid: Mapping[str, Iterable[Any]] | None = None,
    samples: Mapping[str, Any] | None = None,
    seed: int | None = 0,
    client: Any = None,
    metrics: MetricsFn | None = default_metrics,
    histories: str | os.PathLike[str] | None = None,
    out: str | os.PathLike[str] | None = None,
    resume: bool = True,
    progress: bool | str = True,
    *,
    n: int | None = None,
    workers: int | None = None,
    retries: int = 2,
    checkpoint_every: int | None = None,
    checkpoint_s: float = 30.0,
    hours: float | None = None,
) -> pd.DataFrame:
    """Runs a parameter sweep / Monte Carlo on dask.distributed and returns its table
    (pandas DataFrame, one row per run of this sweep in plan order; see the module doc
    for the columns).

    base_scenario: a Scenario, a preset name, a TOML file or a scenario dict.
    grid: {field: [values]}, Cartesian product; samples: {field: spec} with ``n`` draws
    from ``default_rng(seed)`` (see :func:`draw_samples`; e.g. ``("uniform", lo, hi)``,
    ``("normal", mu, sigma)``, ``("ball", centre_xyz, radius)``, a callable(rng), or a
    list of specs for the components of a vector field). Grid points are crossed with the
    samples. ``hours`` overrides the base scenario's duration.
    client: None for a LocalCluster of ``workers`` processes (default all cores, one thread
    each; closed afterwards), a scheduler address ('tcp://host:8786') or a Client. Remote
    workers need touchless installed and, for ``histories``, the same filesystem.
    metrics: callable(Result) -> dict of columns (default :func:`default_metrics`),
    evaluated on the worker (also on the partial result of a failed run).
    histories: a directory for every run's full Result as <key>.h5 (atomic writes).
    out: the table (.parquet/.pq or .csv), rewritten atomically every ``checkpoint_every``
    completed runs (default: the number of workers, or 2 % of the runs if more) or after
    ``checkpoint_s`` seconds, and at the end or on Ctrl-C. resume: skip runs whose key is already in ``out``.
    progress: True a bar over runs on a terminal only, 'force' always, False never.
    """
    from .scenarios import scenario as make_scenario

    base = _base(base_scenario)
    if hours is not None:
        base = make_scenario(base, hours=hours)
    specs = _specs(base, plan(grid, samples, n, seed))
    out_path = Path(out) if out is not None else None
    if out_path is not None:
        _format(out_path)
    hist_dir = Path(histories) if histories is not None else None
    if hist_dir is not None:
        hist_dir.mkdir(parents=True, exist_ok=True)

    # Rows already in the table (resume) and foreign rows (other sweeps) kept as they are.
    import pandas as pd

    if out_path is not None:
        remove_stale_temps(out_path)
    old = read_table(out_path) if out_path is not None and out_path.exists() else None
    current_keys = {s["key"] for s in specs}
    done: dict[str, dict[str, Any]] = {}
    foreign = None
    if old is not None and len(old):
        if "key" not in old.columns:
            raise ValueError(f"{out_path}: not a sweep table (no 'key' column)")
        old = old.astype({"key": str})
        foreign = old[~old["key"].isin(current_keys)]
        if resume:
            for rec in old[old["key"].isin(current_keys)].to_dict("records"):
                if rec.get("status") != "error":
                    done[rec["key"]] = rec

    todo: list[dict[str, Any]] = []
    seen: set[str] = set()
    for s in specs:
        if s["key"] not in done and s["key"] not in seen:
            todo.append(s)
            seen.add(s["key"])
    n_unique = len(current_keys)

    def spec_row(s: Mapping[str, Any]) -> dict[str, Any]:
        return {
            "key": s["key"],
            "index": s["index"],
            "name": s["scenario"].get("name", ""),
            **_param_columns(s["overrides"]),
        }

    new: dict[str, dict[str, Any]] = {}

    def table() -> pd.DataFrame:
        rows = []
        for s in specs:
            rec = new.get(s["key"]) or done.get(s["key"])
            if rec is not None:
                rows.append({**rec, "index": s["index"]})
        return _frame(rows) if rows else pd.DataFrame()

    def checkpoint() -> None:
        if out_path is None:
            return
        df = table()
        if foreign is not None and len(foreign):
            df = pd.concat([df, foreign], ignore_index=True) if len(df) else foreign
        write_table(df, out_path)

    bar = _progress_bar(progress, n_unique, n_unique - len(todo))
    owned: list[Any] = []
    futures: list[Any] = []
    try:
        if todo:
            from distributed import as_completed

            c, owned = _open_client(client, workers)
            if checkpoint_every is None:  # a batch: one run per worker, at most ~50 rewrites of the table
                try:
                    n_workers = len(c.scheduler_info(n_workers=-1)["workers"])
                except Exception:
                    n_workers = int(workers or os.cpu_count() or 1)
                checkpoint_every = max(1, n_workers, len(todo) // 50)
            by_future = {}
            for s in todo:
                hist = str(hist_dir / f"{s['key']}.h5") if hist_dir is not None else None
                f = c.submit(
                    execute,
                    s["scenario"],
                    metrics,
                    hist,
                    key=f"touchless-run-{s['key']}-{uuid.uuid4().hex[:8]}",
                    pure=False,
                    retries=retries,
                )
                futures.append(f)
                by_future[f.key] = s
            pending, last = 0, time.monotonic()
            for f in as_completed(futures):  # type: ignore[no-untyped-call]
                s = by_future[f.key]
                try:
                    outcome = f.result()
                except Exception as e:  # retries exhausted or the worker was killed too often
                    outcome = {"status": "error", "completed": False, "error": f"{type(e).__name__}: {e}"}
                new[s["key"]] = {
                    **spec_row(s),
                    "status": outcome.pop("status"),
                    "completed": outcome.pop("completed"),
                    "error": outcome.pop("error"),
                    **outcome,
                    "history": outcome.get("history", ""),
                    "params_json": json.dumps(s["overrides"], sort_keys=True),
                    "scenario_json": json.dumps(s["scenario"], sort_keys=True),
                    "touchless_version": _core.__version__,
                }
                f.release()
                pending += 1
                if bar is not None:
                    bar.update(1)
                if pending >= checkpoint_every or time.monotonic() - last >= checkpoint_s:
                    checkpoint()
                    pending, last = 0, time.monotonic()
        if todo or (out_path is not None and not out_path.exists()):
            checkpoint()
    except BaseException:
        for f in futures:
            with contextlib.suppress(Exception):
                f.cancel()
        with contextlib.suppress(Exception):
            checkpoint()
        raise
    finally:
        if bar is not None:
            bar.close()
        for obj in owned:
            with contextlib.suppress(Exception):
                obj.close()
    return table()


# --------------------------------------------------------------------------- command line


def _scalar(token: str) -> Any:
    t = token.strip()
    low = t.lower()
    if low in ("true", "false"):
        return low == "true"
    for conv in (int, float):
        try:
            return conv(t)
        except ValueError:
            pass
    return t


def parse_values(text: str) -> list[Any]:
    """The values of ``--grid field=v1,v2,...``: a JSON list body when it parses
    (``[1,0,0],[0,1,0]`` gives two vectors, ``1e4,2e4`` two numbers), else comma-separated
    tokens as int, float, true/false or strings (``lead-follower,optimized``)."""
    try:
        values = json.loads(f"[{text}]")
    except json.JSONDecodeError:
        values = [_scalar(t) for t in text.split(",")]
    if not values:
        raise ValueError(f"{text!r}: no values")
    return list(values)


def _number_or_vector(token: str) -> Any:
    parts = [float(p) for p in token.split(",")]
    return parts[0] if len(parts) == 1 else parts


def parse_distribution(text: str) -> tuple[Any, ...]:
    """``kind:arg:arg`` of ``--samples field=...``: uniform:lo:hi, normal:mu:sigma,
    loguniform:lo:hi, ball:cx,cy,cz:radius, choice:a:b:c; an argument with commas is a
    vector (``uniform:-1,-1,-1:1,1,1``)."""
    kind, *args = text.split(":")
    if kind == "choice":
        return ("choice", [_scalar(a) for a in args])
    if kind not in _DISTRIBUTIONS:
        raise ValueError(f"{text!r}: unknown distribution {kind!r}; known: {', '.join(_DISTRIBUTIONS)}")
    try:
        return (kind, *(_number_or_vector(a) for a in args))
    except ValueError:
        raise ValueError(f"{text!r}: arguments must be numbers or comma-separated vectors") from None


def _assignments(items: Sequence[str] | None, what: str) -> list[tuple[str, str]]:
    out = []
    for item in items or []:
        field, sep, rest = item.partition("=")
        if not sep or not field or not rest:
            raise ValueError(f"{what} {item!r}: expected FIELD=VALUES")
        out.append((field.strip(), rest.strip()))
    return out


def _cmd_sweep(args: Any) -> int:
    from .cli import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_USAGE, _err

    try:
        grid = {f: parse_values(v) for f, v in _assignments(args.grid, "--grid")}
        samples = {f: parse_distribution(v) for f, v in _assignments(args.samples, "--samples")}
        if not grid and not samples:
            raise ValueError("nothing to sweep: give --grid and/or --samples")
        progress: bool | str = "force" if args.progress else not args.no_progress
        t0 = time.perf_counter()
        df = sweep(
            args.base,
            grid=grid or None,
            samples=samples or None,
            n=args.n if samples else None,
            seed=args.seed,
            client=args.scheduler,
            workers=args.workers,
            out=args.out,
            histories=args.histories,
            resume=not args.no_resume,
            progress=progress,
            hours=args.hours,
        )
    except KeyboardInterrupt:
        _err(f"interrupted; finished runs are in {args.out} (rerun the same command to resume)")
        return EXIT_INTERRUPTED
    except (ValueError, OSError) as e:
        _err(str(e))
        return EXIT_USAGE
    counts = df["status"].value_counts().to_dict() if len(df) else {}
    print(
        f"{len(df)} runs ({', '.join(f'{k} {v}' for k, v in counts.items())}) in {time.perf_counter() - t0:.1f} s; "
        f"wrote {args.out}"
    )
    bad = df[df["status"] != "ok"] if len(df) else df
    for rec in bad.head(10).to_dict("records"):
        print(f"  {rec['status']}: {rec['params_json']}: {rec['error']}")
    return 0 if len(bad) == 0 else EXIT_FAILED


def register_cli(sub: Any) -> None:
    """Adds ``touchless sweep`` to the command line's subparsers."""
    import argparse

    p = sub.add_parser(
        "sweep",
        help="parameter sweep / Monte Carlo on dask (table of metrics per run)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Runs a grid (Cartesian product of every --grid) and/or --n random samples (every --samples)\n"
            "of a base scenario on dask.distributed and writes one row of metrics per run to --out\n"
            "(.parquet or .csv), atomically after every batch; rerunning resumes (finished runs are\n"
            "skipped). Exit status: 0 every run ok, 1 some runs failed (recorded), 2 bad usage, 130 Ctrl-C.\n\n"
            "examples:\n"
            "  touchless sweep fig8 --grid control_spheres=1,2,3 --grid orbit=lead-follower,optimized \\\n"
            "      --hours 48 --out cs.parquet\n"
            "  touchless sweep fig8 --grid 'omega0_deg_s=[2,0,0],[0,2,0],[0,0,2]' --out dirs.csv\n"
            "  touchless sweep fig8 --samples believed_cm_B_m=ball:0,0.238,0.9775:0.5 --n 64 --seed 1 \\\n"
            "      --out cm.parquet --scheduler tcp://host:8786\n"
            "  touchless sweep fig8 --grid optimizer.r_star_m=12,17.5,25 \\\n"
            "      --samples phi_max_V=uniform:10e3:30e3 --n 8 --out levels.parquet"
        ),
    )
    p.add_argument("base", metavar="BASE", help="preset name or TOML scenario file")
    p.add_argument(
        "--grid",
        action="append",
        metavar="FIELD=V1,V2,...",
        help="values of one field (repeat for a Cartesian product); vectors as [x,y,z],[x,y,z]; "
        "optimizer settings as optimizer.r_star_m",
    )
    p.add_argument(
        "--samples",
        action="append",
        metavar="FIELD=DIST",
        help="uniform:lo:hi | normal:mu:sigma | loguniform:lo:hi | ball:cx,cy,cz:radius | choice:a:b; "
        "vector bounds as x,y,z",
    )
    p.add_argument("--n", type=int, default=16, help="number of samples (default 16)")
    p.add_argument("--seed", type=int, default=0, help="seed of numpy's default_rng (default 0)")
    p.add_argument("--out", required=True, metavar="TABLE", help="output table, .parquet or .csv")
    p.add_argument("--histories", metavar="DIR", help="also save every run's full result as DIR/<key>.h5")
    p.add_argument("--scheduler", metavar="ADDR", help="dask scheduler address (default: a LocalCluster)")
    p.add_argument("--workers", type=int, help="LocalCluster worker processes (default: all cores)")
    p.add_argument("--hours", type=float, help="duration of every run [h] (default: the base scenario's)")
    p.add_argument("--no-resume", action="store_true", help="rerun runs already in the table")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--progress", action="store_true", help="always show the progress bar")
    g.add_argument("--no-progress", action="store_true", help="never show the progress bar")
    p.set_defaults(func=_cmd_sweep)
