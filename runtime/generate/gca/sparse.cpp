#include "generate/gca/sparse.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "core/random.h"
#include "generate/gca/column_pairs.h"
#include "generate/gca/simd_madd.h"

namespace exg::gca {
namespace {

// ---------------------------------------------------------------- coordinates

uint64_t coord_hash(const Coord& c) {
  const uint64_t a = (static_cast<uint64_t>(static_cast<uint32_t>(c.b)) << 32) | static_cast<uint32_t>(c.x);
  const uint64_t b = (static_cast<uint64_t>(static_cast<uint32_t>(c.y)) << 32) | static_cast<uint32_t>(c.z);
  return mix64((a * kGoldenGamma) ^ mix64(b));
}

bool coord_less(const Coord& a, const Coord& b) {
  if (a.b != b.b) return a.b < b.b;
  if (a.z != b.z) return a.z < b.z;
  if (a.y != b.y) return a.y < b.y;
  return a.x < b.x;
}

// Floor division by 2, also for negative coordinates (crops are padded).
int32_t floor_div2(int32_t v) { return (v - (v < 0 ? 1 : 0)) / 2; }

uint32_t bit_width(uint64_t v) {
  uint32_t n = 0;
  while (v != 0) {
    ++n;
    v >>= 1;
  }
  return n;
}

// LSD radix sort with 8-bit digits over the low `bits` bits; passes whose digit
// is constant are skipped.
void radix_sort(std::vector<uint64_t>& keys, std::vector<uint64_t>& tmp, uint32_t bits) {
  tmp.resize(keys.size());
  for (uint32_t shift = 0; shift < bits; shift += 8) {
    size_t count[257] = {};
    for (uint64_t k : keys) ++count[((k >> shift) & 255u) + 1];
    if (std::find(count + 1, count + 257, keys.size()) != count + 257) continue;
    for (int i = 0; i < 256; ++i) count[i + 1] += count[i];
    for (uint64_t k : keys) tmp[count[(k >> shift) & 255u]++] = k;
    keys.swap(tmp);
  }
}

// Sorts by (b, z, y, x) and removes duplicates: packed keys and a radix sort when
// the ranges fit 64 bits (they always do for voxel grids), std::sort otherwise.
void sort_unique(std::vector<Coord>& c) {
  if (c.size() < 2) return;
  bool sorted = true;
  for (size_t i = 1; i < c.size() && sorted; ++i) sorted = coord_less(c[i - 1], c[i]);
  if (sorted) return;
  int32_t lo[4] = {c[0].b, c[0].z, c[0].y, c[0].x}, hi[4] = {lo[0], lo[1], lo[2], lo[3]};
  for (const Coord& p : c) {
    const int32_t v[4] = {p.b, p.z, p.y, p.x};
    for (int a = 0; a < 4; ++a) {
      lo[a] = std::min(lo[a], v[a]);
      hi[a] = std::max(hi[a], v[a]);
    }
  }
  uint32_t bits[4], total = 0;
  for (int a = 0; a < 4; ++a) {
    bits[a] = bit_width(static_cast<uint64_t>(static_cast<int64_t>(hi[a]) - lo[a]));
    total += bits[a];
  }
  if (total > 64) {
    std::sort(c.begin(), c.end(), coord_less);
    c.erase(std::unique(c.begin(), c.end()), c.end());
    return;
  }
  thread_local std::vector<uint64_t> keys, tmp;
  keys.resize(c.size());
  for (size_t i = 0; i < c.size(); ++i) {
    const int32_t v[4] = {c[i].b, c[i].z, c[i].y, c[i].x};
    uint64_t k = 0;
    for (int a = 0; a < 4; ++a) k = (k << bits[a]) | static_cast<uint64_t>(static_cast<int64_t>(v[a]) - lo[a]);
    keys[i] = k;
  }
  radix_sort(keys, tmp, total);
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  c.resize(keys.size());
  for (size_t i = 0; i < keys.size(); ++i) {
    uint64_t k = keys[i];
    int32_t v[4];
    for (int a = 3; a >= 0; --a) {
      const uint64_t mask = bits[a] == 0 ? 0 : (~0ULL >> (64 - bits[a]));
      v[a] = static_cast<int32_t>(static_cast<int64_t>(k & mask) + lo[a]);
      k = bits[a] == 64 ? 0 : (k >> bits[a]);
    }
    c[i] = Coord{v[0], v[3], v[2], v[1]};
  }
}

// ------------------------------------------------------------- neighbour index

// Dense index over each sample's bounding box (padded by the offsets' reach),
// with a hash fallback for sets whose boxes are too large or too empty. The
// cells live in a per-thread buffer that is kept all -1 between uses.
class NeighborIndex {
 public:
  NeighborIndex(const CoordSet& in, int32_t margin) : in_(in) { build_runs(margin); }
  ~NeighborIndex() {
    if (!dense_) return;
    for (size_t r = 0; r < runs_.size(); ++r) {
      for (uint32_t i = runs_[r].begin; i < runs_[r].end; ++i) cells_[cell(runs_[r], in_[i].x, in_[i].y, in_[i].z)] = -1;
    }
  }
  NeighborIndex(const NeighborIndex&) = delete;
  NeighborIndex& operator=(const NeighborIndex&) = delete;

