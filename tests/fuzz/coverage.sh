#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Source coverage reached by the fuzz corpora: builds the libFuzzer targets with clang's
# source-based coverage (build dir build/fuzz-cov), replays each corpus once (-runs=0) and
# prints llvm-cov's per-file report of src/ and include/touchless/.
# Usage: tests/fuzz/coverage.sh [corpus-root]   (default tests/fuzz/corpus; a campaign's
#        $FUZZ_WORK/corpus holds the grown corpora: tests/fuzz/campaign.sh)
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=${1:-tests/fuzz/corpus}
BUILD=${TOUCHLESS_FUZZ_COV_DIR:-build/fuzz-cov}
bash .ci/setup.sh >/dev/null
CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTOUCHLESS_FUZZ=ON \
  -DCMAKE_CXX_FLAGS="-fprofile-instr-generate -fcoverage-mapping" >/dev/null
cmake --build "$BUILD" -j "${JOBS:-2}" --target fuzz_msm fuzz_simulate >/dev/null
rm -f "$BUILD"/*.profraw
export ASAN_OPTIONS=detect_leaks=0
for t in fuzz_msm fuzz_simulate; do
  seeds=tests/fuzz/corpus/$t
  dirs=("$seeds")
  [ -d "$ROOT/$t" ] && [ "$ROOT/$t" != "$seeds" ] && dirs=("$ROOT/$t" "$seeds")
  n=$(cat <(ls "${dirs[@]}") | wc -l)
  echo "coverage: $t replays $n inputs"
  LLVM_PROFILE_FILE="$BUILD/$t-%p.profraw" "$BUILD/tests/fuzz/$t" -runs=0 "${dirs[@]}" >"$BUILD/$t-replay.log" 2>&1
done
llvm-profdata-14 merge -sparse "$BUILD"/*.profraw -o "$BUILD/all.profdata"
llvm-cov-14 report "$BUILD/tests/fuzz/fuzz_simulate" -object "$BUILD/tests/fuzz/fuzz_msm" \
  -instr-profile="$BUILD/all.profdata" src include/touchless
