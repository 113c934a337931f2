# SPDX-License-Identifier: BSD-3-Clause
"""Local sweeps on threads (the default): from a script without a main guard, from
``python -`` and from a notebook-like ``__main__``; Ctrl-C; bit-identical results on threads
and on worker processes; a driver killed with SIGKILL at random moments (also during a
table write) loses nothing and redoes no written run."""

from __future__ import annotations

import os
import random
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import touchless
from touchless.result import ARRAYS
from touchless.sweep import plan, read_table

BASE = "fig8-lf"
ENV = {**os.environ, "PYTHONUNBUFFERED": "1"}

SWEEP_CODE = textwrap.dedent(
    """
    import os, threading
    import touchless
    df = touchless.sweep("fig8-lf", grid={"phi_max_V": [15e3, 20e3, 25e3]}, hours=0.25, workers=2, progress=False)
    pids = {w.split(":")[1] for w in df["worker"]}
    print("RUNS", len(df), "OK", int((df["status"] == "ok").sum()), "SAMEPROCESS", pids == {str(os.getpid())})
    """
)


def _check_output(p: subprocess.CompletedProcess[str]) -> None:
    assert p.returncode == 0, p.stderr
    assert "RUNS 3 OK 3 SAMEPROCESS True" in p.stdout, p.stdout + p.stderr


def test_sweep_runs_on_threads_of_this_process(tmp_path):
    df = touchless.sweep(BASE, grid={"control_spheres": [1, 2, 3]}, hours=0.25, workers=2, progress=False)
    assert (df["status"] == "ok").all() and len(df) == 3
    hosts, pids, threads = zip(*(w.split(":") for w in df["worker"]), strict=True)
    assert set(pids) == {str(os.getpid())} and set(hosts) == {socket.gethostname()}
    assert all(t.startswith("touchless-sweep") for t in threads)


def test_a_resumed_cli_sweep_says_what_it_found_and_ran(tmp_path):
    out = tmp_path / "table.csv"
    args = [sys.executable, "-m", "touchless", "sweep", "fig8-lf", "--hours", "0.05", "--workers", "2", "--out", str(out)]

    def run(*values: str) -> str:
        p = subprocess.run([*args, "--grid", "phi_max_V=" + ",".join(values)], capture_output=True, text=True,
                           timeout=180, env=ENV)  # fmt: skip
        assert p.returncode == 0, p.stderr
        return p.stdout

    assert "resumed:" not in run("10e3", "15e3")
    assert f"{out}: resumed: 2 runs already in the table, ran 1" in run("10e3", "15e3", "20e3")
    assert f"{out}: resumed: 3 runs already in the table, ran 0" in run("10e3", "15e3", "20e3")


def test_sweep_from_a_script_without_a_main_guard(tmp_path):
    script = tmp_path / "plain_script.py"
    script.write_text(SWEEP_CODE)
    _check_output(subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=180, env=ENV))


def test_sweep_from_stdin():
    _check_output(
        subprocess.run([sys.executable, "-"], input=SWEEP_CODE, capture_output=True, text=True, timeout=180, env=ENV)
    )


def test_sweep_from_python_c():
    _check_output(
        subprocess.run([sys.executable, "-c", SWEEP_CODE], capture_output=True, text=True, timeout=180, env=ENV)
    )


def test_sweep_from_a_notebook_like_main():
    """As in a Jupyter kernel: the code runs in a fresh ``__main__`` module without a file."""
    driver = textwrap.dedent(
        f"""
        import sys, types
        main = types.ModuleType("__main__")
        sys.modules["__main__"] = main
        assert not hasattr(main, "__file__")
        exec(compile({SWEEP_CODE!r}, "<cell>", "exec"), main.__dict__)
        """
    )
    _check_output(subprocess.run([sys.executable, "-c", driver], capture_output=True, text=True, timeout=180, env=ENV))