  struct Run {
    int32_t b = 0, x0 = 0, y0 = 0, z0 = 0;
    int64_t nx = 0, ny = 0, nz = 0;
    size_t base = 0;
    uint32_t begin = 0, end = 0;
  };

  bool dense() const { return dense_; }
  // The run of sample b, or null.
  const Run* run_of(int32_t b) const {
    auto it = std::lower_bound(runs_.begin(), runs_.end(), b, [](const Run& r, int32_t v) { return r.b < v; });
    return it != runs_.end() && it->b == b ? &*it : nullptr;
  }
  bool inside(const Run& r, int32_t x, int32_t y, int32_t z) const {
    return x >= r.x0 && y >= r.y0 && z >= r.z0 && x - r.x0 < r.nx && y - r.y0 < r.ny && z - r.z0 < r.nz;
  }
  size_t cell(const Run& r, int32_t x, int32_t y, int32_t z) const {
    return r.base + static_cast<size_t>(((static_cast<int64_t>(z) - r.z0) * r.ny + (y - r.y0)) * r.nx + (x - r.x0));
  }
  const int32_t* cells() const { return cells_; }
  int32_t find(int32_t b, int32_t x, int32_t y, int32_t z) const {
    if (!dense_) return in_.find(Coord{b, x, y, z});
    const Run* r = run_of(b);
    return r != nullptr && inside(*r, x, y, z) ? cells_[cell(*r, x, y, z)] : -1;
  }

 private:
  void build_runs(int32_t margin) {
    const size_t n = in_.size();
    size_t total = 0;
    double volume = 0.0;
    for (uint32_t i = 0; i < n;) {
      Run r;
      r.b = in_[i].b;
      r.begin = i;
      int32_t lo[3] = {in_[i].x, in_[i].y, in_[i].z}, hi[3] = {lo[0], lo[1], lo[2]};
      for (; i < n && in_[i].b == r.b; ++i) {
        const int32_t v[3] = {in_[i].x, in_[i].y, in_[i].z};
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], v[a]);
          hi[a] = std::max(hi[a], v[a]);
        }
      }
      r.end = i;
      r.x0 = lo[0] - margin;
      r.y0 = lo[1] - margin;
      r.z0 = lo[2] - margin;
      r.nx = static_cast<int64_t>(hi[0]) - lo[0] + 1 + 2 * margin;
      r.ny = static_cast<int64_t>(hi[1]) - lo[1] + 1 + 2 * margin;
      r.nz = static_cast<int64_t>(hi[2]) - lo[2] + 1 + 2 * margin;
      r.base = total;
      // In double: far-apart coordinates must not overflow the volume.
      volume += static_cast<double>(r.nx) * static_cast<double>(r.ny) * static_cast<double>(r.nz);
      if (volume < 1e12) total += static_cast<size_t>(r.nx * r.ny * r.nz);
      runs_.push_back(r);
    }
    // Dense pays while the boxes are not mostly empty; cap the buffer at 64 MiB.
    const size_t limit = std::min<size_t>(size_t{1} << 24, std::max<size_t>(size_t{1} << 20, 64 * n));
    if (n == 0 || volume > static_cast<double>(limit)) return;
    thread_local std::vector<int32_t> buffer;
    if (buffer.size() < total) buffer.resize(total, -1);
    cells_ = buffer.data();
    dense_ = true;
    for (const Run& r : runs_) {
      for (uint32_t i = r.begin; i < r.end; ++i) cells_[cell(r, in_[i].x, in_[i].y, in_[i].z)] = static_cast<int32_t>(i);
    }
  }

  const CoordSet& in_;
  std::vector<Run> runs_;
  int32_t* cells_ = nullptr;
  bool dense_ = false;
};

constexpr uint32_t kMapBlock = 1024;

bool offsets_symmetric(const std::vector<Coord>& off) {
  const size_t k = off.size();
  for (size_t i = 0; i < k; ++i) {
    const Coord& a = off[i];
    const Coord& b = off[k - 1 - i];
    if (a.x != -b.x || a.y != -b.y || a.z != -b.z) return false;
  }
  return true;
}

void reset_map(KernelMap& map, uint32_t kernel, size_t out_count, size_t in_count) {
  map.kernel = kernel;
  map.out_count = static_cast<uint32_t>(out_count);
  map.in_count = static_cast<uint32_t>(in_count);
  map.idx.resize(out_count * kernel);
  map.t_offsets.clear();
  map.t_pairs.clear();
  map.self_transpose = false;
  map.transpose_idx.clear();
  map.transpose_mirrored = false;
}

