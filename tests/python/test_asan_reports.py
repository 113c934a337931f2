# SPDX-License-Identifier: BSD-3-Clause
""".ci/asan_reports.py, which judges the sanitized Python suite (.ci/sanitize-python.sh): a
leak counts against touchless only when its stack has a frame of the repository's own code."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / ".ci" / "asan_reports.py"
RUNTIME = "    #0 0x7f52c5eb89cf in __interceptor_malloc ../../../../src/libsanitizer/asan/asan_malloc_linux.cpp:69\n"


def _judge(tmp_path: Path, report: str) -> subprocess.CompletedProcess[str]:
    (tmp_path / "asan.123").write_text(report)
    return subprocess.run([sys.executable, str(SCRIPT), str(tmp_path), str(ROOT)], capture_output=True, text=True)


def test_an_interpreter_leak_is_not_a_touchless_leak(tmp_path):
    # Found running the suite: the runtime's own frame #0 (.../src/...cpp) matched, and all 132
    # leak records of the interpreter were reported as leaks through touchless code.
    report = (
        "Direct leak of 48 byte(s) in 2 object(s) allocated from:\n" + RUNTIME +
        "    #1 0x7f52c5176c89 in PyFloat_FromDouble Objects/floatobject.c:149\n\n"
        "SUMMARY: AddressSanitizer: 48 byte(s) leaked in 2 allocation(s).\n"
    )
    p = _judge(tmp_path, report)
    assert p.returncode == 0, p.stdout
    assert "0 leaks through touchless code, 1 leak records of the interpreter" in p.stdout


def test_a_leak_from_engine_code_fails(tmp_path):
    report = (
        "Direct leak of 8 byte(s) in 1 object(s) allocated from:\n" + RUNTIME +
        f"    #1 0x5573189d1cbb in touchless::msm_interaction {ROOT}/src/msm.cpp:7\n\n"
    )
    p = _judge(tmp_path, report)
    assert p.returncode == 1 and "1 leaks through touchless code" in p.stdout, p.stdout


def test_a_sanitizer_error_fails(tmp_path):
    p = _judge(tmp_path, f"{ROOT}/include/touchless/msm.hxx:10:5: runtime error: signed integer overflow\n")
    assert p.returncode == 1 and "1 sanitizer errors" in p.stdout, p.stdout
