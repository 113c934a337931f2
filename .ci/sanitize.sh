#!/usr/bin/env bash
# The C++ suite a second time under AddressSanitizer + UndefinedBehaviorSanitizer
# (CMake option TOUCHLESS_SANITIZE). Any report fails the run (-fno-sanitize-recover).
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/setup.sh
# One sanitized tree for the C++ suite and the Python suite (.ci/sanitize-python.sh): the
# library is built once, with the extension _core beside the tests.
BUILD=${TOUCHLESS_ASAN_DIR:-build/asan}
.venv/bin/python -c "import pybind11" 2>/dev/null || .venv/bin/python -m pip install -q --disable-pip-version-check "pybind11>=3"
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTOUCHLESS_SANITIZE=ON -DTOUCHLESS_BUILD_PYTHON=ON \
  -DPython_EXECUTABLE="$PWD/.venv/bin/python" -Dpybind11_DIR="$(.venv/bin/python -m pybind11 --cmakedir)" >/dev/null
cmake --build "$BUILD" -j "${JOBS:-2}"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir "$BUILD" --output-on-failure -j "${JOBS:-2}"