// idx[o][k] = in(scale * out[o] + offsets[k]).
void build_gather(const CoordSet& in, const CoordSet& out, const std::vector<Coord>& offsets, int32_t scale,
                  KernelMap& map, const Parallel& par) {
  const uint32_t kk = static_cast<uint32_t>(offsets.size());
  reset_map(map, kk, out.size(), in.size());
  int32_t reach = 0;
  for (const Coord& c : offsets) reach = std::max({reach, std::abs(c.x), std::abs(c.y), std::abs(c.z)});
  const NeighborIndex index(in, reach);
  const uint32_t blocks = static_cast<uint32_t>((out.size() + kMapBlock - 1) / kMapBlock);
  par.for_each(blocks, [&](uint32_t blk) {
    const size_t o0 = size_t{blk} * kMapBlock, o1 = std::min(out.size(), o0 + kMapBlock);
    const NeighborIndex::Run* run = nullptr;
    int32_t run_b = 0;
    bool have_run = false;
    std::vector<int64_t> delta(kk);
    for (size_t o = o0; o < o1; ++o) {
      const Coord& c = out[o];
      int32_t* row = map.idx.data() + o * kk;
      const int32_t cx = c.x * scale, cy = c.y * scale, cz = c.z * scale;
      if (!index.dense()) {
        for (uint32_t k = 0; k < kk; ++k) {
          row[k] = in.find(Coord{c.b, cx + offsets[k].x, cy + offsets[k].y, cz + offsets[k].z});
        }
        continue;
      }
      if (!have_run || run_b != c.b) {
        run = index.run_of(c.b);
        run_b = c.b;
        have_run = true;
        if (run != nullptr) {
          for (uint32_t k = 0; k < kk; ++k) delta[k] = (offsets[k].z * run->ny + offsets[k].y) * run->nx + offsets[k].x;
        }
      }
      if (run == nullptr) {
        std::fill(row, row + kk, -1);
      } else if (index.inside(*run, cx - reach, cy - reach, cz - reach) &&
                 index.inside(*run, cx + reach, cy + reach, cz + reach)) {
        // The whole window lies in the padded box: linear offsets.
        const int32_t* base = index.cells() + index.cell(*run, cx, cy, cz);
        for (uint32_t k = 0; k < kk; ++k) row[k] = base[delta[k]];
      } else {
        for (uint32_t k = 0; k < kk; ++k) {
          const int32_t x = cx + offsets[k].x, y = cy + offsets[k].y, z = cz + offsets[k].z;
          row[k] = index.inside(*run, x, y, z) ? index.cells()[index.cell(*run, x, y, z)] : -1;
        }
      }
    }
  });
}

const std::vector<Coord>& offsets_2x2x2() {
  static const std::vector<Coord> off = [] {
    std::vector<Coord> o;
    for (int32_t z = 0; z < 2; ++z)
      for (int32_t y = 0; y < 2; ++y)
        for (int32_t x = 0; x < 2; ++x) o.push_back(Coord{0, x, y, z});
    return o;
  }();
  return off;
}

// ------------------------------------------------------------------ conv core

// Rows are processed in blocks of kBlockRows. For each kernel offset k the block
// lists the rows that have a term through k; the weight matrix W[k] is then
// applied to R of them at a time (each W row load feeds R rows, R independent
// accumulator chains hide the add latency), accumulating into a per-block buffer.
// Every row thus sums exactly its own terms in a fixed order: acc = bias; for k
// ascending, for ci ascending: acc += s[ci] * W[k][ci][:]. Results depend neither
// on the blocking, the SIMD width nor the thread count, and equal a naive loop in
// that order. Partial groups are padded with a scratch row that is discarded.
constexpr uint32_t kListMax = 32;     // longer kernels take the scalar path
constexpr uint32_t kBlockRows = 128;  // rows per list buffer and parallel task
constexpr uint32_t kTrash = kBlockRows;
constexpr uint32_t kSlab = 32;        // output columns per pass (16 or 32)

struct BlockLists {
  uint32_t row0 = 0, count = 0;  // the block's rows [row0, row0 + count)
  uint32_t n[kListMax];          // entries per kernel offset
  // 16 entries of slack: the vector fill stores whole vectors.
  uint8_t slot[kListMax][kBlockRows + 16];
  uint32_t src[kListMax][kBlockRows + 16];
};

// Weights are packed slab-major: slab s (columns [32 s, 32 s + sw), sw 16 or
// 32) is kernel x inner x sw at offset kernel * inner * 32 * s.
struct ConvArgs {
  const float* src = nullptr;   // source rows, `inner` floats each
  uint32_t inner = 0;           // summed dimension
  const float* w = nullptr;     // packed weights
  uint32_t kernel = 0;
  uint32_t ldw = 0;             // output width padded to 16
  uint32_t width = 0;           // real output width (= output row stride)
  const float* bias = nullptr;  // ldw floats or null
  float* out = nullptr;
  bool accumulate = false;      // out += sum instead of out = sum
};

using simd::madd;
using simd::v16f;
using simd::v4f;
using simd::v8f;

