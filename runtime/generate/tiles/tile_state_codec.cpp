#include "generate/tiles/tile_state_codec.h"

#include <cstring>
#include <string>

#include "core/crc32.h"

namespace exg::tiles {
namespace {

constexpr char kMagic[4] = {'E', 'X', 'G', 'T'};
constexpr uint32_t kFormat = 1;

struct Header {
  char magic[4];
  uint32_t format;
  uint64_t key_a, key_b;
  uint64_t payload_size;
  uint32_t payload_crc;
  uint32_t header_crc;  // of this header with the field zeroed
};
static_assert(sizeof(Header) == 40, "the state entry header is 40 bytes");

class Writer {
 public:
  std::vector<uint8_t> bytes;
  template <class T>
  void value(const T& v) {
    const size_t at = bytes.size();
    bytes.resize(at + sizeof v);
    std::memcpy(bytes.data() + at, &v, sizeof v);
  }
  template <class T>
  void array(const std::vector<T>& v) {
    value(static_cast<uint64_t>(v.size()));
    const size_t at = bytes.size();
    bytes.resize(at + v.size() * sizeof(T));
    if (!v.empty()) std::memcpy(bytes.data() + at, v.data(), v.size() * sizeof(T));
  }
  void cell(const CellCoord& c) { value(c.x), value(c.y), value(c.z); }
  void core(const CoreVoxels& c) {
    cell(c.tile);
    value(c.voxels.resolution);
    array(c.voxels.keys);
    array(c.voxels.features);
    array(c.source);
    array(c.distance);
  }
};

class Reader {
 public:
  Reader(const uint8_t* at, size_t size) : at_(at), left_(size) {}
  template <class T>
  bool value(T& v) {
    if (left_ < sizeof v) return false;
    std::memcpy(&v, at_, sizeof v);
    at_ += sizeof v, left_ -= sizeof v;
    return true;
  }
  template <class T>
  bool array(std::vector<T>& v) {
    uint64_t n = 0;
    if (!value(n) || n > left_ / sizeof(T)) return false;
    v.resize(static_cast<size_t>(n));
    if (n) std::memcpy(v.data(), at_, static_cast<size_t>(n) * sizeof(T));
    at_ += n * sizeof(T), left_ -= static_cast<size_t>(n) * sizeof(T);
    return true;
  }
  bool cell(CellCoord& c) { return value(c.x) && value(c.y) && value(c.z); }
  bool core(CoreVoxels& c) {
    if (!cell(c.tile) || !value(c.voxels.resolution) || !array(c.voxels.keys) || !array(c.voxels.features) ||
        !array(c.source) || !array(c.distance))
      return false;
    const size_t n = c.voxels.keys.size();
    return (c.voxels.features.empty() || c.voxels.features.size() == 8 * n) && c.source.size() == n &&
           c.distance.size() == n;
  }
  size_t left() const { return left_; }

 private:
  const uint8_t* at_;
  size_t left_;
};

}  // namespace

CacheKey tile_state_key(const CacheKey& tile_key) {
  const uint64_t words[3] = {tile_key.a, tile_key.b, 0x5354415445ull /* "STATE" */};
  return digest_bytes(words, sizeof words);
}

std::vector<uint8_t> encode_tile_state(const CacheKey& key, const TileResult& r) {
  Writer w;
  w.cell(r.tile);
  w.core(r.core);
  w.value(static_cast<uint32_t>(r.claimed.size()));
  for (const CoreVoxels& c : r.claimed) w.core(c);
  w.value(static_cast<uint32_t>(r.trajectory.size()));
  for (const gca::StateCells& s : r.trajectory) {
    w.array(s.voxels);
    w.array(s.features);
  }
  w.value(r.ms);
  w.value(r.window_voxels);
  Header h;
  std::memcpy(h.magic, kMagic, 4);
  h.format = kFormat;
  h.key_a = key.a, h.key_b = key.b;
  h.payload_size = w.bytes.size();
  h.payload_crc = crc32(w.bytes.data(), w.bytes.size());
  h.header_crc = 0;
  h.header_crc = crc32(&h, sizeof h);
  std::vector<uint8_t> out(sizeof h + w.bytes.size());
  std::memcpy(out.data(), &h, sizeof h);
  if (!w.bytes.empty()) std::memcpy(out.data() + sizeof h, w.bytes.data(), w.bytes.size());
  return out;
}

Status decode_tile_state(const CacheKey& key, const CellCoord& expected, const uint8_t* bytes, size_t size, TileResult& out) {
  auto bad = [&](const std::string& why) { return Status(StatusCode::malformed, "tile state entry " + key.name() + ": " + why); };
  if (size < sizeof(Header)) return bad(std::to_string(size) + " bytes, shorter than its header (truncated)");
  Header h;
  std::memcpy(&h, bytes, sizeof h);
  if (std::memcmp(h.magic, kMagic, 4) != 0) return bad("not a tile state entry (bad magic)");
  if (h.format != kFormat) return bad("entry format " + std::to_string(h.format) + ", this runtime writes " + std::to_string(kFormat));
  Header zeroed = h;
  zeroed.header_crc = 0;
  if (crc32(&zeroed, sizeof zeroed) != h.header_crc) return bad("header checksum mismatch (damaged)");
  if (h.key_a != key.a || h.key_b != key.b) return bad("holds another key");
  if (h.payload_size != size - sizeof h) return bad(std::to_string(size - sizeof h) + " payload bytes, the header says " +
                                                    std::to_string(h.payload_size) + " (truncated?)");
  if (crc32(bytes + sizeof h, size - sizeof h) != h.payload_crc) return bad("payload checksum mismatch (damaged)");
  Reader r(bytes + sizeof h, size - sizeof h);
  TileResult t;
  uint32_t claimed = 0, steps = 0;
  if (!r.cell(t.tile) || !r.core(t.core) || !r.value(claimed) || claimed > 26) return bad("malformed core");
  t.claimed.resize(claimed);
  for (CoreVoxels& c : t.claimed)
    if (!r.core(c)) return bad("malformed claimed band");
  if (!r.value(steps) || steps > 1024) return bad("malformed trajectory");
  t.trajectory.resize(steps);
  for (gca::StateCells& s : t.trajectory)
    if (!r.array(s.voxels) || !r.array(s.features) || s.features.size() != 8 * s.voxels.size()) return bad("malformed trajectory");
  if (!r.value(t.ms) || !r.value(t.window_voxels) || r.left() != 0) return bad("malformed tail");
  if (t.tile != expected) return bad("holds another tile");
  out = std::move(t);
  return Status();
}

}  // namespace exg::tiles
