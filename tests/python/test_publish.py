# SPDX-License-Identifier: BSD-3-Clause
"""The files a publication needs (issue 31), read as a package index and a citation tool read
them: LICENSE is the BSD-3-Clause text, pyproject.toml declares it the PEP 639 way, CITATION.cff
parses and cites the paper touchless implements, CHANGELOG.md keeps the Keep a Changelog
headings. The wheel and the sdist themselves are checked by .ci/wheel.sh (twine, the license
files inside the wheel, an install from the sdist)."""

from __future__ import annotations

import datetime
import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PROJECT = PYPROJECT["project"]
PAPER = "Touchless Electrostatic Detumble of a Representative Box-and-Panel Spacecraft Configuration"

# The three conditions and the disclaimer of the BSD 3-Clause License (SPDX BSD-3-Clause).
BSD3_CLAUSES = [
    "Redistributions of source code must retain the above copyright notice, this list of conditions "
    "and the following disclaimer.",
    "Redistributions in binary form must reproduce the above copyright notice, this list of "
    "conditions and the following disclaimer in the documentation and/or other materials provided "
    "with the distribution.",
    "Neither the name of the copyright holder nor the names of its contributors may be used to "
    "endorse or promote products derived from this software without specific prior written permission.",
    'THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"',
    "IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE LIABLE",
]


def _words(text: str) -> str:
    return " ".join(text.split())


def test_license_is_the_bsd_3_clause_text():
    text = (ROOT / "LICENSE").read_text()
    assert text.splitlines()[0] == "BSD 3-Clause License"
    assert "Copyright (c) 2026 the touchless developers" in text
    flat = _words(text)
    for clause in BSD3_CLAUSES:
        assert clause in flat, clause
    # Exactly three numbered conditions: not the 2-clause or the 4-clause (advertising) text.
    assert re.findall(r"^(\d)\. ", text, flags=re.M) == ["1", "2", "3"]
    assert "advertising" not in flat.lower()


def test_pyproject_declares_the_license_by_pep_639():
    assert PROJECT["license"] == "BSD-3-Clause"
    assert PROJECT["license-files"] == ["LICENSE"]
    for pattern in PROJECT["license-files"]:
        assert list(ROOT.glob(pattern)), pattern
    # With an SPDX expression a "License ::" classifier is refused by the build backend.
    assert not [c for c in PROJECT["classifiers"] if c.startswith("License ::")]
    assert PROJECT["authors"] == [{"name": "the touchless developers"}]
    # PEP 639 metadata needs scikit-build-core >= 0.11.
    (skbuild,) = [r for r in PYPROJECT["build-system"]["requires"] if r.startswith("scikit-build-core")]
    floor = re.fullmatch(r"scikit-build-core>=(\d+)\.(\d+)(?:\.\d+)?", skbuild)
    assert floor and (int(floor[1]), int(floor[2])) >= (0, 11), skbuild
    # The license, the citation and the changelog are named for the sdist, root-anchored (a bare
    # "LICENSE" would also pull every .venv/**/LICENSE past sdist.exclude).
    include = PYPROJECT["tool"]["scikit-build"]["sdist"]["include"]
    assert {"/LICENSE", "/CITATION.cff", "/CHANGELOG.md"} <= set(include)
    assert all((ROOT / f.lstrip("/")).is_file() for f in include)


def _cff_scalar(text: str, key: str) -> str:
    """A top-level `key: value` of CITATION.cff, unquoted (no YAML parser needed)."""
    (value,) = re.findall(rf"^{re.escape(key)}:[ \t]*(\S.*)$", text, flags=re.M)
    return value.strip().strip("\"'")


def test_citation_top_level_fields():
    text = (ROOT / "CITATION.cff").read_text()
    assert _cff_scalar(text, "cff-version") == "1.2.0"
    assert _cff_scalar(text, "title") == "touchless"
    assert _cff_scalar(text, "version") == PROJECT["version"]
    assert _cff_scalar(text, "license") == PROJECT["license"]
    assert _words(PAPER) in _words(text)


def test_citation_parses_and_names_the_paper():
    yaml = pytest.importorskip("yaml", reason="PyYAML parses CITATION.cff; the line checks above ran without it")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0"
    assert cff["type"] == "software"
    assert cff["title"] == "touchless"
    assert str(cff["version"]) == PROJECT["version"]
    assert cff["authors"] == [{"name": "the touchless developers"}]
    assert cff["license"] == "BSD-3-Clause"
    assert cff["abstract"].strip() and len(cff["keywords"]) >= 3
    datetime.date.fromisoformat(str(cff["date-released"]))
    refs = cff["references"]
    (paper,) = [r for r in refs if r["type"] == "conference-paper"]
    assert _words(paper["title"]) == PAPER
    assert [(a["given-names"], a["family-names"]) for a in paper["authors"]] == [
        ("Trevor", "Bennett"),
        ("Hanspeter", "Schaub"),
    ]
    assert paper["year"] == 2017
    assert "7th European Conference on Space Debris" in paper["conference"]["name"]
    assert paper["conference"]["city"] == "Darmstadt"
    basilisk = [r for r in refs if "Basilisk" in r["title"]]
    assert {r["type"] for r in basilisk} == {"software", "article"}
    (article,) = [r for r in basilisk if r["type"] == "article"]
    assert article["doi"] == "10.2514/1.I010762"
    assert article["journal"] == "Journal of Aerospace Information Systems"


def test_changelog_keeps_the_keep_a_changelog_headings():
    text = (ROOT / "CHANGELOG.md").read_text()
    assert text.startswith("# Changelog\n")
    assert "https://keepachangelog.com/en/1.1.0/" in text
    assert "https://semver.org/" in text
    releases = re.findall(r"^## (.*)$", text, flags=re.M)
    assert releases[0] == "[Unreleased]", releases
    versions = []
    for heading in releases[1:]:
        m = re.fullmatch(r"\[(\d+)\.(\d+)\.(\d+)\] - (\d{4}-\d{2}-\d{2})", heading)
        assert m, f"not '## [X.Y.Z] - YYYY-MM-DD': {heading!r}"
        datetime.date.fromisoformat(m[4])
        versions.append((int(m[1]), int(m[2]), int(m[3])))
    assert versions, "no released version"
    assert versions == sorted(versions, reverse=True) and len(set(versions)) == len(versions)
    # The newest release is the package's version.
    assert ".".join(map(str, versions[0])) == PROJECT["version"]
    # Change types are Keep a Changelog's.
    kinds = set(re.findall(r"^### (.*)$", text, flags=re.M))
    assert kinds and kinds <= {"Added", "Changed", "Deprecated", "Removed", "Fixed", "Security"}, kinds
    # Unreleased is not empty: it lists what has changed since the last release.
    unreleased = text.split("## [Unreleased]", 1)[1].split("\n## ", 1)[0]
    assert re.search(r"^- \S", unreleased, flags=re.M)


def test_every_source_file_carries_the_spdx_line():
    """Every tracked C++, Python and CI source file names its license in its first lines."""
    import subprocess

    try:
        listed = subprocess.run(["git", "-C", str(ROOT), "ls-files", "*.hpp", "*.cpp", "*.hxx", "*.txx", "*.py",
                                 "*.pyi", ".ci/*"], capture_output=True, text=True, check=True).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: the tracked files are not known")
    files = [f for f in listed if not f.endswith((".supp", ".md"))]
    assert len(files) > 150
    missing = [f for f in files if "SPDX-License-Identifier: BSD-3-Clause" not in
               "\n".join((ROOT / f).read_text().splitlines()[:3])]
    assert not missing, missing
