// Deterministic k-means (k-means++ seeding, then Lloyd iterations) over rows of
// per-Gaussian features, for the baker's cluster selection (issue 3, item 3).
//
// Seeding is greedy k-means++ (the best of 2 + ln k distance-weighted draws per
// seed, as scikit-learn does), which rarely puts two seeds into one blob.
//
// Determinism: the result is a function of (data, dim, options) only, bit-identical
// for any thread count and any scheduling of the Parallel hook:
//  - randomness comes from a counter-based hash (splitmix64 of seed and draw index),
//    never from std:: distributions, whose output is implementation-defined;
//  - rows are processed in fixed blocks of kKMeansBlockRows; every sum is taken
//    per block in double and the block partials are combined in block order;
//  - ties (equal distances) go to the lowest cluster index / lowest row index.
// Empty clusters after an assignment step are re-seeded with the row farthest from
// its centroid (taken from a cluster with more than one member). When no row has a
// positive distance (fewer distinct rows than clusters) the cluster stays empty:
// its centroid then duplicates another one and its size is 0. `assignment` is to
// the final centroids, so (rarely) a cluster can also end empty there.
// Distances are accumulated in double, so no finite float input overflows.
#pragma once

#include <cstdint>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"

namespace exg {

constexpr uint32_t kKMeansBlockRows = 4096;

struct KMeansOptions {
  uint32_t clusters = 10;
  uint32_t iterations = 10;  // Lloyd updates at most; 0 keeps the k-means++ seeds
  uint64_t seed = 1;
};

struct KMeansResult {
  uint32_t clusters = 0;
  uint32_t dim = 0;
  std::vector<float> centroids;      // clusters x dim, row-major
  std::vector<uint32_t> assignment;  // per row: the nearest centroid (lowest index on ties)
  std::vector<uint64_t> sizes;       // rows per cluster under `assignment`
  // Diagnostics: Lloyd updates actually run (stops early once assignments are
  // stable, which gives the same result as running them all) and the sum of
  // squared distances of the rows to their centroids.
  uint32_t iterations_run = 0;
  double inertia = 0;
};

// Clusters `data` (rows x dim, row-major). invalid_argument when clusters == 0,
// dim == 0, data.size() is not a multiple of dim, clusters > rows, or a value is
// not finite. `out` is only written on success.
Status kmeans(const std::vector<float>& data, uint32_t dim, const KMeansOptions& options, const Parallel& par,
              KMeansResult& out);

// Lloyd iterations from given centroids (clusters = initial_centroids.size() / dim),
// e.g. to refine an earlier clustering; the same errors as kmeans(), plus
// non-finite or mis-sized initial centroids.
Status kmeans_refine(const std::vector<float>& data, uint32_t dim, const std::vector<float>& initial_centroids,
                     uint32_t iterations, const Parallel& par, KMeansResult& out);

// Nearest centroid of `model` for every row of `data` (data.size() / model.dim rows;
// a trailing partial row is ignored), lowest index on ties; empty when the model's
// sizes are inconsistent. Same distance code as kmeans(), so
// kmeans_assign(r, data) == r.assignment for the data r came from.
std::vector<uint32_t> kmeans_assign(const KMeansResult& model, const std::vector<float>& data, const Parallel& par);

// The counter-based generator the seeding uses: a uniform double in [0, 1) for
// draw `index` of stream `seed` (53 random bits). Exposed for tests.
double kmeans_uniform(uint64_t seed, uint64_t index);

}  // namespace exg
