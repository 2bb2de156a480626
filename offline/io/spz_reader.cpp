// SPZ (Niantic Labs, github.com/nianticlabs/spz) reader, versions 1-4.
//
// Containers
//   v1-v3: the whole file is one gzip member holding a 16-byte header
//          (u32 magic 0x5053474e "NGSP", u32 version, u32 numPoints, u8 shDegree,
//          u8 fractionalBits, u8 flags, u8 reserved) and then the attribute arrays
//          back to back. With flag 0x2 the current spz library appends extension
//          records after the arrays.
//   v4:    plain 32-byte header (magic, version, numPoints, shDegree, fractionalBits,
//          flags, u8 numStreams, u32 tocByteOffset, 12 reserved bytes), extension
//          records in [32, tocByteOffset) when flag 0x2 is set, a table of contents
//          of numStreams x (u64 compressed size, u64 uncompressed size) at
//          tocByteOffset, then the zstd streams back to back up to the end of file.
//          The writer omits empty arrays (SH at degree 0), so numStreams is the
//          number of non-empty arrays; a full table of 6 is accepted too.
// Arrays, in file order, per Gaussian
//   positions  v1: 3 x float16; v2+: 3 x 24-bit signed LE fixed point, value / 2^fractionalBits
//   alphas     u8 = sigmoid(opacity) * 255
//   colors     3 x u8 = f_dc * (0.15 * 255) + 127.5
//   scales     3 x u8 = (log scale + 10) * 16
//   rotations  v1-v2: 3 x u8 = x,y,z * 127.5 + 127.5 with w >= 0 recovered;
//              v3+: u32 smallest three (see quaternion_codec.h); quaternions are x,y,z,w
//   sh         (K-1) x 3 x u8 (coefficient-major, colour innermost), value = (u - 128) / 128
// Flags: 0x1 (trained with anti-aliasing / mip-splatting) has no GaussianScene field
// and is ignored; 0x2 extension records ([u32 type][u32 length][payload]) are skipped
// except the Adobe coordinate-system record (0xADBE0003), which names the axes the
// data is stored in (RUB unless it says otherwise). Other flag bits and the v4
// reserved bytes are not checked, so later writers' additions still load.
// Choices: a point count of 0 gives an empty scene; SH degree 4 (valid SPZ) is
// unsupported because GaussianScene stops at 3; more than kMaxPoints is refused.
//
// Axes: SPZ stores RUB (x right, y up, z back); scenes get RDF through the flip
// F = diag(1,-1,-1) of io/axis_flip.h (positions, quaternions, SH signs).
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <memory>

#include "io/byte_reader.h"
#include "io/quaternion_codec.h"
#include "io/axis_flip.h"
#include "io/scene_io.h"

