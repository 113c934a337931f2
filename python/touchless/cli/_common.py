# SPDX-License-Identifier: BSD-3-Clause
"""Shared by every command: exit codes, error printing and the interrupt/failure tail.

Exit status: 0 success; 1 a run failed (touchless.SimulationError; the partial result is
saved) or some runs of a sweep failed (recorded); 2 bad usage or bad parameters; 130
interrupted by Ctrl-C (what was computed is saved).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


def err(msg: str) -> None:
    """Prints ``touchless: msg`` to stderr."""
    print(f"touchless: {msg}", file=sys.stderr)


_err = err  # the old name


def guarded(body: Callable[[], int], interrupted: str) -> int:
    """Runs a command body with the common tail: Ctrl-C prints ``interrupted`` and gives
    EXIT_INTERRUPTED; ValueError / OSError (bad parameters, unreadable files) print the
    message and give EXIT_USAGE."""
    try:
        return body()
    except KeyboardInterrupt:
        err(interrupted)
        return EXIT_INTERRUPTED
    except (ValueError, OSError) as e:
        err(str(e))
        return EXIT_USAGE


def run_failure_tail(e: BaseException, path: Path) -> int:
    """The tail of a single run stopped by Ctrl-C (KeyboardInterrupt with ``.partial``) or
    failed (touchless.SimulationError): saves the partial result to path (atomically),
    says so and returns the exit status."""
    from ..sweep.table import atomic_write

    partial = getattr(e, "partial", None)
    if isinstance(e, KeyboardInterrupt):
        if partial is None:
            err("interrupted before the run started; nothing saved")
        else:
            atomic_write(path, partial.save)
            hours, n = partial.hours[-1], len(partial)
            err(f"interrupted at t = {hours:.2f} h; partial result ({n} samples) saved to {path}")
        return EXIT_INTERRUPTED
    if partial is None:  # not raised by touchless.run
        err(f"run failed: {e}; nothing saved")
        return EXIT_FAILED
    atomic_write(path, partial.save)
    err(f"run failed: {e}\npartial result saved to {path}")
    return EXIT_FAILED


def add_progress_flags(p: argparse.ArgumentParser) -> None:
    """--progress / --no-progress (mutually exclusive)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--progress", action="store_true", help="always show the progress bar")
    g.add_argument("--no-progress", action="store_true", help="never show the progress bar")


def progress_of(args: Any) -> bool | str:
    """The ``progress`` argument of the library from --progress / --no-progress."""
    return "force" if args.progress else not args.no_progress


def positive_float(text: str) -> float:
    """argparse type: a number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0: {text!r}")
    return v
