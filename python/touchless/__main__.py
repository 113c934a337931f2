# SPDX-License-Identifier: BSD-3-Clause
"""``python -m touchless``: the command line of touchless.cli."""

import sys

from .cli import main

sys.exit(main())
