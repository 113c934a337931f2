# SPDX-License-Identifier: BSD-3-Clause
"""The figures render: files exist, are non-empty PNGs, with the right number of axes."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

import touchless
from touchless import plotting

PNG = b"\x89PNG\r\n\x1a\n"


def check_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG and len(data) > 10_000


def test_rates_momentum(short_result, tmp_path):
    fig = plotting.rates_momentum([short_result, short_result], labels=["a", "b"], path=tmp_path / "r.png")
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 4
    check_png(tmp_path / "r.png")
    left = fig.axes[0]
    assert len(left.lines) == 3
    np.testing.assert_allclose(left.lines[1].get_ydata(), np.degrees(short_result.omega_BN_B[:, 1]))
    np.testing.assert_allclose(left.lines[1].get_xdata(), short_result.t / 3600)


def test_energy(short_result, tmp_path):
    fig = plotting.energy(short_result, path=tmp_path / "e.png")
    assert len(fig.axes) == 2
    check_png(tmp_path / "e.png")
    assert fig.axes[0].get_yscale() == "log"
    signs = fig.axes[1].lines[0].get_ydata()
    assert set(np.unique(signs)) <= {-1.0, 0.0, 1.0}
    assert signs.size == len(short_result) - 1


def test_orbit(short_result, tmp_path):
    fig = plotting.orbit(short_result, path=tmp_path / "o.png")
    assert len(fig.axes) == 4
    assert fig.axes[0].name == "3d"
    check_png(tmp_path / "o.png")


def test_compare(short_result, tmp_path):
    other = touchless.run("fig8-lf", hours=2, control_spheres=1, progress=False)
    fig = plotting.compare([short_result, other], labels=["3-sphere", "1-sphere"], path=tmp_path / "c.png")
    assert len(fig.axes) == 2
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["3-sphere", "1-sphere"]
    check_png(tmp_path / "c.png")


def test_save_run_figures(short_result, tmp_path):
    paths = plotting.save_run_figures(short_result, tmp_path / "figs")
    assert [p.name for p in paths] == ["fig8-lf_rates.png", "fig8-lf_energy.png", "fig8-lf_orbit.png"]
    for p in paths:
        check_png(p)
