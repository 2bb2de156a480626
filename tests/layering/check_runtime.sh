#!/usr/bin/env bash
# What a game links holds only what ships: the runtime's static library defines
# no symbol of the reference/tools library (CPU reference rasterizer, orbit
# views, SH evaluation, headless Vulkan host, diagnostics) nor of training
# (dropout, weight initialisation); and the bundle's generated FlatBuffers
# header is included only inside runtime/bundle/ (the format's one door: the
# reader's views and the writer in runtime/bundle/write).
#   check_runtime.sh SOURCE_DIR libexg_runtime.a libexg_reference.a [training objects...]
set -euo pipefail
src="$1" runtime="$2" reference="$3"
shift 3
fail=0
defined() { nm -C --defined-only "$@" 2>/dev/null | awk '$2 == "T" { $1 = ""; $2 = ""; sub(/^  /, ""); print }' | sort -u; }

runtime_syms="$(mktemp)"
trap 'rm -f "$runtime_syms"' EXIT
defined "$runtime" > "$runtime_syms"
[[ -s "$runtime_syms" ]] || { echo "layering: no symbols read from $runtime"; exit 1; }

# 1. Everything the tools library (and the training objects) define stays out of the runtime.
if shared="$(comm -12 "$runtime_syms" <(defined "$reference" "$@"))" && [[ -n "$shared" ]]; then
  echo "layering: the runtime defines symbols of the tools/training code:"; echo "$shared" | head -20; fail=1
fi
# 2. By name, in case one moved back wholesale.
if hits="$(grep -E 'render_reference|preprocess_scene|orbit_view|eval_sh_|VulkanHeadless|exg_headless_|dropout_forward|initialize_weights|fast_exact_gap' "$runtime_syms")"; then
  echo "layering: the runtime defines reference or training code:"; echo "$hits" | head -20; fail=1
fi
# 3. The generated bundle header only behind runtime/bundle/.
if includes="$(cd "$src" && grep -rln --include='*.cpp' --include='*.h' --include='*.inc' '#include "bundle_generated.h"' \
     runtime offline sample_host tests sdk | grep -v '^runtime/bundle/')"; then
  echo "layering: bundle_generated.h included outside runtime/bundle/:"; echo "$includes"; fail=1
fi
((fail == 0)) && echo "layering: runtime $(wc -l < "$runtime_syms") symbols, none of the tools or training; bundle schema behind runtime/bundle/"
exit "$fail"