namespace exg::io {
namespace {

constexpr uint32_t kSpzMagic = 0x5053474eu;  // "NGSP" read little endian
constexpr uint32_t kMaxPoints = 50000000;    // ~3.3 GB of packed data at SH degree 3
constexpr uint32_t kMaxFractionalBits = 23;  // a 24-bit signed value keeps its sign bit
constexpr size_t kLegacyHeaderBytes = 16;
constexpr size_t kV4HeaderBytes = 32;
constexpr size_t kTocEntryBytes = 16;
constexpr size_t kMaxLegacyExtensionBytes = size_t{1} << 20;
// Deflate cannot expand more than 1032:1 (zlib FAQ); bounds a header's claims cheaply.
constexpr uint64_t kMaxDeflateRatio = 1032;
constexpr size_t kGrowStep = size_t{1} << 16;
constexpr float kColorScale = 0.15f;
constexpr uint8_t kFlagExtensions = 0x2;
constexpr uint32_t kExtCoordinateSystem = 0xADBE0003u;
// spz CoordinateSystem enum values (splat-types.h).
constexpr uint32_t kCoordUnspecified = 0, kCoordRub = 4, kCoordRdf = 6, kCoordMax = 16;

// Sign of each SH coefficient (k = 1..15, DC excluded) under RUB -> RDF.
enum Attr { kPositions, kAlphas, kColors, kScales, kRotations, kSh, kAttrCount };
const char* const kAttrNames[kAttrCount] = {"positions", "alphas", "colors", "scales", "rotations", "sh"};

struct SpzHeader {
  uint32_t version = 0;
  uint32_t num_points = 0;
  uint8_t sh_degree = 0;
  uint8_t fractional_bits = 0;
  uint8_t flags = 0;
};

// Byte size of each attribute array a header implies (64-bit: no overflow below kMaxPoints).
struct Layout {
  uint64_t bytes[kAttrCount] = {};
  uint64_t total = 0;
};

Layout layout_for(const SpzHeader& h) {
  const uint64_t n = h.num_points;
  const uint64_t sh_rest = static_cast<uint64_t>(sh_coeff_count(h.sh_degree) - 1);
  Layout l;
  l.bytes[kPositions] = n * (h.version == 1 ? 6 : 9);
  l.bytes[kAlphas] = n;
  l.bytes[kColors] = n * 3;
  l.bytes[kScales] = n * 3;
  l.bytes[kRotations] = n * (h.version >= 3 ? 4 : 3);
  l.bytes[kSh] = n * sh_rest * 3;
  for (uint64_t b : l.bytes) l.total += b;
  return l;
}

Status malformed(const std::string& name, const std::string& why) {
  return make_error(StatusCode::malformed, name, why);
}

// Range checks shared by both containers; `where` names the header for messages.
Status check_header(const SpzHeader& h, const std::string& name, const std::string& where) {
  if (h.num_points > kMaxPoints)
    return malformed(name, where + " field 'numPoints': " + std::to_string(h.num_points) +
                               " Gaussians is more than this reader accepts (" + std::to_string(kMaxPoints) + ")");
  if (h.sh_degree == 4)
    return make_error(StatusCode::unsupported, name,
                      where + " field 'shDegree': SH degree 4 is not supported (scenes hold degree 0-3)");
  if (h.sh_degree > 4)
    return malformed(name, where + " field 'shDegree': " + std::to_string(h.sh_degree) + " is not an SH degree (0-4)");
  if (h.version >= 2 && h.fractional_bits > kMaxFractionalBits)
    return malformed(name, where + " field 'fractionalBits': " + std::to_string(h.fractional_bits) +
                               " is more than a 24-bit signed position can hold (at most 23)");
  return Status();
}

// The common first 15 bytes of both headers (magic already checked).
SpzHeader parse_header_fields(const uint8_t* p) {
  ByteReader r(p, 15);
  SpzHeader h;
  r.skip(4);
  h.version = r.read<uint32_t>();
  h.num_points = r.read<uint32_t>();
  h.sh_degree = r.read<uint8_t>();
  h.fractional_bits = r.read<uint8_t>();
  h.flags = r.read<uint8_t>();
  return h;
}

// --- extensions -------------------------------------------------------------

// Maps the Adobe coordinate-system record's value to the axes the arrays use.
Status coordinate_extension(const uint8_t* payload, uint32_t length, const std::string& name,
                            const std::string& where, AxisConvention& stored) {
  if (length < 4) return malformed(name, where + ": coordinate-system record has " + std::to_string(length) + " bytes, needs 4");
  uint32_t v;
  std::memcpy(&v, payload, 4);
  if (v == kCoordUnspecified || v == kCoordRub) stored = AxisConvention::rub;
  else if (v == kCoordRdf) stored = AxisConvention::rdf;
  else if (v <= kCoordMax)
    return make_error(StatusCode::unsupported, name,
                      where + ": coordinate-system record says the data is stored in spz coordinate system " +
                          std::to_string(v) + "; only RUB (4) and RDF (6) are supported");
  else return malformed(name, where + ": coordinate-system record has unknown value " + std::to_string(v));
  return Status();
}

// Walks [u32 type][u32 length][payload] records filling [p, p + n) exactly.
Status parse_extensions(const uint8_t* p, size_t n, const std::string& name, const std::string& where,
                        AxisConvention& stored) {
  size_t pos = 0;
  while (pos < n) {
    const std::string at = where + " at byte " + std::to_string(pos);
    if (n - pos < 8) return malformed(name, at + ": " + std::to_string(n - pos) + " bytes left, too few for a record header");
    uint32_t type, length;
    std::memcpy(&type, p + pos, 4);
    std::memcpy(&length, p + pos + 4, 4);
    pos += 8;
    if (length > n - pos)
      return malformed(name, at + ": record length " + std::to_string(length) + " runs past the end of the extension block (" +
                                 std::to_string(n - pos) + " bytes left)");
    if (type == kExtCoordinateSystem) EXG_RETURN_IF_ERROR(coordinate_extension(p + pos, length, name, at, stored));
    pos += length;  // other records (e.g. 0xADBE0002 safe orbit camera) carry nothing a scene holds
  }
  return Status();
}

// --- attribute decoding ------------------------------------------------------

// float16 -> float; false for Inf/NaN (positions must be finite).
bool half_to_float(uint16_t h, float& out) {
  const uint32_t exponent = (h >> 10) & 0x1fu;
  const uint32_t mantissa = h & 0x3ffu;
  if (exponent == 31) return false;
  const float mag = exponent == 0 ? std::ldexp(static_cast<float>(mantissa), -24)
                                  : std::ldexp(static_cast<float>(mantissa | 0x400u), static_cast<int>(exponent) - 25);
  out = (h & 0x8000u) ? -mag : mag;
  return true;
}

int32_t fixed24(const uint8_t* b) {
  const uint32_t u = static_cast<uint32_t>(b[0]) | (static_cast<uint32_t>(b[1]) << 8) | (static_cast<uint32_t>(b[2]) << 16);
  return static_cast<int32_t>(u ^ 0x800000u) - 0x800000;  // sign-extend bit 23
}

Status decode_positions(const SpzHeader& h, const uint8_t* p, bool flip, const std::string& name, GaussianScene& s) {
  const float sign[3] = {1.0f, flip ? -1.0f : 1.0f, flip ? -1.0f : 1.0f};
  const float step = std::ldexp(1.0f, -static_cast<int>(h.fractional_bits));
  for (size_t i = 0; i < h.num_points; ++i) {
    for (int c = 0; c < 3; ++c) {
      float v;
      if (h.version == 1) {
        uint16_t half;
        std::memcpy(&half, p + 6 * i + 2 * c, 2);
        if (!half_to_float(half, v))
          return malformed(name, "stream 'positions': Gaussian " + std::to_string(i) + " component " + std::to_string(c) +
                                     " is a float16 Inf/NaN");
      } else {
        v = static_cast<float>(fixed24(p + 9 * i + 3 * c)) * step;
      }
      s.positions[3 * i + c] = sign[c] * v;
    }
  }
  return Status();
}

void decode_scales_alphas_colors(const SpzHeader& h, const uint8_t* const a[kAttrCount], GaussianScene& s) {
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  for (size_t i = 0; i < h.num_points; ++i) {
    // The spz library clamps away 0 and 255, whose logits are infinite.
    const float alpha = std::min(std::max(static_cast<float>(a[kAlphas][i]) / 255.0f, 1.0f / 255.0f), 254.0f / 255.0f);
    s.opacity_logits[i] = std::log(alpha / (1.0f - alpha));
    for (size_t c = 0; c < 3; ++c) {
      s.log_scales[3 * i + c] = static_cast<float>(a[kScales][3 * i + c]) / 16.0f - 10.0f;
      s.sh[i * k * 3 + c] = (static_cast<float>(a[kColors][3 * i + c]) / 255.0f - 0.5f) / kColorScale;
    }
  }
}

void decode_rotations(const SpzHeader& h, const uint8_t* p, bool flip, GaussianScene& s) {
  const float f = flip ? -1.0f : 1.0f;
  for (size_t i = 0; i < h.num_points; ++i) {
    float q[4];  // x, y, z, w
    if (h.version >= 3) {
      uint32_t packed;
      std::memcpy(&packed, p + 4 * i, 4);
      decode_spz_smallest_three(packed, q);
    } else {
      float sum_sq = 0.0f;
      for (int c = 0; c < 3; ++c) {
        q[c] = static_cast<float>(p[3 * i + c]) / 127.5f - 1.0f;
        sum_sq += q[c] * q[c];
      }
      q[3] = std::sqrt(std::max(0.0f, 1.0f - sum_sq));
    }
    float* out = &s.rotations[4 * i];
    out[0] = q[3];
    out[1] = q[0];
    out[2] = f * q[1];
    out[3] = f * q[2];
  }
}

void decode_sh(const SpzHeader& h, const uint8_t* p, bool flip, GaussianScene& s) {
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  for (size_t i = 0; i < h.num_points; ++i) {
    for (size_t j = 1; j < k; ++j) {
      const float sign = flip ? kFlipShSign[j - 1] : 1.0f;
      for (size_t c = 0; c < 3; ++c) {
        const uint8_t u = p[(i * (k - 1) + (j - 1)) * 3 + c];
        s.sh[(i * k + j) * 3 + c] = sign * (static_cast<float>(u) - 128.0f) / 128.0f;
      }
    }
  }
}

// Fills a scene from the attribute arrays (each exactly layout_for(h) bytes).
Status decode_arrays(const SpzHeader& h, const uint8_t* const arrays[kAttrCount], AxisConvention stored,
                     const std::string& name, GaussianScene& out) {
  GaussianScene s;
  s.sh_degree = h.sh_degree;
  s.source_axes = stored;
  s.axes = AxisConvention::rdf;
  s.resize(h.num_points);
  const bool flip = stored == AxisConvention::rub;
  EXG_RETURN_IF_ERROR(decode_positions(h, arrays[kPositions], flip, name, s));
  decode_scales_alphas_colors(h, arrays, s);
  decode_rotations(h, arrays[kRotations], flip, s);
  decode_sh(h, arrays[kSh], flip, s);
  out = std::move(s);
  return Status();
}

// Pointers to each array inside one contiguous buffer laid out in file order.
void split_arrays(const uint8_t* base, const Layout& l, const uint8_t* arrays[kAttrCount]) {
  for (int a = 0; a < kAttrCount; ++a) {
    arrays[a] = base;
    base += l.bytes[a];
  }
}

// --- v1-v3: one gzip member --------------------------------------------------

// Incremental gzip inflation into a vector that grows only as output arrives, so a
// header's claims never allocate more than the stream actually produces.
class GzipInflater {
 public:
  GzipInflater(const uint8_t* data, size_t size) : next_(data), left_(size) {
    ok_ = inflateInit2(&zs_, 16 + MAX_WBITS) == Z_OK;  // 16: gzip wrapper only
  }
  ~GzipInflater() {
    if (ok_) inflateEnd(&zs_);
  }
  GzipInflater(const GzipInflater&) = delete;
  GzipInflater& operator=(const GzipInflater&) = delete;

