# SPDX-License-Identifier: BSD-3-Clause
"""Writes docs/fields-reference.md from the engine's field lists.

Every field of ``Scenario``, ``OrbitOptimizerSettings``, ``RunStats``, ``TugSettings`` and
``TugPhase`` is listed once, in C++
(``visit_members`` next to each struct); the bindings expose those lists as
``Scenario.field_info``, ``OrbitOptimizerSettings.field_info`` and
``touchless._core.stats_field_info`` (name, kind, doc). This module turns them into one
Markdown table per struct with the kind, the unit (the leading ``[unit]`` of the doc), the
default and the doc. tests/python/test_docs_gen.py fails when the committed file is stale.

    .venv/bin/python -m touchless.docs_gen            # rewrites docs/fields-reference.md
    .venv/bin/python -m touchless.docs_gen --check    # exit status 1 if it is stale
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from . import _core

#: The command that regenerates the file, for the staleness test's message.
COMMAND = ".venv/bin/python -m touchless.docs_gen"

#: Where the file lives, relative to the repository root.
DEFAULT_PATH = Path("docs") / "fields-reference.md"

_UNIT = re.compile(r"^\[([^\]]+)\]\s*")


def split_unit(doc: str) -> tuple[str, str]:
    """('N m^2/C^2', 'Coulomb constant') from '[N m^2/C^2] Coulomb constant'; ('', doc) without one."""
    m = _UNIT.match(doc)
    return (m.group(1), doc[m.end() :]) if m else ("", doc)


def _cell(text: str) -> str:
    """One Markdown table cell: lines joined, pipes escaped."""
    return " ".join(text.split()).replace("|", "\\|")


def _value(v: Any) -> str:
    if v is None:
        return "None"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return f'"{v}"' if v else '""'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "(table below)"
    return str(v)


def table(info: Iterable[Sequence[str]], defaults: Mapping[str, Any], prefix: str = "") -> list[str]:
    """The Markdown rows of one struct: field, kind, unit, default, doc."""
    lines = ["| field | kind | unit | default | doc |", "|---|---|---|---|---|"]
    for name, kind, doc in info:
        unit, text = split_unit(doc)
        default = f"`{_value(defaults[name])}`" if kind != "nested" else "(table below)"
        lines.append(f"| `{prefix}{name}` | {kind} | {_cell(unit)} | {_cell(default)} | {_cell(text)} |")
    return lines


def render() -> str:
    """The whole file, from the field lists of the installed engine."""
    scenario, optimizer = _core.Scenario(), _core.OrbitOptimizerSettings()
    out = [
        "# Field reference",
        "",
        "Generated from the engine's field lists (`visit_members` next to each struct in",
        "`include/touchless/scenario.hpp` and `include/touchless/simulator.hpp`) by",
        f"`{COMMAND}`; do not edit by hand. Units are those in the field's doc",
        "(also in the name's suffix); the defaults are those of a default-constructed struct (a",
        "preset changes some of them: `touchless.scenario('fig8')`). How the fields are used:",
        "[`guide.md`](guide.md); the model they parametrise: [`model.md`](model.md).",
        "",
        f"## Scenario ({len(_core.Scenario.field_info)} fields)",
        "",
        "Every parameter of a run: Python `touchless.Scenario` properties and `touchless.scenario(...)`",
        "keywords, TOML keys, sweep fields.",
        "",
        *table(_core.Scenario.field_info, scenario.to_dict()),
        "",
        f"## OrbitOptimizerSettings ({len(_core.OrbitOptimizerSettings.field_info)} fields)",
        "",
        "The relative-orbit optimizer (docs/model.md §6): `Scenario.optimizer`, the TOML table",
        "`[optimizer]`, sweep fields `optimizer.NAME`.",
        "",
        *table(_core.OrbitOptimizerSettings.field_info, optimizer.to_dict(), prefix="optimizer."),
        "",
        f"## RunStats ({len(_core.stats_field_info)} fields)",
        "",
        "The statistics of a run: `Result.stats`, the HDF5 group `stats`, sweep table columns.",
        "",
        *table(_core.stats_field_info, _core.stats_defaults),
        "",
        f"## TugSettings ({len(_core.TugSettings.field_info)} fields)",
        "",
        "An electrostatic-tractor run or the base of a mission (docs/tractor.md, in",
        "`include/touchless/tractor.hpp`): `touchless.tractor.run(**fields)`, the `[tug]` table of",
        "a tug or mission file.",
        "",
        *table(_core.TugSettings.field_info, _core.TugSettings().to_dict()),
        "",
        f"## TugPhase ({len(_core.TugPhase.field_info)} fields)",
        "",
        "One phase of a mission (docs/tractor.md §3.2): the `[[phase]]` tables of a mission file,",
        "the dicts of `touchless.tractor.mission(base, phases)`.",
        "",
        *table(_core.TugPhase.field_info, _core.TugPhase().to_dict()),
        "",
    ]
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m touchless.docs_gen", description=__doc__.splitlines()[0])
    p.add_argument("path", nargs="?", default=str(DEFAULT_PATH), help=f"file to write (default {DEFAULT_PATH})")
    p.add_argument("--check", action="store_true", help="do not write; exit 1 if the file differs")
    args = p.parse_args(argv)
    path = Path(args.path)
    text = render()
    if args.check:
        if not path.exists() or path.read_text() != text:
            print(f"{path} is stale: run `{COMMAND}`", file=sys.stderr)
            return 1
        return 0
    path.write_text(text)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
