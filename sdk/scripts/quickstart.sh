#!/usr/bin/env bash
# The main job: set up, render the shared plant capture, bake it into a bundle
# (GCA training with the default preset: a few minutes on 2 cores), generate a
# new plant from the bundle, then load the sample level headless (its volumes
# generate at load time over the shared terrain) and write its screenshot.
# Prints the paths and the load timings.
#   EXG_PRESET=tiny sdk/scripts/quickstart.sh   for a fast smoke run (poor quality)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
data="$(bash "$root/sdk/scripts/find_shared_data.sh")"  # the shared data (override: EXG_SHARED_DATA)
cd "$root"
bash sdk/scripts/setup.sh
plant="$data/exemplars/plant/plant.splat"
credit='"Houseplant" 3DGS capture by Marcel Padilla (github.com/marcelpadilla/splats), CC-BY-4.0'
mkdir -p out
exg=./build/bin/excellgen
$exg info "$plant"
$exg render "$plant" --out out/plant_front.png --width 1280 --height 720 --view 0
# The plant's foliage (leaves and stems, no pot, no soil): the shipped selection
# file, previewed (clusters sheet, the selected Gaussians rendered) and exported.
selection=sdk/selections/plant_foliage.json
$exg select "$plant" --selection "$selection" --preview out/plant_clusters.png --sheet out/plant_cluster_sheet.png \
  --out out/plant_foliage_selection.ply
$exg render out/plant_foliage_selection.ply --out out/plant_foliage_selection.png --width 1280 --height 720 --view 0
# 0.4 m per capture unit: the capture is about 1 unit tall, a houseplant of its kind about 0.4 m.
$exg bake "$plant" --out out/plant.exgb --selection "$selection" --preset "${EXG_PRESET:-default}" \
  --credit "$credit" --licence "CC-BY-4.0" --quality --metres-per-unit 0.4
$exg info out/plant.exgb
$exg generate out/plant.exgb --volume exemplar --seed 1 --out out/plant_generated.ply --stats \
  --render out/plant_generated.png
$exg generate out/plant.exgb --volume exemplar --seed 2 --out out/plant_generated_seed2.ply
# The capture's foliage next to two seeds' results, the same view of each.
$exg render out/plant_foliage_selection.ply out/plant_generated.ply out/plant_generated_seed2.ply --view 0 \
  --width 640 --height 360 --out out/plant_vs_generated.png
$exg eval out/plant.exgb --volume exemplar --seeds 1,2 --fast
# Ground cover at the plant's own scale: a 10 cm band over 1 m x 1 m of the terrain, in seamless tiles.
$exg tiles out/plant.exgb --band "$data/meshes/terrain.glb,0.1,-1,3,0,4" --seed 1 --fast --out out/ground_cover.ply \
  --stats --seams
$exg render out/ground_cover.ply --view 0 --width 1280 --height 720 --out out/ground_cover.png
./build/bin/make_sample_level --terrain "$data/meshes/terrain.glb" --bundle plant.exgb \
  --out out/sample_level.gltf
export VK_DRIVER_FILES="${VK_DRIVER_FILES:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json}"
./build/bin/sample_host --level out/sample_level.gltf --screenshot out/sample_level.png --cache out/level_cache
# Close to the level's ground cover (streamed tiles at the plant's own scale, README "Sample host"),
# its volumes and most tiles from the first run's generation cache.
./build/bin/sample_host --level out/sample_level.gltf --screenshot out/sample_level_ground_cover.png \
  --camera 20,32,1.3 --stream-splats 1300000 --width 960 --height 540 --cache out/level_cache
echo "capture render:   $root/out/plant_front.png"
echo "cluster preview:  $root/out/plant_clusters.png, every cluster: $root/out/plant_cluster_sheet.png"
echo "foliage selected: $root/out/plant_foliage_selection.png ($root/out/plant_foliage_selection.ply, from $selection)"
echo "training curve:   $root/out/plant.exgb.loss.png"
echo "bundle:           $root/out/plant.exgb"
echo "generated plant:  $root/out/plant_generated.png ($root/out/plant_generated.ply)"
echo "capture vs two seeds: $root/out/plant_vs_generated.png"
echo "ground cover:     $root/out/ground_cover.png (out/ground_cover.ply, tiles at the plant's scale)"
echo "sample level:     $root/out/sample_level.png (load timings above: volume lines and load_ms)"
echo "its ground cover: $root/out/sample_level_ground_cover.png (tiles streamed around the view)"
