# SPDX-License-Identifier: BSD-3-Clause
"""Shared fixtures: short lead-follower runs (no optimizer) keep the suite fast."""

from __future__ import annotations

import signal

import pytest

import touchless

# A suite started in the background by a shell without job control inherits SIGINT ignored,
# and so would every child: the Ctrl-C tests (test_cli, test_sweep_local) would see their
# SIGINT ignored and the run finish. Ignored dispositions survive exec, handlers do not, so
# a handler here gives the children the default.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def short_result() -> touchless.Result:
    """fig8 initial rates, lead-follower orbit, 2 h (about 0.1 s of engine time)."""
    return touchless.run("fig8-lf", progress=False, hours=2.0)
