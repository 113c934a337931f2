# SPDX-License-Identifier: BSD-3-Clause
# Sourced by .ci/sanitize.sh and .ci/sanitize-python.sh: the one sanitized tree (ASan + UBSan,
# CMake option TOUCHLESS_SANITIZE, -O1 -g1) with the extension _core beside the C++ tests, so
# the library is built once for both suites. Sets BUILD; configures it (a no-op when it is).
BUILD=${TOUCHLESS_ASAN_DIR:-build/asan}
.venv/bin/python -c "import pybind11" 2>/dev/null || .venv/bin/python -m pip install -q --disable-pip-version-check "pybind11>=3"
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTOUCHLESS_SANITIZE=ON -DTOUCHLESS_BUILD_PYTHON=ON \
  -DPython_EXECUTABLE="$PWD/.venv/bin/python" -Dpybind11_DIR="$(.venv/bin/python -m pybind11 --cmakedir)" >/dev/null
