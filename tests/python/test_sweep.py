# SPDX-License-Identifier: BSD-3-Clause
"""Sweeps on dask.distributed: plan, samples, metrics, failure isolation, resume, atomic
writes, histories, a killed worker, the command line. One quiet 2-worker LocalCluster is
shared by the module; runs are 0.25-1 h of fig8-lf (no optimizer) to keep it fast. The
thread pool (the default) is tested in test_sweep_local.py."""

from __future__ import annotations

import importlib
import json
import logging
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import cloudpickle
import numpy as np
import pandas as pd
import pytest
from distributed import Client, LocalCluster

import touchless

sweep_mod = importlib.import_module("touchless.sweep")  # the module (touchless.sweep is the function)
from touchless.sweep import default_metrics, draw_samples, first_crossing_h, plan, read_table, run_key, write_table  # noqa: E402

# The metrics callables below run on the workers: ship them by value, not as test_sweep.<name>.
cloudpickle.register_pickle_by_value(sys.modules[__name__])

BASE = "fig8-lf"


@pytest.fixture(scope="module")
def client():
    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address="127.0.0.1:0",  # not 8787: no warning when another cluster holds that port
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


def no_temp_files(directory: Path) -> bool:
    return not [p for p in directory.iterdir() if p.name.endswith(".tmp")]


# --------------------------------------------------------------------------- plan and samples


def test_plan_is_the_cartesian_product_crossed_with_the_samples():
    runs = plan(grid={"control_spheres": [2, 3], "orbit": ["lead-follower", "optimized"]})
    assert runs == [
        {"control_spheres": 2, "orbit": "lead-follower"},
        {"control_spheres": 2, "orbit": "optimized"},
        {"control_spheres": 3, "orbit": "lead-follower"},
        {"control_spheres": 3, "orbit": "optimized"},
    ]
    runs = plan(grid={"control_spheres": [2, 3]}, samples={"phi_max_V": ("uniform", 1e4, 3e4)}, n=3)
    assert len(runs) == 6
    assert [r["phi_max_V"] for r in runs[:3]] == [r["phi_max_V"] for r in runs[3:]]  # same draws per grid point
    with pytest.raises(ValueError, match="did you mean 'phi_max_V'"):
        plan(grid={"phi_max": [1.0]})
    with pytest.raises(ValueError, match="optimizer"):
        plan(grid={"optimizer.r_star": [12.0]})
    with pytest.raises(ValueError, match="without n"):
        plan(samples={"phi_max_V": ("uniform", 1e4, 3e4)})
    with pytest.raises(ValueError, match="both in grid and samples"):
        plan(grid={"phi_max_V": [1e4]}, samples={"phi_max_V": ("uniform", 1e4, 3e4)}, n=2)


SPECS = {
    "believed_cm_B_m": ("ball", [0.0, 0.238, 0.9775], 0.5),
    "omega0_deg_s": [("normal", 0.0, 1.0), 0.5, ("uniform", -1.0, 1.0)],
    "phi_max_V": ("loguniform", 1e4, 3e4),
    "control_spheres": ("choice", [2, 3]),
    "saturation_eps": lambda rng: float(rng.uniform(0.01, 0.1)),
}


def test_samples_are_reproducible_by_seed():
    a = draw_samples(SPECS, 20, seed=7)
    assert a == draw_samples(SPECS, 20, seed=7)
    assert a != draw_samples(SPECS, 20, seed=8)
    assert draw_samples(SPECS, 30, seed=7)[:20] == a  # growing n keeps the first samples
    cm = np.array([s["believed_cm_B_m"] for s in a])
    assert cm.shape == (20, 3)
    assert np.all(np.linalg.norm(cm - [0.0, 0.238, 0.9775], axis=1) <= 0.5)
    w = np.array([s["omega0_deg_s"] for s in a])
    assert w.shape == (20, 3) and np.all(w[:, 1] == 0.5) and np.all(np.abs(w[:, 2]) <= 1)
    assert all(1e4 <= s["phi_max_V"] <= 3e4 and s["control_spheres"] in (2, 3) for s in a)
    u = draw_samples({"believed_cm_B_m": ("uniform", [-0.5, -0.5, -0.5], [0.5, 0.5, 0.5])}, 4, seed=1)
    assert all(len(s["believed_cm_B_m"]) == 3 for s in u)
    with pytest.raises(ValueError, match="unknown distribution"):
        draw_samples({"phi_max_V": ("gamma", 1, 2)}, 2)


