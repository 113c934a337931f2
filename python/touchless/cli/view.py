# SPDX-License-Identifier: BSD-3-Clause
"""``touchless view RESULT.h5``: a self-contained HTML page animating a saved result
(touchless.viewer)."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import EXIT_USAGE, err


def _cmd_view(args: argparse.Namespace) -> int:
    from ..viewer import write_viewer

    try:
        page = write_viewer(args.result, args.out, max_frames=args.frames)
    except (OSError, ValueError, TypeError) as e:
        err(f"cannot view {args.result}: {e}")
        return EXIT_USAGE
    print(f"wrote {page} ({page.stat().st_size / 1e3:.0f} kB)")
    return 0


def _frame_count(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if v < 2:
        raise argparse.ArgumentTypeError(f"must be >= 2: {text!r}")
    return v


def register(sub: Any) -> None:
    """Adds ``touchless view`` to the command line's subparsers."""
    v = sub.add_parser("view", help="write a self-contained HTML page animating a saved result in 3-D")
    v.add_argument("result", metavar="RESULT.h5")
    v.add_argument("--out", metavar="PAGE.html", help="page to write (default: RESULT.html beside the result)")
    v.add_argument(
        "--frames", type=_frame_count, default=2000, metavar="N", help="at most N animation frames (default 2000)"
    )
    v.set_defaults(func=_cmd_view)
