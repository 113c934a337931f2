# SPDX-License-Identifier: BSD-3-Clause
"""Set-up shared by the atheris targets (fuzz_toml.py, fuzz_result.py): the module under test
re-imported with coverage instrumentation, and a scratch file in memory for the inputs."""

from __future__ import annotations

import glob
import importlib
import inspect
import os
import shutil
import sys
import tempfile
from types import ModuleType

import atheris

import numpy  # noqa: F401  (heavy dependencies imported uninstrumented, before the rest)
import touchless  # noqa: F401


def instrumented(module: str, also: tuple[str, ...] = ()) -> ModuleType:
    """``module`` (and the standard-library modules ``also``, e.g. tomllib) imported afresh
    with atheris' coverage instrumentation. The editable install loads touchless through a
    custom loader that instrument_imports does not reach, so the module's own functions are
    also instrumented one by one."""
    for name in [m for m in sys.modules if m == module or any(m == a or m.startswith(a + ".") for a in also)]:
        del sys.modules[name]
    with atheris.instrument_imports(include=[module, *also]):
        mod = importlib.import_module(module)
    for name, obj in list(vars(mod).items()):
        if inspect.isfunction(obj) and obj.__module__ == mod.__name__:
            setattr(mod, name, atheris.instrument_func(obj))
    return mod


def scratch_path(name: str) -> str:
    """A path for the target's input file, in a directory in memory (/dev/shm where it
    exists) named after this process. libFuzzer ends the process without running Python's
    atexit handlers, so each start removes the directories of processes that have ended."""
    base = "/dev/shm" if os.path.isdir("/dev/shm") else tempfile.gettempdir()
    for old in glob.glob(os.path.join(base, "touchless-fuzz-*")):
        pid = old.rsplit("-", 1)[-1]
        if pid.isdigit() and not os.path.exists(f"/proc/{pid}"):
            shutil.rmtree(old, ignore_errors=True)
    d = os.path.join(base, f"touchless-fuzz-{os.getpid()}")
    os.makedirs(d, exist_ok=True)
    return os.path.join(d, name)


def main(test_one_input) -> None:  # type: ignore[no-untyped-def]
    atheris.Setup(sys.argv, test_one_input)
    atheris.Fuzz()