def test_run_key_is_stable_and_ignores_the_name():
    s = touchless.scenario(BASE, hours=1.0).to_dict()
    assert run_key(s) == run_key({**s, "name": "other"})
    assert run_key(s) != run_key({**s, "hours": 2.0})
    # an alias resolves to the same run as its field
    spec_deg = sweep_mod._specs(touchless.scenario(BASE), [{"omega0_deg_s": [1.0, 2.0, 0.5]}])[0]
    spec_rad = sweep_mod._specs(touchless.scenario(BASE), [{"omega0_BN_B_rad_s": list(np.radians([1.0, 2.0, 0.5]))}])[0]
    assert spec_deg["key"] == spec_rad["key"]


def test_metrics_of_a_short_run(short_result):
    m = default_metrics(short_result)
    r = short_result
    assert m["T_final_ratio"] == pytest.approx(r.T[-1] / r.T[0])
    assert m["omega_final_deg_s"] == pytest.approx(np.linalg.norm(r.omega_deg_s[-1]))
    assert m["dV_m_s"] == r.dV[-1] and m["switches"] == r.stats["switches"]
    assert m["energy_injecting_fraction"] == pytest.approx(np.mean(np.diff(r.T) > 0))
    assert not m["reached_T0p1"] and math.isnan(m["t_T0p1_h"])
    assert 0 <= m["cone_deg"] <= 180
    h = np.array([0.0, 1.0, 2.0, 3.0])
    assert first_crossing_h(h, np.array([1.0, 0.5, 0.05, 0.01]), 0.1) == pytest.approx(1 + 0.4 / 0.45)
    assert first_crossing_h(h, np.array([1.0, 0.5, 0.05, 0.01]), 0.01) == 3.0
    assert math.isnan(first_crossing_h(h, np.array([1.0, 0.9, 0.8, 0.7]), 0.1))


# --------------------------------------------------------------------------- sweeps


def test_small_sweep_on_a_local_cluster(client, tmp_path):
    out = tmp_path / "small.parquet"
    df = touchless.sweep(
        BASE,
        grid={"control_spheres": [2, 3], "phi_max_V": [10e3, 15e3, 20e3, 25e3]},
        hours=1.0,
        client=client,
        out=out,
        progress=False,
    )
    assert len(df) == 8 and list(df["index"]) == list(range(8))
    assert (df["status"] == "ok").all() and df["completed"].all() and (df["error"] == "").all()
    assert df["key"].is_unique
    assert (df["T_final_ratio"] < 1).all() and (df["hours_simulated"] == 1.0).all()
    assert (df["switches"] > 0).all() and not df["reached_T0p1"].any()
    # more potential, more torque: the energy drops faster at 25 kV than at 10 kV
    for ns in (2, 3):
        sub = df[df["control_spheres"] == ns].sort_values("phi_max_V")
        assert sub["T_final_ratio"].iloc[-1] < sub["T_final_ratio"].iloc[0]
    # each row rebuilds its scenario exactly
    row = df.iloc[5]
    s = touchless.Scenario.from_dict(json.loads(row["scenario_json"]))
    assert s.control_spheres == row["control_spheres"] and s.phi_max_V == row["phi_max_V"] and s.hours == 1.0
    assert json.loads(row["params_json"]) == {"control_spheres": 3, "phi_max_V": 15e3}
    assert len(set(df["worker"])) == 2  # both workers took runs
    back = read_table(out)
    pd.testing.assert_frame_equal(back, df, check_dtype=False)
    assert no_temp_files(tmp_path)


