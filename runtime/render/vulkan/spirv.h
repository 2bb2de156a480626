// SPIR-V of shaders/*.{comp,vert,frag}, embedded at build time (generated/spirv).
#pragma once

#include <cstddef>
#include <cstdint>

namespace exg::shader {
extern const uint32_t spv_splat_preprocess_comp[];
extern const size_t spv_splat_preprocess_comp_size;  // bytes
extern const uint32_t spv_splat_vert[];
extern const size_t spv_splat_vert_size;
extern const uint32_t spv_splat_frag[];
extern const size_t spv_splat_frag_size;
}  // namespace exg::shader
