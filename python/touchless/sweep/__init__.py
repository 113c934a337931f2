# SPDX-License-Identifier: BSD-3-Clause
"""Parameter sweeps and Monte Carlo studies: :func:`sweep`, on threads or dask.distributed.

A sweep is a list of runs, each a base scenario with a few fields overridden: the
Cartesian product of a ``grid`` (field -> list of values), crossed with ``n`` random
``samples`` (field -> distribution) drawn with ``numpy.random.default_rng(seed)``. By default
the runs go to a pool of threads in this process (the engine releases the GIL); with a
scheduler address, a dask ``Client`` or ``processes=True`` each goes to a dask worker as a
plain dict. Either way it is built with ``Scenario.from_dict`` and run with
``touchless.run(progress=False)``, and returns one row of metrics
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

pandas (and dask, distributed for worker processes) are imported only when a sweep runs
(extra ``sweep``). Threads need no ``if __name__ == "__main__":`` guard; a LocalCluster
(``processes=True``) starts its workers with multiprocessing's *spawn*, which re-imports
the main module, so a script using it needs the guard.

Parts: :mod:`.plan` (the runs and their keys), :mod:`.metrics` (one row per run),
:mod:`.table` (the atomic-write helper and the table), :mod:`.runner` (threads or dask).
"""

from .metrics import LEVELS, MetricsFn, default_metrics, first_crossing_h
from .plan import _specs as _specs
from .plan import draw_samples, plan, run_key
from .runner import STATUS, Cancelled, execute, sweep
from .table import _temp_prefix as _temp_prefix
from .table import atomic_write, read_table, remove_stale_temps, write_table

__all__ = [
    "LEVELS",
    "STATUS",
    "Cancelled",
    "MetricsFn",
    "atomic_write",
    "default_metrics",
    "draw_samples",
    "execute",
    "first_crossing_h",
    "plan",
    "read_table",
    "remove_stale_temps",
    "run_key",
    "sweep",
    "write_table",
]
