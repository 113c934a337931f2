# SPDX-License-Identifier: BSD-3-Clause
"""Every script of examples/ runs as its README says, with --quick, into a temporary
directory: it exits 0, prints a number and saves the figure it names."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SCRIPTS = sorted(p for p in EXAMPLES.glob("*.py") if not p.name.startswith("_"))

pytestmark = pytest.mark.examples


def test_every_example_is_listed():
    readme = (EXAMPLES / "README.md").read_text()
    assert 8 <= len(SCRIPTS) <= 12
    for p in SCRIPTS:
        assert f"[`{p.name}`]({p.name})" in readme, p.name
        text = p.read_text()
        assert '"--quick"' in text and '"--out"' in text, p.name
        assert len(text.splitlines()) <= 60, f"{p.name}: an example is a few dozen lines"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_example_runs_quick(script, tmp_path):
    p = subprocess.run([sys.executable, str(script), "--quick", "--out", str(tmp_path)], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert re.search(r"\d", p.stdout), p.stdout
    # The figures the README's table names for this script.
    row = next(line for line in (EXAMPLES / "README.md").read_text().splitlines() if f"[`{script.name}`]" in line)
    pngs = re.findall(r"`([\w/.-]+\.png)`", row)
    if "tumbles/" in row:
        pngs = [str(q.relative_to(tmp_path)) for q in (tmp_path / "tumbles").glob("*.png")]
    assert pngs, row
    for name in pngs:
        assert (tmp_path / name).stat().st_size > 1000, name
