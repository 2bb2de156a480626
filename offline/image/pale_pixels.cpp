#include "image/pale_pixels.h"

#include <algorithm>

namespace exg {

PaleShare pale_pixels(const uint8_t* rgb, size_t pixels, const PaleThresholds& t) {
  PaleShare s;
  for (size_t i = 0; i < pixels; ++i) {
    const uint8_t* p = rgb + 3 * i;
    const float hi = static_cast<float>(std::max({p[0], p[1], p[2]})) / 255.0f;
    const float lo = static_cast<float>(std::min({p[0], p[1], p[2]})) / 255.0f;
    if (!(hi > t.min_foreground)) continue;
    ++s.foreground;
    if ((hi - lo) / hi < t.max_saturation && hi > t.min_value) ++s.pale;
  }
  return s;
}

}  // namespace exg
