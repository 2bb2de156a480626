// Sparse voxel tensors for the GCA network: coordinate sets with a hash index,
// kernel maps between coordinate sets (cached by the caller per set), and the
// layers' forward passes. A batch of states shares one coordinate set; each
// coordinate carries its sample index b so states never mix.
//
// Feature rows are row-major (point x channels), float32. Every kernel uses a
// fixed accumulation order (kernel offsets ascending, then input channels), so
// results do not depend on the thread count.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/parallel.h"

namespace exg::gca {

struct Coord {
  int32_t b, x, y, z;
  bool operator==(const Coord& o) const { return b == o.b && x == o.x && y == o.y && z == o.z; }
};

// How CoordSet::find looks coordinates up: an open-addressing hash index, or a
// binary search over the sorted coordinates for sets that are mostly iterated
// (building the index of a 200k-candidate set costs about 3 ms).
enum class CoordIndex { hashed, sorted_only };

// Sorted (b, z, y, x) unique coordinates with an open-addressing hash index
// (or, for CoordIndex::sorted_only, a binary search).
class CoordSet {
 public:
  // Sorts and removes duplicates.
  void assign(std::vector<Coord> coords, CoordIndex index = CoordIndex::hashed);
  size_t size() const { return coords_.size(); }
  const Coord& operator[](size_t i) const { return coords_[i]; }
  const std::vector<Coord>& coords() const { return coords_; }
  int32_t find(const Coord& c) const;  // index, or -1

