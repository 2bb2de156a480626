#include "voxelize/features.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>


namespace exg {

void LinearBasis::project(const float* x, float* out) const {
  for (uint32_t r = 0; r < output_dim; ++r) {
    double s = 0;
    for (uint32_t c = 0; c < input_dim; ++c) s += static_cast<double>(basis[r * input_dim + c]) * (x[c] - mean[c]);
    out[r] = static_cast<float>(s);
  }
}

LinearBasis fit_pca(const std::vector<float>& data, uint32_t dim, uint32_t output_dim) {
  LinearBasis b;
  b.input_dim = dim;
  b.output_dim = output_dim;
  b.mean.assign(dim, 0.0f);
  b.basis.assign(static_cast<size_t>(dim) * output_dim, 0.0f);
  b.explained_variance.assign(output_dim, 0.0f);
  const size_t rows = dim ? data.size() / dim : 0;
  if (rows == 0) return b;
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(dim);
  for (size_t r = 0; r < rows; ++r)
    for (uint32_t c = 0; c < dim; ++c) mean[c] += data[r * dim + c];
  mean /= static_cast<double>(rows);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd x(dim);
  for (size_t r = 0; r < rows; ++r) {
    for (uint32_t c = 0; c < dim; ++c) x[c] = data[r * dim + c] - mean[c];
    cov.selfadjointView<Eigen::Lower>().rankUpdate(x);
  }
  cov = cov.selfadjointView<Eigen::Lower>();
  cov /= static_cast<double>(rows);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  for (uint32_t c = 0; c < dim; ++c) b.mean[c] = static_cast<float>(mean[c]);
  for (uint32_t k = 0; k < output_dim && k < dim; ++k) {
    const Eigen::Index col = static_cast<Eigen::Index>(dim - 1 - k);  // eigenvalues ascend
    Eigen::VectorXd v = eig.eigenvectors().col(col);
    Eigen::Index big = 0;
    v.cwiseAbs().maxCoeff(&big);
    if (v[big] < 0) v = -v;  // deterministic sign
    for (uint32_t c = 0; c < dim; ++c) b.basis[k * dim + c] = static_cast<float>(v[c]);
    b.explained_variance[k] = static_cast<float>(std::max(0.0, eig.eigenvalues()[col]));
  }
  return b;
}

void normalize_halves(float* f) {
  for (int h = 0; h < 2; ++h) {
    float* v = f + 4 * h;
    const float n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
    if (n > 1e-12f)
      for (int i = 0; i < 4; ++i) v[i] /= n;
    else
      for (int i = 0; i < 4; ++i) v[i] = 0;
  }
}

namespace {

// Occupancy lookup: a dense bitmap for small grids, binary search otherwise.
class Occupancy {
 public:
  Occupancy(const std::vector<uint32_t>& keys, uint32_t r) : keys_(keys), r_(r) {
    if (r <= 256) {
      dense_.assign(static_cast<size_t>(r) * r * r, 0);
      for (uint32_t k : keys) dense_[k] = 1;
    }
  }
  bool at(int x, int y, int z) const {
    const int r = static_cast<int>(r_);
    if (x < 0 || y < 0 || z < 0 || x >= r || y >= r || z >= r) return false;
    const uint32_t k = static_cast<uint32_t>(x + r * (y + r * z));
    if (!dense_.empty()) return dense_[k] != 0;
    return std::binary_search(keys_.begin(), keys_.end(), k);
  }

 private:
  const std::vector<uint32_t>& keys_;
  uint32_t r_;
  std::vector<uint8_t> dense_;
};

void descriptor_of(const Occupancy& occ, int cx, int cy, int cz, const float up[3], float out[4]) {
  // Mean and covariance of the occupied offsets in the 5x5x5 window.
  double sum[3] = {0, 0, 0}, outer[3][3] = {};
  int n = 0;
  for (int dz = -2; dz <= 2; ++dz)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        if (!occ.at(cx + dx, cy + dy, cz + dz)) continue;
        const double d[3] = {static_cast<double>(dx), static_cast<double>(dy), static_cast<double>(dz)};
        ++n;
        for (int i = 0; i < 3; ++i) {
          sum[i] += d[i];
          for (int j = 0; j < 3; ++j) outer[i][j] += d[i] * d[j];
        }
      }
  if (n < 3) {  // isolated: treat as scattered with no preferred normal
    out[0] = 0, out[1] = 0, out[2] = 1, out[3] = 0;
    return;
  }
  Eigen::Matrix3d cov;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cov(i, j) = outer[i][j] / n - (sum[i] / n) * (sum[j] / n);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const double l3 = std::max(0.0, eig.eigenvalues()[0]), l2 = std::max(0.0, eig.eigenvalues()[1]),
               l1 = std::max(1e-12, eig.eigenvalues()[2]);
  const Eigen::Vector3d normal = eig.eigenvectors().col(0);
  out[0] = static_cast<float>((l1 - l2) / l1);
  out[1] = static_cast<float>((l2 - l3) / l1);
  out[2] = static_cast<float>(l3 / l1);
  out[3] = static_cast<float>(std::fabs(normal[0] * up[0] + normal[1] * up[1] + normal[2] * up[2]));
}

}  // namespace

std::vector<float> local_geometry_descriptors(const std::vector<uint32_t>& keys, uint32_t resolution,
                                              const float up[3], const Parallel& par) {
  std::vector<float> out(keys.size() * 4);
  const Occupancy occ(keys, resolution);
  constexpr uint32_t kBlock = 1024;
  const uint32_t blocks = static_cast<uint32_t>((keys.size() + kBlock - 1) / kBlock);
  par.for_each(blocks, [&](uint32_t b) {
    const size_t end = std::min(keys.size(), static_cast<size_t>(b + 1) * kBlock);
    for (size_t i = static_cast<size_t>(b) * kBlock; i < end; ++i) {
      const uint32_t k = keys[i];
      const int x = static_cast<int>(k % resolution), y = static_cast<int>((k / resolution) % resolution),
                z = static_cast<int>(k / (resolution * resolution));
      descriptor_of(occ, x, y, z, up, &out[4 * i]);
    }
  });
  return out;
}

void standardize_descriptors(std::vector<float>& d, LinearBasis& model, bool fit) {
  const size_t n = d.size() / 4;
  if (fit) {
    model = LinearBasis();
    model.input_dim = model.output_dim = 4;
    model.mean.assign(4, 0.0f);
    model.basis.assign(16, 0.0f);
    model.explained_variance.assign(4, 1.0f);
    for (int c = 0; c < 4; ++c) {
      double s = 0, s2 = 0;
      for (size_t i = 0; i < n; ++i) s += d[4 * i + c];
      const double mean = n ? s / static_cast<double>(n) : 0.0;
      for (size_t i = 0; i < n; ++i) s2 += (d[4 * i + c] - mean) * (d[4 * i + c] - mean);
      const double sd = n ? std::sqrt(s2 / static_cast<double>(n)) : 0.0;
      model.mean[static_cast<size_t>(c)] = static_cast<float>(mean);
      model.basis[static_cast<size_t>(c * 4 + c)] = static_cast<float>(sd > 1e-9 ? 1.0 / sd : 0.0);
    }
  }
  for (size_t i = 0; i < n; ++i) {
    float tmp[4];
    model.project(&d[4 * i], tmp);
    for (int c = 0; c < 4; ++c) d[4 * i + c] = tmp[c];
  }
}

}  // namespace exg
