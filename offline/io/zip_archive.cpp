// ZIP layout (PKWARE APPNOTE 6.3): local file header + data per entry, then the
// central directory (one record per entry), then the end-of-central-directory
// record (EOCD), which may be followed by a comment of up to 64 KiB.
#include "io/zip_archive.h"

#include <zlib.h>

#include <algorithm>
#include <cstring>

#include "io/byte_reader.h"

namespace exg::io {
namespace {

constexpr uint32_t kEocdSignature = 0x06054b50u;
constexpr uint32_t kCentralSignature = 0x02014b50u;
constexpr uint32_t kLocalSignature = 0x04034b50u;
constexpr size_t kEocdBytes = 22, kCentralBytes = 46, kLocalBytes = 30;
constexpr uint16_t kStored = 0, kDeflated = 8;
constexpr uint16_t kFlagEncrypted = 0x1;
constexpr uint32_t kZip64Marker = 0xffffffffu;
constexpr uint64_t kMaxDeflateRatio = 1032;  // deflate's largest expansion (zlib FAQ)

uint32_t u32_at(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

Status inflate_raw(const uint8_t* src, size_t src_size, uint64_t expected, std::vector<uint8_t>& out) {
  out.resize(expected);
  z_stream z{};
  if (inflateInit2(&z, -MAX_WBITS) != Z_OK) return Status(StatusCode::internal, "inflateInit2 failed");
  z.next_in = const_cast<Bytef*>(src);
  z.avail_in = static_cast<uInt>(src_size);
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(expected);
  const int rc = inflate(&z, Z_FINISH);
  const uint64_t produced = z.total_out;
  inflateEnd(&z);
  if (rc != Z_STREAM_END || produced != expected)
    return Status(StatusCode::malformed, rc == Z_STREAM_END || rc == Z_BUF_ERROR
                                             ? "deflate data does not give the recorded size"
                                             : "deflate data is corrupt");
  return Status();
}

}  // namespace

Status ZipArchive::open(const uint8_t* data, size_t size, const std::string& name, ZipArchive& out) {
  out = ZipArchive();
  if (size < kEocdBytes) return make_error(StatusCode::malformed, name, "too small for a ZIP archive");
  // The EOCD is the last record; scan back over a possible comment.
  const size_t lowest = size > kEocdBytes + 0xffff ? size - kEocdBytes - 0xffff : 0;
  size_t eocd = size;
  for (size_t p = size - kEocdBytes + 1; p-- > lowest;) {
    if (u32_at(data + p) != kEocdSignature) continue;
    uint16_t comment;
    std::memcpy(&comment, data + p + 20, 2);
    if (p + kEocdBytes + comment == size) {
      eocd = p;
      break;
    }
  }
  if (eocd == size) return make_error(StatusCode::malformed, name, "no ZIP end-of-directory record (truncated?)");
  ByteReader r(data + eocd + 4, kEocdBytes - 4);
  const uint16_t disk = r.read<uint16_t>(), dir_disk = r.read<uint16_t>();
  const uint16_t disk_entries = r.read<uint16_t>(), entries = r.read<uint16_t>();
  const uint32_t dir_size = r.read<uint32_t>(), dir_offset = r.read<uint32_t>();
  if (disk != 0 || dir_disk != 0 || disk_entries != entries)
    return make_error(StatusCode::unsupported, name, "multi-disk ZIP archives are not supported");
  if (dir_offset == kZip64Marker || dir_size == kZip64Marker || entries == 0xffff)
    return make_error(StatusCode::unsupported, name, "ZIP64 archives are not supported");
  if (uint64_t{dir_offset} + dir_size > eocd)
    return make_error(StatusCode::malformed, name, "ZIP central directory lies outside the archive");

  ByteReader dir(data + dir_offset, dir_size);
  out.entries_.reserve(std::min<size_t>(entries, dir_size / kCentralBytes));
  for (uint32_t i = 0; i < entries; ++i) {
    const std::string where = "ZIP directory entry " + std::to_string(i);
    if (dir.remaining() < kCentralBytes || dir.read<uint32_t>() != kCentralSignature)
      return make_error(StatusCode::malformed, name, where + ": bad or truncated record");
    dir.skip(4);  // versions
    const uint16_t flags = dir.read<uint16_t>();
    Entry e;
    e.method = dir.read<uint16_t>();
    dir.skip(4);  // time, date
    e.crc32 = dir.read<uint32_t>();
    const uint32_t csize = dir.read<uint32_t>(), usize = dir.read<uint32_t>();
    const uint16_t name_len = dir.read<uint16_t>(), extra_len = dir.read<uint16_t>(), comment_len = dir.read<uint16_t>();
    dir.skip(8);  // disk, internal and external attributes
    const uint32_t local = dir.read<uint32_t>();
    e.name.resize(name_len);
    if (!dir.read_bytes(e.name.data(), name_len) || !dir.skip(size_t{extra_len} + comment_len))
      return make_error(StatusCode::malformed, name, where + ": truncated name or extra field");
    if (csize == kZip64Marker || usize == kZip64Marker || local == kZip64Marker)
      return make_error(StatusCode::unsupported, name, "'" + e.name + "': ZIP64 entries are not supported");
    if (flags & kFlagEncrypted)
      return make_error(StatusCode::unsupported, name, "'" + e.name + "': encrypted ZIP entries are not supported");
    if (e.method != kStored && e.method != kDeflated)
      return make_error(StatusCode::unsupported, name,
                        "'" + e.name + "': ZIP compression method " + std::to_string(e.method) +
                            " is not supported (stored or deflate)");
    e.compressed_size = csize;
    e.size = usize;
    e.local_header_offset = local;
    if (e.size > kMaxEntryBytes)
      return make_error(StatusCode::unsupported, name, "'" + e.name + "': entry of " + std::to_string(e.size) +
                                                           " bytes is larger than this reader accepts");
    if (e.method == kStored ? e.size != e.compressed_size : e.size > e.compressed_size * kMaxDeflateRatio + 64)
      return make_error(StatusCode::malformed, name, "'" + e.name + "': sizes in the directory are inconsistent");
    if (out.find(e.name)) return make_error(StatusCode::malformed, name, "'" + e.name + "' is in the archive twice");
    out.entries_.push_back(std::move(e));
  }
  out.data_ = data;
  out.size_ = size;
  out.name_ = name;
  return Status();
}

const ZipArchive::Entry* ZipArchive::find(const std::string& entry) const {
  for (const Entry& e : entries_)
    if (e.name == entry) return &e;
  return nullptr;
}

bool ZipArchive::contains(const std::string& entry) const { return find(entry) != nullptr; }

Status ZipArchive::extract(const std::string& entry, std::vector<uint8_t>& out) const {
  out.clear();
  const Entry* e = find(entry);
  if (!e) return make_error(StatusCode::malformed, name_, "'" + entry + "' is not in the archive");
  const std::string where = "'" + e->name + "'";
  if (e->local_header_offset + kLocalBytes > size_ || u32_at(data_ + e->local_header_offset) != kLocalSignature)
    return make_error(StatusCode::malformed, name_, where + ": local header missing (truncated archive?)");
  uint16_t name_len, extra_len;
  std::memcpy(&name_len, data_ + e->local_header_offset + 26, 2);
  std::memcpy(&extra_len, data_ + e->local_header_offset + 28, 2);
  const uint64_t start = e->local_header_offset + kLocalBytes + name_len + extra_len;
  if (start + e->compressed_size > size_)
    return make_error(StatusCode::malformed, name_, where + ": data runs past the end of the archive (truncated?)");
  const uint8_t* src = data_ + start;
  if (e->method == kStored) {
    out.assign(src, src + e->size);
  } else {
    Status s = inflate_raw(src, e->compressed_size, e->size, out);
    if (!s.ok()) {
      out.clear();
      return make_error(StatusCode::malformed, name_, where + ": " + s.message());
    }
  }
  const uint32_t crc = static_cast<uint32_t>(crc32(0L, out.data(), static_cast<uInt>(out.size())));
  if (crc != e->crc32) {
    out.clear();
    return make_error(StatusCode::corrupt, name_, where + ": CRC-32 mismatch (damaged archive)");
  }
  return Status();
}

}  // namespace exg::io
