#!/usr/bin/env bash
# The wheel that installs without the build tree: `pip wheel .` (scikit-build-core builds the
# engine against Debian's SUNDIALS and NLopt), `auditwheel repair` copies those shared
# libraries into the wheel (touchless.libs/, RPATH set; libstdc++, libgcc_s and glibc are the
# manylinux policy's system libraries) and retags it for the oldest glibc its symbols allow;
# `auditwheel show` prints the result. The repaired wheel is installed into a fresh venv in a
# directory outside the work tree, where `touchless paper` runs a short smoke test; the
# extension must load its SUNDIALS and NLopt from the wheel, not from /usr/lib.
# Tools (auditwheel, patchelf) go into a scratch venv, never into .venv.
# Usage: .ci/wheel.sh [OUT_DIR]   (default build/wheel; the repaired wheel lands in OUT/dist)
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/setup.sh >/dev/null
OUT=$(realpath -m "${1:-build/wheel}")
mkdir -p "$OUT"
PY=${PYTHON:-python3}

TOOLS=$OUT/tools
[ -x "$TOOLS/bin/auditwheel" ] || { "$PY" -m venv "$TOOLS" && "$TOOLS/bin/pip" install -q --disable-pip-version-check auditwheel patchelf; }
export PATH="$TOOLS/bin:$PATH"  # auditwheel calls patchelf

rm -rf "$OUT/raw" "$OUT/dist"
export CMAKE_BUILD_PARALLEL_LEVEL=${CMAKE_BUILD_PARALLEL_LEVEL:-${JOBS:-2}}
# Its own CMake tree (the editable install's is build-py/): the two builds never share objects.
"$TOOLS/bin/pip" wheel -q --disable-pip-version-check --no-deps -w "$OUT/raw" -C build-dir="$OUT/cmake" .
raw=$(ls "$OUT"/raw/touchless-*.whl)
auditwheel show "$raw"
auditwheel repair -w "$OUT/dist" "$raw"
wheel=$(ls "$OUT"/dist/touchless-*.whl)
auditwheel show "$wheel"

# A clean venv in a fresh directory outside the work tree; only the wheel and its
# dependencies from the package index.
SMOKE=$(mktemp -d /tmp/touchless-wheel-smoke.XXXXXX)
trap 'rm -rf "$SMOKE"' EXIT
"$PY" -m venv "$SMOKE/venv"
"$SMOKE/venv/bin/pip" install -q --disable-pip-version-check "$wheel"
cd "$SMOKE"
"$SMOKE/venv/bin/python" - <<'PY'
import pathlib, subprocess, touchless, touchless._core as c
so = pathlib.Path(c.__file__)
assert "site-packages" in str(so) and "/work" not in str(so), so
libs = subprocess.run(["ldd", str(so)], capture_output=True, text=True, check=True).stdout
for name in ("sundials_cvode", "sundials_arkode", "nlopt"):
    line = next(l for l in libs.splitlines() if name in l)
    assert "touchless.libs" in line, f"{name} not from the wheel: {line.strip()}"
print("wheel: _core from", so)
PY
"$SMOKE/venv/bin/touchless" paper "$SMOKE/out" --hours 0.5 --no-progress
test -s "$SMOKE/out/fig8.png" && test -s "$SMOKE/out/summary.json"
echo "wheel: $(basename "$wheel") ($(du -k "$wheel" | cut -f1) kB) installs and runs touchless paper"
