#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Fuzz campaign: N executions of each target, one after another (-jobs=1 equivalent: one
# process per target). Usage: tests/fuzz/campaign.sh N [target ...]
#   targets: fuzz_msm fuzz_simulate fuzz_tractor fuzz_table (libFuzzer, clang, ASan + UBSan, build dir build/fuzz)
#            fuzz_toml fuzz_result (atheris, Python layer, in .venv)
# Starts from the committed seed corpus tests/fuzz/corpus/<target>/ and works on a copy in
# $FUZZ_WORK (default build/fuzz-work) so the repository is not modified; with
# FUZZ_UPDATE_CORPUS=1 the merged corpus is written back. A crash, a property violation,
# a leak or a timeout fails the script and leaves the input in $FUZZ_WORK/artifacts/.
# Per target: FUZZ_MAX_TIME_S caps the wall time (default: none). Prints libFuzzer's final
# cov/ft counters and exec/s for each target. FUZZ_SEED fixes libFuzzer's random seed (default:
# a new one per run), so that a short campaign tries the same mutations on every machine.
set -euo pipefail
cd "$(dirname "$0")/../.."
N=${1:?usage: campaign.sh N [target ...]}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(fuzz_msm fuzz_simulate fuzz_tractor fuzz_table fuzz_toml fuzz_result)
BUILD=${TOUCHLESS_FUZZ_DIR:-build/fuzz}
WORK=${FUZZ_WORK:-build/fuzz-work}
MAXT=${FUZZ_MAX_TIME_S:-0}
mkdir -p "$WORK/artifacts"

# Everything the targets need (clang 14, libFuzzer, the sanitizer runtimes, atheris in .venv)
# is installed by .ci/setup.sh (idempotent, quick when nothing is missing).
bash .ci/setup.sh
native=0
for t in "${TARGETS[@]}"; do case $t in fuzz_msm|fuzz_simulate|fuzz_tractor|fuzz_table) native=1 ;; esac; done
if [ $native = 1 ]; then
  CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTOUCHLESS_FUZZ=ON >/dev/null
  cmake --build "$BUILD" -j "${JOBS:-2}" >/dev/null
fi

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
for t in "${TARGETS[@]}"; do
  seeds=tests/fuzz/corpus/$t
  corpus=$WORK/corpus/$t
  mkdir -p "$corpus" "$seeds"
  case $t in
    fuzz_msm|fuzz_simulate|fuzz_tractor|fuzz_table) cmd=("$BUILD/tests/fuzz/$t") ;;
    fuzz_toml|fuzz_result) cmd=(.venv/bin/python "tests/fuzz/$t.py") ;;
    *) echo "campaign: unknown target $t" >&2; exit 2 ;;
  esac
  log=$WORK/$t.log
  echo "campaign: $t, $N executions"
  start=$(date +%s)
  # Timeout 30 s per input: simulate's wall budget is 0.1 s (+ the 4.5 s the harness allows).
  seed=()
  [ -z "${FUZZ_SEED:-}" ] || seed=(-seed="$FUZZ_SEED")
  if ! "${cmd[@]}" "$corpus" "$seeds" "${seed[@]}" -runs="$N" -max_total_time="$MAXT" -timeout=30 -rss_limit_mb=4096 \
      -print_final_stats=1 -artifact_prefix="$WORK/artifacts/$t-" >"$log" 2>&1; then
    echo "campaign: $t FAILED, see $log and $WORK/artifacts/" >&2
    grep -E "ERROR|PROPERTY|Traceback|Error|exception" "$log" | head -20 >&2 || true
    status=1
    continue
  fi
  end=$(date +%s)
  runs=$(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -Eo '[0-9]+$' | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  echo "campaign: $t done: ${runs:-?} executions in $((end - start)) s; last status: $last"
  if [ "${FUZZ_UPDATE_CORPUS:-0}" = 1 ]; then
    tmp=$WORK/merged/$t
    rm -rf "$tmp"; mkdir -p "$tmp"
    "${cmd[@]}" -merge=1 "$tmp" "$seeds" "$corpus" >"$WORK/$t.merge.log" 2>&1
    rm -rf "$seeds"; mv "$tmp" "$seeds"
    echo "campaign: $t corpus merged: $(ls "$seeds" | wc -l) inputs"
  fi
done
exit $status
