#!/usr/bin/env bash
# Runs every test: the Release suite, then the same suite under AddressSanitizer
# and UndefinedBehaviorSanitizer (truncation sweeps and bad-input tests must be
# clean there too). Installs and builds whatever is missing first.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
bash sdk/scripts/setup.sh --sanitize
echo "== tests (Release) =="
ctest --test-dir build --output-on-failure
echo "== tests (ASan + UBSan) =="
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure
