# SPDX-License-Identifier: BSD-3-Clause
"""Command line: ``touchless list | run | plot | paper | sweep | check-model | study | view``
(also ``python -m touchless``). One module per command group; library modules never
import this package.

Exit status: 0 success; 1 a run failed (touchless.SimulationError; the partial result is
saved); 2 bad usage or bad parameters; 130 interrupted by Ctrl-C (the partial result is
saved).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from .. import __version__
from . import check_model, mission, run, study, sweep, view
from ._common import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_USAGE, err

__all__ = ["EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_USAGE", "build_parser", "err", "main"]

#: The command groups, in the order of ``touchless --help``.
COMMAND_GROUPS = (run, sweep, check_model, study, mission, view)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="touchless",
        description="Touchless electrostatic detumble of a box-and-panel GEO target (docs/ of the repository).",
    )
    p.add_argument("--version", action="version", version=f"touchless {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for group in COMMAND_GROUPS:
        group.register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))
