# SPDX-License-Identifier: BSD-3-Clause
"""Running a sweep: :func:`sweep` (thread pool by default, dask.distributed on request),
:func:`execute` (one run, what a thread or a dask task executes)."""

from __future__ import annotations

import contextlib
import json
import logging
import os
import socket
import threading
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import _core
from .._core import Scenario, SimulationError
from .metrics import MetricsFn, default_metrics
from .plan import _base, _param_columns, _specs, plan, run_key
from .table import _format, _frame, atomic_write, log_event, read_table, remove_stale_temps, write_table

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["STATUS", "execute", "sweep"]

#: Row status values.
STATUS = ("ok", "failed", "invalid", "error")


class Cancelled(Exception):
    """A run stopped by the sweep's cancel event (Ctrl-C): not recorded, rerun on resume."""


#: What a sweep runs for each spec: the scenario -> a result with ``completed``, ``error``,
#: ``len()`` and ``save(path)`` (touchless.Result; a removal's TugResult). None: touchless.run.
Runner = Callable[[Scenario], Any]


def execute(
    scenario_dict: Mapping[str, Any],
    metrics: MetricsFn | None = default_metrics,
    history_path: str | None = None,
    cancel: threading.Event | None = None,
    runner: Runner | None = None,
) -> dict[str, Any]:
    """One run of a sweep (what a dask task executes): builds the scenario from the plain
    dict, runs it without a progress bar and returns its outcome row (status, completed,
    error, metrics, wall_s, started_unix, worker, history). ValueError and SimulationError
    are caught and recorded; anything else propagates (dask retries it). ``cancel`` (a
    threading.Event, thread pool only) stops the run early: :class:`Cancelled` is raised.
    ``runner`` (picklable for dask, e.g. a functools.partial of a module-level function)
    runs the scenario instead of touchless.run, e.g. as a removal's detumble phase."""
    from ..result import run

    started = time.time()
    t0 = time.perf_counter()
    row: dict[str, Any] = {"status": "ok", "completed": False, "error": ""}
    result = None
    try:
        s = Scenario.from_dict(dict(scenario_dict))
        log_event(f"start {run_key(scenario_dict)}")
        keep_going = None if cancel is None else (lambda _t, _tf: not cancel.is_set())
        if runner is not None:
            result = runner(s)
        else:
            result = run(s, progress=keep_going if keep_going is not None else False)
        if cancel is not None and cancel.is_set() and not result.completed:
            raise Cancelled(result.error)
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
            atomic_write(history_path, result.save)
            row["history"] = history_path
    row["wall_s"] = time.perf_counter() - t0
    row["started_unix"] = started
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}:{threading.current_thread().name}"
    return row


def _open_client(client: Any, workers: int | None) -> tuple[Any, list[Any]]:
    """(client, objects to close): an existing Client as is; an address string or a
    cluster object connected to; None: a LocalCluster of ``workers`` (default all cores)
    single-threaded worker processes, quiet (HTTP server on a random local port, error-only
    logs). Worker processes are spawned: they re-import the main module, so a script
    using them needs the ``if __name__ == "__main__":`` guard (threads do not)."""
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

    from .._progress import bar_disable

    return tqdm(
        total=total,
        initial=initial,
        unit="run",
        desc=f"sweep ({initial} resumed)" if initial else "sweep",
        disable=bar_disable(progress),  # True: only on a terminal or in a notebook
        smoothing=0.05,
    )


def _worker_count(workers: int | None) -> int:
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers = {workers!r}: must be an integer >= 1")
    return int(workers or os.cpu_count() or 1)


def _history(hist_dir: Path | None, s: Mapping[str, Any]) -> str | None:
    return str(hist_dir / f"{s['key']}.h5") if hist_dir is not None else None


def _error_outcome(e: BaseException) -> dict[str, Any]:
    return {"status": "error", "completed": False, "error": f"{type(e).__name__}: {e}"}


Record = Callable[[Mapping[str, Any], dict[str, Any]], None]


