#include "generate/generation_cache.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <type_traits>

#include "generate/assemble/transform_scene.h"
#include "core/crc32.h"
#include "core/random.h"

namespace exg {
namespace {

constexpr char kEntryMagic[4] = {'E', 'X', 'G', 'C'};
constexpr uint32_t kEntryFormat = 1;

#pragma pack(push, 1)
struct EntryHeader {
  char magic[4];
  uint32_t format;
  uint64_t key_a, key_b;
  uint32_t sh_degree;
  uint32_t reserved;
  uint64_t count;
  uint32_t payload_crc;
  uint32_t header_crc;  // of this header with header_crc = 0
};
#pragma pack(pop)
static_assert(sizeof(EntryHeader) == 48, "entry header layout is part of the format");

// Two independent 64-bit digests of the same byte stream: a 128-bit key.
struct KeyHasher {
  uint64_t a = 0x6a09e667f3bcc908ull, b = 0xbb67ae8584caa73bull;
  void bytes(const void* p, size_t n) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) {
      a = (a ^ c[i]) * 1099511628211ull;
      b = splitmix64(b ^ c[i]);
    }
  }
  template <class T>
  void value(const T& v) {
    static_assert(std::is_arithmetic<T>::value || std::is_enum<T>::value, "hash fields one by one");
    bytes(&v, sizeof v);
  }
};

size_t floats_per_splat(uint32_t sh_degree) { return 3 + 3 + 4 + 1 + 3 * static_cast<size_t>(sh_coeff_count(static_cast<int>(sh_degree))); }

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

std::string CacheKey::name() const {
  char s[33];
  std::snprintf(s, sizeof s, "%016llx%016llx", static_cast<unsigned long long>(a), static_cast<unsigned long long>(b));
  return s;
}

namespace {
void hash_params(KeyHasher& h, const GenerationConfig& p);
}  // namespace

CacheKey generation_cache_key(const Bundle& bundle, const VoxelSet& cond, const GenerationConfig& p) {
  KeyHasher h;
  h.value(kGeneratorVersion);
  h.value(bundle.content_id());
  h.value(cond.resolution);
  h.value(cond.keys.size());
  h.bytes(cond.keys.data(), cond.keys.size() * sizeof(uint32_t));
  h.value(cond.features.size());
  h.bytes(cond.features.data(), cond.features.size() * sizeof(float));
  hash_params(h, p);
  return CacheKey{h.a, h.b};
}

CacheKey digest_bytes(const void* bytes, size_t size) {
  KeyHasher h;
  h.value(size);
  h.bytes(bytes, size);
  return CacheKey{h.a, h.b};
}

CacheKey tile_cache_key(const Bundle& bundle, const CacheKey& region, const int32_t tile_xyz[3], uint32_t margin,
                        float cell_size, const GenerationConfig& p) {
  KeyHasher h;
  h.value(kGeneratorVersion);
  h.value(kTiledGeneratorVersion);
  h.value(bundle.content_id());
  h.value(region.a);
  h.value(region.b);
  for (int k = 0; k < 3; ++k) h.value(tile_xyz[k]);
  h.value(margin);
  h.value(cell_size);
  hash_params(h, p);
  return CacheKey{h.a, h.b};
}

namespace {
void hash_params(KeyHasher& h, const GenerationConfig& p) {
  // Every parameter that can change the canonical scene's bytes (the
  // placement is applied after the cache, the budget only refuses). A field
  // added to the configuration must be added here: the size check says so.
  static_assert(sizeof(GenerationConfig) == 128, "new generation parameter: add it to the cache key");
  h.value(p.seed);
  h.value(p.gca_steps);
  h.value(p.gca_mode_steps);
  h.value(p.max_gca_voxels);
  h.value(p.patch_iterations);
  h.value(p.vote_iterations);
  h.value(p.feature_weight);
  h.value(p.geometry_limit_sq);
  h.value(p.search);
  h.value(p.fast_rounds);
  h.value(p.fast_cold_rounds);
  h.value(p.fast_random);
  h.value(p.keep_coverage);
  h.value(p.coarse_context);
  h.value(p.source_balance);
  h.value(p.max_scale_voxels);
}
}  // namespace

CacheBlob::~CacheBlob() {
  if (map_) munmap(map_, map_size_);
}

bool FolderCacheStore::read(const std::string& name, CacheBlob& bytes) const {
  const int fd = open((folder_ + "/" + name + ".exgc").c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  struct stat st;
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    close(fd);
    return false;
  }
  // An empty file maps nothing: it reads as zero bytes (refused as truncated).
  // A file replaced while mapped keeps this mapping's inode (rename, never
  // rewrite in place), so the bytes cannot change under the reader.
  const size_t size = static_cast<size_t>(st.st_size);
  void* m = size ? mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0) : MAP_FAILED;
  close(fd);
  if (m != MAP_FAILED) bytes.map(m, size);
  return true;
}

Status FolderCacheStore::write(const std::string& name, const std::vector<uint8_t>& bytes) const {
  // A temporary unique to this process and call, then an atomic rename: two
  // threads storing the same entry each rename a whole file over it.
  static std::atomic<uint64_t> counter{0};
  const std::string path = folder_ + "/" + name + ".exgc";
  const std::string tmp = path + ".tmp." + std::to_string(static_cast<long>(getpid())) + "." +
                          std::to_string(counter.fetch_add(1, std::memory_order_relaxed));
  const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return Status(StatusCode::io_error, "generation cache: cannot create " + tmp + ": " + std::strerror(errno));
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w <= 0) break;
    done += static_cast<size_t>(w);
  }
  const bool ok = done == bytes.size() && fsync(fd) == 0;
  close(fd);
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    unlink(tmp.c_str());
    return Status(StatusCode::io_error, "generation cache: cannot write " + path);
  }
  return Status();
}