// The kernels, compiled once per target (conv_kernel.inc): the FMA intrinsics
// need the target on every function they inline into.
namespace kernel_sse {
#include "generate/gca/conv_kernel.inc"
}  // namespace kernel_sse
void conv_block_sse(const BlockLists& L, const ConvArgs& a) { kernel_sse::conv_block_t<v4f>(L, a); }
#ifdef EXG_GCA_X86
// Wider paths for the CPU found at run time (the build targets baseline x86-64).
EXG_TARGET_BEGIN_AVX2
namespace kernel_avx2 {
#include "generate/gca/conv_kernel.inc"
}  // namespace kernel_avx2
void conv_block_avx2(const BlockLists& L, const ConvArgs& a) { kernel_avx2::conv_block_t<v8f>(L, a); }
EXG_TARGET_END
EXG_TARGET_BEGIN_AVX512
namespace kernel_avx512 {
#include "generate/gca/conv_kernel.inc"
}  // namespace kernel_avx512
void conv_block_avx512(const BlockLists& L, const ConvArgs& a) { kernel_avx512::conv_block_t<v16f>(L, a); }
EXG_TARGET_END
#else
void conv_block_avx2(const BlockLists& L, const ConvArgs& a) { kernel_sse::conv_block_t<v4f>(L, a); }
void conv_block_avx512(const BlockLists& L, const ConvArgs& a) { kernel_sse::conv_block_t<v4f>(L, a); }
#endif

int cpu_simd_level() {
#ifdef EXG_GCA_X86
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return 2;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return 1;
#endif
  return 0;
}

KernelLevel g_simd_level(cpu_simd_level);

using ConvBlockFn = void (*)(const BlockLists&, const ConvArgs&);
ConvBlockFn conv_block_fn() {
  switch (conv_simd_level()) {
    case 2: return conv_block_avx512;
    case 1: return conv_block_avx2;
    default: return conv_block_sse;
  }
}

uint32_t round16(uint32_t v) { return (v + 15u) & ~15u; }

// Packs weights slab-major (see ConvArgs); get(k, i, c) reads the source layout.
template <class Get>
void pack_weights(uint32_t kernel, uint32_t inner, uint32_t width, Get&& get, std::vector<float>& out) {
  const uint32_t ldw = round16(width);
  out.assign(size_t{kernel} * inner * ldw, 0.0f);
  for (uint32_t c0 = 0; c0 < ldw; c0 += kSlab) {
    const uint32_t sw = std::min(kSlab, ldw - c0);
    float* slab = out.data() + size_t{kernel} * inner * c0;
    for (uint32_t k = 0; k < kernel; ++k)
      for (uint32_t i = 0; i < inner; ++i)
        for (uint32_t c = c0; c < std::min(width, c0 + sw); ++c) slab[(size_t{k} * inner + i) * sw + (c - c0)] = get(k, i, c);
  }
}

// The block's lists from a row-major table (rows x kernel, -1 = none): column k
// feeds weight matrix k, or kernel-1-k when mirrored.
void fill_table(BlockLists& L, const int32_t* table, uint32_t kernel, bool mirror, ColumnPairsFn<uint8_t> pairs) {
  for (uint32_t k = 0; k < kernel; ++k) {
    const uint32_t kw = mirror ? kernel - 1 - k : k;
    L.n[kw] = pairs(table + size_t{L.row0} * kernel + k, kernel, L.count, 0, L.slot[kw], L.src[kw]);
  }
}

// Runs `rows` rows in tasks of kBlockRows, with lists from `table`.
void run_table(uint32_t rows, const ConvArgs& a, const int32_t* table, bool mirror, const Parallel& par) {
  const ConvBlockFn fn = conv_block_fn();
  const ColumnPairsFn<uint8_t> pairs = column_pairs_for<uint8_t>(conv_simd_level());
  const uint32_t tasks = (rows + kBlockRows - 1) / kBlockRows;
  par.for_each(tasks, [&](uint32_t t) {
    BlockLists L;
    L.row0 = t * kBlockRows;
    L.count = std::min(kBlockRows, rows - L.row0);
    fill_table(L, table, a.kernel, mirror, pairs);
    fn(L, a);
  });
}

// Scalar path for kernels longer than kListMax (same order as the fast path).
void conv_forward_scalar(const KernelMap& map, const float* x, uint32_t cin, const float* W, const float* bias,
                         uint32_t cout, float* y, const Parallel& par) {
  const uint32_t tasks = (map.out_count + kBlockRows - 1) / kBlockRows;
  par.for_each(tasks, [&](uint32_t t) {
    std::vector<float> acc(cout);
    const uint32_t o1 = std::min(map.out_count, (t + 1) * kBlockRows);
    for (uint32_t o = t * kBlockRows; o < o1; ++o) {
      for (uint32_t c = 0; c < cout; ++c) acc[c] = bias != nullptr ? bias[c] : 0.0f;
      for (uint32_t k = 0; k < map.kernel; ++k) {
        const int32_t i = map.idx[size_t{o} * map.kernel + k];
        if (i < 0) continue;
        for (uint32_t ci = 0; ci < cin; ++ci) {
          const float s = x[size_t(i) * cin + ci];
          const float* w = W + (size_t{k} * cin + ci) * cout;
          for (uint32_t c = 0; c < cout; ++c) acc[c] = simd::madd(acc[c], s, w[c]);
        }
      }
      std::memcpy(y + size_t{o} * cout, acc.data(), cout * sizeof(float));
    }
  });
}

