# SPDX-License-Identifier: BSD-3-Clause
"""The command line end to end, through ``python -m touchless`` in a subprocess."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import touchless
from touchless import paper


#: .ci/sanitize-python.sh scales the time limits (the engine runs several times slower under ASan).
TIMEOUT_SCALE = float(os.environ.get("TOUCHLESS_TEST_TIMEOUT_SCALE", "1"))


def cli(*args: str, cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "touchless", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout * TIMEOUT_SCALE,
        check=False,
    )


def test_list():
    p = cli("list")
    assert p.returncode == 0, p.stderr
    names = [line.split()[0] for line in p.stdout.splitlines()]
    assert names == touchless.presets()


def test_run_preset_writes_h5_and_figures(tmp_path):
    out = tmp_path / "out"
    p = cli(
        "run", "fig8", "--hours", "2", "--orbit", "lead-follower", "--control-spheres", "2", "--out", str(out), "--csv"
    )
    assert p.returncode == 0, p.stderr
    assert p.stderr == ""  # no progress bar when not on a terminal
    h5 = out / "fig8.h5"
    r = touchless.load(h5)
    assert r.completed and r.t[-1] == 7200.0
    assert r.scenario == touchless.scenario("fig8", hours=2, orbit="lead-follower", control_spheres=2)
    for suffix in ("rates", "energy", "orbit"):
        png = out / f"fig8_{suffix}.png"
        assert png.stat().st_size > 10_000, png
    assert (out / "fig8.csv").stat().st_size > 0
    assert "fig8: 2.00 h" in p.stdout


def test_run_toml_then_plot(tmp_path):
    f = tmp_path / "short.toml"
    f.write_text('preset = "fig6-lf"\nhours = 1.0\noutput_dt_s = 30.0\n')
    p = cli("run", str(f), "--out", str(tmp_path), "--no-plots")
    assert p.returncode == 0, p.stderr
    r = touchless.load(tmp_path / "short.h5")
    assert r.name == "short" and len(r) == 121
    figs = tmp_path / "figs"
    p = cli("plot", str(tmp_path / "short.h5"), "--out", str(figs))
    assert p.returncode == 0, p.stderr
    assert sorted(x.name for x in figs.iterdir()) == ["short_energy.png", "short_orbit.png", "short_rates.png"]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("run", "fig99"), "preset = fig99: unknown preset"),
        (("run", "fig8", "--hours", "-3"), "must be > 0"),
        (("run", "fig8", "--orbit", "circular"), "invalid choice"),
        (("run", "fig8", "--control-spheres", "4"), "invalid choice"),
        (("plot", "missing.h5"), "cannot read missing.h5"),
        ((), "required"),
    ],
)
def test_usage_errors(tmp_path, args, fragment):
    p = cli(*args, cwd=tmp_path)
    assert p.returncode == 2
    assert fragment in p.stderr


def test_bad_toml_exit_2(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("hours = -4\n")
    p = cli("run", str(f), "--out", str(tmp_path))
    assert p.returncode == 2
    assert f"{f}: hours = -4" in p.stderr


def test_ctrl_c_saves_partial(tmp_path):
    """SIGINT during a long run: exit 130, the partial result saved."""
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "touchless",
            "run",
            "fig8-lf",
            "--hours",
            "2000",
            "--out",
            str(tmp_path),
            "--progress",
            "--no-plots",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # The forced progress bar appears once the run has started.
        ready, _, _ = select.select([proc.stderr], [], [], 60)
        assert ready, "no progress output"
        time.sleep(0.5)
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "interrupted at t =" in err
    r = touchless.load(tmp_path / "fig8-lf.h5")
    assert not r.completed and r.error.startswith("cancelled")
    assert 0 < r.t[-1] < 2000 * 3600


@pytest.mark.slow
def test_paper_writes_every_figure(tmp_path):
    p = cli("paper", str(tmp_path), "--hours", "0.5", "--no-progress")
    assert p.returncode == 0, p.stderr
    names = {x.name for x in tmp_path.iterdir()}
    for run in paper.RUNS:
        assert f"{run}.h5" in names
        assert f"orbit_{run}.png" in names
    for n in range(6, 15):
        png = tmp_path / f"fig{n}.png"
        assert png.stat().st_size > 10_000, png
    for stem in paper.FIGURES:
        assert f"{stem}.png" in names
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary) == set(paper.RUNS)
    assert all(s["completed"] and s["hours"] == 0.5 for s in summary.values())
    # Optimized presets used their own optimized orbit, lead-follower ones the fixed one.
    assert summary["fig8-lf"]["X_r_m"] == [0, 0, 0, 17.5, 0, 0]
    assert summary["fig8"]["X_r_m"] != summary["fig8-lf"]["X_r_m"]