std::vector<uint8_t> encode_cache_entry(const CacheKey& key, const GaussianScene& s) {
  const size_t n = s.size();
  const std::vector<float>* arrays[5] = {&s.positions, &s.log_scales, &s.rotations, &s.opacity_logits, &s.sh};
  std::vector<uint8_t> out(sizeof(EntryHeader));
  for (const std::vector<float>* a : arrays) {
    const uint8_t* p = reinterpret_cast<const uint8_t*>(a->data());
    out.insert(out.end(), p, p + a->size() * sizeof(float));
  }
  EntryHeader h;
  std::memset(&h, 0, sizeof h);
  std::memcpy(h.magic, kEntryMagic, 4);
  h.format = kEntryFormat;
  h.key_a = key.a;
  h.key_b = key.b;
  h.sh_degree = static_cast<uint32_t>(s.sh_degree);
  h.count = n;
  h.payload_crc = crc32(out.data() + sizeof h, out.size() - sizeof h);
  h.header_crc = crc32(&h, sizeof h);
  std::memcpy(out.data(), &h, sizeof h);
  return out;
}

Status decode_cache_entry(const CacheKey& key, const uint8_t* bytes, size_t size, GaussianScene& s) {
  auto bad = [&](const std::string& why) { return Status(StatusCode::malformed, "cache entry " + key.name() + ": " + why); };
  if (size < sizeof(EntryHeader)) return bad(std::to_string(size) + " bytes, shorter than its header (truncated)");
  EntryHeader h;
  std::memcpy(&h, bytes, sizeof h);
  if (std::memcmp(h.magic, kEntryMagic, 4) != 0) return bad("not a cache entry (bad magic)");
  if (h.format != kEntryFormat) return bad("entry format " + std::to_string(h.format) + ", this runtime writes " + std::to_string(kEntryFormat));
  EntryHeader zeroed = h;
  zeroed.header_crc = 0;
  if (crc32(&zeroed, sizeof zeroed) != h.header_crc) return bad("header checksum mismatch (damaged)");
  if (h.key_a != key.a || h.key_b != key.b) return bad("holds another key");
  if (h.sh_degree > 3 || h.reserved != 0) return bad("bad SH degree or reserved field");
  const size_t per = floats_per_splat(h.sh_degree) * sizeof(float);
  const size_t payload = size - sizeof h;
  if (h.count > payload / per || h.count * per != payload)
    return bad(std::to_string(payload) + " payload bytes for " + std::to_string(h.count) + " splats (truncated?)");
  if (crc32(bytes + sizeof h, payload) != h.payload_crc) return bad("payload checksum mismatch (damaged)");
  const size_t n = static_cast<size_t>(h.count);
  s = GaussianScene();
  s.sh_degree = static_cast<int>(h.sh_degree);
  s.axes = s.source_axes = AxisConvention::rub;  // entries hold canonical scenes: +y up, as assembly makes them
  std::vector<float>* arrays[5] = {&s.positions, &s.log_scales, &s.rotations, &s.opacity_logits, &s.sh};
  const size_t widths[5] = {3, 3, 4, 1, 3 * static_cast<size_t>(sh_coeff_count(s.sh_degree))};
  const uint8_t* at = bytes + sizeof h;
  for (int i = 0; i < 5; ++i) {
    const float* first = reinterpret_cast<const float*>(at);  // the format keeps every array 4-byte aligned
    arrays[i]->assign(first, first + n * widths[i]);
    at += n * widths[i] * sizeof(float);
  }
  return Status();
}

Status generate_scene_cached(const Bundle& bundle, const std::function<Status(const PreparedExemplar*&)>& prepared,
                             const VoxelSet& cond, const GenerationConfig& p, const Parallel& par,
                             const CacheStore& store, GaussianScene& out, SceneGenerateStats* stats,
                             CacheOutcome& outcome) {
  const auto t0 = std::chrono::steady_clock::now();
  outcome = CacheOutcome();
  if (!(p.placement.scale > 0 && std::isfinite(p.placement.scale)))
    return Status(StatusCode::invalid_argument, "the placement's scale must be positive and finite");
  const CacheKey key = generation_cache_key(bundle, cond, p);
  CacheBlob bytes;
  if (store.read(key.name(), bytes)) {
    const Status st = decode_cache_entry(key, bytes.data(), bytes.size(), out);
    if (st.ok()) {
      const Status budget = check_result_budget(out.size(), out.sh_degree, p.memory_budget_bytes);
      if (!budget.ok()) {
        out = GaussianScene();
        return budget;
      }
      transform_scene(p.placement, out);
      outcome.hit = true;
      if (stats) {
        *stats = SceneGenerateStats();
        stats->conditioning_cells = static_cast<uint32_t>(cond.size());
        stats->splats = out.size();
        stats->assemble_ms = stats->total_ms = ms_since(t0);
      }
      return Status();
    }
    outcome.problem = st.message() + "; regenerated";
  }
  const PreparedExemplar* ex = nullptr;
  EXG_RETURN_IF_ERROR(prepared(ex));
  SceneGenerateStats st;
  EXG_RETURN_IF_ERROR(generate_canonical_scene(*ex, cond, p, par, out, &st));
  const Status stored = store.write(key.name(), encode_cache_entry(key, out));
  if (!stored.ok()) outcome.problem += (outcome.problem.empty() ? "" : "; ") + stored.message();
  transform_scene(p.placement, out);
  st.total_ms = ms_since(t0);
  if (stats) *stats = st;
  return Status();
}

}  // namespace exg
