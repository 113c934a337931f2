# SPDX-License-Identifier: BSD-3-Clause
"""The README is a landing page whose commands and code work as written, and the reference it
points to (docs/guide.md) runs too: every Python block runs (each in a fresh process, in a
temporary directory), the TOML block is a valid scenario with the values it shows, the shell
commands of the tour run (horizons shortened where a test must be quick), and every relative
link of the README and the docs resolves to a file of the repository."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import touchless

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
GUIDE = ROOT / "docs" / "guide.md"
TOUCHLESS = Path(sys.executable).with_name("touchless")


def _blocks(path: Path, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", path.read_text(), flags=re.S)


def _run(code: str, cwd: Path) -> str:
    p = subprocess.run([sys.executable, "-"], input=code, cwd=cwd, capture_output=True, text=True,
                       timeout=600)  # fmt: skip
    assert p.returncode == 0, p.stderr
    return p.stdout


def _commands(path: Path) -> list[list[str]]:
    """The `.venv/bin/touchless ...` lines of the sh blocks, comments and optional [...] parts
    dropped, continuation lines joined, as argument lists (without the executable)."""
    out = []
    for block in _blocks(path, "sh"):
        for line in block.replace("\\\n", " ").splitlines():
            line = re.sub(r"\[[^\]]*\]", "", line.split("#")[0]).strip()
            if line.startswith(".venv/bin/touchless "):
                out.append(shlex.split(line)[1:])
    return out


def test_readme_is_a_landing_page():
    text = README.read_text()
    assert len(text.splitlines()) <= 120
    # The two set-up commands, unchanged.
    assert "bash .ci/setup.sh && .venv/bin/touchless paper out/paper" in text
    assert "\nbash .ci/test.sh " in text
    assert re.search(r"!\[[^\]]+\]\(docs/img/[\w.-]+\.png\)", text), "the picture"
    for doc in ("docs/guide.md", "docs/engine.md", "docs/fields-reference.md", "docs/model.md"):
        assert f"({doc})" in text


@pytest.mark.parametrize("path", [README, *sorted((ROOT / "docs").glob("*.md"))], ids=lambda p: p.name)
def test_relative_links_resolve(path):
    """Every [text](target) naming a file (a path with a suffix or a folder) that is not a URL
    names one inside the repository (the model's math has [x](t) too)."""
    for target in re.findall(r"\]\(([^)\s]+)\)", path.read_text()):
        if re.match(r"[a-z]+:", target) or target.startswith("#") or not re.search(r"\.\w+(#.*)?$|/", target):
            continue
        resolved = (path.parent / target.split("#")[0]).resolve()
        assert resolved.is_relative_to(ROOT), f"{path.name}: {target} points outside the repository"
        assert resolved.exists(), f"{path.name}: {target} does not exist"


def test_readme_images_are_small():
    for target in re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", README.read_text()):
        assert (ROOT / target).stat().st_size < 200_000, target


def test_readme_python_block_runs(tmp_path):
    (block,) = _blocks(README, "python")
    code = block.replace("touchless.run(s)", "touchless.run(s, progress=False)")
    out = _run(code + "\nprint('SNIPPET OK', r.completed, r.hours[-1])\n", tmp_path)
    lines = out.strip().splitlines()
    t_ratio, dv, switches = (float(x) for x in lines[0].split())
    # A 24 h detumble drains energy, spends Delta-V and switches the potential.
    assert 0 < t_ratio < 1 and dv > 0 and switches >= 1
    assert lines[-1] == "SNIPPET OK True 24.0"
    assert (tmp_path / "fig8.h5").exists()


def test_readme_toml_block_is_the_scenario_it_shows(tmp_path):
    (block,) = _blocks(README, "toml")
    path = tmp_path / "my.toml"
    path.write_text(block)
    s = touchless.load_scenario(path)
    base = touchless.scenario("fig8")
    assert (s.hours, s.control_spheres, s.phi_max_V, s.optimizer.r_star_m) == (48, 2, 25e3, 20.0)
    assert s.phi_T_V == base.phi_T_V and s.offset_mass == base.offset_mass  # the rest is fig8's


def test_readme_commands_run(tmp_path):
    """The tour's commands as written, with the horizons of the sweep and the study cut so
    that the test takes seconds (--hours and --n are the only arguments changed)."""
    commands = _commands(README)
    assert [c[0] for c in commands] == ["list", "run", "view", "sweep", "study", "mission"]
    shorten = {"--hours": "0.05", "--n": "1"}
    for args in commands:
        args = [shorten.get(a0, a) if a0 in shorten and args[0] in ("sweep", "study") else a
                for a0, a in zip(["", *args[:-1]], args, strict=True)]  # fmt: skip
        p = subprocess.run([str(TOUCHLESS), *args, *(["--no-progress"] if args[0] == "study" else [])], cwd=tmp_path,
                           capture_output=True, text=True, timeout=600)  # fmt: skip
        assert p.returncode == 0, (args, p.stderr)
    assert (tmp_path / "out" / "fig8.h5").exists() and (tmp_path / "out" / "fig8.html").exists()
    assert (tmp_path / "sweep.parquet").exists()
    assert any((tmp_path / "out" / "tumbles").iterdir())
    assert (tmp_path / "out" / "mission" / "mission_summary.json").exists()


def test_guide_python_snippet_runs(tmp_path):
    blocks = _blocks(GUIDE, "python")
    assert len(blocks) == 3 and "touchless.run(s)" in blocks[0] and "from touchless import fields" in blocks[2]
    code = blocks[0].replace("touchless.run(s)", "touchless.run(s, progress=False)")
    code = code.replace("hours=2)", "hours=2, progress=False)")
    out = _run(code + "\nprint('SNIPPET OK', len(df))\n", tmp_path)
    assert "SNIPPET OK 2" in out
    assert (tmp_path / "fig8.h5").exists()


def test_guide_held_guidance_snippet_runs(tmp_path):
    code = _blocks(GUIDE, "python")[1]
    assert 'guidance="hold"' in code
    out = _run(code, tmp_path)
    # 2 h re-planned every hour: plans at 0 and 1 h; held at 1.02 x the 12.5 m keep-out.
    m = re.search(r"^(\d+) hold points; the last \[(.*)\] m in N; ([\d.]+) m closest$", out.strip(), flags=re.M)
    assert m, out
    assert int(m.group(1)) == 2
    assert np.linalg.norm([float(x) for x in m.group(2).split()]) == pytest.approx(1.02 * 12.5, rel=1e-3)
    assert 12.5 <= float(m.group(3)) <= 17.5


@pytest.mark.slow
def test_guide_fields_snippet_runs(tmp_path, monkeypatch):
    monkeypatch.setenv("TOUCHLESS_BEM_CACHE", str(tmp_path / "cache"))
    code = _blocks(GUIDE, "python")[2]
    # Print the last expression so the values are checked, not only that the code ran.
    lines = code.rstrip().splitlines()
    lines[-1] = f"print(repr(({lines[-1].split('#')[0].strip()})))"
    out = _run("\n".join(lines) + "\n", tmp_path)
    vals = eval(out.strip().splitlines()[-1], {"array": lambda x: x, "np": None})  # noqa: S307
    force_B, torque_B, q_T, q_S, err = vals
    # Opposite potentials attract: the target is pulled toward the servicer (+x), charges of opposite sign.
    assert force_B[0] > 0 and q_T < 0 < q_S
    assert max(err.values()) < 0.01


def test_guide_commands_name_real_subcommands():
    """Every command of the guide is accepted by the command line's parser (--help of each
    subcommand and option spelling; running them all would take hours)."""
    from touchless.cli import build_parser

    parser = build_parser()
    for args in _commands(GUIDE):
        parser.parse_args([a.split("|")[0] for a in args])  # one of a|b|c
