#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The short fuzz campaign of CI: every target (tests/fuzz/campaign.sh) from its committed
# corpus for at most 25 s of fuzzing each (about 100 s in all, after the clang build).
# The seed is fixed (FUZZ_SEED=1): CI replays the corpus and then tries the same mutations on
# every run, so that it gates regressions instead of failing at random on a new finding; the
# open-ended search is the longer campaign (tests/fuzz/campaign.sh with no seed, docs/reliability.md).
set -euo pipefail
cd "$(dirname "$0")/.."
FUZZ_SEED=${FUZZ_SEED:-1} FUZZ_MAX_TIME_S=${FUZZ_MAX_TIME_S:-25} bash tests/fuzz/campaign.sh "${FUZZ_RUNS:-1000000}"
