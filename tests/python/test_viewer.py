# SPDX-License-Identifier: BSD-3-Clause
"""The 3-D viewer page (touchless view): written by the library and the CLI, self-contained,
and loaded in a real headless browser (Debian's chromium, installed by .ci/setup.sh):
no script errors, the canvas is drawn, the animation advances, and the momentum direction
the page draws agrees with the engine's H_N turned into the Hill frame."""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import touchless
from touchless import viewer


@pytest.fixture(scope="module")
def fig8_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """fig8 (optimized orbit), 0.2 h with a 2 s output grid: 361 samples."""
    r = touchless.run("fig8", progress=False, hours=0.2, output_dt_s=2.0)
    path = tmp_path_factory.mktemp("view") / "fig8.h5"
    r.save(path)
    return path


def page_data(page: str) -> dict:
    m = re.search(r'<script type="application/json" id="tl-data">(.*?)</script>', page, re.S)
    assert m, "data block missing"
    return json.loads(m.group(1))


def chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.fail("chromium is not installed: run `bash .ci/setup.sh` (it installs Debian's chromium)")
    return exe


def dump_dom(page: Path, profile: Path, budget_ms: int = 5000) -> str:
    """The DOM after budget_ms of virtual time in headless chromium."""
    p = subprocess.run(
        [
            chromium(),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            f"--user-data-dir={profile}",
            f"--virtual-time-budget={budget_ms}",
            "--dump-dom",
            page.resolve().as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=180,
        check=False,
    )
    assert p.returncode == 0, p.stderr[-2000:]
    return p.stdout


def body_attr(dom: str, name: str) -> str:
    m = re.search(r"<body[^>]*\s" + re.escape(name) + r'="([^"]*)"', dom)
    assert m, f"body has no {name}: {dom[:500]}"
    return m.group(1)


def test_cli_view_writes_a_self_contained_page(fig8_file, tmp_path):
    out = tmp_path / "page.html"
    p = subprocess.run(
        [sys.executable, "-m", "touchless", "view", str(fig8_file), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert p.returncode == 0, p.stderr
    assert f"wrote {out}" in p.stdout
    page = out.read_text(encoding="utf-8")
    # Nothing fetched from anywhere: no URLs, no external scripts, styles or images.
    assert not re.search(r"https?:|<link|\ssrc=|@import|url\(", page)
    d = page_data(page)
    r = touchless.load(fig8_file)
    assert d["samples"] == len(r) == 361
    assert d["frames"] == 361 and d["stride"] == 1
    assert d["servicer_radius_m"] == r.scenario.servicer_radius_m
    assert d["cm_O_m"] == pytest.approx([0.0, 0.238, 0.9775], abs=1e-3)
    assert d["bus"]["size_m"] == [3.0, 3.0, 3.0] and d["panel"]["centre_O_m"] == [0.0, 1.4, 5.75]


def test_default_output_is_beside_the_result(fig8_file, tmp_path):
    copy = tmp_path / "run.h5"
    shutil.copy(fig8_file, copy)
    page = viewer.write_viewer(copy)
    assert page == tmp_path / "run.html" and page.stat().st_size > 10_000


def test_page_runs_in_headless_chromium(fig8_file, tmp_path):
    page = viewer.write_viewer(fig8_file, tmp_path / "v.html")
    dom = dump_dom(page, tmp_path / "profile")
    assert body_attr(dom, "data-errors") == "0", re.search(r'<pre id="tl-errors"[^>]*>(.*?)</pre>', dom, re.S)
    # The first frame really drew something (pixels differing from the background).
    assert int(body_attr(dom, "data-drawn")) > 5000
    # The animation advanced: 5 s of virtual time at ~30 ticks/s, 361 frames (no wrap yet).
    frame = int(body_attr(dom, "data-frame"))
    assert 20 < frame < 361
    assert re.search(r'<td id="tl-frame">' + str(frame) + " / 360</td>", dom)


def test_drawn_momentum_matches_the_engine(fig8_file, tmp_path):
    """The page turns body vectors into the scene with [HB] = [HN][NB] from quat_BN and
    n t; its H = [HB] I omega must equal the engine's H_N turned into H ([HN] H_N)."""
    r = touchless.load(fig8_file)
    page = viewer.write_viewer(r, tmp_path / "h.html")
    frames = [0, 100, 250, 360]
    probe = (
        "<script>document.body.setAttribute('data-h', JSON.stringify(["
        + ",".join(f"window.touchlessViewer.momentumScene({k})" for k in frames)
        + "]));</script></body>"
    )
    text = page.read_text(encoding="utf-8").replace("</body>", probe)
    page.write_text(text, encoding="utf-8")
    dom = dump_dom(page, tmp_path / "profile", budget_ms=500)
    assert body_attr(dom, "data-errors") == "0"
    h_page = np.array(json.loads(body_attr(dom, "data-h").replace("&quot;", '"')))
    n = r.scenario.mean_motion_rad_s
    for row, k in zip(h_page, frames, strict=True):
        a = n * r.t[k]
        NH = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        h_engine = NH.T @ r.H_N[k]
        # The page stores 6 digits of omega and quat_BN and 4 decimals of the inertia.
        assert np.linalg.norm(row - h_engine) < 1e-4 * np.linalg.norm(h_engine), (k, row, h_engine)


def test_long_runs_are_thinned(tmp_path):
    r = touchless.run("fig8-lf", progress=False, hours=0.5, output_dt_s=1.0)  # 1801 samples
    page = viewer.write_viewer(r, tmp_path / "thin.html", max_frames=100)
    d = page_data(page.read_text(encoding="utf-8"))
    assert d["samples"] == 1801
    assert d["frames"] <= 100 and d["stride"] == 19
    # Every stride-th sample, the last one kept.
    assert d["t_s"][:3] == [0.0, 19.0, 38.0] and d["t_s"][-1] == 1800.0
    assert len(d["quat_BN"]) == 4 * d["frames"] and len(d["r_H_m"]) == 3 * d["frames"]
    assert d["max_turn_deg"] > 0


def test_partial_result_is_labelled(short_result, tmp_path):
    import dataclasses

    partial = dataclasses.replace(short_result, completed=False, error="cancelled at t = 3600 s")
    d = page_data(viewer.write_viewer(partial, tmp_path / "p.html").read_text(encoding="utf-8"))
    assert d["completed"] is False and d["error"] == "cancelled at t = 3600 s"


def test_bad_arguments_name_the_argument(short_result, tmp_path):
    with pytest.raises(TypeError, match="result_or_path"):
        viewer.write_viewer(42, tmp_path / "x.html")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="out_html"):
        viewer.write_viewer(short_result)
    with pytest.raises(ValueError, match="max_frames = 1"):
        viewer.write_viewer(short_result, tmp_path / "x.html", max_frames=1)
    with pytest.raises(TypeError, match="max_frames"):
        viewer.write_viewer(short_result, tmp_path / "x.html", max_frames=2.5)  # type: ignore[arg-type]
    import dataclasses

    T = short_result.T.copy()
    T[3] = np.nan
    with pytest.raises(ValueError, match="T holds non-finite values"):
        viewer.write_viewer(dataclasses.replace(short_result, T=T), tmp_path / "x.html")
    empty = dataclasses.replace(short_result, **{k: getattr(short_result, k)[:0] for k in viewer._ARRAYS})
    with pytest.raises(ValueError, match="no samples"):
        viewer.write_viewer(empty, tmp_path / "x.html")
    assert not (tmp_path / "x.html").exists()


def test_cli_bad_file_names_it(tmp_path):
    bad = tmp_path / "not_a_result.h5"
    bad.write_text("hello")
    p = subprocess.run(
        [sys.executable, "-m", "touchless", "view", str(bad)], capture_output=True, text=True, timeout=60, check=False
    )
    assert p.returncode == 2
    assert "not_a_result.h5" in p.stderr


def test_edge_cases_load_without_errors(tmp_path):
    """A target at rest (T = 0 at t = 0, log axis), no potentials (phi_S = 0), a single
    sample and the deep-space variant: the page still loads without script errors."""
    at_rest = touchless.run("fig8-lf", progress=False, hours=0.05, omega0_deg_s=[0.0, 0.0, 0.0])
    assert at_rest.T[0] == 0.0
    off = touchless.run("fig8-lf", progress=False, hours=0.05, potentials_on=False)
    assert np.all(off.phi_S == 0.0)
    one = touchless.run("fig8-lf", progress=False, hours=0.05, output_dt_s=180.0)
    one = type(one)(**{**one.__dict__, **{k: getattr(one, k)[:1] for k in one.array_fields if k != "X_r"}})
    assert len(one) == 1
    deep = touchless.run("fig8", progress=False, hours=0.05, relative_motion="fixed-inertial")
    for i, r in enumerate((at_rest, off, one, deep)):
        page = viewer.write_viewer(r, tmp_path / f"e{i}.html")
        dom = dump_dom(page, tmp_path / f"profile{i}", budget_ms=1000)
        assert body_attr(dom, "data-errors") == "0", (i, re.search(r'<pre id="tl-errors"[^>]*>(.*?)</pre>', dom, re.S))
        assert int(body_attr(dom, "data-drawn")) > 5000
    assert page_data((tmp_path / "e3.html").read_text(encoding="utf-8"))["n_rad_s"] == 0.0


def test_the_error_probe_catches_errors(fig8_file, tmp_path):
    """The page's error capture works (so a clean run above means something): a script error
    in <head> before <body> exists and one in the animation loop are both recorded."""
    page = viewer.write_viewer(fig8_file, tmp_path / "err.html")
    text = page.read_text(encoding="utf-8")
    text = text.replace("<style>", "<script>notDefinedEarly();</script><style>", 1)
    text = text.replace("function tick() {", "function tick() { if (frame > 3) notDefinedLater();", 1)
    page.write_text(text, encoding="utf-8")
    dom = dump_dom(page, tmp_path / "profile", budget_ms=1000)
    errors = re.search(r'<pre id="tl-errors"[^>]*>(.*?)</pre>', dom, re.S)
    assert errors and "notDefinedEarly" in errors.group(1) and "notDefinedLater" in errors.group(1)
    assert int(body_attr(dom, "data-errors")) >= 2


@pytest.fixture(scope="module")
def removal_result():
    from touchless import tractor

    text = (Path(tractor.__file__).parent / "data" / "missions" / "fig8-removal.toml").read_text()
    return _short_removal(text)


def _short_removal(text: str):
    import tempfile

    from touchless import tractor

    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "m.toml"
        f.write_text(text.replace("delta_a_m = 300000.0", "delta_a_m = 3000.0"))
        return tractor.mission(str(f))


def test_a_removal_is_one_time_line_in_the_hill_frame(removal_result):
    r = removal_result
    det = r.detumble
    n = det.scenario.mean_motion_rad_s
    # The tug's first sample is the hand-over: the target's attitude relative to its Hill frame
    # and the servicer in that frame are the detumble's last, by an independent route (the
    # detumble's [BN] [NH](n t) against the tug engine's q_BH from its own osculating frame).
    t = det.t[-1]
    c, s = math.cos(n * t), math.sin(n * t)
    C_NH = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    from touchless.guidance import dcm_BN

    C_BH_det = dcm_BN(det.quat_BN[-1]) @ C_NH
    C_BH_tug = dcm_BN([r.series[f"q_BH_{i}"][0] for i in range(4)])
    assert np.abs(C_BH_det - C_BH_tug).max() < 1e-9
    r_H_tug = [r.series[f"r_H_{a}_m"][0] for a in "xyz"]
    assert np.allclose(r_H_tug, det.r_H[-1], rtol=0, atol=1e-6)
    d = page_data(viewer.viewer_html(r))
    assert d["samples"] == len(np.unique(np.concatenate([det.t, r.series["t_s"]])))
    assert d["t_s"][-1] == pytest.approx(r.t_end_s, abs=1e-3)
    assert "detumble → transfer → tug" in d["name"]
    # The target's potential per frame: the detumble's, then the tug's.
    assert d["phi_T_frames"][0] == det.scenario.phi_T_V and d["phi_T_frames"][-1] == r.series["phi_T_V"][-1]
    assert np.all(np.diff(d["t_s"]) > 0)


def test_a_removal_page_runs_in_headless_chromium(removal_result, tmp_path):
    page = viewer.write_viewer(removal_result, tmp_path / "removal.html")
    dom = dump_dom(page, tmp_path / "profile")
    assert body_attr(dom, "data-errors") == "0", re.search(r'<pre id="tl-errors"[^>]*>(.*?)</pre>', dom, re.S)
    assert int(body_attr(dom, "data-drawn")) > 5000
