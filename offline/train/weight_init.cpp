#include "train/weight_init.h"

#include <cmath>

#include "core/random.h"

namespace exg::gca {

void initialize_weights(Weights& w, uint64_t seed) {
  for (size_t t = 0; t < w.tensors.size(); ++t) {
    const TensorInfo& info = w.tensors[t];
    float* d = w.data.data() + info.offset;
    const std::string& n = info.name;
    const bool is_w = n.size() > 2 && n.compare(n.size() - 2, 2, ".w") == 0;
    const bool gamma = n.find(".gamma") != std::string::npos;
    const bool zero_start = n.find(".conv2.w") != std::string::npos;
    for (size_t i = 0; i < info.size; ++i) {
      if (gamma) {
        d[i] = 1.0f;
      } else if (is_w && !zero_start) {
        const float fan_in = static_cast<float>(info.shape[0] * info.shape[1]);
        const float bound = std::sqrt(6.0f / fan_in) * (n == "head.out.w" ? 0.1f : 1.0f);
        const uint64_t r = splitmix64(seed ^ splitmix64(t * 0x10000000ull + i));
        const float u = static_cast<float>(r >> 40) / static_cast<float>(1ull << 24);  // [0, 1)
        d[i] = (2.0f * u - 1.0f) * bound;
      } else {
        d[i] = 0.0f;
      }
    }
  }
  // Start with a low occupancy prior: most candidates are empty.
  if (const TensorInfo* b = w.find("head.out.b")) w.data[b->offset] = -2.0f;
}
}  // namespace exg::gca
