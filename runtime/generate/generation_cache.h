// A cache of generation results, for level loads: the second load of a level
// reads each volume's splats instead of generating them. An entry is keyed by
// everything that decides its bytes: the bundle's content (Bundle::content_id),
// the conditioning cells, every generation parameter and the generator's
// version. The placement is not in the key: entries hold the canonical scene
// and the placement is applied on reading, so the bytes equal an uncached
// generation's and one entry serves every placement of a volume.
//
// Entry file (little-endian): "EXGC", format 1, the key, SH degree, splat
// count, CRC-32 of the payload, CRC-32 of this header; then positions,
// log-scales, rotations, opacity logits and SH as float arrays. A damaged,
// truncated or foreign entry is detected, reported and regenerated.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/status.h"
#include "generate/scene_generator.h"

namespace exg {

// Bumped whenever generation would give other bytes for the same inputs.
// 2: the Dice occupancy term of the patch distance; 3: the coarse context term.
constexpr uint32_t kGeneratorVersion = 3;

struct CacheKey {
  uint64_t a = 0, b = 0;
  std::string name() const;  // 32 hex digits: the entry's file name stem
  bool operator==(const CacheKey& o) const { return a == o.a && b == o.b; }
};

CacheKey generation_cache_key(const Bundle& bundle, const VoxelSet& conditioning, const GenerationConfig& params);

// Bumped whenever tiled generation (generate/tiles) would give other bytes for
// the same inputs, on top of kGeneratorVersion. 2: colours ranked as a Gray code;
// 3: keys from the tile's dependencies, not the whole lattice.
constexpr uint32_t kTiledGeneratorVersion = 3;

// A 128-bit digest of raw bytes (a tile's dependency record).
CacheKey digest_bytes(const void* bytes, size_t size);
// A tile of an exemplar-scale volume: its bytes follow from the bundle, what
// it depends on in the lattice (`region`: a digest of
// TiledGenerator::dependency_record), the tile's coordinate, the margin, the
// cell size (the output is in metres) and the generation parameters. (Its
// generator state is a second entry, generate/tiles/tile_state_codec.h.)
CacheKey tile_cache_key(const Bundle& bundle, const CacheKey& region, const int32_t tile_xyz[3], uint32_t margin,
                        float cell_size, const GenerationConfig& params);

// An entry's bytes as read: a read-only mapping of its file (no copy, no
// fresh pages to fault in: a hit's cost is then mostly the one copy into the
// result), or bytes the store owns.
class CacheBlob {
 public:
  CacheBlob() = default;
  ~CacheBlob();
  CacheBlob(const CacheBlob&) = delete;
  CacheBlob& operator=(const CacheBlob&) = delete;
  const uint8_t* data() const { return map_ ? static_cast<const uint8_t*>(map_) : owned_.data(); }
  size_t size() const { return map_ ? map_size_ : owned_.size(); }
  std::vector<uint8_t>& owned() { return owned_; }
  void map(void* address, size_t size) { map_ = address, map_size_ = size; }

 private:
  std::vector<uint8_t> owned_;
  void* map_ = nullptr;
  size_t map_size_ = 0;
};

// Where entries live: a folder (files NAME.exgc, written atomically), or the
// host's own storage.
class CacheStore {
 public:
  virtual ~CacheStore() = default;
  // false when there is no such entry (or it cannot be read).
  virtual bool read(const std::string& name, CacheBlob& bytes) const = 0;
  virtual Status write(const std::string& name, const std::vector<uint8_t>& bytes) const = 0;
};

class FolderCacheStore final : public CacheStore {
 public:
  explicit FolderCacheStore(std::string folder) : folder_(std::move(folder)) {}
  bool read(const std::string& name, CacheBlob& bytes) const override;
  Status write(const std::string& name, const std::vector<uint8_t>& bytes) const override;

 private:
  std::string folder_;
};

std::vector<uint8_t> encode_cache_entry(const CacheKey& key, const GaussianScene& canonical);
// The canonical scene of an entry; an error naming what is wrong when the bytes
// are not a whole, intact entry for this key.
Status decode_cache_entry(const CacheKey& key, const uint8_t* bytes, size_t size, GaussianScene& canonical);
inline Status decode_cache_entry(const CacheKey& key, const std::vector<uint8_t>& bytes, GaussianScene& canonical) {
  return decode_cache_entry(key, bytes.data(), bytes.size(), canonical);
}

struct CacheOutcome {
  bool hit = false;
  std::string problem;  // an entry that was refused (and regenerated) or could not be stored, for the log
};

// generate_scene through the cache. `prepared` yields the prepared exemplar and
// is called only on a miss (preparing a bundle is itself work a hit avoids).
// The budget applies to hits too.
Status generate_scene_cached(const Bundle& bundle, const std::function<Status(const PreparedExemplar*&)>& prepared,
                             const VoxelSet& conditioning, const GenerationConfig& params, const Parallel& par,
                             const CacheStore& store, GaussianScene& out, SceneGenerateStats* stats,
                             CacheOutcome& outcome);

}  // namespace exg
