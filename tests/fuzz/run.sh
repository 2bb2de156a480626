#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each for a bounded
# time on a seed corpus made from the shared plant; any finding exits non-zero.
#   tests/fuzz/run.sh [SECONDS_PER_TARGET [TARGET...]]   (default 30 s, every target)
# TARGET is ply, compressed_ply, splat, spz, gltf, sog, bundle, conditioning, c_api or level.
# Corpora grow in build-fuzz/corpus/<target>/ (the inputs of past findings in
# tests/fuzz/regressions/<target>/ are replayed first); findings are written to
# build-fuzz/findings/<target>/ (reproduce: EXG_FUZZ_BUNDLE=build-fuzz/seeds/bundle/plant400.exgb
# build-fuzz/bin/fuzz_<target> FILE; only fuzz_c_api needs the variable).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
data="$(bash "$root/sdk/scripts/find_shared_data.sh")"  # the shared data (override: EXG_SHARED_DATA)
cd "$root"
seconds="${1:-30}"
shift || true
targets=("$@")
((${#targets[@]})) || targets=(ply compressed_ply splat spz gltf sog bundle conditioning c_api level)
plant="$data/exemplars/plant/plant.splat"
dicts="$root/tests/fuzz"
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DEXG_FUZZ=ON -DEXG_BUILD_TESTS=OFF -DEXG_WITH_VULKAN=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build-fuzz -j"$(nproc)"
exg=build-fuzz/bin/excellgen

seeds=build-fuzz/seeds
rm -rf "$seeds" && mkdir -p "$seeds"/{ply,compressed_ply,splat,spz,gltf,sog,bundle,conditioning,c_api,level}
cp tests/fuzz/seeds_level/* "$seeds/level/"
cp tests/fuzz/seeds_sog/*.sog "$seeds/sog/"  # splat-transform's (tests/fuzz/seeds_sog/README.md)
head -c $((32 * 400)) "$plant" > "$seeds/splat/plant400.splat"
head -c $((32 * 3)) "$plant" > "$seeds/splat/plant3.splat"
$exg convert "$seeds/splat/plant3.splat" --out "$seeds/ply/plant3.ply" >/dev/null
$exg convert "$seeds/splat/plant400.splat" --out "$seeds/ply/plant400.compressed.ply" >/dev/null
$exg convert "$seeds/splat/plant3.splat" --out "$seeds/spz/plant3_v3.spz" >/dev/null
$exg convert "$seeds/splat/plant3.splat" --out "$seeds/spz/plant3_v4.spz" --spz-version 4 >/dev/null
$exg convert "$seeds/splat/plant3.splat" --out "$seeds/gltf/plant3.glb" >/dev/null
$exg bake "$seeds/splat/plant400.splat" --out "$seeds/bundle/plant400.exgb" --iterations 0 \
  --finest 16 --fine 8 --coarse 4 --clusters 3 >/dev/null
ascii_header='ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\nproperty float scale_0\nproperty float scale_1\nproperty float scale_2\nproperty float rot_0\nproperty float rot_1\nproperty float rot_2\nproperty float rot_3\nproperty float opacity\nproperty float f_dc_0\nproperty float f_dc_1\nproperty float f_dc_2\n%b'
printf "$ascii_header" 1 'end_header\n0 0 0 -4 -4 -4 1 0 0 0 0.5 0.1 0.2 0.3\n' > "$seeds/ply/ascii.ply"
# SH degree 1 (9 f_rest values), so the compressed seed carries the SH bytes.
sh_props="$(for i in 0 1 2 3 4 5 6 7 8; do printf 'property float f_rest_%d\\n' "$i"; done)"
printf "$ascii_header" 2 "${sh_props}end_header\n0 0 0 -4 -4 -4 1 0 0 0 0.5 0.1 0.2 0.3 .1 .2 .3 .4 .5 .6 .7 .8 .9\n1 2 3 -3 -4 -5 0 1 0 0 -1 0.3 0.2 0.1 -.1 -.2 -.3 -.4 -.5 -.6 -.7 -.8 -.9\n" \
  > "$seeds/ply/ascii_sh1.ply"
$exg convert "$seeds/ply/ascii_sh1.ply" --out "$seeds/compressed_ply/sh1.compressed.ply" >/dev/null
$exg convert "$seeds/ply/ascii_sh1.ply" --out "$seeds/gltf/sh1.glb" >/dev/null
$exg convert "$seeds/splat/plant3.splat" --out "$seeds/compressed_ply/plant3.compressed.ply" >/dev/null
cp "$seeds/ply/plant400.compressed.ply" "$seeds/compressed_ply/"
for w in 0 1 2 3 4; do head -c 200 /dev/urandom > "$seeds/conditioning/r$w"; done
# fuzz_c_api: byte 0 picks the entry point, byte 1 the NULL/raw-index mode (see fuzz_c_api.cpp).
for w in 0 1 2 3 5; do
  { printf "\\x$w\\x00\\x10"; head -c 400 /dev/zero | tr '\0' '\001'; } > "$seeds/c_api/small$w"
  { printf "\\x$w"; head -c 400 /dev/urandom; } > "$seeds/c_api/r$w"
done
{ printf '\x01\x01'; printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x3f\x00\x00\x00\x3f\x00\x00\x00\x3f'; } \
  > "$seeds/c_api/box"
{ printf '\x04\x00\x00'; cat "$seeds/bundle/plant400.exgb"; } > "$seeds/c_api/bundle"
{ printf '\x04\x00\x01'; cat "$seeds/bundle/plant400.exgb"; } > "$seeds/c_api/bundle_copy"
export EXG_FUZZ_BUNDLE="$root/$seeds/bundle/plant400.exgb"

dict_of() {
  case "$1" in
    ply | compressed_ply) echo "-dict=$dicts/ply.dict" ;;
    spz) echo "-dict=$dicts/spz.dict" ;;
    bundle | c_api) echo "-dict=$dicts/bundle.dict" ;;
    level | gltf) echo "-dict=$dicts/level.dict" ;;
  esac
}

status=0
for target in "${targets[@]}"; do
  corpus="build-fuzz/corpus/$target" findings="build-fuzz/findings/$target" log="build-fuzz/fuzz_$target.log"
  mkdir -p "$corpus" "$findings"
  echo "== fuzz_$target for ${seconds}s"
  # Inputs earlier findings were (tests/fuzz/regressions/<target>/) run first, under clang's sanitizers.
  regressions=()
  [[ -d tests/fuzz/regressions/$target ]] && regressions=("tests/fuzz/regressions/$target")
  # shellcheck disable=SC2046
  if ! "build-fuzz/bin/fuzz_$target" "$corpus" "$seeds/$target" "${regressions[@]}" $(dict_of "$target") -max_total_time="$seconds" \
       -timeout=20 -rss_limit_mb=4096 -artifact_prefix="$findings/" -print_final_stats=1 2>"$log"; then
    echo "fuzz_$target: FINDING (see $log and $findings/)"
    grep -A25 -E "^==[0-9]+==ERROR|runtime error|deadly signal|timeout after|out-of-memory" "$log" | head -60 || tail -40 "$log"
    status=1
  fi
  grep -E "stat::number_of_executed_units|stat::average_exec_per_sec" "$log" || true
  grep -E "cov: " "$log" | tail -1 || true
done
exit $status
