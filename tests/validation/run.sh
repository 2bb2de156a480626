#!/usr/bin/env bash
# The Vulkan tests (renderer, C API, CLI, sample host) again with the Khronos
# validation layer: any validation message fails, the child processes' too
# (tests/support/run_cli.h passes theirs on). Skips, with a line saying so,
# where the layer is not installed.
#   tests/validation/run.sh path/to/exg_tests
set -euo pipefail
if [[ $# != 1 || ! -x $1 ]]; then
  echo "usage: tests/validation/run.sh path/to/exg_tests (got: ${1:-nothing}, not an executable)" >&2
  exit 2
fi
tests="$1"
layer_json=""
for dir in /usr/share/vulkan/explicit_layer.d /usr/local/share/vulkan/explicit_layer.d /etc/vulkan/explicit_layer.d; do
  [[ -f "$dir/VkLayer_khronos_validation.json" ]] && layer_json="$dir/VkLayer_khronos_validation.json"
done
if [[ -z "$layer_json" ]]; then
  echo "skipped: VK_LAYER_KHRONOS_validation is not installed (Debian: vulkan-validationlayers)"
  exit 0
fi
export VK_DRIVER_FILES="${VK_DRIVER_FILES:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json}"
export VK_INSTANCE_LAYERS=VK_LAYER_KHRONOS_validation
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
status=0
"$tests" -tc="vulkan*,cli: render --backend*,sample host*" >"$log" 2>&1 || status=$?
# The layer must really have been there: a test run that loaded no layer proves nothing.
loader_log=$(VK_LOADER_DEBUG=layer "$tests" -tc="vulkan: single Gaussian*" 2>&1 || true)
if [[ $loader_log != *'Insert instance layer "VK_LAYER_KHRONOS_validation"'* ]]; then
  echo "validation layer $layer_json did not load"
  exit 1
fi
messages=$(grep -c -E "Validation (Error|Warning)|VUID-" "$log" || true)
tail -n 3 "$log"
if [[ $status != 0 || $messages != 0 ]]; then
  grep -E "Validation (Error|Warning)|VUID-|FAILED|ERROR" "$log" | head -n 20
  echo "validation run: exit $status, $messages validation messages"
  exit 1
fi
echo "validation run: clean ($layer_json)"
