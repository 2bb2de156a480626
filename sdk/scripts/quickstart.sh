#!/usr/bin/env bash
# The main job: set up, then render the shared plant capture to a PNG and print
# its path. (Later stages extend this to bake -> generate -> render.)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
bash sdk/scripts/setup.sh
plant="$root/../shared/data/exemplars/plant/plant.splat"
mkdir -p out
./build/bin/excellgen info "$plant"
./build/bin/excellgen render "$plant" --out out/plant_front.png --width 1280 --height 720 --view 0
echo "picture: $root/out/plant_front.png"
