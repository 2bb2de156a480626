#!/usr/bin/env bash
# Runs every test: the Release suite, then the same suite under AddressSanitizer
# and UndefinedBehaviorSanitizer (truncation sweeps and bad-input tests must be
# clean there too), the determinism check (threads and builds), then every
# libFuzzer target for a bounded time on its seed corpus (any finding fails).
# Installs and builds whatever is missing first.
#   EXG_FUZZ_SECONDS=N   seconds per fuzz target (default 20)
#   EXG_SKIP_FUZZ=1      skip the fuzz build and runs (and the clang install)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
fuzz=1
[[ ${EXG_SKIP_FUZZ:-0} == 1 ]] && fuzz=0
setup_flags=(--sanitize)
((fuzz)) && setup_flags+=(--fuzz)
bash sdk/scripts/setup.sh "${setup_flags[@]}"
echo "== tests (Release) =="
ctest --test-dir build --output-on-failure
echo "== tests (ASan + UBSan) =="
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure
bash tests/determinism/check.sh
if ((fuzz)); then
  echo "== fuzzing (${EXG_FUZZ_SECONDS:-20} s per target) =="
  bash tests/fuzz/run.sh "${EXG_FUZZ_SECONDS:-20}"
else
  echo "== fuzzing skipped (EXG_SKIP_FUZZ=1) =="
fi