// CSR transpose of `map` into offsets/pairs (ascending (o, k) per input row).
void transpose_into(const KernelMap& map, std::vector<uint32_t>& offsets, std::vector<uint32_t>& pairs) {
  offsets.assign(size_t{map.in_count} + 1, 0);
  const size_t entries = size_t{map.out_count} * map.kernel;
  const int32_t* idx = map.idx.data();
  for (size_t e = 0; e < entries; ++e) {
    if (idx[e] >= 0) ++offsets[size_t(idx[e]) + 1];
  }
  for (size_t i = 0; i < map.in_count; ++i) offsets[i + 1] += offsets[i];
  pairs.resize(offsets[map.in_count]);
  std::vector<uint32_t> cursor(offsets.begin(), offsets.end() - 1);
  for (size_t e = 0; e < entries; ++e) {
    if (idx[e] >= 0) pairs[cursor[size_t(idx[e])]++] = static_cast<uint32_t>(e);
  }
}

// t[i][k] = the output reading input i through k, or -1; false when some input
// is read twice through one offset (then only the CSR transpose can hold it).
bool dense_transpose(const KernelMap& map, std::vector<int32_t>& t) {
  const uint32_t kk = map.kernel;
  t.assign(size_t{map.in_count} * kk, -1);
  const int32_t* idx = map.idx.data();
  for (uint32_t o = 0; o < map.out_count; ++o) {
    const int32_t* row = idx + size_t{o} * kk;
    for (uint32_t k = 0; k < kk; ++k) {
      if (row[k] < 0) continue;
      int32_t& slot = t[size_t(row[k]) * kk + k];
      if (slot >= 0) return false;
      slot = static_cast<int32_t>(o);
    }
  }
  return true;
}

constexpr uint32_t kNormBlock = 2048;

}  // namespace

// ================================================================= CoordSet

void CoordSet::assign(std::vector<Coord> coords, CoordIndex index) {
  sort_unique(coords);
  coords_ = std::move(coords);
  if (index == CoordIndex::sorted_only) {
    table_.clear();
    mask_ = 0;
    return;
  }
  size_t cap = 16;
  while (cap < 2 * coords_.size()) cap <<= 1;
  table_.assign(cap, -1);
  mask_ = static_cast<uint32_t>(cap - 1);
  for (size_t i = 0; i < coords_.size(); ++i) {
    uint32_t h = static_cast<uint32_t>(coord_hash(coords_[i])) & mask_;
    while (table_[h] != -1) h = (h + 1) & mask_;
    table_[h] = static_cast<int32_t>(i);
  }
}

int32_t CoordSet::find(const Coord& c) const {
  if (table_.empty()) {
    const auto it = std::lower_bound(coords_.begin(), coords_.end(), c, coord_less);
    return it != coords_.end() && *it == c ? static_cast<int32_t>(it - coords_.begin()) : -1;
  }
  uint32_t h = static_cast<uint32_t>(coord_hash(c)) & mask_;
  for (;;) {
    const int32_t i = table_[h];
    if (i < 0 || coords_[size_t(i)] == c) return i;
    h = (h + 1) & mask_;
  }
}

// ================================================================= maps

void KernelMap::build_transpose() { transpose_into(*this, t_offsets, t_pairs); }

const std::vector<Coord>& offsets_3x3x3() {
  static const std::vector<Coord> off = [] {
    std::vector<Coord> o;
    for (int32_t z = -1; z <= 1; ++z)
      for (int32_t y = -1; y <= 1; ++y)
        for (int32_t x = -1; x <= 1; ++x) o.push_back(Coord{0, x, y, z});
    return o;
  }();
  return off;
}

const std::vector<Coord>& offsets_l1_ball2() {
  static const std::vector<Coord> off = [] {
    std::vector<Coord> o;
    for (int32_t z = -2; z <= 2; ++z)
      for (int32_t y = -2; y <= 2; ++y)
        for (int32_t x = -2; x <= 2; ++x)
          if (std::abs(x) + std::abs(y) + std::abs(z) <= 2) o.push_back(Coord{0, x, y, z});
    return o;
  }();
  return off;
}

void gather_map(const CoordSet& in, const CoordSet& out, const std::vector<Coord>& offsets, KernelMap& map,
                const Parallel& par) {
  build_gather(in, out, offsets, 1, map, par);
  map.self_transpose = &in == &out && offsets_symmetric(offsets);
}

KernelMap gather_map(const CoordSet& in, const CoordSet& out, const std::vector<Coord>& offsets) {
  KernelMap m;
  gather_map(in, out, offsets, m, Parallel());
  return m;
}

void submanifold_map(const CoordSet& s, KernelMap& map, const Parallel& par) {
  gather_map(s, s, offsets_3x3x3(), map, par);
}

KernelMap submanifold_map(const CoordSet& s) {
  KernelMap m;
  submanifold_map(s, m, Parallel());
  return m;
}