def _run_threads(
    todo: Sequence[Mapping[str, Any]],
    n_workers: int,
    metrics: MetricsFn | None,
    hist_dir: Path | None,
    retries: int,
    record: Record,
    runner: Runner | None = None,
) -> None:
    """Runs every spec on a pool of n_workers threads (the engine releases the GIL); calls
    record(spec, outcome) in this thread as runs finish. An unexpected exception is retried
    ``retries`` times, then recorded as status 'error'. Ctrl-C (or any exception here) sets
    the cancel event: running runs stop within ~0.1 s, queued ones never start, none of
    them is recorded."""
    cancel = threading.Event()

    def task(s: Mapping[str, Any]) -> dict[str, Any]:
        for attempt in range(retries + 1):
            if cancel.is_set():
                raise Cancelled("cancelled before the start")
            try:
                return execute(s["scenario"], metrics, _history(hist_dir, s), cancel, runner)
            except Cancelled:
                raise
            except Exception as e:
                if attempt == retries:
                    return _error_outcome(e)
        raise AssertionError("unreachable")

    pool = ThreadPoolExecutor(max_workers=n_workers, thread_name_prefix="touchless-sweep")
    try:
        futures = {pool.submit(task, s): s for s in todo}
        not_done = set(futures)
        while not_done:
            # A timeout keeps the main thread responsive to Ctrl-C.
            done, not_done = wait(not_done, timeout=0.2, return_when=FIRST_COMPLETED)
            for f in done:
                record(futures[f], f.result())
    except BaseException:
        cancel.set()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _run_dask(
    todo: Sequence[Mapping[str, Any]],
    client: Any,
    workers: int | None,
    metrics: MetricsFn | None,
    hist_dir: Path | None,
    retries: int,
    record: Record,
    runner: Runner | None = None,
) -> None:
    """Runs every spec as a dask task (client: see :func:`sweep`); a task whose worker dies
    is rescheduled by dask, one that raises is retried ``retries`` times, then recorded as
    status 'error'."""
    from distributed import as_completed

    c, owned = _open_client(client, workers)
    futures: list[Any] = []
    try:
        by_future = {}
        for s in todo:
            f = c.submit(
                execute,
                s["scenario"],
                metrics,
                _history(hist_dir, s),
                None,
                runner,
                key=f"touchless-run-{s['key']}-{uuid.uuid4().hex[:8]}",
                pure=False,
                retries=retries,
            )
            futures.append(f)
            by_future[f.key] = s
        for f in as_completed(futures):  # type: ignore[no-untyped-call]
            try:
                outcome = f.result()
            except Exception as e:  # retries exhausted or the worker was killed too often
                outcome = _error_outcome(e)
            f.release()
            record(by_future[f.key], outcome)
    except BaseException:
        for f in futures:
            with contextlib.suppress(Exception):
                f.cancel()
        raise
    finally:
        for obj in owned:
            with contextlib.suppress(Exception):
                obj.close()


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
    processes: bool = False,
    runner: Runner | None = None,
) -> pd.DataFrame:
    """Runs a parameter sweep / Monte Carlo and returns its table
    (pandas DataFrame, one row per run of this sweep in plan order; see the module doc
    for the columns).

    base_scenario: a Scenario, a preset name, a TOML file or a scenario dict.
    grid: {field: [values]}, Cartesian product; samples: {field: spec} with ``n`` draws
    from ``default_rng(seed)`` (see :func:`draw_samples`; e.g. ``("uniform", lo, hi)``,
    ``("normal", mu, sigma)``, ``("ball", centre_xyz, radius)``, a callable(rng), or a
    list of specs for the components of a vector field). Grid points are crossed with the
    samples. ``hours`` overrides the base scenario's duration.
    client: None (default) runs on a pool of ``workers`` threads in this process (default
    all cores; the engine releases the GIL, so runs go in parallel, and nothing is spawned:
    works from any script, ``python -`` or a notebook). A scheduler address
    ('tcp://host:8786'), a dask ``Client`` or a cluster object runs on dask.distributed
    workers, as does ``processes=True`` (a LocalCluster of ``workers`` single-threaded
    processes, closed afterwards; a script then needs the ``__main__`` guard). Remote
    workers need touchless installed and, for ``histories``, the same filesystem.
    metrics: callable(Result) -> dict of columns (default :func:`default_metrics`),
    evaluated on the worker (also on the partial result of a failed run).
    histories: a directory for every run's full Result as <key>.h5 (atomic writes).
    out: the table (.parquet/.pq or .csv), rewritten atomically every ``checkpoint_every``
    completed runs (default: the number of workers, or 2 % of the runs if more) or after
    ``checkpoint_s`` seconds, and at the end or on Ctrl-C. resume: skip runs whose key is already in ``out``.
    runner: what runs each scenario (default touchless.run; see :data:`Runner`); the key is the
    scenario's, so a runner that adds settings of its own should name them in the scenario's
    ``name`` (touchless.studies.removal does).
    progress: True a bar over runs on a terminal only, 'force' always, False never.
    """
    from ..scenarios import scenario as make_scenario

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
    pending, last = 0, time.monotonic()

    def record(s: Mapping[str, Any], outcome: dict[str, Any]) -> None:
        nonlocal pending, last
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
        pending += 1
        if bar is not None:
            bar.update(1)
        if pending >= (checkpoint_every or 1) or time.monotonic() - last >= checkpoint_s:
            checkpoint()
            pending, last = 0, time.monotonic()

    use_dask = client is not None or processes
    try:
        if todo:
            n_workers = _worker_count(workers)
            if checkpoint_every is None:  # a batch: one run per worker, at most ~50 rewrites of the table
                checkpoint_every = max(1, n_workers, len(todo) // 50)
            if use_dask:
                _run_dask(todo, client, workers, metrics, hist_dir, retries, record, runner)
            else:
                _run_threads(todo, n_workers, metrics, hist_dir, retries, record, runner)
        if todo or (out_path is not None and not out_path.exists()):
            checkpoint()
    except BaseException:
        with contextlib.suppress(Exception):
            checkpoint()
        raise
    finally:
        if bar is not None:
            bar.close()
    df = table()
    # How this call met the table: runs found finished in it, and runs it ran.
    df.attrs["resumed"] = len(done)
    df.attrs["ran"] = len(new)
    return df
