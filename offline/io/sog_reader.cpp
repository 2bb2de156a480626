// SOG, PlayCanvas's splat format (what SuperSplat exports; written by
// splat-transform): a meta.json that describes a set of lossless WebP textures,
// one texel per splat in row-major order, either as loose files next to it or
// together in a ZIP archive (.sog). Learned from splat-transform 2.7.1's reader;
// the test data under tests/data/sog was written by that tool.
//
// Version 2 (meta "version": 2, "count": N)
//   means    files [means_l, means_u]: x,y,z of texel i are 16-bit (low, high
//            byte), v = mins + (maxs - mins) * q / 65535 per axis, and the
//            position is sign(v) * (exp|v| - 1) (the writer's log transform).
//   quats    files [quats]: r,g,b = the three smaller components of (w,x,y,z)
//            in increasing index order as (byte / 255 * 2 - 1) / sqrt 2; alpha =
//            252 + index of the largest one, recovered from unit length.
//   scales   codebook (<= 256 log scales), files [scales]: r,g,b index it.
//   sh0      codebook (f_dc values), files [sh0]: r,g,b index it; alpha =
//            sigmoid(opacity) * 255.
//   shN      optional: bands 1..3, count (palette size <= 65536), codebook,
//            files [centroids, labels]: labels' r | g << 8 picks a palette entry;
//            entry e's coefficient j (of 3, 8, 15) is the centroid texel at
//            x = (e % 64) * coeffs + j, y = e / 64, whose r,g,b index the codebook.
// Version 1 (no "version"; count from means.shape[0]) differs in scales (per-axis
//   mins/maxs, 8-bit linear in log scale), sh0 (mins/maxs[4]: colour and the
//   opacity logit, 8-bit linear) and shN (scalar mins/maxs, 8-bit linear; bands
//   from the centroid texture's width 192/512/960).
// Axes: SOG stores what PLY stores (RDF); scenes get RDF.
// Choices: splat-transform maps a bad quaternion tag to identity and an
// out-of-range palette label to zero SH; both are refused here, naming the splat,
// since a valid writer never produces them (lossless WebP keeps every byte).
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <functional>

#include "io/opacity_limits.h"
#include "io/quaternion_codec.h"
#include "io/scene_io.h"
#include "io/webp_image.h"
#include "io/zip_archive.h"
#include "util/file.h"

namespace exg::io {
namespace {

using Json = nlohmann::json;
constexpr uint64_t kMaxSplats = 50000000;
constexpr uint32_t kPaletteRow = 64;  // palette entries per centroid texture row
constexpr size_t kMaxPalette = 65536;  // 16-bit labels

// Reads meta.json fields with their path in every error ("scales.codebook[3]").
class MetaReader {
 public:
  explicit MetaReader(const std::string& name) : name_(name) {}

  Status error(const std::string& path, const std::string& why) const {
    return make_error(StatusCode::malformed, name_, "meta.json '" + path + "' " + why);
  }
  Status object(const Json& parent, const char* key, const std::string& path, const Json*& out) const {
    auto it = parent.find(key);
    if (it == parent.end() || !it->is_object()) return error(path, "is missing or not an object");
    out = &*it;
    return Status();
  }
  Status numbers(const Json& parent, const char* key, const std::string& path, size_t min_len, size_t max_len,
                 std::vector<double>& out) const {
    out.clear();
    auto it = parent.find(key);
    if (it == parent.end() || !it->is_array()) return error(path, "is missing or not an array");
    if (it->size() < min_len || it->size() > max_len)
      return error(path, "has " + std::to_string(it->size()) + " entries (expected " + std::to_string(min_len) +
                             (min_len == max_len ? "" : ".." + std::to_string(max_len)) + ")");
    for (size_t i = 0; i < it->size(); ++i) {
      const Json& v = (*it)[i];
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        return error(path + "[" + std::to_string(i) + "]", "is not a finite number");
      out.push_back(v.get<double>());
    }
    return Status();
  }
  Status number(const Json& parent, const char* key, const std::string& path, double& out) const {
    auto it = parent.find(key);
    if (it == parent.end() || !it->is_number() || !std::isfinite(it->get<double>()))
      return error(path, "is missing or not a finite number");
    out = it->get<double>();
    return Status();
  }
  Status count(const Json& v, const std::string& path, uint64_t max, uint64_t& out) const {
    if (!v.is_number_integer() || v.get<int64_t>() < 0 || uint64_t(v.get<int64_t>()) > max)
      return error(path, "is not an integer in 0.." + std::to_string(max));
    out = uint64_t(v.get<int64_t>());
    return Status();
  }
  // The texture file names of one attribute: plain names, never paths.
  Status files(const Json& attr, const std::string& path, size_t n, std::vector<std::string>& out) const {
    out.clear();
    auto it = attr.find("files");
    if (it == attr.end() || !it->is_array() || it->size() != n)
      return error(path + ".files", "is missing or does not list " + std::to_string(n) + " file(s)");
    for (size_t i = 0; i < n; ++i) {
      const Json& f = (*it)[i];
      const std::string where = path + ".files[" + std::to_string(i) + "]";
      if (!f.is_string()) return error(where, "is not a string");
      const std::string s = f.get<std::string>();
      if (s.empty() || s.size() > 255 || s == "." || s == ".." || s.find_first_of("/\\:") != std::string::npos ||
          s.find('\0') != std::string::npos)
        return error(where, "'" + s + "' is not a plain file name");
      out.push_back(s);
    }
    return Status();
  }