  bool ok() const { return ok_; }
  bool input_left() const { return zs_.avail_in != 0 || left_ != 0; }
  const char* message() const { return zs_.msg ? zs_.msg : "no detail"; }

  // Appends to `out` until it holds `limit` bytes (returns Z_OK) or the stream ends
  // (Z_STREAM_END) or fails (a zlib error; Z_BUF_ERROR means the input ran out).
  int fill(std::vector<uint8_t>& out, size_t limit) {
    size_t len = out.size();
    int rc = Z_OK;
    while (len < limit) {
      if (len == out.size()) out.resize(std::min(limit, len + std::max(len, kGrowStep)));
      feed();
      const size_t room = std::min<size_t>(out.size() - len, UINT_MAX);
      zs_.next_out = out.data() + len;
      zs_.avail_out = static_cast<uInt>(room);
      rc = inflate(&zs_, Z_NO_FLUSH);
      len += room - zs_.avail_out;
      if (rc != Z_OK) break;
    }
    out.resize(len);
    return rc;
  }

 private:
  // zlib counts input in 32-bit units; hand it the file in slices.
  void feed() {
    if (zs_.avail_in != 0 || left_ == 0) return;
    const size_t n = std::min<size_t>(left_, UINT_MAX);
    zs_.next_in = const_cast<Bytef*>(next_);
    zs_.avail_in = static_cast<uInt>(n);
    next_ += n;
    left_ -= n;
  }

