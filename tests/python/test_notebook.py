# SPDX-License-Identifier: BSD-3-Clause
"""What a notebook shows: Result's and Scenario's concise repr and HTML (the numbers are the
run's own, recomputed here from its arrays and stats), and progress bars that are on in a
Jupyter kernel although its stderr is no terminal."""

from __future__ import annotations

import sys
import types

import pytest

import touchless
from touchless import _progress


def test_result_repr_and_html_summarise_the_run(short_result):
    r = short_result
    text = repr(r)
    assert text.startswith("Result('fig8-lf', ") and text.endswith(", completed)")
    assert f"T/T0 {r.T[-1] / r.T[0]:.4g}" in text
    assert f"ΔV {r.dV[-1]:.4g} m/s" in text and f"switches {r.stats['switches']}" in text
    assert f"horizon {r.hours[-1]:g} h" in text and "wall " in text
    assert "array(" not in text  # not every array, as a dataclass repr would print
    html = r._repr_html_()
    assert html.startswith("<table>") and f"<td>{r.stats['switches']}</td>" in html
    assert "&#x27;fig8-lf&#x27;" in html  # escaped


def test_partial_result_says_why():
    r = touchless.run("fig8-lf", hours=1.0, progress=lambda t, tf: t < 600.0)
    assert not r.completed and "partial: cancelled" in repr(r)


def test_scenario_html_lists_the_changed_fields():
    s = touchless.scenario("fig8", control_spheres=2, phi_max_V=25e3, hours=3)
    html = s._repr_html_()
    for name in ("control_spheres", "phi_max_V"):
        assert f"<td>{name}</td>" in html
    assert "<td>3 h</td>" in html and "<td>k_c</td>" not in html  # unchanged fields left out


@pytest.fixture
def fake_ipython(monkeypatch):
    def install(shell_class_name: str | None) -> None:
        module = types.ModuleType("IPython")
        shell = type(shell_class_name, (), {})() if shell_class_name else None
        module.get_ipython = lambda: shell  # type: ignore[attr-defined]
        monkeypatch.setitem(sys.modules, "IPython", module)

    return install


def test_progress_bars_show_in_a_jupyter_kernel(fake_ipython, monkeypatch):
    monkeypatch.delitem(sys.modules, "IPython", raising=False)
    assert _progress.bar_disable(True) is None  # tqdm decides: only on a terminal
    assert _progress.bar_disable("force") is False
    fake_ipython("TerminalInteractiveShell")  # IPython in a terminal: tqdm's own test holds
    assert not _progress.in_notebook() and _progress.bar_disable(True) is None
    fake_ipython("ZMQInteractiveShell")  # a Jupyter kernel
    assert _progress.in_notebook() and _progress.bar_disable(True) is False
    fake_ipython(None)  # IPython imported, no shell running
    assert not _progress.in_notebook()