 private:
  std::vector<Coord> coords_;
  std::vector<int32_t> table_;  // power-of-two size, -1 = empty
  uint32_t mask_ = 0;
};

// out_count x kernel entries: the input row feeding output o through kernel
// offset k, or -1.
struct KernelMap {
  uint32_t kernel = 0;
  uint32_t out_count = 0;
  uint32_t in_count = 0;
  std::vector<int32_t> idx;
  // Transpose, for backward passes: for each input row, (output row, k) pairs in
  // ascending (o, k) order; CSR layout.
  std::vector<uint32_t> t_offsets;  // in_count + 1
  std::vector<uint32_t> t_pairs;    // o * kernel + k
  void build_transpose();
  // Set by the builders when in == out and offsets[kernel-1-k] == -offsets[k]
  // (submanifold maps): input i feeds output idx[i][kernel-1-k] through k, so
  // the backward pass needs no CSR transpose for this map.
  bool self_transpose = false;
  // Optional dense transpose (in_count x kernel, -1 = none) set by a builder
  // that can look it up directly (the trainer's head map): input i feeds
  // output transpose_idx[i][k] through weight k, or through kernel-1-k when
  // transpose_mirrored. conv_transpose_accumulate then builds none itself.
  std::vector<int32_t> transpose_idx;
  bool transpose_mirrored = false;
};

// The 27 offsets of a 3x3x3 window, (dz, dy, dx) lexicographic from (-1,-1,-1).
const std::vector<Coord>& offsets_3x3x3();
// The 25 offsets of the L1 ball of radius 2 (|x|+|y|+|z| <= 2), lexicographic.
const std::vector<Coord>& offsets_l1_ball2();

// Generic map: input coordinate = out[o] + offsets[k] (same b), looked up in `in`.
KernelMap gather_map(const CoordSet& in, const CoordSet& out, const std::vector<Coord>& offsets);
// Submanifold convolution on one set: gather_map(s, s, offsets_3x3x3()).
KernelMap submanifold_map(const CoordSet& s);
// Coarse set of a fine set: floor(c / 2) per axis (b kept).
void downsample_coords(const CoordSet& fine, CoordSet& coarse);
// out = union over s and offsets of s + offset (same b): the candidate set N(s)
// for offsets_l1_ball2(). Marks a dense grid per sample and emits it in order
// (no sort) when the boxes are small, else sorts.
// Samples are marked in parallel over `par` (the result does not depend on it).
void dilate_coords(const CoordSet& s, const std::vector<Coord>& offsets, CoordSet& out,
                   const Parallel& par = Parallel{}, CoordIndex index = CoordIndex::hashed);
// Stride-2 convolution with a 2x2x2 kernel: output o (coarse) reads fine 2 o + k,
// k = (kz, ky, kx) in {0,1}^3 lexicographic.
KernelMap down_map(const CoordSet& fine, const CoordSet& coarse);
// Transposed stride-2 convolution: output f (fine) reads its parent floor(f/2)
// through kernel k = f - 2 floor(f/2) (exactly one valid entry per output row).
KernelMap up_map(const CoordSet& coarse, const CoordSet& fine);

// The builders above, writing into `map` (its buffers are reused: re-touching
// freed memory is slow) and splitting the lookups over `par`. A set whose
// bounding box per sample is small enough is indexed densely (about 3x faster
// than hashing); otherwise its hash index is used. Results are identical.
void gather_map(const CoordSet& in, const CoordSet& out, const std::vector<Coord>& offsets, KernelMap& map,
                const Parallel& par);
void submanifold_map(const CoordSet& s, KernelMap& map, const Parallel& par);
void down_map(const CoordSet& fine, const CoordSet& coarse, KernelMap& map, const Parallel& par);
void up_map(const CoordSet& coarse, const CoordSet& fine, KernelMap& map, const Parallel& par);

// y[o] = bias + sum_k W[k]^T x[map(o,k)], W is kernel x cin x cout (row-major),
// bias may be null. y is out_count x cout (overwritten).
void conv_forward(const KernelMap& map, const float* x, uint32_t cin, const float* W, const float* bias,
                  uint32_t cout, float* y, const Parallel& par);

// The transposed application, for the backward pass: dx[i] += sum over the
// (o, k) feeding from i of W[k] dy[o] (dx is in_count x cin, accumulated).
// Uses idx itself when self_transpose, else a dense in_count x kernel transpose
// built in one pass when every input is read at most once per offset (true of
// all the builders here; build_transpose is not needed), else the CSR transpose
// (built, or temporary) on a slow scalar path. Each input row is owned by one
// task and sums its terms in a fixed order (weight offset k ascending, then co).
// accumulate false: dx = the sum instead (every row written; no clearing needed).
void conv_transpose_accumulate(const KernelMap& map, const float* dy, uint32_t cout, const float* W, uint32_t cin,
                               float* dx, const Parallel& par, bool accumulate = true);

// SIMD path of the convolution kernels: 0 portable (SSE2), 1 AVX2 + FMA,
// 2 AVX-512F. Every path gives bit-identical results (fused multiply-adds in the
// same per-lane order, simd_madd.h). The default is the fastest the CPU
// supports; set clamps to what it supports.
int conv_simd_level();
void set_conv_simd_level(int level);

// Group normalisation per sample: channels split into `groups` groups; mean and
// variance over all points of a sample and the channels of a group; then
// y = gamma * x_hat + beta per channel. sample_of[i] in [0, samples). Saves
// mean/rstd (samples x groups) for the backward pass when non-null.
// channels must be a multiple of groups; x_hat = (x - mean) / sqrt(var + eps);
// gamma / beta may be null (1 / 0). Statistics are summed in double per fixed
// block of rows and merged in block order (thread-independent).
void group_norm_forward(const float* x, uint32_t n, uint32_t channels, uint32_t groups, const int32_t* sample_of,
                        uint32_t samples, const float* gamma, const float* beta, float eps, float* y,
                        float* saved_mean, float* saved_rstd, const Parallel& par);

// Elementwise work is split in chunks of this many floats.
constexpr size_t kElementwiseChunk = size_t{1} << 15;

void relu_forward(const float* x, size_t count, float* y, const Parallel& par = Parallel{});


}  // namespace exg::gca
