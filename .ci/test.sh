#!/usr/bin/env bash
# Every test: set-up, then the C++ suite (Catch2 + benchmark smoke runs) under ctest, then
# the Python suite under pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/setup.sh

BUILD=${TOUCHLESS_BUILD_DIR:-build/ci}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release ${TOUCHLESS_CMAKE_ARGS:-} >/dev/null
cmake --build "$BUILD" -j "${JOBS:-2}"
ctest --test-dir "$BUILD" --output-on-failure -j "${JOBS:-2}"

if [ -d tests/python ]; then
  .venv/bin/python -m pytest -q tests/python
fi
