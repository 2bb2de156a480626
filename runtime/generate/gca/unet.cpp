#include "generate/gca/unet.h"

#include "core/random.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace exg::gca {
namespace {

using exg::splitmix64;

uint32_t level_width(const UNetConfig& c, uint32_t l) { return c.width << l; }

// Builds the tape of one network; tensor and buffer ids are assigned in order.
class Builder {
 public:
  Builder(const Weights& w, Tape& t, const ForwardOptions& o, const Parallel& p) : w_(w), t_(t), opt_(o), par_(p) {}

  int32_t tensor(const std::string& name) const {
    for (size_t i = 0; i < w_.tensors.size(); ++i)
      if (w_.tensors[i].name == name) return static_cast<int32_t>(i);
    return -1;
  }
  // Buffers of an earlier pass are reused (their memory stays touched): every op
  // overwrites its whole output, so no clearing is needed.
  int32_t new_buffer(uint32_t rows, uint32_t channels) {
    if (used_ == t_.buffers.size()) t_.buffers.emplace_back();
    Buffer& b = t_.buffers[used_];
    b.rows = rows;
    b.channels = channels;
    const size_t n = static_cast<size_t>(rows) * channels;
    if (b.data.capacity() < n) b.data.reserve(n + n / 2);  // states grow step by step: grow once, with headroom
    b.data.resize(n);
    return static_cast<int32_t>(used_++);
  }
  size_t used() const { return used_; }
  const float* W(int32_t id) const { return w_.data.data() + w_.tensors[static_cast<size_t>(id)].offset; }

  int32_t conv(int32_t in, int32_t map, const std::string& name, uint32_t cout) {
    const KernelMap& m = t_.maps[static_cast<size_t>(map)];
    Op op{OpKind::conv, in, -1, new_buffer(m.out_count, cout), map, tensor(name + ".w"), tensor(name + ".b"), 0, 0};
    const Buffer& x = t_.buffers[static_cast<size_t>(in)];
    conv_forward(m, x.data.data(), x.channels, W(op.weight), W(op.bias), cout,
                 t_.buffers[static_cast<size_t>(op.out)].data.data(), par_);
    t_.ops.push_back(op);
    return op.out;
  }
  int32_t gn(int32_t in, int32_t level, const std::string& name) {
    const Buffer& x = t_.buffers[static_cast<size_t>(in)];
    Op op{OpKind::group_norm, in, -1, new_buffer(x.rows, x.channels), -1, tensor(name + ".gamma"),
          tensor(name + ".beta"), level, 0};
    const size_t off = t_.gn_mean.size();
    t_.gn_offsets.push_back(off);
    t_.gn_mean.resize(off + t_.samples * w_.config.groups);
    t_.gn_rstd.resize(off + t_.samples * w_.config.groups);
    const Buffer& xx = t_.buffers[static_cast<size_t>(in)];
    group_norm_forward(xx.data.data(), xx.rows, xx.channels, w_.config.groups,
                       t_.sample_of[static_cast<size_t>(level)].data(), t_.samples, W(op.weight), W(op.bias), 1e-5f,
                       t_.buffers[static_cast<size_t>(op.out)].data.data(), &t_.gn_mean[off], &t_.gn_rstd[off], par_);
    t_.ops.push_back(op);
    return op.out;
  }
  int32_t relu(int32_t in) {
    const Buffer& x = t_.buffers[static_cast<size_t>(in)];
    Op op{OpKind::relu, in, -1, new_buffer(x.rows, x.channels), -1, -1, -1, 0, 0};
    const Buffer& xx = t_.buffers[static_cast<size_t>(in)];
    relu_forward(xx.data.data(), xx.data.size(), t_.buffers[static_cast<size_t>(op.out)].data.data(), par_);
    t_.ops.push_back(op);
    return op.out;
  }
  int32_t dropout(int32_t in) {
    if (!opt_.dropout || w_.config.dropout <= 0) return in;
    const Buffer& x = t_.buffers[static_cast<size_t>(in)];
    Op op{OpKind::dropout, in, -1, new_buffer(x.rows, x.channels), -1, -1, -1, 0,
          splitmix64(opt_.dropout_seed ^ (0x1000ull * t_.ops.size()))};
    const Buffer& xx = t_.buffers[static_cast<size_t>(in)];
    opt_.dropout(xx.data.data(), xx.data.size(), w_.config.dropout, op.seed,
                    t_.buffers[static_cast<size_t>(op.out)].data.data(), par_);
    t_.ops.push_back(op);
    return op.out;
  }
  int32_t add(int32_t a, int32_t b) {
    const Buffer& x = t_.buffers[static_cast<size_t>(a)];
    Op op{OpKind::add, a, b, new_buffer(x.rows, x.channels), -1, -1, -1, 0, 0};
    float* y = t_.buffers[static_cast<size_t>(op.out)].data.data();
    const float* p = t_.buffers[static_cast<size_t>(a)].data.data();
    const float* q = t_.buffers[static_cast<size_t>(b)].data.data();
    par_.for_ranges(t_.buffers[static_cast<size_t>(op.out)].data.size(), kElementwiseChunk, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) y[i] = p[i] + q[i];
    });
    t_.ops.push_back(op);
    return op.out;
  }
  int32_t concat(int32_t a, int32_t b) {
    const uint32_t ca = t_.buffers[static_cast<size_t>(a)].channels, cb = t_.buffers[static_cast<size_t>(b)].channels;
    const uint32_t rows = t_.buffers[static_cast<size_t>(a)].rows;
    Op op{OpKind::concat, a, b, new_buffer(rows, ca + cb), -1, -1, -1, 0, 0};
    float* y = t_.buffers[static_cast<size_t>(op.out)].data.data();
    const float* p = t_.buffers[static_cast<size_t>(a)].data.data();
    const float* q = t_.buffers[static_cast<size_t>(b)].data.data();
    par_.for_ranges(rows, kElementwiseChunk / (ca + cb), [&](size_t begin, size_t end) {
      for (size_t r = begin; r < end; ++r) {
        std::memcpy(y + r * (ca + cb), p + r * ca, ca * sizeof(float));
        std::memcpy(y + r * (ca + cb) + ca, q + r * cb, cb * sizeof(float));
      }
    });
    t_.ops.push_back(op);
    return op.out;
  }
  int32_t residual(int32_t x, int32_t level, int32_t sub_map, const std::string& name, uint32_t c) {
    int32_t h = relu(gn(x, level, name + ".gn1"));
    h = conv(h, sub_map, name + ".conv1", c);
    h = dropout(relu(gn(h, level, name + ".gn2")));
    h = conv(h, sub_map, name + ".conv2", c);
    return add(x, h);
  }

 private:
  const Weights& w_;
  Tape& t_;
  const ForwardOptions& opt_;
  const Parallel& par_;
  size_t used_ = 0;
};

