#!/usr/bin/env bash
# Prints the shared data folder (exemplars/, meshes/): $EXG_SHARED_DATA when set,
# else ../shared/data next to the checkout, else next to the local repository
# this checkout was cloned from (a scratch clone of a working copy). When none
# holds the plant capture it prints the first default; callers then report the
# missing file by name.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
if [[ -n ${EXG_SHARED_DATA:-} ]]; then
  echo "$EXG_SHARED_DATA"
  exit 0
fi
origin="$(git -C "$root" config --get remote.origin.url 2>/dev/null || true)"
for base in "$root" "$origin"; do
  if [[ -n $base && -d $base && -f $base/../shared/data/exemplars/plant/plant.splat ]]; then
    (cd "$base/../shared/data" && pwd)
    exit 0
  fi
done
echo "$root/../shared/data"
