# Turns SPIR-V binaries into a C++ source of uint32 arrays (run with cmake -P):
#   -DOUT=file.cpp -DINPUTS="a.spv|b.spv" ; array names are exg_spirv_<file stem>.
file(WRITE ${OUT}.tmp "// Generated from shaders/*.{comp,vert,frag} by glslangValidator; do not edit.\n#include <cstddef>\n#include <cstdint>\nnamespace exg::shader {\n")
string(REPLACE "|" ";" INPUTS "${INPUTS}")
foreach(spv ${INPUTS})
  get_filename_component(stem ${spv} NAME_WE)
  get_filename_component(ext ${spv} LAST_EXT)
  file(READ ${spv} hex HEX)
  # Little-endian bytes -> 32-bit words.
  string(REGEX REPLACE "([0-9a-f][0-9a-f])([0-9a-f][0-9a-f])([0-9a-f][0-9a-f])([0-9a-f][0-9a-f])" "0x\\4\\3\\2\\1u," words "${hex}")
  string(REGEX REPLACE "(([^,]*,){8})" "\\1\n" words "${words}")
  file(APPEND ${OUT}.tmp "extern const uint32_t ${stem}[] = {\n${words}};\nextern const size_t ${stem}_size = sizeof(${stem});\n")
endforeach()
file(APPEND ${OUT}.tmp "}  // namespace exg::shader\n")
file(RENAME ${OUT}.tmp ${OUT})
