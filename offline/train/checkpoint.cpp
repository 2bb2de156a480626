#include "train/checkpoint.h"

#include <cstring>
#include <sys/stat.h>

#include "core/crc32.h"
#include "util/file.h"

namespace exg::gca {
namespace {

constexpr char kMagic[8] = {'E', 'X', 'G', 'C', 'K', 'P', 'T', '1'};

template <class T>
void put(std::vector<uint8_t>& out, const T& v) {
  const size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &v, sizeof(T));
}

void put_floats(std::vector<uint8_t>& out, const std::vector<float>& v) {
  const size_t at = out.size();
  out.resize(at + v.size() * sizeof(float));
  if (!v.empty()) std::memcpy(out.data() + at, v.data(), v.size() * sizeof(float));
}

}  // namespace

bool checkpoint_exists(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0;
}

Status save_checkpoint(const std::string& path, const Weights& w, const AdamState& adam, uint32_t iteration) {
  std::vector<uint8_t> out(kMagic, kMagic + 8);
  const std::string cfg = w.config.describe();
  put(out, static_cast<uint32_t>(cfg.size()));
  out.insert(out.end(), cfg.begin(), cfg.end());
  put(out, iteration);
  put(out, adam.step);
  put(out, static_cast<uint64_t>(w.data.size()));
  put_floats(out, w.data);
  put_floats(out, adam.m);
  put_floats(out, adam.v);
  put(out, crc32(out.data(), out.size()));
  return write_file_atomic(path, out.data(), out.size());
}

Status load_checkpoint(const std::string& path, Weights& w, AdamState& adam, uint32_t& iteration) {
  std::vector<uint8_t> b;
  EXG_RETURN_IF_ERROR(read_file_bytes(path, b));
  auto bad = [&](const std::string& why) { return make_error(StatusCode::malformed, path, "checkpoint " + why); };
  if (b.size() < 8 + 4 + 4 || std::memcmp(b.data(), kMagic, 8) != 0) return bad("has a bad magic or is truncated");
  uint32_t crc;
  std::memcpy(&crc, b.data() + b.size() - 4, 4);
  if (crc32(b.data(), b.size() - 4) != crc) return make_error(StatusCode::corrupt, path, "checkpoint checksum mismatch");
  size_t pos = 8;
  uint32_t cfg_len;
  std::memcpy(&cfg_len, b.data() + pos, 4);
  pos += 4;
  if (cfg_len > b.size() - pos) return bad("is truncated");
  const std::string cfg(reinterpret_cast<const char*>(b.data() + pos), cfg_len);
  pos += cfg_len;
  if (cfg != w.config.describe())
    return make_error(StatusCode::invalid_argument, path, "checkpoint is for network '" + cfg + "', not '" + w.config.describe() + "'");
  uint64_t count = 0;
  if (b.size() - pos < 4 + 8 + 8) return bad("is truncated");
  std::memcpy(&iteration, b.data() + pos, 4);
  std::memcpy(&adam.step, b.data() + pos + 4, 8);
  std::memcpy(&count, b.data() + pos + 12, 8);
  pos += 20;
  if (count != w.data.size() || b.size() - pos != 3 * count * sizeof(float) + 4) return bad("has the wrong size");
  adam.m.resize(count);
  adam.v.resize(count);
  std::memcpy(w.data.data(), b.data() + pos, count * 4);
  std::memcpy(adam.m.data(), b.data() + pos + count * 4, count * 4);
  std::memcpy(adam.v.data(), b.data() + pos + 2 * count * 4, count * 4);
  return Status();
}

}  // namespace exg::gca
