# SPDX-License-Identifier: BSD-3-Clause
"""Reads the ASan/LSan/UBSan report files of .ci/sanitize-python.sh and fails (exit 1) on
any sanitizer error, or on a leak whose allocation stack passes through touchless code
(libtouchless, the extension _core, the headers). Other leaks are CPython's own
process-lifetime allocations (interned strings, type and module state): counted, ignored.
Usage: asan_reports.py REPORT_DIR [REPO_ROOT]   (default root: the repository of this file)

The interpreter is built without frame pointers, so ASan's fast unwinder stops at the first
CPython frame: a Python object leaked by CPython's API on behalf of the bindings shows no
touchless frame. Such leaks would grow with the number of engine calls; the per-process
totals are printed so that growth shows."""

import re
import sys
from pathlib import Path



def touchless_frames(root: str) -> re.Pattern[str]:
    """A stack frame of touchless: a source file of the repository at ROOT (src/,
    include/touchless/, bindings/), the extension _core, or a touchless:: symbol. Anchored on
    the repository so that the sanitizer runtime's own frame #0
    (../src/libsanitizer/asan/asan_malloc_linux.cpp) does not count: it did, and every
    interpreter leak was reported as a touchless one."""
    base = re.escape(root.rstrip("/"))
    return re.compile(rf"{base}/(src|include/touchless|bindings)/[^ ]*\.(cpp|hpp|hxx|txx)|_core\.cpython|touchless::")


def main(directory: str, root: str) -> int:
    TOUCHLESS = touchless_frames(root)
    errors, ours, others, totals = [], [], 0, []
    for f in sorted(Path(directory).glob("*")):
        text = f.read_text(errors="replace")
        totals += [int(b) for b in re.findall(r"SUMMARY: AddressSanitizer: (\d+) byte\(s\) leaked", text)]
        for m in re.finditer(r"^(==\d+==ERROR: AddressSanitizer.*|.*runtime error:.*)$", text, re.M):
            errors.append(f"{f.name}: {m.group(1)}")
        for block in re.split(r"\n(?=(?:Direct|Indirect) leak of )", text):
            if not re.match(r"(Direct|Indirect) leak of ", block):
                continue
            if TOUCHLESS.search(block):
                ours.append(f"{f.name}:\n{block.strip()[:3000]}")
            else:
                others += 1
    print(f"asan_reports: {len(errors)} sanitizer errors, {len(ours)} leaks through touchless code, "
          f"{others} leak records of the interpreter itself (ignored), in {directory}")
    if totals:
        print(f"asan_reports: leaked at exit per process: {min(totals)}..{max(totals)} bytes ({len(totals)} processes)")
    for e in errors[:20]:
        print("  ", e)
    for o in ours[:10]:
        print(o)
    return 1 if errors or ours else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else str(Path(__file__).resolve().parent.parent)))