def test_ctrl_c_stops_a_thread_sweep_and_keeps_finished_runs(tmp_path):
    out = tmp_path / "int.parquet"
    args = ["sweep", BASE, "--samples", "phi_max_V=uniform:10e3:30e3", "--n", "40", "--hours", "24",
            "--workers", "2", "--out", str(out), "--no-progress"]  # fmt: skip
    p = subprocess.Popen([sys.executable, "-m", "touchless", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=ENV)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not out.exists() and p.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert p.poll() is None, "the sweep ended before it could be interrupted"
        t0 = time.monotonic()
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        stopped_s = time.monotonic() - t0
    finally:
        p.kill()
    assert p.returncode == 130, err
    assert "interrupted" in err and str(out) in err
    assert stopped_s < 10  # running runs are cancelled, queued ones never start
    df = read_table(out)
    assert 1 <= len(df) < 40 and (df["status"] == "ok").all() and df["completed"].all()


# --------------------------------------------------------------------------- determinism


def _histories(directory: Path) -> dict[str, dict[str, np.ndarray]]:
    out = {}
    for p in sorted(directory.glob("*.h5")):
        r = touchless.load(p)
        out[p.stem] = {name: np.asarray(getattr(r, name)) for name in ARRAYS}
    return out


def test_sweep_results_are_bit_identical_on_threads_and_processes(tmp_path):
    """8 runs of fig8 (optimized orbit: the optimizer runs in every task) with random
    rates: two thread-pool sweeps, one on two worker processes and the same runs one by
    one in this process give the same arrays bit for bit."""
    kwargs = {
        "samples": {"omega0_deg_s": [("uniform", -2, 2)] * 3},
        "n": 8,
        "seed": 5,
        "hours": 0.5,
        "progress": False,
        "resume": False,
    }
    runs = {}
    for label, extra in (
        ("threads-1", {"workers": 2}),
        ("threads-2", {"workers": 2}),
        ("processes", {"workers": 2, "processes": True}),
    ):
        hist = tmp_path / label
        df = touchless.sweep("fig8", histories=hist, **kwargs, **extra)
        assert (df["status"] == "ok").all() and len(df) == 8
        runs[label] = (df.set_index("key"), _histories(hist))
    assert len({w.split(":")[1] for w in runs["processes"][0]["worker"]}) >= 1
    assert {w.split(":")[1] for w in runs["processes"][0]["worker"]} != {str(os.getpid())}
    ref_df, ref = runs["threads-1"]
    assert len(ref) == 8
    for label in ("threads-2", "processes"):
        df, hist = runs[label]
        assert hist.keys() == ref.keys()
        for key in ref:
            for name in ARRAYS:
                assert np.array_equal(hist[key][name], ref[key][name]), (label, key, name)
        for col in ("T_final_ratio", "omega_final_deg_s", "dV_m_s", "switches", "T0_J"):
            assert df.loc[list(ref), col].tolist() == ref_df.loc[list(ref), col].tolist(), (label, col)
    # one by one in this process, without the sweep machinery
    for key, row in ref_df.iterrows():
        r = touchless.run(touchless.Scenario.from_dict(__import__("json").loads(row["scenario_json"])), progress=False)
        for name in ARRAYS:
            assert np.array_equal(np.asarray(getattr(r, name)), ref[key][name]), (key, name)


# --------------------------------------------------------------------------- a killed driver


def _log_lines(log: Path) -> list[list[str]]:
    return [line.split() for line in log.read_text().splitlines()] if log.exists() else []


def test_a_driver_killed_at_random_moments_loses_nothing(tmp_path):
    """kill -9 of the process running ``touchless sweep`` five times: once while it writes
    the table (the write pauses by the test hook), four times at random moments; then a
    last resume. Every run ends up in the table exactly once, and no run that was in the
    table when a driver was killed is started again by a later driver (execution log)."""
    out = tmp_path / "kill.parquet"
    log = tmp_path / "exec.log"
    n = 16
    args = ["sweep", BASE, "--samples", "phi_max_V=uniform:10e3:30e3", "--n", str(n), "--seed", "2",
            "--hours", "24", "--workers", "2", "--out", str(out), "--no-progress"]  # fmt: skip
    env = {**ENV, "TOUCHLESS_SWEEP_EXEC_LOG": str(log), "TOUCHLESS_TEST_WRITE_PAUSE_S": "0.3"}
    rng = random.Random(20261215)
    written_before: dict[int, set[str]] = {}  # driver pid -> keys in the table when it started
    killed_in_write = False
    for cycle in range(6):
        keys_at_start = set(read_table(out)["key"]) if out.exists() else set()
        err_path = tmp_path / f"stderr-{cycle}.txt"
        with err_path.open("w") as err_file:
            p = subprocess.Popen([sys.executable, "-m", "touchless", *args], env=env,
                                 stdout=subprocess.DEVNULL, stderr=err_file)  # fmt: skip
        written_before[p.pid] = keys_at_start
        try:
            if cycle == 5:  # the last resume runs to the end
                p.wait(timeout=180)
                assert p.returncode == 0, err_path.read_text()
                break
            deadline = time.monotonic() + 120
            if cycle == 0:  # kill inside a table write: the hook logs "write <table> <pid>", then pauses
                while time.monotonic() < deadline and p.poll() is None:
                    if any(e[0] == "write" and e[-1] == str(p.pid) for e in _log_lines(log)):
                        break
                    time.sleep(0.01)
                killed_in_write = p.poll() is None
            else:  # a random moment after this driver's first run started
                while time.monotonic() < deadline and p.poll() is None:
                    if any(e[0] == "start" and e[-1] == str(p.pid) for e in _log_lines(log)):
                        break
                    time.sleep(0.01)
                time.sleep(rng.uniform(0.0, 1.5))
            assert p.poll() is None, f"cycle {cycle}: the sweep finished before the kill"
            os.kill(p.pid, signal.SIGKILL)
            p.wait(timeout=30)
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
        if cycle == 0:
            assert killed_in_write
            temps = list(tmp_path.glob(f".kill.parquet.*.{p.pid}.*.tmp"))
            assert temps, "the kill during the write should leave the writer's temporary file"
        if out.exists():  # the table is always whole (atomic writes)
            t = read_table(out)
            assert t["key"].is_unique and (t["status"] == "ok").all()
    # the end: every run exactly once, all ok
    df = read_table(out)
    keys = [run_key_of(s) for s in plan(samples={"phi_max_V": ("uniform", 10e3, 30e3)}, n=n, seed=2)]
    assert sorted(df["key"]) == sorted(keys) and df["key"].is_unique and (df["status"] == "ok").all()
    assert not list(tmp_path.glob("*.tmp"))  # the killed writers' leftovers were removed
    # no run in the table when a driver started was executed again by that driver
    events = _log_lines(log)
    started: dict[str, list[str]] = {}
    for e in events:
        if e[0] == "start":
            started.setdefault(e[-1], []).append(e[1])
    assert len(started) == 6  # every driver ran something
    for pid, keys_started in started.items():
        assert not set(keys_started) & written_before[int(pid)], pid
        assert len(keys_started) == len(set(keys_started)), pid  # a driver runs each run once
    # and the table's rows are those of the runs that were executed (not made up)
    assert set(df["key"]) <= {k for ks in started.values() for k in ks}


def run_key_of(overrides: dict) -> str:
    """The key the sweep gives the run of fig8-lf, 24 h, with these overrides."""
    from touchless.sweep import _specs

    return _specs(touchless.scenario(BASE, hours=24), [overrides])[0]["key"]


@pytest.mark.parametrize("bad", [0, -1, 1.5, True])
def test_bad_worker_counts_are_refused(bad):
    with pytest.raises(ValueError, match="workers"):
        touchless.sweep(BASE, grid={"control_spheres": [1]}, hours=0.25, workers=bad, progress=False)
