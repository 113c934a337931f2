#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The Python suite against an ASan + UBSan build of the extension touchless._core (g++).
# The sanitized _core is built by CMake directly in the tree of .ci/sanitize.sh (TOUCHLESS_SANITIZE,
# TOUCHLESS_BUILD_PYTHON: nothing to build when that ran first), next to a copy of
# python/touchless in $BUILD/pkg; a venv without the
# editable touchless, which sees .venv's other packages, runs pytest with that copy first on
# PYTHONPATH. The ASan runtime is preloaded (the interpreter itself is not instrumented),
# CPython allocates with malloc (PYTHONMALLOC=malloc) so LeakSanitizer sees every block.
# CPython keeps many allocations for the life of the process; LeakSanitizer matches a
# suppression against every frame of a stack, so broad entries (leak:_PyObject_) would hide
# touchless leaks too (every call into _core passes through _PyObject_Call). Instead
# .ci/lsan-python.supp lists only libraries touchless never calls (HDF5, ...), and
# .ci/asan_reports.py fails on any leak whose stack has a touchless frame; the remaining
# leaks (the interpreter's own) are counted and ignored. Any ASan/UBSan error fails.
# Left out by default (checked on this machine):
#  - the boundary-element tests (test_fields*.py, test_study_fidelity.py, the guide's fields
#    snippet, the one real field solve of test_bem_table.py; its other tests, which stand a
#    cheap MSM field in for the solve, run here): bempp-cl and touchless.fields.response JIT-compile with numba. numba runs under
#    the preloaded ASan, but one tiny njit function took 35 s instead of 2.8 s and left 1,652
#    leak records of llvmlite's LLVM; the suite's bempp JIT (about 30 s unsanitized) would
#    take several minutes. The only engine call of touchless.fields is _core.MsmInteraction,
#    which test_physics.py and test_fuzz.py exercise here under ASan.
#  - test_viewer.py: the page is loaded in chromium, a subprocess that inherits LD_PRELOAD;
#    under libasan `chromium --headless --dump-dom about:blank` hangs with no output (killed
#    after 60 s; 2 s without the preload). The page's data come from Result.save and load,
#    which test_result_io.py covers here.
#  - test_examples.py: the eight example scripts as subprocesses (matplotlib, a dask
#    LocalCluster, the tumble study); they reach the engine through run, sweep and
#    MsmInteraction, which the rest of the suite exercises here (their cost under ASan was
#    not measured; unsanitized they take about 60 s).
# Usage: .ci/sanitize-python.sh [pytest args]   (default: tests/python less the above)
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/setup.sh
source .ci/asan-tree.sh
cmake --build "$BUILD" -j "${JOBS:-2}" --target _core

# The package: the sources of python/touchless plus the sanitized extension.
PKG=$BUILD/pkg
rm -rf "$PKG"; mkdir -p "$PKG/touchless"
cp python/touchless/*.py python/touchless/*.pyi python/touchless/*.html python/touchless/py.typed "$PKG/touchless/"  # the viewer page too
cp -r python/touchless/*/ "$PKG/touchless/" 2>/dev/null || true  # subpackages, if any
cp "$BUILD"/bindings/_core*.so "$PKG/touchless/"

# A venv that sees .venv's packages but not its editable touchless (its .pth hook is not run).
VENV=$BUILD/venv
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
site_main=$(.venv/bin/python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
site_new=$("$VENV/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
echo "$site_main" > "$site_new/touchless-main-venv.pth"
# The console script `touchless` (pyproject's [project.scripts]), as pip would write it.
printf '#!%s\nimport sys\nfrom touchless.cli import main\nsys.exit(main())\n' "$PWD/$VENV/bin/python" > "$VENV/bin/touchless"
chmod +x "$VENV/bin/touchless"

ASAN_LIB=$(g++ -print-file-name=libasan.so)
UBSAN_LIB=$(g++ -print-file-name=libubsan.so)
export LD_PRELOAD="$ASAN_LIB:$UBSAN_LIB"
export PYTHONMALLOC=malloc
export PYTHONPATH="$PWD/$PKG"
# Subprocess time limits of the tests (a CLI `paper` run takes over 120 s under ASan on a
# loaded machine) are scaled by this factor (tests/python/test_cli.py: TIMEOUT_SCALE).
export TOUCHLESS_TEST_TIMEOUT_SCALE=${TOUCHLESS_TEST_TIMEOUT_SCALE:-5}
LOGS=$BUILD/reports
rm -rf "$LOGS"; mkdir -p "$LOGS"
# Reports go to $LOGS/asan.<pid> (pytest's worker processes included). A leak report does not
# by itself fail the process (exitcode 0 for LSan); .ci/asan_reports.py then fails the run on
# any ASan/UBSan error and on any leak whose allocation stack passes through touchless code.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_odr_violation=0:log_path=$PWD/$LOGS/asan}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/.ci/lsan-python.supp:print_suppressions=0:exitcode=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:log_path=$PWD/$LOGS/ubsan}
# Check that the sanitized extension is the one imported.
"$VENV/bin/python" -c "
import touchless._core as c, sys
assert c.__file__.startswith('$PWD/$PKG'), c.__file__
print('sanitize-python: touchless._core from', c.__file__)"
# Worker subprocesses (sweeps, CLI tests) inherit the environment, so they run sanitized too.
status=0
default_args=(tests/python --ignore=tests/python/test_fields.py --ignore=tests/python/test_fields_fit.py
  --ignore=tests/python/test_study_fidelity.py --ignore=tests/python/test_viewer.py
  --ignore=tests/python/test_examples.py
  --deselect=tests/python/test_readme.py::test_guide_fields_snippet_runs
  --deselect=tests/python/test_bem_table.py::test_coarse_nodes_are_the_extrapolated_field_of_the_fidelity_datasets)
[ $# -gt 0 ] || set -- "${default_args[@]}"
"$VENV/bin/python" -m pytest -q -p no:cacheprovider "$@" || status=$?
unset LD_PRELOAD
python3 .ci/asan_reports.py "$LOGS" "$PWD" || status=1
exit $status
