#!/usr/bin/env bash
# Digests of what the tools write, for refactors that must leave outputs alone:
# a small bake of the shared plant (bundle bytes), fast and exact generations
# (PLY bytes), CPU and Vulkan renders, a selection preview, eval's figures and
# the sample level's screenshot. Run it before and after a change and diff:
#   tests/determinism/output_digests.sh build /tmp/before > before.txt
#   ... change, rebuild ...
#   tests/determinism/output_digests.sh build /tmp/after > after.txt && diff before.txt after.txt
# About 2 minutes on 2 cores. Timings are filtered out of the text outputs.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:?usage: output_digests.sh BUILD_DIR SCRATCH_DIR}"
scratch="${2:?usage: output_digests.sh BUILD_DIR SCRATCH_DIR}"
data="$(bash "$root/sdk/scripts/find_shared_data.sh")"
exg="$build/bin/excellgen"
export VK_DRIVER_FILES="${VK_DRIVER_FILES:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json}"
mkdir -p "$scratch"
rm -f "$scratch"/*
plant="$data/exemplars/plant/plant.splat"

digest() { printf '%-28s %s\n' "$1" "$(sha256sum < "$2" | cut -c1-64)"; }
# Text outputs without the figures that vary from run to run (times, rates, paths).
figures() { grep -v -E '(_ms|ms\b| s\b|/s\b|seconds|rate|wrote|elapsed|time|left)' | sed "s#$scratch#SCRATCH#g"; }

"$exg" bake "$plant" --out "$scratch/plant.exgb" --selection "$root/sdk/selections/plant_foliage.json" \
  --preset tiny --iterations 30 --threads 2 >/dev/null
digest bundle "$scratch/plant.exgb"
for mode in fast exact; do
  "$exg" generate "$scratch/plant.exgb" --volume exemplar --seed 3 --$mode --threads 2 \
    --out "$scratch/gen_$mode.ply" >/dev/null
  digest "generate --$mode" "$scratch/gen_$mode.ply"
done
"$exg" render "$scratch/gen_fast.ply" --view 0 --width 320 --height 240 --out "$scratch/cpu.png" >/dev/null
digest "render cpu" "$scratch/cpu.png"
if "$exg" render "$scratch/gen_fast.ply" --view 0 --width 320 --height 240 --backend vulkan \
     --out "$scratch/vk.png" >/dev/null 2>&1; then
  digest "render vulkan" "$scratch/vk.png"
fi
"$exg" select "$plant" --selection "$root/sdk/selections/plant_foliage.json" --threads 2 \
  --preview "$scratch/preview.png" --out "$scratch/selection.ply" >/dev/null
digest "select preview" "$scratch/preview.png"
digest "select ply" "$scratch/selection.ply"
echo "eval --fast --seeds 1,2:"
"$exg" eval "$scratch/plant.exgb" --volume exemplar --seeds 1,2 --fast --threads 2 2>&1 | figures
if [[ -x "$build/bin/sample_host" ]]; then
  "$build/bin/make_sample_level" --terrain "$data/meshes/terrain.glb" --bundle plant.exgb \
    --out "$scratch/level.gltf" >/dev/null
  "$build/bin/sample_host" --level "$scratch/level.gltf" --screenshot "$scratch/level.png" \
    --width 320 --height 240 | figures
  digest "sample level screenshot" "$scratch/level.png"
fi
