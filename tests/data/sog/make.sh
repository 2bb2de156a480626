#!/usr/bin/env bash
# Remakes the SOG test data with PlayCanvas's own tool (run once; the outputs are
# committed): two crops of the shared plant capture (CC-BY 4.0, see
# ../../../../shared/data/ATTRIBUTION.md and this folder's README.md), written by
# splat-transform as PLY (the reference) and as SOG, bundled (.sog) and unbundled
# (meta.json + WebP), the second crop with SH degree 3 added by add_sh3.py.
#   tests/data/sog/make.sh [PATH/TO/splat-transform]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$here/../../.."
st="${1:-$root/build/npm/node_modules/.bin/splat-transform}"
plant="$root/../shared/data/exemplars/plant/plant.ply"
cd "$here"
# splat-transform's boxes are in its engine axes (x and y negated from PLY's).
"$st" -q -w "$plant" -B -0.08,-0.5,-0.08,0.1,-0.2,0.06 plant_top.ply
"$st" -q -w -g cpu plant_top.ply plant_top.sog
"$st" -q -w "$plant" -B 0.0,-0.5,-0.15,0.15,-0.25,0.0 crop.tmp.ply
python3 add_sh3.py crop.tmp.ply plant_sh3.ply && rm crop.tmp.ply
rm -rf plant_sh3 && mkdir plant_sh3
"$st" -q -w -g cpu plant_sh3.ply plant_sh3/meta.json
ls -l plant_top.* plant_sh3.ply plant_sh3
