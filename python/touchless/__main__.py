"""``python -m touchless``: the command line of touchless.cli."""

import sys

from .cli import main

sys.exit(main())
