# SPDX-License-Identifier: BSD-3-Clause
"""Runs: progress callbacks, cancellation, interruption with a partial result, failures,
and the GIL released while the engine runs."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import touchless
from touchless import _core


def test_run_accepts_preset_name_and_overrides():
    r = touchless.run("fig8-lf", progress=False, hours=1, output_dt_s=120)
    assert len(r) == 31 and r.completed
    assert r.scenario.output_dt_s == 120


def test_progress_callback_sees_time():
    seen = []
    r = touchless.run("fig8-lf", hours=2, progress=lambda t, tf: seen.append((t, tf)))
    assert r.completed
    assert seen and seen[-1] == (7200.0, 7200.0)
    assert all(0 < t <= tf for t, tf in seen)


def test_callback_false_returns_partial():
    r = touchless.run("fig8-lf", hours=240, progress=lambda t, tf: t < 3600.0)
    assert not r.completed
    assert r.error.startswith("cancelled at t = ")
    assert 3600.0 <= r.t[-1] < 240 * 3600.0
    assert isinstance(r, touchless.Result)


@pytest.mark.parametrize("exc", [KeyboardInterrupt, ZeroDivisionError])
def test_exception_in_callback_stops_run_with_partial(exc):
    calls = []

    def cb(t, tf):
        calls.append(t)
        if t >= 3600.0:
            raise exc("stop")

    with pytest.raises(exc) as info:
        touchless.run("fig8-lf", hours=240, progress=cb)
    partial = info.value.partial
    assert isinstance(partial, touchless.Result)
    assert not partial.completed and partial.error.startswith("cancelled")
    # The engine reports its current time; the partial ends on the last output sample before it.
    assert partial.t[-1] <= calls[-1] < partial.t[-1] + partial.scenario.output_dt_s
    assert len(partial) == round(partial.t[-1] / 60) + 1


def test_core_simulate_interrupt_partial_is_core_result():
    def cb(t, tf):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt) as info:
        _core.simulate(touchless.scenario("fig8-lf", hours=48), cb)
    assert isinstance(info.value.partial, _core.Result)


def test_simulation_error_carries_partial():
    s = touchless.scenario("fig8-lf", hours=10, max_steps=200)
    with pytest.raises(touchless.SimulationError) as info:
        touchless.run(s, progress=False)
    e = info.value
    assert isinstance(e, RuntimeError)
    assert "step budget exceeded" in str(e)
    assert isinstance(e.partial, touchless.Result)
    assert not e.partial.completed and e.partial.error == str(e)
    assert len(e.partial) >= 1 and e.partial.t[0] == 0.0


def test_bad_scenario_is_value_error():
    s = touchless.Scenario()
    s.hours = -2.0
    with pytest.raises(ValueError, match="hours = -2"):
        touchless.simulate(s)


def test_bad_progress_argument():
    with pytest.raises(ValueError, match="progress = 'loud'"):
        touchless.run("fig8-lf", hours=1, progress="loud")


def test_gil_released_during_run():
    """A counter thread keeps running while another thread runs the engine."""
    stop = threading.Event()
    count = [0]

    def counter():
        while not stop.is_set():
            count[0] += 1
            time.sleep(0)

    seen = {}

    def runner():
        seen["before"] = count[0]
        t0 = time.perf_counter()
        seen["result"] = touchless.run("fig8", hours=240, progress=False)  # ~0.5 s of engine time
        seen["wall"] = time.perf_counter() - t0
        seen["after"] = count[0]

    c = threading.Thread(target=counter)
    c.start()
    time.sleep(0.05)
    w = threading.Thread(target=runner)
    w.start()
    w.join(60)
    stop.set()
    c.join(10)
    assert seen["result"].completed
    advanced = seen["after"] - seen["before"]
    # Held GIL: the counter could only move at the few progress checks (every 0.1 s).
    assert advanced > 200, (advanced, seen["wall"])


def test_two_runs_in_threads_match_serial():
    s = touchless.scenario("fig6-lf", hours=3)
    serial = touchless.run(s, progress=False)
    out = [None, None]

    def go(i):
        out[i] = touchless.run(s, progress=False)

    threads = [threading.Thread(target=go, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    for r in out:
        assert np.array_equal(r.omega_BN_B, serial.omega_BN_B)


def test_optimized_orbit_run():
    """fig8 with its optimized reference orbit (docs/model.md §6) for a short run."""
    r = touchless.run("fig8", hours=1, progress=False, optimizer={"starts": 4})
    assert r.completed
    assert np.all(r.X_r >= 0)
    assert np.linalg.norm(r.r_H, axis=1).min() >= 17.5 - 1e-3
    assert not np.array_equal(r.X_r, [0, 0, 0, 17.5, 0, 0])
