#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each for a bounded
# time on a seed corpus made from the shared plant; any finding exits non-zero.
#   tests/fuzz/run.sh [SECONDS_PER_TARGET]   (default 30)
# Findings are written to build-fuzz/findings/<target>/ (reproduce: build-fuzz/bin/<target> FILE).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
seconds="${1:-30}"
plant="$root/../shared/data/exemplars/plant/plant.splat"
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DEXG_FUZZ=ON -DEXG_BUILD_TESTS=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build-fuzz -j"$(nproc)"
exg=build-fuzz/bin/excellgen

seeds=build-fuzz/seeds
rm -rf "$seeds" && mkdir -p "$seeds"/{ply,splat,spz,bundle,conditioning}
head -c $((32 * 400)) "$plant" > "$seeds/splat/plant400.splat"
head -c $((32 * 3)) "$plant" > "$seeds/splat/plant3.splat"
$exg convert "$seeds/splat/plant3.splat" --out "$seeds/ply/plant3.ply" >/dev/null
$exg convert "$seeds/splat/plant400.splat" --out "$seeds/ply/plant400.compressed.ply" >/dev/null
$exg convert "$seeds/splat/plant3.splat" --out "$seeds/spz/plant3_v3.spz" >/dev/null
$exg convert "$seeds/splat/plant3.splat" --out "$seeds/spz/plant3_v4.spz" --spz-version 4 >/dev/null
$exg bake "$seeds/splat/plant400.splat" --out "$seeds/bundle/plant400.exgb" --iterations 0 \
  --finest 16 --fine 8 --coarse 4 --clusters 3 >/dev/null
printf 'ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty float scale_0\nproperty float scale_1\nproperty float scale_2\nproperty float rot_0\nproperty float rot_1\nproperty float rot_2\nproperty float rot_3\nproperty float opacity\nproperty float f_dc_0\nproperty float f_dc_1\nproperty float f_dc_2\nend_header\n0 0 0 -4 -4 -4 1 0 0 0 0.5 0.1 0.2 0.3\n' \
  > "$seeds/ply/ascii.ply"
for w in 0 1 2 3 4; do head -c 200 /dev/urandom > "$seeds/conditioning/r$w"; done

status=0
for target in ply splat spz bundle conditioning; do
  corpus="build-fuzz/corpus/$target" findings="build-fuzz/findings/$target"
  mkdir -p "$corpus" "$findings"
  echo "== fuzz_$target for ${seconds}s"
  if ! "build-fuzz/bin/fuzz_$target" "$corpus" "$seeds/$target" -max_total_time="$seconds" -rss_limit_mb=4096 \
       -artifact_prefix="$findings/" -print_final_stats=1 2>"build-fuzz/fuzz_$target.log"; then
    echo "fuzz_$target: FINDING (see build-fuzz/fuzz_$target.log and $findings/)"
    status=1
  fi
  grep -E "stat::number_of_executed_units|stat::average_exec_per_sec|cov: " "build-fuzz/fuzz_$target.log" | tail -3 || true
done
exit $status
