#include "select/kmeans.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/random.h"

namespace exg {

namespace {

Status invalid(const std::string& message) { return make_error(StatusCode::invalid_argument, "kmeans", message); }

// Fixed row blocks: the unit of parallel work and of partial sums, independent
// of the thread count.
struct Blocks {
  size_t rows = 0;
  uint32_t count = 0;
  explicit Blocks(size_t n) : rows(n), count(static_cast<uint32_t>((n + kKMeansBlockRows - 1) / kKMeansBlockRows)) {}
  size_t begin(uint32_t b) const { return static_cast<size_t>(b) * kKMeansBlockRows; }
  size_t end(uint32_t b) const { return std::min(rows, begin(b) + kKMeansBlockRows); }
};

// Sum of per-block values in block order (the fixed combination order).
double ordered_sum(const std::vector<double>& per_block) {
  double s = 0;
  for (double v : per_block) s += v;
  return s;
}

// Points (centroids or candidates) as dim x padded doubles, padded = k rounded up
// to kLanes: the distance kernel then handles kLanes points at a time with the
// running sums in registers. Every distance is still the sum over d in order of
// (x_d - p_d)^2, so the bits do not depend on the layout or the unrolling.
constexpr uint32_t kLanes = 4;

struct PointsT {
  uint32_t k = 0;
  uint32_t padded = 0;
  std::vector<double> t;  // t[d * padded + c]; padding columns are 0
};

PointsT transpose(const std::vector<float>& points, uint32_t k, uint32_t dim) {
  PointsT p;
  p.k = k;
  p.padded = (k + kLanes - 1) / kLanes * kLanes;
  p.t.assign(static_cast<size_t>(p.padded) * dim, 0.0);
  for (uint32_t c = 0; c < k; ++c)
    for (uint32_t d = 0; d < dim; ++d)
      p.t[static_cast<size_t>(d) * p.padded + c] = points[static_cast<size_t>(c) * dim + d];
  return p;
}

// Squared distances of row x to all points into acc[padded]. D > 0 fixes dim at
// compile time (fully unrolled); both instantiations do the same arithmetic.
template <uint32_t D>
[[gnu::always_inline]] inline void distances_dim(const float* x, const PointsT& p, uint32_t dim, double* acc) {
  if (D > 0) dim = D;
  const double* t = p.t.data();  // locals: acc may alias what p holds
  const size_t padded = p.padded;
  for (size_t c0 = 0; c0 < padded; c0 += kLanes) {
    double a[kLanes] = {0, 0, 0, 0};
    for (uint32_t d = 0; d < dim; ++d) {
      const double xd = x[d];
      const double* row = t + d * padded + c0;
      for (uint32_t j = 0; j < kLanes; ++j) {
        const double diff = xd - row[j];
        a[j] += diff * diff;
      }
    }
    for (uint32_t j = 0; j < kLanes; ++j) acc[c0 + j] = a[j];
  }
}

void distances(const float* x, const PointsT& p, uint32_t dim, double* acc) {
  if (dim == 8) {
    distances_dim<8>(x, p, dim, acc);  // the feature width the baker uses
  } else {
    distances_dim<0>(x, p, dim, acc);
  }
}

// Nearest point to row x, lowest index on ties; its squared distance in
// `best_dist`. `acc` is p.padded doubles of scratch.
uint32_t nearest(const float* x, const PointsT& p, uint32_t dim, double* acc, double& best_dist) {
  distances(x, p, dim, acc);
  uint32_t best = 0;
  for (uint32_t c = 1; c < p.k; ++c)
    if (acc[c] < acc[best]) best = c;
  best_dist = acc[best];
  return best;
}

template <uint32_t D>
[[gnu::always_inline]] inline double squared_distance_dim(const float* a, const float* b, uint32_t dim) {
  if (D > 0) dim = D;
  double s = 0;
  for (uint32_t d = 0; d < dim; ++d) {
    const double diff = static_cast<double>(a[d]) - static_cast<double>(b[d]);
    s += diff * diff;
  }
  return s;
}

double squared_distance(const float* a, const float* b, uint32_t dim) {
  return dim == 8 ? squared_distance_dim<8>(a, b, dim) : squared_distance_dim<0>(a, b, dim);
}

// Assignment step: nearest centroid and its squared distance for every row.
void assign_rows(const std::vector<float>& data, uint32_t dim, const std::vector<float>& centroids, uint32_t k,
                 const Parallel& par, std::vector<uint32_t>& assign, std::vector<double>& dist) {
  const Blocks blocks(data.size() / dim);
  const PointsT ct = transpose(centroids, k, dim);
  assign.resize(blocks.rows);
  dist.resize(blocks.rows);
  par.for_each(blocks.count, [&](uint32_t b) {
    std::vector<double> acc(ct.padded);
    for (size_t i = blocks.begin(b); i < blocks.end(b); ++i)
      assign[i] = nearest(&data[i * dim], ct, dim, acc.data(), dist[i]);
  });
}

// Per-cluster sums (double) and counts of the rows under `assign`: per block,
// then combined in block order.
void accumulate(const std::vector<float>& data, uint32_t dim, const std::vector<uint32_t>& assign, uint32_t k,
                const Parallel& par, std::vector<double>& sums, std::vector<uint64_t>& counts) {
  const Blocks blocks(assign.size());
  const size_t width = static_cast<size_t>(k) * dim;
  std::vector<double> part_sums(blocks.count * width, 0.0);
  std::vector<uint64_t> part_counts(static_cast<size_t>(blocks.count) * k, 0);
  par.for_each(blocks.count, [&](uint32_t b) {
    double* s = &part_sums[b * width];
    uint64_t* n = &part_counts[static_cast<size_t>(b) * k];
    for (size_t i = blocks.begin(b); i < blocks.end(b); ++i) {
      const uint32_t c = assign[i];
      ++n[c];
      for (uint32_t d = 0; d < dim; ++d) s[static_cast<size_t>(c) * dim + d] += data[i * dim + d];
    }
  });
  sums.assign(width, 0.0);
  counts.assign(k, 0);
  for (uint32_t b = 0; b < blocks.count; ++b) {
    for (size_t j = 0; j < width; ++j) sums[j] += part_sums[b * width + j];
    for (uint32_t c = 0; c < k; ++c) counts[c] += part_counts[static_cast<size_t>(b) * k + c];
  }
}

// Row with the largest distance that may move to an empty cluster: positive
// distance and a cluster of more than one row. Lowest row index on ties; returns
// rows (no candidate) when none qualifies.
size_t farthest_movable(const std::vector<uint32_t>& assign, const std::vector<double>& dist,
                        const std::vector<uint64_t>& counts, const Parallel& par) {
  const Blocks blocks(assign.size());
  std::vector<size_t> best(blocks.count, blocks.rows);
  par.for_each(blocks.count, [&](uint32_t b) {
    double top = 0;
    for (size_t i = blocks.begin(b); i < blocks.end(b); ++i)
      if (dist[i] > top && counts[assign[i]] > 1) {
        top = dist[i];
        best[b] = i;
      }
  });
  size_t pick = blocks.rows;
  for (uint32_t b = 0; b < blocks.count; ++b)
    if (best[b] != blocks.rows && (pick == blocks.rows || dist[best[b]] > dist[pick])) pick = best[b];
  return pick;
}

// Moves the farthest movable rows into empty clusters (ascending cluster order).
// Returns true when any row moved; the moved row becomes the cluster's centroid.
bool reseed_empty(const std::vector<float>& data, uint32_t dim, uint32_t k, const Parallel& par,
                  std::vector<uint32_t>& assign, std::vector<double>& dist, std::vector<uint64_t>& counts,
                  std::vector<float>& centroids) {
  bool moved = false;
  for (uint32_t c = 0; c < k; ++c) {
    if (counts[c] != 0) continue;
    const size_t i = farthest_movable(assign, dist, counts, par);
    if (i == assign.size()) break;  // every row sits on its centroid: fewer distinct rows than clusters
    --counts[assign[i]];
    assign[i] = c;
    counts[c] = 1;
    dist[i] = 0;
    std::copy(&data[i * dim], &data[i * dim] + dim, &centroids[static_cast<size_t>(c) * dim]);
    moved = true;
  }
  return moved;
}

// Row index for a uniform u in [0, 1) over n rows.
size_t uniform_row(double u, size_t n) { return std::min(n - 1, static_cast<size_t>(u * static_cast<double>(n))); }

// Row sampled with probability proportional to d2 (k-means++): the first row whose
// running sum exceeds u * total, the sum taken in block order.
size_t sample_weighted(const std::vector<double>& d2, const std::vector<double>& block_sums, double u) {
  const Blocks blocks(d2.size());
  double target = u * ordered_sum(block_sums);
  uint32_t b = 0;
  uint32_t last_positive = 0;
  for (; b < blocks.count; ++b) {
    if (block_sums[b] > 0) last_positive = b;
    if (block_sums[b] > target) break;
    target -= block_sums[b];
  }
  if (b == blocks.count) b = last_positive;  // rounding left the target past the end
  double run = 0;
  size_t last = blocks.begin(b);
  for (size_t i = blocks.begin(b); i < blocks.end(b); ++i) {
    if (d2[i] <= 0) continue;
    last = i;
    run += d2[i];
    if (run > target) return i;
  }
  return last;
}

// Squared distance of every row to its nearest seed so far, and per-block sums.
struct SeedState {
  std::vector<double> d2;
  std::vector<double> block_sums;
};

// Adds row `pick` as a seed: d2 = min(d2, distance to it), block sums refreshed.
void add_seed(const std::vector<float>& data, uint32_t dim, size_t pick, const Blocks& blocks, const Parallel& par,
              SeedState& st) {
  const float* centre = &data[pick * dim];
  par.for_each(blocks.count, [&](uint32_t b) {
    double s = 0;
    for (size_t i = blocks.begin(b); i < blocks.end(b); ++i) {
      st.d2[i] = std::min(st.d2[i], squared_distance(&data[i * dim], centre, dim));
      s += st.d2[i];
    }
    st.block_sums[b] = s;
  });
}

// Index of the candidate row whose addition leaves the smallest potential
// (sum over rows of min(d2, distance to it)); lowest candidate on ties.
size_t best_candidate(const std::vector<float>& data, uint32_t dim, const std::vector<size_t>& candidates,
                      const Blocks& blocks, const SeedState& st, const Parallel& par) {
  const uint32_t m = static_cast<uint32_t>(candidates.size());
  std::vector<float> rows;
  for (size_t c : candidates) rows.insert(rows.end(), &data[c * dim], &data[c * dim] + dim);
  const PointsT rows_t = transpose(rows, m, dim);
  std::vector<double> part(static_cast<size_t>(blocks.count) * m, 0.0);
  par.for_each(blocks.count, [&](uint32_t b) {
    std::vector<double> acc(rows_t.padded);
    double* p = &part[static_cast<size_t>(b) * m];
    for (size_t i = blocks.begin(b); i < blocks.end(b); ++i) {
      distances(&data[i * dim], rows_t, dim, acc.data());
      for (uint32_t j = 0; j < m; ++j) p[j] += std::min(st.d2[i], acc[j]);
    }
  });
  std::vector<double> potential(m, 0.0);
  for (uint32_t b = 0; b < blocks.count; ++b)
    for (uint32_t j = 0; j < m; ++j) potential[j] += part[static_cast<size_t>(b) * m + j];
  uint32_t best = 0;
  for (uint32_t j = 1; j < m; ++j)
    if (potential[j] < potential[best]) best = j;
  return candidates[best];
}

// Candidates per greedy k-means++ step: 2 + floor(ln k) (as scikit-learn), with
// ln computed by exact comparisons so no libm result is involved.
uint32_t candidates_per_step(uint32_t k) {
  uint32_t m = 0;
  for (double p = 2.718281828459045; p <= static_cast<double>(k); p *= 2.718281828459045) ++m;
  return 2 + m;
}

// Greedy k-means++ seeds: the first row uniform (draw 0); each next seed is the
// best of L rows drawn with probability proportional to their squared distance
// to the nearest seed so far (draws 1 + c * L + j). Greedy, because plain
// k-means++ puts two seeds into one of several well-separated blobs now and then.
std::vector<float> seed_plus_plus(const std::vector<float>& data, uint32_t dim, uint32_t k, uint64_t seed,
                                  const Parallel& par) {
  const Blocks blocks(data.size() / dim);
  const uint32_t per_step = candidates_per_step(k);
  std::vector<float> centroids(static_cast<size_t>(k) * dim);
  SeedState st{std::vector<double>(blocks.rows, std::numeric_limits<double>::infinity()),
               std::vector<double>(blocks.count, 0.0)};
  std::vector<size_t> candidates(per_step);
  size_t pick = uniform_row(kmeans_uniform(seed, 0), blocks.rows);
  for (uint32_t c = 0;; ++c) {
    std::copy(&data[pick * dim], &data[pick * dim] + dim, &centroids[static_cast<size_t>(c) * dim]);
    if (c + 1 == k) break;
    add_seed(data, dim, pick, blocks, par, st);
    const uint64_t draw = 1 + static_cast<uint64_t>(c) * per_step;
    if (!(ordered_sum(st.block_sums) > 0)) {
      // Every row sits on a seed: any row duplicates one; its cluster ends up empty.
      pick = uniform_row(kmeans_uniform(seed, draw), blocks.rows);
      continue;
    }
    for (uint32_t j = 0; j < per_step; ++j)
      candidates[j] = sample_weighted(st.d2, st.block_sums, kmeans_uniform(seed, draw + j));
    pick = best_candidate(data, dim, candidates, blocks, st, par);
  }
  return centroids;
}

// New centroids = cluster means; an empty cluster keeps its centroid.
void update_centroids(const std::vector<double>& sums, const std::vector<uint64_t>& counts, uint32_t k, uint32_t dim,
                      std::vector<float>& centroids) {
  for (uint32_t c = 0; c < k; ++c) {
    if (counts[c] == 0) continue;
    const double n = static_cast<double>(counts[c]);
    for (uint32_t d = 0; d < dim; ++d) {
      const size_t j = static_cast<size_t>(c) * dim + d;
      centroids[j] = static_cast<float>(sums[j] / n);
    }
  }
}

Status validate(const std::vector<float>& data, uint32_t dim, uint32_t clusters) {
  if (dim == 0) return invalid("dim must be at least 1");
  if (data.size() % dim != 0)
    return invalid("data has " + std::to_string(data.size()) + " values, not a multiple of dim " + std::to_string(dim));
  const size_t rows = data.size() / dim;
  if (clusters == 0) return invalid("clusters must be at least 1");
  if (clusters > rows) return invalid(std::to_string(clusters) + " clusters for " + std::to_string(rows) + " rows");
  if (rows > std::numeric_limits<uint32_t>::max()) return invalid("more than 2^32-1 rows");
  for (size_t j = 0; j < data.size(); ++j)
    if (!std::isfinite(data[j]))
      return invalid("row " + std::to_string(j / dim) + ", column " + std::to_string(j % dim) + ": value is " +
                     (std::isnan(data[j]) ? "NaN" : "infinite"));
  return Status::ok_status();
}

// The result for a final assignment: sizes and inertia (block-ordered sum).
KMeansResult summarise(std::vector<float> centroids, std::vector<uint32_t> assign, const std::vector<double>& dist,
                       uint32_t k, uint32_t dim, const Parallel& par) {
  KMeansResult r;
  r.clusters = k;
  r.dim = dim;
  r.sizes.assign(k, 0);
  for (uint32_t c : assign) ++r.sizes[c];
  const Blocks blocks(assign.size());
  std::vector<double> block_inertia(blocks.count, 0.0);
  par.for_each(blocks.count, [&](uint32_t b) {
    for (size_t i = blocks.begin(b); i < blocks.end(b); ++i) block_inertia[b] += dist[i];
  });
  r.inertia = ordered_sum(block_inertia);
  r.centroids = std::move(centroids);
  r.assignment = std::move(assign);
  return r;
}

// Lloyd iterations from `centroids` (k x dim), then the final assignment.
KMeansResult lloyd(const std::vector<float>& data, uint32_t dim, std::vector<float> centroids, uint32_t k,
                   uint32_t iterations, const Parallel& par) {
  std::vector<uint32_t> assign, previous;
  std::vector<double> dist, sums;
  std::vector<uint64_t> counts;
  uint32_t run = 0;
  for (; run < iterations; ++run) {
    assign_rows(data, dim, centroids, k, par, assign, dist);
    accumulate(data, dim, assign, k, par, sums, counts);
    // Same assignment as the one that made these centroids and nothing to
    // re-seed: the update would reproduce them, so the rest are no-ops.
    const bool any_empty = std::find(counts.begin(), counts.end(), 0) != counts.end();
    if (assign == previous && !any_empty) break;
    // Sums are recomputed rather than patched so they stay a pure function of
    // the assignment (what makes the early stop above exact).
    if (any_empty && reseed_empty(data, dim, k, par, assign, dist, counts, centroids))
      accumulate(data, dim, assign, k, par, sums, counts);
    update_centroids(sums, counts, k, dim, centroids);
    previous.swap(assign);
  }
  assign_rows(data, dim, centroids, k, par, assign, dist);
  KMeansResult r = summarise(std::move(centroids), std::move(assign), dist, k, dim, par);
  r.iterations_run = run;
  return r;
}

}  // namespace

double kmeans_uniform(uint64_t seed, uint64_t index) {
  return unit_double(mix64(mix64(seed) + (index + 1) * kGoldenGamma));
}

Status kmeans(const std::vector<float>& data, uint32_t dim, const KMeansOptions& options, const Parallel& par,
              KMeansResult& out) {
  EXG_RETURN_IF_ERROR(validate(data, dim, options.clusters));
  std::vector<float> seeds = seed_plus_plus(data, dim, options.clusters, options.seed, par);
  out = lloyd(data, dim, std::move(seeds), options.clusters, options.iterations, par);
  return Status::ok_status();
}

Status kmeans_refine(const std::vector<float>& data, uint32_t dim, const std::vector<float>& initial_centroids,
                     uint32_t iterations, const Parallel& par, KMeansResult& out) {
  if (dim == 0) return invalid("dim must be at least 1");
  if (initial_centroids.size() % dim != 0)
    return invalid("initial centroids have " + std::to_string(initial_centroids.size()) +
                   " values, not a multiple of dim " + std::to_string(dim));
  if (initial_centroids.size() / dim > std::numeric_limits<uint32_t>::max()) return invalid("too many centroids");
  const uint32_t k = static_cast<uint32_t>(initial_centroids.size() / dim);
  EXG_RETURN_IF_ERROR(validate(data, dim, k));
  for (float v : initial_centroids)
    if (!std::isfinite(v)) return invalid("an initial centroid is not finite");
  out = lloyd(data, dim, initial_centroids, k, iterations, par);
  return Status::ok_status();
}

std::vector<uint32_t> kmeans_assign(const KMeansResult& model, const std::vector<float>& data, const Parallel& par) {
  std::vector<uint32_t> assign;
  const size_t expected = static_cast<size_t>(model.clusters) * model.dim;
  if (model.dim == 0 || model.clusters == 0 || model.centroids.size() != expected) return assign;
  std::vector<double> dist;
  assign_rows(data, model.dim, model.centroids, model.clusters, par, assign, dist);
  return assign;
}

}  // namespace exg
