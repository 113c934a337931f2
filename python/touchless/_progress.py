# SPDX-License-Identifier: BSD-3-Clause
"""When tqdm's progress bars show: on a terminal, and in a Jupyter notebook (tqdm.auto draws
its widget there, but its own ``disable=None`` test asks whether stderr is a terminal, which a
notebook's is not)."""

from __future__ import annotations

import sys


def in_notebook() -> bool:
    """True inside a Jupyter kernel (IPython's ZMQ shell), not in a terminal IPython."""
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    shell = getattr(ipython, "get_ipython", lambda: None)()
    return type(shell).__name__ == "ZMQInteractiveShell"


def bar_disable(progress: object) -> bool | None:
    """tqdm's ``disable`` for a ``progress`` argument: True -> only on a terminal or in a
    notebook (None lets tqdm test for a terminal); anything else ('force') -> always shown."""
    if progress is True:
        return False if in_notebook() else None
    return False
