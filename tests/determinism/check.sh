#!/usr/bin/env bash
# Determinism: one generation's output must be bit-identical (sha256 of the PLY)
# for 1, 2 and 4 threads and between the Release (build/) and the Debug
# ASan + UBSan (build-asan/) builds; the exact search once for 1 and 2 threads.
# The bundle is a small trained one (--preset tiny), baked once per run.
#   tests/determinism/check.sh        (after sdk/scripts/setup.sh --sanitize)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
release=build/bin/excellgen asan=build-asan/bin/excellgen
for exe in "$release" "$asan"; do
  [[ -x $exe ]] || { echo "determinism: $exe missing (run sdk/scripts/setup.sh --sanitize)"; exit 1; }
done
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
out=build/determinism
rm -rf "$out" && mkdir -p "$out"
bundle="$out/plant_tiny.exgb"
"$release" bake "$root/../shared/data/exemplars/plant/plant.splat" --out "$bundle" --preset tiny --threads 2 >/dev/null

declare -A hash
run() {  # NAME EXE SEARCH THREADS
  "$2" generate "$bundle" --volume exemplar --seed 3 --out "$out/$1.ply" --threads "$4" "--$3" >/dev/null
  hash[$1]="$(sha256sum "$out/$1.ply" | cut -d' ' -f1)"
  printf '  %-20s %s\n' "$1" "${hash[$1]}"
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
run release-fast-t1 "$release" fast 1
run release-fast-t2 "$release" fast 2
run release-fast-t4 "$release" fast 4
run asan-fast-t1 "$asan" fast 1
run asan-fast-t2 "$asan" fast 2
run release-exact-t1 "$release" exact 1
run release-exact-t2 "$release" exact 2
same "fast search over threads and builds" release-fast-t1 release-fast-t2 release-fast-t4 asan-fast-t1 asan-fast-t2
same "exact search over threads" release-exact-t1 release-exact-t2
((status == 0)) && echo "determinism: all equal"
exit $status
