# SPDX-License-Identifier: BSD-3-Clause
"""docs/fields-reference.md is generated from the engine's field lists and is current: it has
one row per field of Scenario, OrbitOptimizerSettings and RunStats with the kind, the unit of
the doc, the default and the doc, and it equals what the generator writes today."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import touchless
from touchless import _core, docs_gen

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / docs_gen.DEFAULT_PATH

#: Name suffixes that carry a unit (docs/model.md's naming): such a field's doc must state it.
UNIT_SUFFIX = re.compile(r"_(m|s|V|kg|J|A|eV|F|m2|m_s|rad_s|deg_s|kg_m2)$")


def test_reference_is_current():
    assert REFERENCE.read_text() == docs_gen.render(), (
        f"{docs_gen.DEFAULT_PATH} is stale (a field was added or changed): run `{docs_gen.COMMAND}` "
        "from the repository root and commit the file"
    )


def _rows(text: str) -> dict[tuple[str, str], list[str]]:
    """(section, field) -> [kind, unit, default, doc] of every table row."""
    out, section = {}, ""
    for line in text.splitlines():
        if line.startswith("## "):
            section = line.split()[1]
        m = re.match(r"\| `([\w.]+)` \| (.*) \|$", line)
        if m:
            out[section, m.group(1)] = [c.strip() for c in re.split(r"(?<!\\)\|", m.group(2))]
    return out


def test_every_field_has_a_row_with_its_default_and_doc():
    rows = _rows(docs_gen.render())
    lists = [("Scenario", "", _core.Scenario.field_info, touchless.Scenario().to_dict()),
             ("OrbitOptimizerSettings", "optimizer.", _core.OrbitOptimizerSettings.field_info,
              touchless.OrbitOptimizerSettings().to_dict()),
             ("RunStats", "", _core.stats_field_info, _core.stats_defaults),
             ("TugSettings", "", _core.TugSettings.field_info, _core.TugSettings().to_dict()),
             ("TugPhase", "", _core.TugPhase.field_info, _core.TugPhase().to_dict())]  # fmt: skip
    n = 0
    for section, prefix, info, defaults in lists:
        for name, kind, doc in info:
            kind_cell, unit, default, text = rows[section, prefix + name]
            assert kind_cell == kind
            assert text.replace("\\|", "|") == " ".join(docs_gen.split_unit(doc)[1].split())
            if unit:
                assert doc.startswith(f"[{unit}]")
            if kind not in ("nested", "sphere model"):
                assert default.strip("`") == docs_gen._value(defaults[name])
            n += 1
    assert len(rows) == n == sum(len(info) for _, _, info, _ in lists)


def test_defaults_read_back():
    """The defaults column is the struct's: a TOML-like literal that rebuilds the default."""
    rows = _rows(docs_gen.render())
    assert rows["Scenario", "hours"][2] == f"`{touchless.Scenario().hours!r}`"
    assert rows["OrbitOptimizerSettings", "optimizer.r_star_m"][2] == "`17.5`"  # Table 1
    k_c = rows["Scenario", "k_c"]
    assert k_c[1] == "N m^2/C^2" and float(k_c[2].strip("`")) == touchless.K_COULOMB


@pytest.mark.parametrize("info", ["Scenario", "OrbitOptimizerSettings", "RunStats"])
def test_fields_named_with_a_unit_state_it(info):
    field_info = _core.stats_field_info if info == "RunStats" else getattr(_core, info).field_info
    missing = [name for name, _, doc in field_info if UNIT_SUFFIX.search(name) and not docs_gen.split_unit(doc)[0]]
    assert missing == [], f"{info}: fields whose name carries a unit but whose doc does not start with [unit]"


def test_split_unit():
    assert docs_gen.split_unit("[N m^2/C^2] Coulomb constant (eq 1)") == ("N m^2/C^2", "Coulomb constant (eq 1)")
    assert docs_gen.split_unit("no unit [m] later") == ("", "no unit [m] later")


def test_check_mode_reports_a_stale_file(tmp_path):
    stale = tmp_path / "fields-reference.md"
    stale.write_text(docs_gen.render().replace("| `hours` |", "| `horas` |"))
    cmd = [sys.executable, "-m", "touchless.docs_gen", "--check", str(stale)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode == 1 and docs_gen.COMMAND in p.stderr
    subprocess.run([sys.executable, "-m", "touchless.docs_gen", str(stale)], check=True, capture_output=True, timeout=120)
    assert subprocess.run(cmd, capture_output=True, timeout=120).returncode == 0
