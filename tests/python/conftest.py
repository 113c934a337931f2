"""Shared fixtures: short lead-follower runs (no optimizer) keep the suite fast."""

from __future__ import annotations

import pytest

import touchless


@pytest.fixture(scope="session")
def short_result() -> touchless.Result:
    """fig8 initial rates, lead-follower orbit, 2 h (about 0.1 s of engine time)."""
    return touchless.run("fig8-lf", progress=False, hours=2.0)