void downsample_coords(const CoordSet& fine, CoordSet& coarse) {
  std::vector<Coord> c;
  c.reserve(fine.size() / 2 + 1);
  for (const Coord& f : fine.coords()) {
    const Coord p{f.b, floor_div2(f.x), floor_div2(f.y), floor_div2(f.z)};
    // Sorted input: children of one parent along x are adjacent; skip repeats.
    if (c.empty() || !(c.back() == p)) c.push_back(p);
  }
  coarse.assign(std::move(c));
}

void dilate_coords(const CoordSet& s, const std::vector<Coord>& offsets, CoordSet& out, const Parallel& par,
                   CoordIndex index) {
  int32_t reach = 0;
  for (const Coord& c : offsets) reach = std::max({reach, std::abs(c.x), std::abs(c.y), std::abs(c.z)});
  struct Box {
    uint32_t begin, end;
    int32_t x0, y0, z0;
    int64_t nx, ny, nz;
  };
  std::vector<Box> boxes;
  double volume = 0.0;  // the largest box, in double: far-apart points must not overflow
  for (uint32_t i = 0; i < s.size();) {
    Box bx{i, i, s[i].x, s[i].y, s[i].z, 0, 0, 0};
    int32_t hi[3] = {s[i].x, s[i].y, s[i].z};
    for (; i < s.size() && s[i].b == s[bx.begin].b; ++i) {
      bx.x0 = std::min(bx.x0, s[i].x);
      bx.y0 = std::min(bx.y0, s[i].y);
      bx.z0 = std::min(bx.z0, s[i].z);
      hi[0] = std::max(hi[0], s[i].x);
      hi[1] = std::max(hi[1], s[i].y);
      hi[2] = std::max(hi[2], s[i].z);
    }
    bx.end = i;
    bx.nx = static_cast<int64_t>(hi[0]) - bx.x0 + 1 + 2 * reach;
    bx.ny = static_cast<int64_t>(hi[1]) - bx.y0 + 1 + 2 * reach;
    bx.nz = static_cast<int64_t>(hi[2]) - bx.z0 + 1 + 2 * reach;
    bx.x0 -= reach;
    bx.y0 -= reach;
    bx.z0 -= reach;
    volume = std::max(volume, static_cast<double>(bx.nx) * static_cast<double>(bx.ny) * static_cast<double>(bx.nz));
    boxes.push_back(bx);
  }
  std::vector<Coord> c;
  const size_t n = s.size();
  const size_t limit = std::min<size_t>(size_t{1} << 26, std::max<size_t>(size_t{1} << 20, 256 * n));
  if (volume > static_cast<double>(limit)) {
    c.reserve(n * offsets.size());
    for (const Coord& p : s.coords())
      for (const Coord& o : offsets) c.push_back(Coord{p.b, p.x + o.x, p.y + o.y, p.z + o.z});
    out.assign(std::move(c), index);
    return;
  }
  // One sample a task, each in a grid of its thread kept all zero between uses;
  // the samples' lists are joined in sample order.
  thread_local std::vector<std::vector<Coord>> per_box;
  if (per_box.size() < boxes.size()) per_box.resize(boxes.size());
  std::vector<Coord>* lists = per_box.data();
  par.for_each(static_cast<uint32_t>(boxes.size()), [&](uint32_t task) {
    thread_local std::vector<uint8_t> grid;
    const Box& bx = boxes[task];
    const size_t cells = static_cast<size_t>(bx.nx * bx.ny * bx.nz);
    if (grid.size() < cells) grid.resize(cells, 0);
    for (uint32_t i = bx.begin; i < bx.end; ++i) {
      const Coord& p = s[i];
      for (const Coord& o : offsets) {
        const int64_t x = p.x + o.x - bx.x0, y = p.y + o.y - bx.y0, z = p.z + o.z - bx.z0;
        grid[static_cast<size_t>((z * bx.ny + y) * bx.nx + x)] = 1;
      }
    }
    std::vector<Coord>& list = lists[task];
    list.clear();
    const int32_t b = s[bx.begin].b;
    size_t cell = 0;
    for (int64_t z = 0; z < bx.nz; ++z)
      for (int64_t y = 0; y < bx.ny; ++y)
        for (int64_t x = 0; x < bx.nx; ++x, ++cell) {
          if (grid[cell] == 0) continue;
          grid[cell] = 0;
          list.push_back(Coord{b, static_cast<int32_t>(bx.x0 + x), static_cast<int32_t>(bx.y0 + y),
                               static_cast<int32_t>(bx.z0 + z)});
        }
  });
  size_t total = 0;
  for (size_t t = 0; t < boxes.size(); ++t) total += lists[t].size();
  c.reserve(total);
  for (size_t t = 0; t < boxes.size(); ++t) c.insert(c.end(), lists[t].begin(), lists[t].end());
  out.assign(std::move(c), index);  // already sorted: assign only checks
}

void down_map(const CoordSet& fine, const CoordSet& coarse, KernelMap& map, const Parallel& par) {
  build_gather(fine, coarse, offsets_2x2x2(), 2, map, par);
}