 private:
  const std::string& name_;
};

struct Texture {
  std::string file;
  RgbaImage image;
  const uint8_t* texel(size_t i) const { return image.rgba.data() + 4 * i; }
};

class SogDecoder {
 public:
  SogDecoder(const std::string& name, const SogFileSource& files) : name_(name), files_(files), meta_(name) {}

  Status decode(const Json& meta, GaussianScene& out) {
    if (!meta.is_object()) return make_error(StatusCode::malformed, name_, "meta.json is not a JSON object");
    auto version = meta.find("version");
    if (version == meta.end()) return decode_v1(meta, out);
    if (!version->is_number_integer() || version->get<int64_t>() != 2)
      return make_error(StatusCode::unsupported, name_,
                        "SOG version " + version->dump() + " is not supported (versions 1 and 2)");
    return decode_v2(meta, out);
  }

 private:
  Status load(const std::string& file, Texture& out) {
    out.file = file;
    std::vector<uint8_t> bytes;
    EXG_RETURN_IF_ERROR(files_(file, bytes));
    EXG_RETURN_IF_ERROR(decode_webp_rgba(bytes.data(), bytes.size(), name_ + ": '" + file + "'", out.image));
    if (uint64_t(out.image.width) * out.image.height < count_)
      return make_error(StatusCode::malformed, name_,
                        "'" + file + "' has " + std::to_string(out.image.width) + "x" +
                            std::to_string(out.image.height) + " texels, fewer than the " + std::to_string(count_) +
                            " splats");
    return Status();
  }

  Status start(GaussianScene& out, int sh_degree) {
    out = GaussianScene();
    out.sh_degree = sh_degree;
    out.resize(count_);
    out.source_axes = out.axes = AxisConvention::rdf;
    return Status();
  }

  // Loads the position textures (which proves the splat count is backed by
  // texels) before the scene is allocated, then decodes positions.
  Status means(const Json& meta, int sh_degree) {
    const Json* m;
    EXG_RETURN_IF_ERROR(meta_.object(meta, "means", "means", m));
    std::vector<double> mins, maxs;
    std::vector<std::string> files;
    EXG_RETURN_IF_ERROR(meta_.numbers(*m, "mins", "means.mins", 3, 3, mins));
    EXG_RETURN_IF_ERROR(meta_.numbers(*m, "maxs", "means.maxs", 3, 3, maxs));
    EXG_RETURN_IF_ERROR(meta_.files(*m, "means", 2, files));
    Texture lo, hi;
    EXG_RETURN_IF_ERROR(load(files[0], lo));
    EXG_RETURN_IF_ERROR(load(files[1], hi));
    EXG_RETURN_IF_ERROR(start(*scene_, sh_degree));
    for (size_t i = 0; i < count_; ++i)
      for (int a = 0; a < 3; ++a) {
        const double range = maxs[a] - mins[a] != 0.0 ? maxs[a] - mins[a] : 1.0;  // as splat-transform
        const double q = lo.texel(i)[a] | (hi.texel(i)[a] << 8);
        const double v = mins[a] + range * (q / 65535.0);
        const double p = std::expm1(std::fabs(v));
        if (!std::isfinite(p))
          return make_error(StatusCode::malformed, name_, "splat " + std::to_string(i) + ": position is infinite");
        scene_->positions[3 * i + a] = float(v < 0 ? -p : p);
      }
    return Status();
  }

