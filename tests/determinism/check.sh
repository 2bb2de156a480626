#!/usr/bin/env bash
# Determinism: one generation's output must be bit-identical (sha256 of the PLY)
# for 1, 2 and 4 threads and between the Release (build/) and the Debug
# ASan + UBSan (build-asan/) builds; the exact search once for 1 and 2 threads
# (2 patch iterations: the exact search of the whole exemplar takes a minute a run).
# The bundle is a small trained one (--preset tiny), baked once per run.
#   tests/determinism/check.sh        (after sdk/scripts/setup.sh --sanitize)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
data="$(bash "$root/sdk/scripts/find_shared_data.sh")"  # the shared data (override: EXG_SHARED_DATA)
cd "$root"
release=build/bin/excellgen asan=build-asan/bin/excellgen
for exe in "$release" "$asan"; do
  [[ -x $exe ]] || { echo "determinism: $exe missing (run sdk/scripts/setup.sh --sanitize)"; exit 1; }
done
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
out=build/determinism
rm -rf "$out" && mkdir -p "$out"
bundle="$out/plant_tiny.exgb"
"$release" bake "$data/exemplars/plant/plant.splat" --out "$bundle" --preset tiny --threads 2 >/dev/null

declare -A hash
run() {  # NAME EXE THREADS GENERATE_OPTIONS...
  local name="$1" exe="$2" threads="$3"
  shift 3
  "$exe" generate "$bundle" --volume exemplar --seed 3 --out "$out/$name.ply" --threads "$threads" "$@" >/dev/null
  hash[$name]="$(sha256sum "$out/$name.ply" | cut -d' ' -f1)"
  printf '  %-20s %s\n' "$name" "${hash[$name]}"
}
status=0
same() {  # WHAT NAME...
  local what="$1" first="$2"
  shift 2
  for n in "$@"; do
    if [[ ${hash[$n]} != "${hash[$first]}" ]]; then
      echo "determinism: $what differs: $first vs $n"
      status=1
    fi
  done
}
echo "== determinism (sha256 of generate --seed 3 on a tiny bundle) =="
exact=(--exact --patch-iterations 2 --vote-iterations 1)
run release-fast-t1 "$release" 1 --fast
run release-fast-t2 "$release" 2 --fast
run release-fast-t4 "$release" 4 --fast
run asan-fast-t1 "$asan" 1 --fast
run asan-fast-t2 "$asan" 2 --fast
run release-exact-t1 "$release" 1 "${exact[@]}"
run release-exact-t2 "$release" 2 "${exact[@]}"
same "fast search over threads and builds" release-fast-t1 release-fast-t2 release-fast-t4 asan-fast-t1 asan-fast-t2
same "exact search over threads" release-exact-t1 release-exact-t2
((status == 0)) && echo "determinism: all equal"
exit $status