void add_tensor(Weights& w, const std::string& name, std::vector<uint32_t> shape) {
  TensorInfo t;
  t.name = name;
  t.shape = std::move(shape);
  t.size = 1;
  for (uint32_t d : t.shape) t.size *= d;
  t.offset = w.data.size();
  w.data.resize(w.data.size() + t.size, 0.0f);
  w.tensors.push_back(std::move(t));
}

void add_conv(Weights& w, const std::string& name, uint32_t kernel, uint32_t cin, uint32_t cout) {
  add_tensor(w, name + ".w", {kernel, cin, cout});
  add_tensor(w, name + ".b", {cout});
}

void add_gn(Weights& w, const std::string& name, uint32_t c) {
  add_tensor(w, name + ".gamma", {c});
  add_tensor(w, name + ".beta", {c});
}

void add_residual(Weights& w, const std::string& name, uint32_t c) {
  add_gn(w, name + ".gn1", c);
  add_conv(w, name + ".conv1", 27, c, c);
  add_gn(w, name + ".gn2", c);
  add_conv(w, name + ".conv2", 27, c, c);
}

std::vector<int32_t> samples_of(const CoordSet& s) {
  std::vector<int32_t> out(s.size());
  for (size_t i = 0; i < s.size(); ++i) out[i] = s[i].b;
  return out;
}

}  // namespace

std::string UNetConfig::describe() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "gca-unet-v1 width=%u levels=%u blocks=%u groups=%u dropout=%g", width, levels,
                blocks, groups, static_cast<double>(dropout));
  return buf;
}

Status UNetConfig::parse(const std::string& text, UNetConfig& out) {
  std::istringstream in(text);
  std::string tag;
  in >> tag;
  if (tag != "gca-unet-v1") return Status(StatusCode::unsupported, "unknown network architecture '" + tag + "'");
  UNetConfig c;
  std::string kv;
  while (in >> kv) {
    const size_t eq = kv.find('=');
    if (eq == std::string::npos) return Status(StatusCode::malformed, "bad architecture field '" + kv + "'");
    const std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !std::isfinite(d) || d < 0 || d > 1e6)
      return Status(StatusCode::malformed, "bad architecture value '" + kv + "'");
    if (k == "width") c.width = static_cast<uint32_t>(d);
    else if (k == "levels") c.levels = static_cast<uint32_t>(d);
    else if (k == "blocks") c.blocks = static_cast<uint32_t>(d);
    else if (k == "groups") c.groups = static_cast<uint32_t>(d);
    else if (k == "dropout") c.dropout = static_cast<float>(d);
    else return Status(StatusCode::malformed, "unknown architecture field '" + k + "'");
  }
  EXG_RETURN_IF_ERROR(c.validate());
  out = c;
  return Status();
}

Status UNetConfig::validate() const {
  if (width < 1 || width > 256) return Status(StatusCode::invalid_argument, "network width must be in 1..256");
  if (levels < 1 || levels > 4) return Status(StatusCode::invalid_argument, "network levels must be in 1..4");
  if (blocks > 8) return Status(StatusCode::invalid_argument, "network blocks must be in 0..8");
  if (groups < 1 || width % groups != 0) return Status(StatusCode::invalid_argument, "group-norm groups must divide the width");
  if (!(dropout >= 0 && dropout < 1)) return Status(StatusCode::invalid_argument, "dropout must be in [0, 1)");
  return Status();
}

