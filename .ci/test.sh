#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Every test: set-up, then the C++ suite (Catch2 + benchmark smoke runs) under ctest, then
# the Python suite under pytest. TOUCHLESS_TEST_PARTS="cpp" or "python" runs one part
# (.ci/run runs them as separate stages).
# The slowest Python tests are marked `slow` (over ~20 s on the 2-core machine: the README's
# boundary-element snippet with bempp's JIT, the examples, the CLI's paper run, ...); pytest
# lists the 15 slowest with their times, so a test that grows past its budget shows up here.
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/setup.sh
PARTS=${TOUCHLESS_TEST_PARTS:-cpp python}

if [[ " $PARTS " == *" cpp "* ]]; then
  BUILD=${TOUCHLESS_BUILD_DIR:-build/ci}
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release ${TOUCHLESS_CMAKE_ARGS:-} >/dev/null
  cmake --build "$BUILD" -j "${JOBS:-2}"
  ctest --test-dir "$BUILD" --output-on-failure -j "${JOBS:-2}"
fi

if [[ " $PARTS " == *" python "* ]] && [ -d tests/python ]; then
  .venv/bin/python -m pytest -q --durations=15 tests/python
fi
