#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The wheel that installs without the build tree: `pip wheel .` (scikit-build-core builds the
# engine against Debian's SUNDIALS and NLopt), `auditwheel repair` copies those shared
# libraries into the wheel (touchless.libs/, RPATH set; libstdc++, libgcc_s and glibc are the
# manylinux policy's system libraries) and retags it for the oldest glibc its symbols allow;
# `auditwheel show` prints the result. The repaired wheel is installed into a fresh venv in a
# directory outside the work tree, where `touchless paper` runs a short smoke test; the
# extension must load its SUNDIALS and NLopt from the wheel, not from /usr/lib.
# The publishing checks follow: the wheel carries touchless's LICENSE and the license texts
# of the libraries in it (touchless/_third_party_licenses/, installed by CMakeLists.txt);
# `python -m build --sdist` builds the sdist, which must hold LICENSE, CITATION.cff and
# CHANGELOG.md and no build tree; the sdist is installed with pip into another clean venv
# outside the work tree (pip compiles the engine from it) and runs `touchless run fig8
# --hours 1`; `twine check --strict` checks the sdist's and the repaired wheel's metadata.
# Tools (auditwheel, patchelf, build, twine) go into a scratch venv, never into .venv.
# Usage: .ci/wheel.sh [OUT_DIR]   (default build/wheel; the repaired wheel lands in OUT/dist,
# the sdist in OUT/sdist)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
bash .ci/setup.sh >/dev/null
OUT=$(realpath -m "${1:-build/wheel}")
mkdir -p "$OUT"
PY=${PYTHON:-python3}

TOOLS=$OUT/tools
[ -x "$TOOLS/bin/python" ] || "$PY" -m venv "$TOOLS"
for tool in auditwheel patchelf build twine; do
  # `build` is a module (python -m build), the others are commands. -P: the work tree's own
  # build/ directory must not pass for the module (found by CI: it did, and `build` was never
  # installed).
  [ -x "$TOOLS/bin/$tool" ] || "$TOOLS/bin/python" -P -c "import $tool" 2>/dev/null ||
    "$TOOLS/bin/pip" install -q --disable-pip-version-check "$tool"
done
export PATH="$TOOLS/bin:$PATH"  # auditwheel calls patchelf

rm -rf "$OUT/raw" "$OUT/dist" "$OUT/sdist"
export CMAKE_BUILD_PARALLEL_LEVEL=${CMAKE_BUILD_PARALLEL_LEVEL:-${JOBS:-2}}
# Its own CMake tree (the editable install's is build-py/): the two builds never share objects.
"$TOOLS/bin/pip" wheel -q --disable-pip-version-check --no-deps -w "$OUT/raw" -C build-dir="$OUT/cmake" .
raw=$(ls "$OUT"/raw/touchless-*.whl)
auditwheel show "$raw"
auditwheel repair -w "$OUT/dist" "$raw"
wheel=$(ls "$OUT"/dist/touchless-*.whl)
auditwheel show "$wheel"
# The licenses inside the repaired wheel: touchless's own (PEP 639, .dist-info/licenses/), those
# of the libraries auditwheel copied into touchless.libs/ and of the header-only ones compiled
# into _core (touchless/_third_party_licenses/, docs/engine.md "Licenses").
"$PY" - "$wheel" <<'PY'
import os, sys, zipfile
names = zipfile.ZipFile(sys.argv[1]).namelist()
dist = "-".join(os.path.basename(sys.argv[1]).split("-")[:2])  # touchless-<version>
want = [f"{dist}.dist-info/licenses/LICENSE"] + [
    f"touchless/_third_party_licenses/{f}" for f in ("README", "SUNDIALS-copyright", "NLopt-copyright", "LGPL-2.1",
                                                   "Eigen-copyright", "pybind11-LICENSE")]
missing = [w for w in want if w not in names]
assert not missing, f"not in the wheel: {missing}"
libs = sorted(n.split("/", 1)[1] for n in names if n.startswith("touchless.libs/") and not n.endswith("/"))
print("wheel: bundled libraries:", ", ".join(libs))
print("wheel: license files:", *want, sep="\n  ")
PY

# A clean venv in a fresh directory outside the work tree; only the wheel and its
# dependencies from the package index.
SMOKE=$(mktemp -d /tmp/touchless-wheel-smoke.XXXXXX)
SDIST_SMOKE=""
trap 'rm -rf "$SMOKE" ${SDIST_SMOKE:+"$SDIST_SMOKE"}' EXIT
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

# The sdist: built by `build` (scikit-build-core's sdist, no compilation), checked for the
# files a publication needs and for build trees that must stay out.
cd "$ROOT"
"$TOOLS/bin/python" -P -m build --sdist -o "$OUT/sdist" .
sdist=$(ls "$OUT"/sdist/touchless-*.tar.gz)
"$PY" - "$sdist" <<'PY'
import sys, tarfile
names = tarfile.open(sys.argv[1]).getnames()
root = names[0].split("/")[0]
rel = {n.split("/", 1)[1] for n in names if "/" in n}
missing = [f for f in ("LICENSE", "CITATION.cff", "CHANGELOG.md", "README.md", "pyproject.toml", "CMakeLists.txt") if f not in rel]
assert not missing, f"not in the sdist: {missing}"
stray = sorted(n for n in rel if n.split("/")[0].startswith(("build", ".venv", "out")))
assert not stray, f"build trees in the sdist: {stray[:5]}"
print(f"sdist: {root}.tar.gz, {len(names)} members, LICENSE, CITATION.cff and CHANGELOG.md in, no build trees")
PY

# The metadata of both as a package index renders it.
twine check --strict "$sdist" "$wheel"

# The sdist installed by pip into a clean venv outside the work tree: pip builds the engine
# from the sources in the sdist (scikit-build-core and pybind11 in pip's isolated build
# environment, SUNDIALS and NLopt from Debian), then a one-hour fig8 runs there.
SDIST_SMOKE=$(mktemp -d /tmp/touchless-sdist-smoke.XXXXXX)
"$PY" -m venv "$SDIST_SMOKE/venv"
cp "$sdist" "$SDIST_SMOKE/"
cd "$SDIST_SMOKE"
t0=$SECONDS
"$SDIST_SMOKE/venv/bin/pip" install -q --disable-pip-version-check ./"$(basename "$sdist")"
echo "sdist: pip install $(basename "$sdist") built and installed in $((SECONDS - t0)) s"
"$SDIST_SMOKE/venv/bin/touchless" run fig8 --hours 1 --out "$SDIST_SMOKE/out" --no-progress
test -s "$SDIST_SMOKE/out/fig8.h5"
"$SDIST_SMOKE/venv/bin/python" -c "import touchless, touchless._core as c; assert '/work' not in c.__file__, c.__file__; print('sdist: _core from', c.__file__)"
echo "sdist: $(basename "$sdist") ($(du -k "$sdist" | cut -f1) kB) installs with pip and runs touchless run fig8 --hours 1"
