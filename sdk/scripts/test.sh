#!/usr/bin/env bash
# Runs every test: the Release suite, then the same suite under AddressSanitizer
# and UndefinedBehaviorSanitizer (truncation sweeps and bad-input tests must be
# clean there too), the threaded tests under ThreadSanitizer (generation, the C
# API from several threads at once, the renderer), the determinism check
# (threads and builds), then every libFuzzer target for a bounded time on its
# seed corpus (any finding fails). Each stage prints its duration.
# Installs and builds whatever is missing first.
#   EXG_FUZZ_SECONDS=N   seconds per fuzz target (default 20)
#   EXG_SKIP_FUZZ=1      skip the fuzz build and runs (and the clang install)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
fuzz=1
[[ ${EXG_SKIP_FUZZ:-0} == 1 ]] && fuzz=0
setup_flags=(--sanitize --tsan)
((fuzz)) && setup_flags+=(--fuzz)
stage_start=$SECONDS
stage() {  # prints the previous stage's duration, then the next stage's name
  echo "   (${1:-stage} took $((SECONDS - stage_start)) s)"
  stage_start=$SECONDS
}
bash sdk/scripts/setup.sh "${setup_flags[@]}"
stage "setup and builds"
echo "== tests (Release) =="
EXG_REQUIRE_SPLAT_TRANSFORM=1 ctest --test-dir build --output-on-failure
stage "Release tests"
echo "== installed package: hosts built with find_package and pkg-config =="
mkdir -p build/consumer
build/bin/excellgen bake "$(bash sdk/scripts/find_shared_data.sh)/exemplars/plant/plant.splat" \
  --out build/consumer/tiny.exgb --preset tiny --iterations 10 --threads 2 >/dev/null
bash tests/consumer/run.sh build build/consumer/tiny.exgb
stage "installed package"
echo "== tests (ASan + UBSan) =="
# The tiny bundle with a physical scale, baked by the Release tool (the ASan
# suite bakes the plain tiny bundle itself; this one is the same bake plus one
# metadata field, which test_bake covers under ASan).
plant="$(bash sdk/scripts/find_shared_data.sh)/exemplars/plant/plant.splat"
mkdir -p build-asan/test_bundles
build/bin/excellgen bake "$plant" --out build-asan/test_bundles/tiny_scaled.exgb --preset tiny --threads 2 --metres-per-unit 0.4 >/dev/null
EXG_TEST_TINY_SCALED_BUNDLE="$root/build-asan/test_bundles/tiny_scaled.exgb" \
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure
stage "ASan tests"
echo "== tests (ThreadSanitizer) =="
# The bundles its tests generate from, baked by the Release tool (bakes are
# bit-identical across builds; a TSan bake would take minutes).
tsan_bundles=build-tsan/test_bundles
mkdir -p "$tsan_bundles"
build/bin/excellgen bake "$plant" --out "$tsan_bundles/tiny.exgb" --preset tiny --threads 2 >/dev/null
build/bin/excellgen bake "$plant" --out "$tsan_bundles/untrained.exgb" --iterations 0 >/dev/null
EXG_TEST_TINY_BUNDLE="$root/$tsan_bundles/tiny.exgb" EXG_TEST_UNTRAINED_BUNDLE="$root/$tsan_bundles/untrained.exgb" \
  ctest --test-dir build-tsan --output-on-failure
stage "ThreadSanitizer tests"
bash tests/determinism/check.sh
stage "determinism"
if ((fuzz)); then
  echo "== fuzzing (${EXG_FUZZ_SECONDS:-20} s per target) =="
  bash tests/fuzz/run.sh "${EXG_FUZZ_SECONDS:-20}"
  stage "fuzzing"
else
  echo "== fuzzing skipped (EXG_SKIP_FUZZ=1) =="
fi