  Status quats(const Json& meta) {
    const Json* q;
    EXG_RETURN_IF_ERROR(meta_.object(meta, "quats", "quats", q));
    std::vector<std::string> files;
    EXG_RETURN_IF_ERROR(meta_.files(*q, "quats", 1, files));
    Texture t;
    EXG_RETURN_IF_ERROR(load(files[0], t));
    for (size_t i = 0; i < count_; ++i) {
      const uint8_t* px = t.texel(i);
      if (px[3] < 252)
        return make_error(StatusCode::malformed, name_,
                          "'" + t.file + "' splat " + std::to_string(i) + ": rotation tag " + std::to_string(px[3]) +
                              " is not 252..255");
      float stored[3];
      for (int k = 0; k < 3; ++k) stored[k] = (px[k] / 255.0f * 2.0f - 1.0f) * kSqrtHalf;
      place_smallest_three(px[3] - 252u, stored, &scene_->rotations[4 * i]);  // w,x,y,z like rot_0..3
    }
    return Status();
  }

  // Codebook-indexed channels (V2): out[stride*i + c] = codebook[texel[c]] for c < channels.
  Status lookup(const Texture& t, const std::vector<double>& codebook, const std::string& book, int channels,
                float* out, size_t stride) {
    for (size_t i = 0; i < count_; ++i)
      for (int c = 0; c < channels; ++c) {
        const uint8_t b = t.texel(i)[c];
        if (b >= codebook.size())
          return make_error(StatusCode::malformed, name_,
                            "'" + t.file + "' splat " + std::to_string(i) + ": index " + std::to_string(b) +
                                " past the " + std::to_string(codebook.size()) + "-entry " + book);
        out[stride * i + c] = float(codebook[b]);
      }
    return Status();
  }

  static float opacity_from_byte(uint8_t b) {
    if (b == 0 || b == 255) return saturated_opacity_logit(b == 255);
    const double p = b / 255.0;
    return float(std::log(p / (1.0 - p)));
  }

  Status decode_v2(const Json& meta, GaussianScene& out) {
    auto count = meta.find("count");
    if (count == meta.end()) return meta_.error("count", "is missing");
    EXG_RETURN_IF_ERROR(meta_.count(*count, "count", kMaxSplats, count_));
    const Json *scales, *sh0, *shn = nullptr;
    EXG_RETURN_IF_ERROR(meta_.object(meta, "scales", "scales", scales));
    EXG_RETURN_IF_ERROR(meta_.object(meta, "sh0", "sh0", sh0));
    int bands = 0;
    uint64_t palette = 0;
    if (meta.contains("shN")) {
      EXG_RETURN_IF_ERROR(meta_.object(meta, "shN", "shN", shn));
      uint64_t b = 0;
      if (!shn->contains("bands")) return meta_.error("shN.bands", "is missing");
      EXG_RETURN_IF_ERROR(meta_.count((*shn)["bands"], "shN.bands", 3, b));
      if (!shn->contains("count")) return meta_.error("shN.count", "is missing");
      EXG_RETURN_IF_ERROR(meta_.count((*shn)["count"], "shN.count", kMaxPalette, palette));
      bands = int(b);
      if (bands > 0 && palette == 0) return meta_.error("shN.count", "is 0 with SH bands to decode");
    }
    GaussianScene scene;
    scene_ = &scene;
    EXG_RETURN_IF_ERROR(means(meta, bands));
    EXG_RETURN_IF_ERROR(quats(meta));

    std::vector<double> book;
    std::vector<std::string> files;
    Texture t;
    EXG_RETURN_IF_ERROR(meta_.numbers(*scales, "codebook", "scales.codebook", 1, 256, book));
    EXG_RETURN_IF_ERROR(meta_.files(*scales, "scales", 1, files));
    EXG_RETURN_IF_ERROR(load(files[0], t));
    EXG_RETURN_IF_ERROR(lookup(t, book, "scales.codebook", 3, scene.log_scales.data(), 3));

    EXG_RETURN_IF_ERROR(meta_.numbers(*sh0, "codebook", "sh0.codebook", 1, 256, book));
    EXG_RETURN_IF_ERROR(meta_.files(*sh0, "sh0", 1, files));
    EXG_RETURN_IF_ERROR(load(files[0], t));
    const size_t k_count = size_t(scene.sh_coeffs());
    EXG_RETURN_IF_ERROR(lookup(t, book, "sh0.codebook", 3, scene.sh.data(), 3 * k_count));
    for (size_t i = 0; i < count_; ++i) scene.opacity_logits[i] = opacity_from_byte(t.texel(i)[3]);

    if (bands > 0) {
      EXG_RETURN_IF_ERROR(meta_.numbers(*shn, "codebook", "shN.codebook", 1, 256, book));
      EXG_RETURN_IF_ERROR(sh_rest(*shn, book, palette, /*v1 range*/ 0.0, 0.0));
    }
    out = std::move(scene);
    return Status();
  }

