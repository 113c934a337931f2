#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Idempotent set-up on Debian 12: the C++ toolchain and libraries from Debian (only the
# missing ones, without recommends), then .venv with touchless installed editable.
# Quick when nothing is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PKGS=(cmake ninja-build g++ pkg-config libeigen3-dev libsundials-dev libnlopt-cxx-dev catch2 libbenchmark-dev)
# A headless browser for tests/python/test_viewer.py (the `touchless view` page is loaded in it).
APT_PKGS+=(chromium)
# The fuzz targets (tests/fuzz/, .ci/fuzz-short.sh): clang 14 with libFuzzer and the sanitizer
# runtimes; atheris (installed into .venv below) builds against the same clang.
APT_PKGS+=(clang-14 clang libfuzzer-14-dev libclang-rt-14-dev libomp-14-dev llvm-14)
missing=()
for p in "${APT_PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv"
  "$PY" -m venv .venv
fi

[ -f pyproject.toml ] || exit 0  # no Python package yet

# Reinstall the package only when what the build reads changed: the content of the C++ side
# and pyproject, and the list of Python files (the editable install imports python/touchless
# from the work tree, so an edited .py file needs no rebuild).
stamp=.venv/.touchless-stamp
hash=$({ git ls-files -z pyproject.toml CMakeLists.txt include src bindings | xargs -0 cat; git ls-files python; } 2>/dev/null |
  sha1sum | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$hash" ] || ! .venv/bin/python -c "import touchless" 2>/dev/null; then
  echo "setup: installing touchless into .venv (builds the C++ engine)"
  export CMAKE_BUILD_PARALLEL_LEVEL=${CMAKE_BUILD_PARALLEL_LEVEL:-2}
  .venv/bin/python -m pip install -q --disable-pip-version-check -e ".[test]"
  echo "$hash" > "$stamp"
fi

# atheris, for the Python fuzz targets (tests/fuzz/fuzz_toml.py, fuzz_result.py).
if ! .venv/bin/python -c "import atheris" 2>/dev/null; then
  echo "setup: installing atheris into .venv"
  CLANG_BIN=clang .venv/bin/python -m pip install -q --disable-pip-version-check "atheris>=2.3"
fi
