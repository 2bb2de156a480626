// Line plots as PNG (loss curves): series drawn as polylines over a light grid,
// y on a log scale, with numeric tick labels drawn in a small built-in font.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/status.h"

namespace exg {

struct PlotSeries {
  std::vector<float> values;  // y per x = 1..n
  std::array<uint8_t, 3> color;
  uint32_t smooth = 1;        // moving-average window
  std::vector<float> xs;      // optional x per value (then the x axis spans their range, linear)
};

Status write_line_plot(const std::string& path, const std::vector<PlotSeries>& series, int width, int height);

}  // namespace exg