def test_failures_are_recorded_and_do_not_stop_the_sweep(client, tmp_path):
    df = touchless.sweep(
        BASE,
        grid={"dwell_s": [1.0, 0.0], "max_steps": [50_000_000, 100]},
        hours=0.5,
        client=client,
        out=tmp_path / "fail.csv",
        progress=False,
    )
    by = {(r.dwell_s, r.max_steps): r for r in df.itertuples()}
    ok = by[(1.0, 50_000_000)]
    assert ok.status == "ok" and ok.completed and ok.error == "" and ok.T_final_ratio < 1
    for steps in (50_000_000, 100):
        bad = by[(0.0, steps)]  # continuous control without a dwell is rejected by validation
        assert bad.status == "invalid" and not bad.completed
        assert bad.error.startswith("ValueError: dwell_s = 0")
        assert math.isnan(bad.T_final_ratio)
    failed = by[(1.0, 100)]  # the integrator's step budget runs out: SimulationError with a partial result
    assert failed.status == "failed" and not failed.completed
    assert failed.error.startswith("SimulationError: step budget exceeded")
    assert 0 < failed.hours_simulated < 0.5  # metrics of the partial result
    back = read_table(tmp_path / "fail.csv")
    assert list(back["status"]) == list(df["status"]) and list(back["error"]) == list(df["error"])


def counting_metrics(log: str):
    def metrics(r):
        with open(log, "a") as f:
            f.write(r.scenario.name + "\n")
        return default_metrics(r)

    return metrics


def test_resume_runs_only_the_missing_runs(client, tmp_path, monkeypatch):
    out = tmp_path / "resume.parquet"
    log = tmp_path / "executions.log"
    phis = [10e3, 15e3, 20e3, 25e3, 30e3, 12e3]
    common = {"hours": 0.25, "client": client, "out": out, "progress": False, "metrics": counting_metrics(str(log))}
    first = touchless.sweep(BASE, grid={"phi_max_V": phis[:3]}, **common)
    assert len(log.read_text().splitlines()) == 3
    assert (first.attrs["resumed"], first.attrs["ran"]) == (0, 3)
    full = touchless.sweep(BASE, grid={"phi_max_V": phis}, **common)
    executed = log.read_text().splitlines()
    assert len(executed) == 6  # only the 3 missing runs ran
    assert (full.attrs["resumed"], full.attrs["ran"]) == (3, 3)  # and the table says so
    assert set(executed[3:]) == set(full["name"].iloc[3:])
    assert list(full["phi_max_V"]) == phis and (full["status"] == "ok").all()
    # finished rows come back untouched from the table
    pd.testing.assert_frame_equal(full.iloc[:3].reset_index(drop=True), first, check_dtype=False)
    # nothing left to do: no cluster is even contacted
    for runner in ("_run_threads", "_run_dask"):
        monkeypatch.setattr(sweep_mod.runner, runner, lambda *a: pytest.fail("should not run anything"))
    again = touchless.sweep(BASE, grid={"phi_max_V": phis}, **{**common, "client": None})
    assert len(log.read_text().splitlines()) == 6
    pd.testing.assert_frame_equal(again, full)
    assert (again.attrs["resumed"], again.attrs["ran"]) == (6, 0)
    # resume=False reruns everything; rows of other sweeps in the table are kept
    monkeypatch.undo()
    touchless.sweep(BASE, grid={"phi_max_V": phis[:2]}, **{**common, "resume": False})
    assert len(log.read_text().splitlines()) == 8
    assert len(read_table(out)) == 6


