#include "eval/structure.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "core/random.h"

namespace exg {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// 1-D squared distance transform of f (n samples, stride apart) in place: the
// lower envelope of parabolas (Felzenszwalb and Huttenlocher).
void edt_1d(double* f, size_t n, size_t stride, std::vector<double>& d, std::vector<int>& v, std::vector<double>& z) {
  d.resize(n);
  v.resize(n);
  z.resize(n + 1);
  int k = -1;
  for (size_t q = 0; q < n; ++q) {
    const double fq = f[q * stride];
    if (fq == kInf) continue;
    const double qd = static_cast<double>(q);
    while (k >= 0) {
      const double p = v[static_cast<size_t>(k)];
      const double s = ((fq + qd * qd) - (f[static_cast<size_t>(p) * stride] + p * p)) / (2 * qd - 2 * p);
      if (s > z[static_cast<size_t>(k)]) {
        ++k;
        v[static_cast<size_t>(k)] = static_cast<int>(q);
        z[static_cast<size_t>(k)] = s;
        z[static_cast<size_t>(k) + 1] = kInf;
        break;
      }
      --k;
    }
    if (k < 0) {
      k = 0;
      v[0] = static_cast<int>(q);
      z[0] = -kInf;
      z[1] = kInf;
    }
  }
  if (k < 0) return;  // no sample: all stay infinite
  int j = 0;
  for (size_t q = 0; q < n; ++q) {
    const double qd = static_cast<double>(q);
    while (z[static_cast<size_t>(j) + 1] < qd) ++j;
    const double p = v[static_cast<size_t>(j)];
    d[q] = (qd - p) * (qd - p) + f[static_cast<size_t>(p) * stride];
  }
  for (size_t q = 0; q < n; ++q) f[q * stride] = d[q];
}

uint32_t coarse_key(uint32_t fine_key, uint32_t fine_r, uint32_t coarse_r) {
  uint32_t c[3];
  VoxelSet::coords_of(fine_key, fine_r, c);
  const uint32_t ratio = fine_r / coarse_r;
  return VoxelSet::key_of(c[0] / ratio, c[1] / ratio, c[2] / ratio, coarse_r);
}

// Per conditioning cell: the sum of the set's features and its voxel count.
std::map<uint32_t, std::pair<std::vector<double>, size_t>> cell_sums(const VoxelSet& s, uint32_t coarse_r) {
  std::map<uint32_t, std::pair<std::vector<double>, size_t>> cells;
  for (size_t i = 0; i < s.size(); ++i) {
    auto& cell = cells[coarse_key(s.keys[i], s.resolution, coarse_r)];
    cell.first.resize(8, 0.0);
    for (size_t k = 0; k < 8; ++k) cell.first[k] += s.features[8 * i + k];
    ++cell.second;
  }
  return cells;
}

double distance8(const double* a, const double* b) {
  double s = 0;
  for (int k = 0; k < 8; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(s);
}

}  // namespace

double chamfer(const VoxelSet& from, const VoxelSet& to) {
  if (from.size() == 0) return 0;
  if (to.size() == 0 || from.resolution != to.resolution || to.resolution == 0) return NAN;
  const size_t r = to.resolution;
  std::vector<double> f(r * r * r, kInf);
  for (uint32_t k : to.keys) f[k] = 0;
  std::vector<double> d, z;
  std::vector<int> v;
  for (size_t a = 0; a < r * r; ++a) edt_1d(&f[a * r], r, 1, d, v, z);  // along x
  for (size_t zc = 0; zc < r; ++zc)
    for (size_t x = 0; x < r; ++x) edt_1d(&f[zc * r * r + x], r, r, d, v, z);  // along y
  for (size_t a = 0; a < r * r; ++a) edt_1d(&f[a], r, r * r, d, v, z);  // along z
  double sum = 0;
  for (uint32_t k : from.keys) sum += std::sqrt(f[k]);
  return sum / static_cast<double>(from.size());
}

VoxelSet random_fill(const VoxelSet& conditioning, uint32_t fine_resolution, size_t count, uint64_t seed) {
  VoxelSet out;
  out.resolution = fine_resolution;
  if (conditioning.resolution == 0 || fine_resolution % conditioning.resolution != 0) return out;
  const uint32_t ratio = fine_resolution / conditioning.resolution;
  std::vector<uint32_t> cells;
  cells.reserve(conditioning.size() * ratio * ratio * ratio);
  for (uint32_t key : conditioning.keys) {
    uint32_t c[3];
    VoxelSet::coords_of(key, conditioning.resolution, c);
    for (uint32_t dz = 0; dz < ratio; ++dz)
      for (uint32_t dy = 0; dy < ratio; ++dy)
        for (uint32_t dx = 0; dx < ratio; ++dx)
          cells.push_back(VoxelSet::key_of(c[0] * ratio + dx, c[1] * ratio + dy, c[2] * ratio + dz, fine_resolution));
  }
  const size_t n = std::min(count, cells.size());
  for (size_t i = 0; i < n; ++i) {  // partial Fisher-Yates
    const size_t j = i + static_cast<size_t>(splitmix64(seed * kGoldenGamma + i) % (cells.size() - i));
    std::swap(cells[i], cells[j]);
  }
  cells.resize(n);
  std::sort(cells.begin(), cells.end());
  out.keys = std::move(cells);
  return out;
}

LayoutError layout_error(const VoxelSet& result, const VoxelSet& exemplar, const VoxelSet& conditioning) {
  LayoutError e;
  const uint32_t cr = conditioning.resolution;
  if (cr == 0 || exemplar.features.size() != 8 * exemplar.size() || result.features.size() != 8 * result.size())
    return e;
  const auto ex = cell_sums(exemplar, cr), res = cell_sums(result, cr);
  std::vector<std::vector<double>> ex_mean, res_mean;
  for (uint32_t key : conditioning.keys) {
    const auto it = ex.find(key);
    if (it == ex.end()) continue;
    std::vector<double> m(8, 0.0), g(8, 0.0);
    for (size_t k = 0; k < 8; ++k) m[k] = it->second.first[k] / static_cast<double>(it->second.second);
    const auto jt = res.find(key);
    if (jt != res.end())
      for (size_t k = 0; k < 8; ++k) g[k] = jt->second.first[k] / static_cast<double>(jt->second.second);
    ex_mean.push_back(std::move(m));
    res_mean.push_back(std::move(g));
  }
  const size_t n = ex_mean.size();
  if (n == 0) return e;
  for (size_t c = 0; c < n; ++c) e.result += distance8(ex_mean[c].data(), res_mean[c].data());
  e.result /= static_cast<double>(n);
  constexpr int kShuffles = 8;
  std::vector<size_t> perm(n);
  for (int s = 1; s <= kShuffles; ++s) {
    for (size_t c = 0; c < n; ++c) perm[c] = c;
    for (size_t i = n - 1; i > 0; --i)
      std::swap(perm[i], perm[static_cast<size_t>(splitmix64(static_cast<uint64_t>(s) * kGoldenGamma + i) % (i + 1))]);
    double sum = 0;
    for (size_t c = 0; c < n; ++c) sum += distance8(ex_mean[c].data(), ex_mean[perm[c]].data());
    e.shuffled += sum / static_cast<double>(n) / kShuffles;
  }
  return e;
}

double height_profile_tv(const VoxelSet& exemplar, const std::vector<uint32_t>& source, uint32_t bands) {
  if (exemplar.size() == 0 || bands == 0 || source.empty()) return NAN;
  std::vector<double> p(bands, 0.0), q(bands, 0.0);
  auto band = [&](uint32_t key) {
    uint32_t c[3];
    VoxelSet::coords_of(key, exemplar.resolution, c);
    return static_cast<size_t>(static_cast<uint64_t>(c[1]) * bands / exemplar.resolution);
  };
  for (uint32_t k : exemplar.keys) p[band(k)] += 1.0 / static_cast<double>(exemplar.size());
  for (uint32_t s : source) {
    if (s >= exemplar.size()) return NAN;
    q[band(exemplar.keys[s])] += 1.0 / static_cast<double>(source.size());
  }
  double tv = 0;
  for (uint32_t b = 0; b < bands; ++b) tv += std::fabs(p[b] - q[b]);
  return 0.5 * tv;
}

SourceUse source_use(const VoxelSet& exemplar, const std::vector<uint32_t>& source) {
  SourceUse o;
  const int r = static_cast<int>(exemplar.resolution);
  if (exemplar.size() == 0 || r == 0) return o;
  std::vector<uint8_t> dense(static_cast<size_t>(r) * r * r, 0);
  for (uint32_t k : exemplar.keys) dense[k] = 1;
  std::vector<double> count(exemplar.size(), 0.0);
  for (size_t i = 0; i < exemplar.size(); ++i) {
    uint32_t c[3];
    VoxelSet::coords_of(exemplar.keys[i], exemplar.resolution, c);
    for (int dz = -2; dz <= 2; ++dz)
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const int x = static_cast<int>(c[0]) + dx, y = static_cast<int>(c[1]) + dy, z = static_cast<int>(c[2]) + dz;
          if (x >= 0 && y >= 0 && z >= 0 && x < r && y < r && z < r)
            count[i] += dense[static_cast<size_t>(x + r * (y + r * z))];
        }
    o.exemplar += count[i] / static_cast<double>(exemplar.size());
  }
  std::vector<uint32_t> uses(exemplar.size(), 0);
  for (uint32_t s : source)
    if (s < exemplar.size()) o.sources += count[s] / static_cast<double>(source.size()), ++uses[s];
  if (source.empty()) return o;
  size_t distinct = 0;
  for (uint32_t u : uses) distinct += u > 0;
  o.distinct_share = static_cast<double>(distinct) / static_cast<double>(exemplar.size());
  std::sort(uses.rbegin(), uses.rend());
  const size_t top = std::max<size_t>(1, exemplar.size() / 20);
  size_t supplied = 0;
  for (size_t i = 0; i < top; ++i) supplied += uses[i];
  o.top5_share = static_cast<double>(supplied) / static_cast<double>(source.size());
  return o;
}

}  // namespace exg