  // The SH palette; V2 passes a codebook, V1 an empty one and its [lo, hi] range.
  Status sh_rest(const Json& shn, const std::vector<double>& book, uint64_t palette, double lo, double hi) {
    std::vector<std::string> files;
    EXG_RETURN_IF_ERROR(meta_.files(shn, "shN", 2, files));
    Texture centroids, labels;
    const uint64_t count = count_;
    count_ = 0;  // the centroid texture's size is not tied to the splat count
    EXG_RETURN_IF_ERROR(load(files[0], centroids));
    count_ = count;
    EXG_RETURN_IF_ERROR(load(files[1], labels));
    const uint32_t rest = uint32_t(scene_->sh_coeffs() - 1);
    if (centroids.image.width != kPaletteRow * rest)
      return make_error(StatusCode::malformed, name_,
                        "'" + centroids.file + "' is " + std::to_string(centroids.image.width) + " texels wide, not " +
                            std::to_string(kPaletteRow * rest) + " for SH degree " +
                            std::to_string(scene_->sh_degree));
    if (palette == 0) palette = uint64_t(kPaletteRow) * centroids.image.height;  // V1: the texture's capacity
    if (palette > uint64_t(kPaletteRow) * centroids.image.height)
      return make_error(StatusCode::malformed, name_,
                        "'" + centroids.file + "' holds fewer than the " + std::to_string(palette) + " palette entries");
    const size_t k_count = rest + 1;
    for (size_t i = 0; i < count_; ++i) {
      const uint32_t label = labels.texel(i)[0] | (labels.texel(i)[1] << 8);
      if (label >= palette)
        return make_error(StatusCode::malformed, name_,
                          "'" + labels.file + "' splat " + std::to_string(i) + ": palette entry " +
                              std::to_string(label) + " of " + std::to_string(palette));
      const size_t row = label / kPaletteRow, first = (label % kPaletteRow) * rest;
      for (uint32_t j = 0; j < rest; ++j) {
        const uint8_t* px = centroids.texel(row * centroids.image.width + first + j);
        for (int c = 0; c < 3; ++c) {
          float v;
          if (book.empty()) {
            v = float(lo + (hi - lo) * (px[c] / 255.0));
          } else {
            if (px[c] >= book.size())
              return make_error(StatusCode::malformed, name_,
                                "'" + centroids.file + "' palette entry " + std::to_string(label) + ": index " +
                                    std::to_string(px[c]) + " past the " + std::to_string(book.size()) +
                                    "-entry shN.codebook");
            v = float(book[px[c]]);
          }
          scene_->sh[(i * k_count + 1 + j) * 3 + c] = v;
        }
      }
    }
    return Status();
  }

