#include "image/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "image/png.h"

namespace exg {
namespace {

// 3x5 glyphs for "0123456789.e-", one row per 3-bit pattern (top to bottom).
const char kGlyphs[] = "0123456789.e-";
const uint8_t kFont[13][5] = {{7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
                              {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7},
                              {0, 0, 0, 0, 2}, {0, 7, 7, 4, 7}, {0, 0, 7, 0, 0}};

struct Canvas {
  int w, h;
  std::vector<uint8_t> px;
  void set(int x, int y, const std::array<uint8_t, 3>& c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    for (int k = 0; k < 3; ++k) px[(static_cast<size_t>(y) * w + x) * 3 + k] = c[static_cast<size_t>(k)];
  }
  void line(float x0, float y0, float x1, float y1, const std::array<uint8_t, 3>& c) {
    const int steps = static_cast<int>(std::max(std::fabs(x1 - x0), std::fabs(y1 - y0))) + 1;
    for (int i = 0; i <= steps; ++i) {
      const float t = static_cast<float>(i) / static_cast<float>(steps);
      set(static_cast<int>(std::lround(x0 + t * (x1 - x0))), static_cast<int>(std::lround(y0 + t * (y1 - y0))), c);
    }
  }
  void text(int x, int y, const std::string& s, int scale) {
    for (char ch : s) {
      const char* g = std::strchr(kGlyphs, ch);
      if (g && *g) {
        const uint8_t* rows = kFont[g - kGlyphs];
        for (int r = 0; r < 5; ++r)
          for (int c = 0; c < 3; ++c)
            if (rows[r] & (4 >> c))
              for (int dy = 0; dy < scale; ++dy)
                for (int dx = 0; dx < scale; ++dx) set(x + c * scale + dx, y + r * scale + dy, {40, 40, 40});
      }
      x += 4 * scale;
    }
  }
};

std::vector<float> smooth(const std::vector<float>& v, uint32_t window) {
  std::vector<float> out(v.size());
  double sum = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    sum += v[i];
    if (i >= window) sum -= v[i - window];
    out[i] = static_cast<float>(sum / static_cast<double>(std::min<size_t>(i + 1, window)));
  }
  return out;
}

}  // namespace

Status write_line_plot(const std::string& path, const std::vector<PlotSeries>& series, int width, int height) {
  if (width < 64 || height < 64) return Status(StatusCode::invalid_argument, "plot is too small");
  Canvas cv{width, height, std::vector<uint8_t>(static_cast<size_t>(width) * height * 3, 255)};
  float lo = INFINITY, hi = -INFINITY;
  size_t n = 1;
  std::vector<std::vector<float>> sm;
  for (const PlotSeries& s : series) {
    sm.push_back(smooth(s.values, std::max(1u, s.smooth)));
    n = std::max(n, s.values.size());
    for (float v : sm.back())
      if (v > 0 && std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  if (!(lo < hi)) lo = 1e-3f, hi = 1;
  const float llo = std::floor(std::log10(lo)), lhi = std::ceil(std::log10(hi));
  const int left = 48, right = width - 12, top = 12, bottom = height - 28;
  const float fbottom = static_cast<float>(bottom), span = static_cast<float>(bottom - top);
  float xlo = 0, xhi = static_cast<float>(std::max<size_t>(1, n - 1));
  bool have_xs = false;
  for (const PlotSeries& s : series)
    if (!s.xs.empty()) {
      if (!have_xs) xlo = INFINITY, xhi = -INFINITY;
      have_xs = true;
      for (float x : s.xs) xlo = std::min(xlo, x), xhi = std::max(xhi, x);
    }
  if (!(xlo < xhi)) xhi = xlo + 1;
  auto Xv = [&](float x) { return static_cast<float>(left) + static_cast<float>(right - left) * (x - xlo) / (xhi - xlo); };
  auto X = [&](size_t s, size_t i) {
    return Xv(series[s].xs.size() == series[s].values.size() ? series[s].xs[i] : static_cast<float>(i));
  };
  auto Y = [&](float v) { return fbottom - span * (std::log10(std::max(v, lo)) - llo) / std::max(1e-6f, lhi - llo); };
  // Decade grid lines with labels, iteration ticks at the ends.
  for (float d = llo; d <= lhi; d += 1) {
    const float y = fbottom - span * (d - llo) / std::max(1e-6f, lhi - llo);
    cv.line(static_cast<float>(left), y, static_cast<float>(right), y, {220, 220, 220});
    char buf[16];
    std::snprintf(buf, sizeof buf, "1e%d", static_cast<int>(d));
    cv.text(4, static_cast<int>(y) - 5, buf, 2);
  }
  cv.line(static_cast<float>(left), static_cast<float>(top), static_cast<float>(left), static_cast<float>(bottom), {80, 80, 80});
  cv.line(static_cast<float>(left), static_cast<float>(bottom), static_cast<float>(right), static_cast<float>(bottom), {80, 80, 80});
  const std::string lo_label = have_xs ? std::to_string(static_cast<long>(xlo)) : "0";
  const std::string hi_label = have_xs ? std::to_string(static_cast<long>(xhi)) : std::to_string(n);
  cv.text(left, bottom + 8, lo_label, 2);
  cv.text(right - 4 * 2 * static_cast<int>(hi_label.size()), bottom + 8, hi_label, 2);
  for (size_t s = 0; s < series.size(); ++s)
    for (size_t i = 1; i < sm[s].size(); ++i)
      cv.line(X(s, i - 1), Y(sm[s][i - 1]), X(s, i), Y(sm[s][i]), series[s].color);
  return write_png(path, width, height, 3, cv.px.data());
}

}  // namespace exg
