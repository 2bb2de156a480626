#!/usr/bin/env bash
# Installs a build tree into a scratch prefix and builds hosts against the
# installed package only: with find_package(excellgen CONFIG) (C99 and C++,
# static, shared where built, the headless host where Vulkan is), once more
# with pkg-config, and the public header alone as C99 and C11 with warnings as
# errors. Every host then generates from BUNDLE.
#   tests/consumer/run.sh BUILD_DIR BUNDLE.exgb
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$(cd "${1:?usage: run.sh BUILD_DIR BUNDLE}" && pwd)"
bundle="${2:?usage: run.sh BUILD_DIR BUNDLE}"
work="$(mktemp -d /tmp/exg_consumer.XXXXXX)"
trap 'rm -rf "$work"' EXIT
export VK_DRIVER_FILES="${VK_DRIVER_FILES:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json}"

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
echo "consumer: installed $(find "$work/prefix" -type f | wc -l) files into the prefix:"
(cd "$work/prefix" && find . -type f | sort | sed 's/^/  /')
# The hosts' sources are copied out, so no path of theirs leads back into the tree.
mkdir -p "$work/src"
cp "$root/tests/consumer/CMakeLists.txt" "$root/tests/consumer/consumer.c" "$root/tests/consumer/consumer.cpp" "$work/src/"

cmake -S "$work/src" -B "$work/cmake" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_EXPORT_COMPILE_COMMANDS=ON > "$work/configure.log"
cmake --build "$work/cmake" -j"$(nproc)" > "$work/build.log" || { cat "$work/build.log"; exit 1; }
if grep -q "$root" "$work/cmake/compile_commands.json"; then
  echo "consumer: the consumer build reaches into the source tree:"; grep "$root" "$work/cmake/compile_commands.json"; exit 1
fi
"$work/cmake/consumer_c" "$bundle"
"$work/cmake/consumer_cpp" "$bundle"
if [[ -x "$work/cmake/consumer_c_shared" ]]; then
  "$work/cmake/consumer_c_shared" "$bundle" | sed 's/(C)/(C, shared library)/'
  lib="$(ls "$work"/prefix/lib*/libexcellgen.so.* 2>/dev/null | head -1)"
  if nm -D --defined-only "$lib" | awk '{print $3}' | grep -v '^exg_' | grep -q .; then
    echo "consumer: $lib exports symbols beyond the C API:"; nm -D --defined-only "$lib" | grep -v ' exg_' | head; exit 1
  fi
  echo "consumer: $(basename "$lib") (SONAME $(objdump -p "$lib" | awk '/SONAME/ {print $2}')) exports $(nm -D --defined-only "$lib" | grep -c ' exg_') exg_ symbols and nothing else"
fi

# pkg-config: the shared library where installed (-lexcellgen finds it first),
# else the static one (--static brings the C++ runtime along).
export PKG_CONFIG_PATH="$(dirname "$(find "$work/prefix" -name excellgen.pc)")"
libdir="$(pkg-config --variable=libdir excellgen)"
if ls "$libdir"/libexcellgen.so > /dev/null 2>&1; then
  libs="$(pkg-config --libs excellgen) -Wl,-rpath,$libdir" kind="shared"
else
  libs="$(pkg-config --static --libs excellgen)" kind="static"
fi
cc -std=c99 -Wall -Wextra -pedantic -Werror "$work/src/consumer.c" -o "$work/consumer_pc" $(pkg-config --cflags excellgen) $libs
"$work/consumer_pc" "$bundle" | sed "s/(C)/(C, pkg-config, $kind)/"
for std in c99 c11; do
  echo '#include <excellgen/excellgen.h>
int main(void) { return exg_library_api_version() == EXG_API_VERSION ? 0 : 1; }' > "$work/header_$std.c"
  cc -std=$std -Wall -Wextra -pedantic -Werror -c "$work/header_$std.c" -o "$work/header_$std.o" $(pkg-config --cflags excellgen)
done
echo "consumer: excellgen.h compiles as C99 and C11 with -Wall -Wextra -pedantic -Werror; pkg-config version $(pkg-config --modversion excellgen)"
