# SPDX-License-Identifier: BSD-3-Clause
"""``touchless check-model``: does a control MSM model straddle the CM (paper §3.4-3.5)?"""

from __future__ import annotations

import json
from typing import Any

from ._common import EXIT_USAGE, err


def _cmd_check_model(args: Any) -> int:
    from ..validity import check_control_model

    try:
        cm: Any = args.offset_mass or "bus"
        if args.cm is not None:
            cm = [float(v) for v in args.cm.split(",")]
        report = check_control_model(args.spheres, cm, warn=False)
    except ValueError as e:
        err(str(e))
        return EXIT_USAGE
    print(json.dumps(report.to_dict(), indent=2) if args.json else report)
    return 0 if report.valid else 1


def register(sub: Any) -> None:
    """Adds ``touchless check-model`` to the command line's subparsers."""
    p = sub.add_parser(
        "check-model",
        help="does a control MSM model straddle the CM on every axis with an offset? (paper §3.4-3.5)",
        description=(
            "Checks one of the paper's control MSM models (Table 3) against a CM: per body axis the span of "
            "the sphere centres, whether it straddles the CM, the CM offset from the model's charge and "
            "geometric centres. Exit status 0 valid, 1 not valid, 2 bad usage."
        ),
    )
    p.add_argument("--spheres", type=int, choices=[1, 2, 3], required=True, help="control model (Table 3)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--offset-mass", choices=["bus", "x-edge"], help="CM of eq (5) (default) or eq (6)")
    g.add_argument("--cm", metavar="X,Y,Z", help="CM [m] from the bus centre in body axes")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=_cmd_check_model)