const TensorInfo* Weights::find(const std::string& name) const {
  for (const TensorInfo& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

Weights declare_weights(const UNetConfig& c) {
  Weights w;
  w.config = c;
  add_conv(w, "in", 27, kInputChannels, c.width);
  for (uint32_t l = 0; l < c.levels; ++l) {
    const uint32_t wl = level_width(c, l);
    const std::string L = "enc" + std::to_string(l);
    if (l > 0) add_conv(w, L + ".down", 8, level_width(c, l - 1), wl);
    for (uint32_t b = 0; b < c.blocks; ++b) add_residual(w, L + ".res" + std::to_string(b), wl);
  }
  for (uint32_t l = c.levels - 1; l-- > 0;) {
    const uint32_t wl = level_width(c, l);
    const std::string L = "dec" + std::to_string(l);
    add_conv(w, L + ".up", 8, level_width(c, l + 1), wl);
    add_conv(w, L + ".fuse", 27, 2 * wl, wl);
    for (uint32_t b = 0; b < c.blocks; ++b) add_residual(w, L + ".res" + std::to_string(b), wl);
  }
  add_gn(w, "head.gn", c.width);
  add_conv(w, "head.out", static_cast<uint32_t>(offsets_l1_ball2().size()), c.width, kOutputChannels);
  return w;
}

Status forward(const Weights& w, const NetworkInput& input, const ForwardOptions& options, const Parallel& par,
               Tape& t) {
  const UNetConfig& c = w.config;
  EXG_RETURN_IF_ERROR(c.validate());
  if (input.features.size() != input.coords.size() * kInputChannels)
    return Status(StatusCode::invalid_argument, "network input features do not match the coordinates");
  // Keep the previous pass's buffers and maps: re-touching freed memory costs
  // about 10 us a page here, more than many of the layers themselves.
  t.ops.clear();
  t.gn_mean.clear();
  t.gn_rstd.clear();
  t.gn_offsets.clear();
  t.sample_of.clear();
  t.samples = std::max<uint32_t>(1, input.samples);
  t.levels.resize(c.levels);
  t.levels[0] = input.coords;
  for (uint32_t l = 1; l < c.levels; ++l) downsample_coords(t.levels[l - 1], t.levels[l]);
  for (const CoordSet& s : t.levels) t.sample_of.push_back(samples_of(s));
  // Maps: submanifold per level, down / up between levels, head onto the candidates.
  std::vector<int32_t> sub(c.levels), down(c.levels, -1), up(c.levels, -1);
  t.maps.resize(3 * static_cast<size_t>(c.levels) - 1);
  int32_t next_map = 0;
  for (uint32_t l = 0; l < c.levels; ++l) {
    sub[l] = next_map++;
    submanifold_map(t.levels[l], t.maps[static_cast<size_t>(sub[l])], par);
    if (l > 0) {
      down[l] = next_map++;
      down_map(t.levels[l - 1], t.levels[l], t.maps[static_cast<size_t>(down[l])], par);
      up[l] = next_map++;
      up_map(t.levels[l], t.levels[l - 1], t.maps[static_cast<size_t>(up[l])], par);
    }
  }
  const int32_t head_map = next_map;
  gather_map(t.levels[0], input.candidates, offsets_l1_ball2(), t.maps[static_cast<size_t>(head_map)], par);

  Builder b(w, t, options, par);
  const int32_t in = b.new_buffer(static_cast<uint32_t>(input.coords.size()), kInputChannels);
  t.buffers[static_cast<size_t>(in)].data = input.features;
  int32_t x = b.conv(in, sub[0], "in", c.width);
  std::vector<int32_t> skips(c.levels, -1);
  for (uint32_t l = 0; l < c.levels; ++l) {
    const std::string L = "enc" + std::to_string(l);
    if (l > 0) x = b.conv(x, down[l], L + ".down", level_width(c, l));
    for (uint32_t k = 0; k < c.blocks; ++k)
      x = b.residual(x, static_cast<int32_t>(l), sub[l], L + ".res" + std::to_string(k), level_width(c, l));
    skips[l] = x;
  }
  for (uint32_t l = c.levels - 1; l-- > 0;) {
    const std::string L = "dec" + std::to_string(l);
    x = b.conv(x, up[l + 1], L + ".up", level_width(c, l));
    x = b.concat(x, skips[l]);
    x = b.conv(x, sub[l], L + ".fuse", level_width(c, l));
    for (uint32_t k = 0; k < c.blocks; ++k)
      x = b.residual(x, static_cast<int32_t>(l), sub[l], L + ".res" + std::to_string(k), level_width(c, l));
  }
  x = b.relu(b.gn(x, 0, "head.gn"));
  t.output = b.conv(x, head_map, "head.out", kOutputChannels);
  t.buffers.resize(b.used());
  return Status();
}

}  // namespace exg::gca