  Status decode_v1(const Json& meta, GaussianScene& out) {
    const Json *m, *scales, *sh0;
    EXG_RETURN_IF_ERROR(meta_.object(meta, "means", "means", m));
    auto shape = m->find("shape");
    if (shape == m->end() || !shape->is_array() || shape->empty())
      return meta_.error("means.shape", "is missing (no 'version' either: not a SOG meta.json?)");
    EXG_RETURN_IF_ERROR(meta_.count((*shape)[0], "means.shape[0]", kMaxSplats, count_));
    EXG_RETURN_IF_ERROR(meta_.object(meta, "scales", "scales", scales));
    EXG_RETURN_IF_ERROR(meta_.object(meta, "sh0", "sh0", sh0));
    const Json* shn = nullptr;
    int bands = 0;
    if (meta.contains("shN")) {
      EXG_RETURN_IF_ERROR(meta_.object(meta, "shN", "shN", shn));
      // V1 has no band count: it is read off the centroid texture's width.
      std::vector<std::string> files;
      EXG_RETURN_IF_ERROR(meta_.files(*shn, "shN", 2, files));
      Texture centroids;
      const uint64_t count = count_;
      count_ = 0;
      EXG_RETURN_IF_ERROR(load(files[0], centroids));
      count_ = count;
      const uint32_t w = centroids.image.width;
      bands = w == 192 ? 1 : w == 512 ? 2 : w == 960 ? 3 : 0;
      if (bands == 0)
        return make_error(StatusCode::malformed, name_,
                          "'" + files[0] + "' is " + std::to_string(w) + " texels wide (SH palettes are 192, 512 or 960)");
    }
    GaussianScene scene;
    scene_ = &scene;
    EXG_RETURN_IF_ERROR(means(meta, bands));
    EXG_RETURN_IF_ERROR(quats(meta));

    std::vector<double> mins, maxs;
    std::vector<std::string> files;
    Texture t;
    EXG_RETURN_IF_ERROR(meta_.numbers(*scales, "mins", "scales.mins", 3, 3, mins));
    EXG_RETURN_IF_ERROR(meta_.numbers(*scales, "maxs", "scales.maxs", 3, 3, maxs));
    EXG_RETURN_IF_ERROR(meta_.files(*scales, "scales", 1, files));
    EXG_RETURN_IF_ERROR(load(files[0], t));
    for (size_t i = 0; i < count_; ++i)
      for (int a = 0; a < 3; ++a)
        scene.log_scales[3 * i + a] = float(mins[a] + (maxs[a] - mins[a]) * (t.texel(i)[a] / 255.0));

    EXG_RETURN_IF_ERROR(meta_.numbers(*sh0, "mins", "sh0.mins", 4, 4, mins));
    EXG_RETURN_IF_ERROR(meta_.numbers(*sh0, "maxs", "sh0.maxs", 4, 4, maxs));
    EXG_RETURN_IF_ERROR(meta_.files(*sh0, "sh0", 1, files));
    EXG_RETURN_IF_ERROR(load(files[0], t));
    const size_t k_count = size_t(scene.sh_coeffs());
    for (size_t i = 0; i < count_; ++i) {
      for (int c = 0; c < 3; ++c)
        scene.sh[i * k_count * 3 + c] = float(mins[c] + (maxs[c] - mins[c]) * (t.texel(i)[c] / 255.0));
      scene.opacity_logits[i] = float(mins[3] + (maxs[3] - mins[3]) * (t.texel(i)[3] / 255.0));
    }
    if (bands > 0) {
      double lo, hi;
      EXG_RETURN_IF_ERROR(meta_.number(*shn, "mins", "shN.mins", lo));
      EXG_RETURN_IF_ERROR(meta_.number(*shn, "maxs", "shN.maxs", hi));
      EXG_RETURN_IF_ERROR(sh_rest(*shn, {}, 0, lo, hi));
    }
    out = std::move(scene);
    return Status();
  }

  const std::string& name_;
  const SogFileSource& files_;
  MetaReader meta_;
  uint64_t count_ = 0;
  GaussianScene* scene_ = nullptr;
};

}  // namespace

Status read_sog_meta(const uint8_t* meta, size_t size, const std::string& name, const SogFileSource& files,
                     GaussianScene& out) {
  out = GaussianScene();
  const Json parsed = Json::parse(meta, meta + size, nullptr, /*allow_exceptions=*/false);
  if (parsed.is_discarded()) return make_error(StatusCode::malformed, name, "meta.json is not valid JSON");
  return SogDecoder(name, files).decode(parsed, out);
}

Status read_sog(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out) {
  out = GaussianScene();
  ZipArchive zip;
  EXG_RETURN_IF_ERROR(ZipArchive::open(data, size, name, zip));
  if (!zip.contains("meta.json")) return make_error(StatusCode::malformed, name, "archive has no meta.json (not a SOG?)");
  std::vector<uint8_t> meta;
  EXG_RETURN_IF_ERROR(zip.extract("meta.json", meta));
  const SogFileSource files = [&zip](const std::string& file, std::vector<uint8_t>& bytes) {
    return zip.extract(file, bytes);
  };
  return read_sog_meta(meta.data(), meta.size(), name, files, out);
}

SogFileSource sog_folder_source(const std::string& folder) {
  return [folder](const std::string& file, std::vector<uint8_t>& bytes) {
    return read_file_bytes(folder.empty() ? file : folder + "/" + file, bytes);
  };
}

}  // namespace exg::io
