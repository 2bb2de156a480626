// The share of pale pixels in a picture: low saturation and bright, among the
// pixels that are not background. Whites and greys (a pot, a wall, stray
// highlights) among foliage show up here, which is how a selection leak or a
// generation that copies the wrong part of an exemplar is seen in renders.
#pragma once

#include <cstddef>
#include <cstdint>

namespace exg {

struct PaleThresholds {
  float max_saturation = 0.2f;  // HSV saturation (max - min) / max
  float min_value = 0.55f;      // HSV value = max channel
  float min_foreground = 0.06f; // pixels with value at most this are background
};

struct PaleShare {
  size_t foreground = 0;  // pixels brighter than min_foreground
  size_t pale = 0;        // of those, saturation < max and value > min
  double share() const { return foreground ? static_cast<double>(pale) / static_cast<double>(foreground) : 0.0; }
};

// rgb: pixels x 3 bytes.
PaleShare pale_pixels(const uint8_t* rgb, size_t pixels, const PaleThresholds& t = {});

}  // namespace exg