KernelMap down_map(const CoordSet& fine, const CoordSet& coarse) {
  KernelMap m;
  down_map(fine, coarse, m, Parallel());
  return m;
}

void up_map(const CoordSet& coarse, const CoordSet& fine, KernelMap& map, const Parallel& par) {
  reset_map(map, 8, fine.size(), coarse.size());
  const NeighborIndex index(coarse, 0);
  const uint32_t blocks = static_cast<uint32_t>((fine.size() + kMapBlock - 1) / kMapBlock);
  par.for_each(blocks, [&](uint32_t blk) {
    const size_t f1 = std::min(fine.size(), (size_t{blk} + 1) * kMapBlock);
    for (size_t f = size_t{blk} * kMapBlock; f < f1; ++f) {
      const Coord& c = fine[f];
      const int32_t px = floor_div2(c.x), py = floor_div2(c.y), pz = floor_div2(c.z);
      const int32_t k = ((c.z - 2 * pz) * 2 + (c.y - 2 * py)) * 2 + (c.x - 2 * px);
      int32_t* row = map.idx.data() + f * 8;
      std::fill(row, row + 8, -1);
      row[k] = index.find(c.b, px, py, pz);
    }
  });
}

KernelMap up_map(const CoordSet& coarse, const CoordSet& fine) {
  KernelMap m;
  up_map(coarse, fine, m, Parallel());
  return m;
}

// ================================================================= conv

int conv_simd_level() { return g_simd_level.get(); }
void set_conv_simd_level(int level) { g_simd_level.set(level); }

void conv_forward(const KernelMap& map, const float* x, uint32_t cin, const float* W, const float* bias,
                  uint32_t cout, float* y, const Parallel& par) {
  if (map.out_count == 0 || cout == 0) return;
  if (map.kernel > kListMax) {
    conv_forward_scalar(map, x, cin, W, bias, cout, y, par);
    return;
  }
  thread_local std::vector<float> wpack, bpad;
  pack_weights(
      map.kernel, cin, cout, [&](uint32_t k, uint32_t i, uint32_t c) { return W[(size_t{k} * cin + i) * cout + c]; },
      wpack);
  ConvArgs a;
  a.src = x;
  a.inner = cin;
  a.w = wpack.data();
  a.kernel = map.kernel;
  a.ldw = round16(cout);
  a.width = cout;
  a.out = y;
  if (bias != nullptr) {
    bpad.assign(a.ldw, 0.0f);
    std::memcpy(bpad.data(), bias, cout * sizeof(float));
    a.bias = bpad.data();
  }
  const int32_t* idx = map.idx.data();
  run_table(map.out_count, a, idx, false, par);
}

void conv_transpose_accumulate(const KernelMap& map, const float* dy, uint32_t cout, const float* W, uint32_t cin,
                               float* dx, const Parallel& par, bool accumulate) {
  if (map.in_count == 0 || cin == 0 || cout == 0) return;
  const uint32_t kk = map.kernel;
  // Transposed weights: inner = cout, output columns = cin.
  auto get = [&](uint32_t k, uint32_t co, uint32_t ci) { return W[(size_t{k} * cin + ci) * cout + co]; };
  thread_local std::vector<int32_t> tl_dense;
  std::vector<int32_t>& dense = tl_dense;
  const bool self = map.self_transpose && map.in_count == map.out_count && kk <= kListMax;
  const bool given = !self && kk <= kListMax && map.transpose_idx.size() == size_t{map.in_count} * kk;
  // A dense in_count x kernel transpose (one pass, no sort) serves every map
  // whose outputs read an input at most once per offset: all builders here.
  const bool use_dense = !self && !given && kk <= kListMax && dense_transpose(map, dense);
  if (self || given || use_dense) {
    thread_local std::vector<float> wpack;
    pack_weights(kk, cout, cin, get, wpack);
    ConvArgs a;
    a.src = dy;
    a.inner = cout;
    a.w = wpack.data();
    a.kernel = kk;
    a.ldw = round16(cin);
    a.width = cin;
    a.out = dx;
    a.accumulate = accumulate;
    if (self) {
      // Input i feeds output idx[i][kk-1-k] through k (symmetric offsets, one set).
      run_table(map.in_count, a, map.idx.data(), true, par);
    } else if (given) {
      run_table(map.in_count, a, map.transpose_idx.data(), map.transpose_mirrored, par);
    } else {
      run_table(map.in_count, a, dense.data(), false, par);
    }
    return;
  }
  // General maps: the CSR transpose on a scalar path (pairs ascending, then co).
  thread_local std::vector<uint32_t> tmp_offsets, tmp_pairs;
  const bool built = map.t_offsets.size() == size_t{map.in_count} + 1;
  if (!built) transpose_into(map, tmp_offsets, tmp_pairs);
  const uint32_t* offsets = built ? map.t_offsets.data() : tmp_offsets.data();
  const uint32_t* pairs = built ? map.t_pairs.data() : tmp_pairs.data();
  const uint32_t tasks = (map.in_count + kBlockRows - 1) / kBlockRows;
  par.for_each(tasks, [&](uint32_t t) {
    std::vector<float> acc(cin);
    const uint32_t i1 = std::min(map.in_count, (t + 1) * kBlockRows);
    for (uint32_t i = t * kBlockRows; i < i1; ++i) {
      std::fill(acc.begin(), acc.end(), 0.0f);
      for (uint32_t p = offsets[i]; p < offsets[i + 1]; ++p) {
        const uint32_t o = pairs[p] / kk, k = pairs[p] % kk;
        for (uint32_t co = 0; co < cout; ++co)
          for (uint32_t ci = 0; ci < cin; ++ci) acc[ci] += dy[size_t{o} * cout + co] * get(k, co, ci);
      }
      for (uint32_t ci = 0; ci < cin; ++ci) dx[size_t{i} * cin + ci] = (accumulate ? dx[size_t{i} * cin + ci] : 0.0f) + acc[ci];
    }
  });
}