def test_atomic_table_writes(tmp_path, monkeypatch):
    df = pd.DataFrame({"key": ["a", "b"], "x": [1.0, 2.0], "error": ["", "boom"]})
    for name in ("t.parquet", "t.csv"):
        path = write_table(df, tmp_path / name)
        pd.testing.assert_frame_equal(read_table(path), df, check_dtype=False)
        assert oct(path.stat().st_mode & 0o777) != oct(0o600)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv", "t.parquet"]

    # a write that fails half way leaves the old table intact and no temporary file
    def broken(self, f, **kw):
        f.write(b"PAR1 half a table")
        raise OSError("disk full")

    monkeypatch.setattr(pd.DataFrame, "to_parquet", broken)
    with pytest.raises(OSError, match="disk full"):
        write_table(df.iloc[:1], tmp_path / "t.parquet")
    monkeypatch.undo()
    pd.testing.assert_frame_equal(read_table(tmp_path / "t.parquet"), df, check_dtype=False)
    assert no_temp_files(tmp_path)
    with pytest.raises(ValueError, match="parquet"):
        write_table(df, tmp_path / "t.xlsx")


def test_histories_are_saved_per_run(client, tmp_path):
    hist = tmp_path / "runs"
    df = touchless.sweep(
        BASE, grid={"control_spheres": [1, 2]}, hours=0.25, client=client, histories=hist, progress=False
    )
    assert sorted(p.name for p in hist.iterdir()) == sorted(f"{k}.h5" for k in df["key"])
    for row in df.itertuples():
        r = touchless.load(row.history)
        assert r.completed and r.scenario.control_spheres == row.control_spheres
        assert r.T[-1] / r.T[0] == pytest.approx(row.T_final_ratio)


def die_once(marker: str):
    def metrics(r):
        if not os.path.exists(marker):
            Path(marker).touch()
            os._exit(1)  # the worker process dies mid-task
        return default_metrics(r)

    return metrics


def test_a_killed_workers_task_is_retried(client, tmp_path):
    marker = tmp_path / "killed"
    df = touchless.sweep(
        BASE,
        grid={"phi_max_V": [10e3, 20e3, 30e3]},
        hours=0.25,
        client=client,
        metrics=die_once(str(marker)),
        progress=False,
    )
    assert marker.exists()
    assert (df["status"] == "ok").all() and len(df) == 3
    client.wait_for_workers(2, timeout=60)


