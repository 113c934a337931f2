#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The C++ suite a second time under AddressSanitizer + UndefinedBehaviorSanitizer
# (CMake option TOUCHLESS_SANITIZE). Any report fails the run (-fno-sanitize-recover).
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/setup.sh
# One sanitized tree for the C++ suite and the Python suite (.ci/sanitize-python.sh).
source .ci/asan-tree.sh
cmake --build "$BUILD" -j "${JOBS:-2}"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir "$BUILD" --output-on-failure -j "${JOBS:-2}"
