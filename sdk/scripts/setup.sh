#!/usr/bin/env bash
# One-time (and idempotent) setup: installs exactly the Debian packages the
# project builds with, then configures and builds into build/ (Release).
#   sdk/scripts/setup.sh              install + build Release into build/
#   sdk/scripts/setup.sh --sanitize   also build the ASan+UBSan Debug tree build-asan/
#   sdk/scripts/setup.sh --tsan       also build the ThreadSanitizer tree build-tsan/ (no sample host or benchmarks)
#   sdk/scripts/setup.sh --fuzz       also install clang and its libFuzzer runtime
#                                     (tests/fuzz/run.sh builds build-fuzz/); flags combine
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"

packages=(
  cmake g++ make pkg-config
  zlib1g-dev libzstd-dev   # SPZ (gzip, zstd) readers, SOG's ZIP
  libwebp-dev              # SOG textures
  libstb-dev               # PNG output
  libeigen3-dev            # baker: PCA
  libflatbuffers-dev flatbuffers-compiler  # bundle schema
  libtinygltf-dev nlohmann-json3-dev       # glTF meshes (eval volumes, sample levels)
  doctest-dev              # tests
  libvulkan-dev glslang-tools mesa-vulkan-drivers vulkan-validationlayers  # Vulkan renderer, lavapipe for tests
  libglfw3-dev xvfb xauth  # sample host (window, headless X for CI)
)
sanitize=0
tsan=0
for arg in "$@"; do
  case "$arg" in
    --sanitize) sanitize=1 ;;
    --tsan) tsan=1 ;;
    --fuzz) packages+=(clang libclang-rt-14-dev) ;;  # libFuzzer + sanitizer runtimes (a Recommends of clang)
    *) echo "setup: unknown option $arg (--sanitize, --tsan, --fuzz)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=()
  [[ $(id -u) -ne 0 ]] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# PlayCanvas's splat-transform, the outside oracle of the interop tests
# (tests/unit/test_interop.cpp), from the npm registry into build/npm (pinned).
splat_transform_version=2.7.1
if ! command -v npm > /dev/null; then
  echo "setup: installing nodejs npm"
  sudo_cmd=()
  [[ $(id -u) -ne 0 ]] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends nodejs npm
fi
if [[ "$(build/npm/node_modules/.bin/splat-transform --version 2>/dev/null)" != *"v$splat_transform_version"* ]]; then
  echo "setup: installing @playcanvas/splat-transform@$splat_transform_version (npm) into build/npm"
  mkdir -p build/npm
  npm install --prefix build/npm --no-audit --no-fund --loglevel=error \
    "@playcanvas/splat-transform@$splat_transform_version" > /dev/null
fi

jobs="$(nproc)"
data="$(bash sdk/scripts/find_shared_data.sh)"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DEXG_BUILD_SHARED=ON -DEXG_SHARED_DATA="$data" >/dev/null
cmake --build build -j"$jobs"
if ((sanitize)); then
  # No benchmarks in the sanitizer trees: nothing runs them there.
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DEXG_SANITIZE=ON -DEXG_BUILD_BENCH=OFF -DEXG_SHARED_DATA="$data" >/dev/null
  cmake --build build-asan -j"$jobs"
fi
if ((tsan)); then
  cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=Debug -DEXG_TSAN=ON -DEXG_BUILD_SAMPLE=OFF -DEXG_BUILD_BENCH=OFF \
    -DEXG_SHARED_DATA="$data" >/dev/null
  cmake --build build-tsan -j"$jobs"
fi