  z_stream zs_{};
  const uint8_t* next_;
  size_t left_;
  bool ok_ = false;
};

Status gzip_error(const GzipInflater& z, int rc, size_t produced, const std::string& name) {
  const std::string at = "gzip stream (after " + std::to_string(produced) + " decompressed bytes): ";
  if (rc == Z_BUF_ERROR) return malformed(name, at + "compressed data ends early (truncated file)");
  if (rc == Z_MEM_ERROR) return make_error(StatusCode::out_of_memory, name, at + "zlib ran out of memory");
  return malformed(name, at + "corrupt compressed data (zlib: " + z.message() + ")");
}

Status read_legacy_header(GzipInflater& z, std::vector<uint8_t>& raw, const std::string& name, SpzHeader& h) {
  const int rc = z.fill(raw, kLegacyHeaderBytes);
  if (raw.size() < kLegacyHeaderBytes) {
    if (rc == Z_STREAM_END)
      return malformed(name, "gzip stream holds only " + std::to_string(raw.size()) + " bytes, less than the 16-byte SPZ header");
    return gzip_error(z, rc, raw.size(), name);
  }
  uint32_t magic;
  std::memcpy(&magic, raw.data(), 4);
  if (magic != kSpzMagic) return malformed(name, "gzip data does not start with the SPZ magic 'NGSP' (gzip, but not SPZ)");
  h = parse_header_fields(raw.data());
  if (h.version < 1 || h.version > 3)
    return make_error(StatusCode::unsupported, name,
                      "SPZ header field 'version': version " + std::to_string(h.version) +
                          " is not supported in a gzip SPZ file (versions 1-3 are; 4 uses the zstd container)");
  return check_header(h, name, "SPZ header");
}

// Bytes after the arrays: extension records when flag 0x2 says so, an error otherwise.
Status legacy_trailer(const SpzHeader& h, const uint8_t* p, size_t n, const std::string& name, AxisConvention& stored) {
  if (n == 0) return Status();
  if (!(h.flags & kFlagExtensions))
    return malformed(name, "gzip stream holds " + std::to_string(n) +
                               " bytes more than the header's numPoints and shDegree imply, and no extension flag is set");
  Status st = parse_extensions(p, n, name, "extension block after the attribute arrays", stored);
  if (st.ok() || st.code() == StatusCode::unsupported) return st;
  // st's message already names the file.
  return Status(StatusCode::unsupported,
                st.message() + " (older spz writers put extension records elsewhere; that layout is not supported)");
}

Status read_legacy(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out) {
  GzipInflater z(data, size);
  if (!z.ok()) return make_error(StatusCode::out_of_memory, name, "could not initialise zlib");
  std::vector<uint8_t> raw;
  SpzHeader h;
  EXG_RETURN_IF_ERROR(read_legacy_header(z, raw, name, h));
  const Layout l = layout_for(h);
  if (l.total > static_cast<uint64_t>(size) * kMaxDeflateRatio)
    return malformed(name, "SPZ header field 'numPoints': " + std::to_string(h.num_points) + " Gaussians need " +
                               std::to_string(l.total) + " bytes of arrays, more than a " + std::to_string(size) +
                               "-byte gzip file can hold (truncated file or corrupt header)");
  const size_t expected = kLegacyHeaderBytes + static_cast<size_t>(l.total);
  const size_t allowance = (h.flags & kFlagExtensions) ? kMaxLegacyExtensionBytes : 0;
  const int rc = z.fill(raw, expected + allowance + 1);  // +1: detect excess output
  if (rc != Z_STREAM_END) {
    if (rc == Z_OK)
      return malformed(name, "gzip stream decompresses to more than the " + std::to_string(expected + allowance) +
                                 " bytes the header's numPoints and shDegree allow");
    return gzip_error(z, rc, raw.size(), name);
  }
  if (z.input_left()) return malformed(name, "bytes follow the end of the gzip stream");
  if (raw.size() < expected)
    return malformed(name, "gzip stream decompresses to " + std::to_string(raw.size()) + " bytes but the header (" +
                               std::to_string(h.num_points) + " Gaussians, SH degree " + std::to_string(h.sh_degree) +
                               ") needs " + std::to_string(expected) + " (truncated arrays)");
  AxisConvention stored = AxisConvention::rub;
  EXG_RETURN_IF_ERROR(legacy_trailer(h, raw.data() + expected, raw.size() - expected, name, stored));
  const uint8_t* arrays[kAttrCount];
  split_arrays(raw.data() + kLegacyHeaderBytes, l, arrays);
  return decode_arrays(h, arrays, stored, name, out);
}

// --- v4: plain header, table of contents, zstd streams -----------------------

struct ZstdContextDeleter {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};

// Decompresses one stream (one or more frames) that must yield exactly `expected`
// bytes; output space grows with the data, never beyond expected + 1.
Status zstd_exact(const uint8_t* src, size_t n, size_t expected, const std::string& name, const std::string& where,
                  std::vector<uint8_t>& out) {
  out.clear();
  if (n == 0) {
    if (expected == 0) return Status();
    return malformed(name, where + ": stream is empty but the TOC promises " + std::to_string(expected) + " bytes");
  }
  std::unique_ptr<ZSTD_DCtx, ZstdContextDeleter> ctx(ZSTD_createDCtx());
  if (!ctx) return make_error(StatusCode::out_of_memory, name, where + ": could not create a zstd context");
  ZSTD_inBuffer in{src, n, 0};
  const size_t limit = expected + 1;
  size_t len = 0;
  size_t ret = 1;
  while (in.pos < in.size || ret != 0) {
    if (len == out.size()) {
      if (len == limit) break;
      out.resize(std::min(limit, len + std::max(len, kGrowStep)));
    }
    ZSTD_outBuffer ob{out.data() + len, out.size() - len, 0};
    const size_t in_before = in.pos;
    ret = ZSTD_decompressStream(ctx.get(), &ob, &in);
    if (ZSTD_isError(ret))
      return malformed(name, where + ": corrupt zstd data (" + ZSTD_getErrorName(ret) + ")");
    len += ob.pos;
    if (ob.pos == 0 && in.pos == in_before)
      return malformed(name, where + ": zstd data ends inside a frame (truncated)");
  }
  out.resize(len);
  if (len > expected)
    return malformed(name, where + ": decompresses to more than the " + std::to_string(expected) + " bytes the TOC declares");
  if (len < expected)
    return malformed(name, where + ": decompresses to " + std::to_string(len) + " bytes, the TOC declares " +
                               std::to_string(expected));
  return Status();
}

// Which array each TOC entry holds: all six, or (as the spz writer does) only the non-empty ones.
Status map_streams(const Layout& l, size_t num_streams, const std::string& name, std::vector<int>& attr_of) {
  attr_of.clear();
  if (num_streams == kAttrCount) {
    for (int a = 0; a < kAttrCount; ++a) attr_of.push_back(a);
    return Status();
  }
  for (int a = 0; a < kAttrCount; ++a)
    if (l.bytes[a] != 0) attr_of.push_back(a);
  if (attr_of.size() == num_streams) return Status();
  return malformed(name, "SPZ v4 header field 'numStreams': " + std::to_string(num_streams) + ", expected " +
                             std::to_string(attr_of.size()) + " (one per non-empty array) or 6");
}

struct StreamEntry {
  int attr = 0;
  uint64_t offset = 0;
  uint64_t compressed = 0;
};

// Reads and checks the TOC: sizes match the header, streams tile the rest of the file.
Status read_toc(const uint8_t* data, size_t size, uint64_t toc, const SpzHeader& h, const std::vector<int>& attr_of,
                const std::string& name, std::vector<StreamEntry>& entries) {
  const Layout l = layout_for(h);
  ByteReader r(data + toc, attr_of.size() * kTocEntryBytes);
  uint64_t offset = toc + attr_of.size() * kTocEntryBytes;
  for (size_t i = 0; i < attr_of.size(); ++i) {
    StreamEntry e;
    e.attr = attr_of[i];
    e.offset = offset;
    e.compressed = r.read<uint64_t>();
    const uint64_t uncompressed = r.read<uint64_t>();
    const std::string where = "SPZ v4 TOC entry " + std::to_string(i) + " (stream '" + kAttrNames[e.attr] + "')";
    if (uncompressed != l.bytes[e.attr])
      return malformed(name, where + ": uncompressed size " + std::to_string(uncompressed) + ", but the header (" +
                                 std::to_string(h.num_points) + " Gaussians, SH degree " + std::to_string(h.sh_degree) +
                                 ") implies " +
                                 std::to_string(l.bytes[e.attr]));
    if (e.compressed > size - offset)
      return malformed(name, where + ": compressed size " + std::to_string(e.compressed) + " runs past the end of the file (" +
                                 std::to_string(size - offset) + " bytes left; truncated?)");
    offset += e.compressed;
    entries.push_back(e);
  }
  if (offset != size)
    return malformed(name, std::to_string(size - offset) + " bytes follow the last SPZ v4 stream");
  return Status();
}

Status read_v4_header(const uint8_t* data, size_t size, const std::string& name, SpzHeader& h, size_t& num_streams,
                      uint64_t& toc) {
  if (size < kV4HeaderBytes)
    return malformed(name, "file has " + std::to_string(size) + " bytes, less than the 32-byte SPZ v4 header (truncated)");
  h = parse_header_fields(data);
  if (h.version != 4) {
    const std::string why = h.version >= 1 && h.version <= 3 ? " (versions 1-3 are stored gzip-compressed)" : "";
    return make_error(StatusCode::unsupported, name,
                      "SPZ header field 'version': version " + std::to_string(h.version) +
                          " is not supported in an uncompressed SPZ header (only 4 is)" + why);
  }
  EXG_RETURN_IF_ERROR(check_header(h, name, "SPZ v4 header"));
  num_streams = data[15];
  uint32_t toc32;
  std::memcpy(&toc32, data + 16, 4);
  toc = toc32;
  if (toc < kV4HeaderBytes)
    return malformed(name, "SPZ v4 header field 'tocByteOffset': " + std::to_string(toc) + " points inside the 32-byte header");
  if (toc + num_streams * kTocEntryBytes > size)
    return malformed(name, "SPZ v4 header field 'tocByteOffset': the " + std::to_string(num_streams) + "-entry TOC at byte " +
                               std::to_string(toc) + " ends past the end of the " + std::to_string(size) +
                               "-byte file (truncated?)");
  return Status();
}

Status read_v4(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out) {
  SpzHeader h;
  size_t num_streams = 0;
  uint64_t toc = 0;
  EXG_RETURN_IF_ERROR(read_v4_header(data, size, name, h, num_streams, toc));
  AxisConvention stored = AxisConvention::rub;
  if (h.flags & kFlagExtensions)
    EXG_RETURN_IF_ERROR(parse_extensions(data + kV4HeaderBytes, static_cast<size_t>(toc) - kV4HeaderBytes, name,
                                         "SPZ v4 extension block", stored));
  const Layout l = layout_for(h);
  std::vector<int> attr_of;
  EXG_RETURN_IF_ERROR(map_streams(l, num_streams, name, attr_of));
  std::vector<StreamEntry> entries;
  EXG_RETURN_IF_ERROR(read_toc(data, size, toc, h, attr_of, name, entries));
  std::vector<uint8_t> buffers[kAttrCount];
  for (const StreamEntry& e : entries) {
    const std::string where = "SPZ v4 stream '" + std::string(kAttrNames[e.attr]) + "'";
    EXG_RETURN_IF_ERROR(zstd_exact(data + e.offset, static_cast<size_t>(e.compressed), static_cast<size_t>(l.bytes[e.attr]),
                                   name, where, buffers[e.attr]));
  }
  const uint8_t* arrays[kAttrCount];
  for (int a = 0; a < kAttrCount; ++a) arrays[a] = buffers[a].data();
  return decode_arrays(h, arrays, stored, name, out);
}

Status read_spz_impl(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out) {
  if (size == 0) return malformed(name, "empty file");
  if (size >= 2 && data[0] == 0x1f && data[1] == 0x8b) return read_legacy(data, size, name, out);
  uint32_t magic = 0;
  if (size >= 4) std::memcpy(&magic, data, 4);
  if (magic == kSpzMagic) return read_v4(data, size, name, out);
  return malformed(name, "not an SPZ file (neither a gzip stream nor the 'NGSP' magic)");
}

}  // namespace

Status read_spz(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out) {
  out = GaussianScene();
  Status st = read_spz_impl(data, size, name, out);
  if (!st.ok()) out = GaussianScene();
  return st;
}

}  // namespace exg::io