def test_cli_sweep_with_samples(tmp_path):
    out = tmp_path / "cli.csv"
    args = ["sweep", BASE, "--grid", "control_spheres=2,3", "--samples", "phi_max_V=uniform:15e3:25e3",
            "--n", "2", "--seed", "3", "--hours", "0.25", "--workers", "1", "--out", str(out)]  # fmt: skip
    p = subprocess.run([sys.executable, "-m", "touchless", *args], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "4 runs (ok 4)" in p.stdout
    df = read_table(out)
    expected = [s["phi_max_V"] for s in draw_samples({"phi_max_V": ("uniform", 15e3, 25e3)}, 2, seed=3)]
    assert list(df["phi_max_V"]) == expected * 2 and list(df["control_spheres"]) == [2, 2, 3, 3]
    p = subprocess.run([sys.executable, "-m", "touchless", "sweep", BASE, "--grid", "phi_max=1", "--out", str(out)],
                       capture_output=True, text=True, timeout=60)  # fmt: skip
    assert p.returncode == 2 and "did you mean 'phi_max_V'" in p.stderr


def test_a_killed_sweep_resumes_from_its_last_table(client, tmp_path):
    out = tmp_path / "killed.parquet"
    args = ["sweep", BASE, "--samples", "phi_max_V=uniform:10e3:30e3", "--n", "8", "--hours", "1",
            "--workers", "1", "--out", str(out)]  # fmt: skip
    p = subprocess.Popen(
        [sys.executable, "-m", "touchless", *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        deadline = time.monotonic() + 60
        while not out.exists() and p.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        p.kill()  # SIGKILL: no chance to write anything more
        p.wait(timeout=30)
    assert out.exists()
    killed_at = time.time()
    before = read_table(out)
    assert 1 <= len(before) < 8  # a temporary file may be left if the kill hit a write
    df = touchless.sweep(
        BASE, samples={"phi_max_V": ("uniform", 10e3, 30e3)}, n=8, hours=1.0, client=client, out=out, progress=False
    )
    assert len(df) == 8 and (df["status"] == "ok").all()
    kept = df[df["key"].isin(before["key"])]
    assert list(kept["started_unix"]) == list(before["started_unix"])  # not rerun
    assert (df[~df["key"].isin(before["key"])]["started_unix"] > killed_at).all()
    assert no_temp_files(tmp_path)  # the dead writer's leftovers were removed


def test_stale_temporary_files_of_dead_writers_are_removed(tmp_path):
    table = tmp_path / "t.parquet"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f"{sweep_mod._temp_prefix(table, dead.pid)}abc.tmp"
    live = tmp_path / f"{sweep_mod._temp_prefix(table)}abc.tmp"  # this process: a writer at work
    other = tmp_path / ".other.parquet.host.1.abc.tmp"
    for p in (stale, live, other):
        p.write_bytes(b"x")
    assert sweep_mod.remove_stale_temps(table) == [stale]
    assert live.exists() and other.exists()


def test_studies_smoke(client, tmp_path):
    """Every study at a toy size writes its table, figures and summary."""
    from touchless import studies

    s = studies.cone(tmp_path / "cone", hours=0.25, n=3, client=client, progress=False)
    assert s["runs"] == 6 and s["status_counts"] == {"ok": 6} and s["metric"] == "T_final_ratio"
    s = studies.cm_error(tmp_path / "cm", hours=0.25, n=2, client=client, progress=False)
    assert s["runs"] == 6 and set(s["per_control_model"]) == {"3-sphere", "2-sphere"}
    s = studies.levels(tmp_path / "lv", hours=0.25, n=2, orbits=("lead-follower",), client=client, progress=False)
    assert s["phi_kV"] == [10.0, 20.0, 30.0] and s["r_star_m"] == [12.0, 17.5, 30.0] and s["runs"] == 9
    assert s["per_orbit"]["lead-follower"]["a_phi"] > 0  # more potential, faster detumble
    for d, name in (("cone", "cone"), ("cm", "cm_error"), ("lv", "levels")):
        summary = json.loads((tmp_path / d / f"{name}_summary.json").read_text())
        assert summary["figures"] and all(Path(f).stat().st_size > 10_000 for f in summary["figures"])
        assert len(read_table(tmp_path / d / f"{name}.parquet")) == summary["runs"]


def test_quat_aligning_momentum_with_a_direction():
    from touchless.studies import fibonacci_sphere, quat_BN_aligning

    s0 = touchless.scenario("fig8")
    h_B = np.asarray(s0.mass_properties().inertia) @ s0.omega0_BN_B_rad_s
    dirs = fibonacci_sphere(16)
    assert np.allclose(np.linalg.norm(dirs, axis=1), 1.0) and abs(dirs.mean(axis=0)).max() < 0.05
    for d in [*dirs, h_B, -h_B]:
        q = quat_BN_aligning(h_B, d)
        H_N = touchless.scenario(s0, quat0_BN=q.tolist()).initial_momentum_N()
        np.testing.assert_allclose(H_N / np.linalg.norm(H_N), d / np.linalg.norm(d), atol=1e-12)


def test_sweep_on_a_scheduler_address(client):
    address = client.scheduler.address  # e.g. tcp://127.0.0.1:40000, as for a remote `dask scheduler`
    assert isinstance(address, str) and address.startswith("tcp://")
    df = touchless.sweep(BASE, grid={"control_spheres": [2, 3]}, hours=0.25, client=address, progress=False)
    assert (df["status"] == "ok").all()
    assert client.status == "running"  # the sweep closed only its own connection