// ================================================================= group norm

void group_norm_forward(const float* x, uint32_t n, uint32_t channels, uint32_t groups, const int32_t* sample_of,
                        uint32_t samples, const float* gamma, const float* beta, float eps, float* y,
                        float* saved_mean, float* saved_rstd, const Parallel& par) {
  if (channels == 0 || groups == 0 || samples == 0) return;
  const uint32_t cpg = channels / groups;
  const size_t sg = size_t{samples} * groups;
  // Per-block partial sums in double, merged in block order: thread-independent.
  const uint32_t blocks = (n + kNormBlock - 1) / kNormBlock;
  // The calling thread's buffer (tasks must not name the thread_local itself).
  thread_local std::vector<double> tl_partial;
  std::vector<double>& partial = tl_partial;
  partial.assign(size_t{blocks} * sg * 2, 0.0);
  par.for_each(blocks, [&](uint32_t blk) {
    double* p = partial.data() + size_t{blk} * sg * 2;
    const uint32_t i1 = std::min(n, (blk + 1) * kNormBlock);
    for (uint32_t i = blk * kNormBlock; i < i1; ++i) {
      const float* row = x + size_t{i} * channels;
      double* ps = p + size_t(sample_of[i]) * groups * 2;
      for (uint32_t g = 0; g < groups; ++g) {
        double s = 0.0, q = 0.0;
        for (uint32_t c = g * cpg; c < (g + 1) * cpg; ++c) {
          s += row[c];
          q += double{row[c]} * row[c];
        }
        ps[2 * g] += s;
        ps[2 * g + 1] += q;
      }
    }
  });
  std::vector<double> total(sg * 2, 0.0);
  std::vector<uint32_t> count(samples, 0);
  for (uint32_t i = 0; i < n; ++i) ++count[size_t(sample_of[i])];
  for (uint32_t blk = 0; blk < blocks; ++blk)
    for (size_t e = 0; e < sg * 2; ++e) total[e] += partial[size_t{blk} * sg * 2 + e];
  // y = x * scale + shift per (sample, channel).
  std::vector<float> scale(size_t{samples} * channels), shift(size_t{samples} * channels);
  for (uint32_t s = 0; s < samples; ++s) {
    const double m = static_cast<double>(count[s]) * cpg;
    for (uint32_t g = 0; g < groups; ++g) {
      const size_t e = size_t{s} * groups + g;
      const double mean = m > 0 ? total[2 * e] / m : 0.0;
      const double var = m > 0 ? std::max(0.0, total[2 * e + 1] / m - mean * mean) : 0.0;
      const double rstd = 1.0 / std::sqrt(var + double{eps});
      if (saved_mean != nullptr) saved_mean[e] = static_cast<float>(mean);
      if (saved_rstd != nullptr) saved_rstd[e] = static_cast<float>(rstd);
      for (uint32_t c = g * cpg; c < (g + 1) * cpg; ++c) {
        const double a = double{gamma != nullptr ? gamma[c] : 1.0f} * rstd;
        scale[size_t{s} * channels + c] = static_cast<float>(a);
        shift[size_t{s} * channels + c] = static_cast<float>(double{beta != nullptr ? beta[c] : 0.0f} - mean * a);
      }
    }
  }
  par.for_each(blocks, [&](uint32_t blk) {
    const uint32_t i1 = std::min(n, (blk + 1) * kNormBlock);
    for (uint32_t i = blk * kNormBlock; i < i1; ++i) {
      const float* a = scale.data() + size_t(sample_of[i]) * channels;
      const float* b = shift.data() + size_t(sample_of[i]) * channels;
      const float* xr = x + size_t{i} * channels;
      float* yr = y + size_t{i} * channels;
      for (uint32_t c = 0; c < channels; ++c) yr[c] = xr[c] * a[c] + b[c];
    }
  });
}

// ================================================================= activations

void relu_forward(const float* x, size_t count, float* y, const Parallel& par) {
  par.for_ranges(count, kElementwiseChunk, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) y[i] = x[i] > 0.0f ? x[i] : 0.0f;
  });
}

}  // namespace exg::gca
