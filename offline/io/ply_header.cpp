#include "io/ply_header.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace exg::io {
namespace {

constexpr size_t kMaxHeaderBytes = 1 << 20;

bool parse_type(const std::string& s, PlyType& t) {
  static const struct {
    const char* a;
    const char* b;
    PlyType t;
  } kTypes[] = {{"char", "int8", PlyType::int8},       {"uchar", "uint8", PlyType::uint8},
                {"short", "int16", PlyType::int16},    {"ushort", "uint16", PlyType::uint16},
                {"int", "int32", PlyType::int32},      {"uint", "uint32", PlyType::uint32},
                {"float", "float32", PlyType::float32}, {"double", "float64", PlyType::float64}};
  for (const auto& k : kTypes) {
    if (s == k.a || s == k.b) {
      t = k.t;
      return true;
    }
  }
  return false;
}

std::vector<std::string> split_words(const std::string& line) {
  std::vector<std::string> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

double read_binary(const uint8_t* p, PlyType t) {
  switch (t) {
    case PlyType::int8: { int8_t v; std::memcpy(&v, p, 1); return v; }
    case PlyType::uint8: return *p;
    case PlyType::int16: { int16_t v; std::memcpy(&v, p, 2); return v; }
    case PlyType::uint16: { uint16_t v; std::memcpy(&v, p, 2); return v; }
    case PlyType::int32: { int32_t v; std::memcpy(&v, p, 4); return v; }
    case PlyType::uint32: { uint32_t v; std::memcpy(&v, p, 4); return v; }
    case PlyType::float32: { float v; std::memcpy(&v, p, 4); return v; }
    case PlyType::float64: { double v; std::memcpy(&v, p, 8); return v; }
  }
  return 0;
}

}  // namespace

const char* ply_type_name(PlyType t) {
  switch (t) {
    case PlyType::int8: return "char";
    case PlyType::uint8: return "uchar";
    case PlyType::int16: return "short";
    case PlyType::uint16: return "ushort";
    case PlyType::int32: return "int";
    case PlyType::uint32: return "uint";
    case PlyType::float32: return "float";
    case PlyType::float64: return "double";
  }
  return "?";
}

size_t ply_type_size(PlyType t) {
  switch (t) {
    case PlyType::int8: case PlyType::uint8: return 1;
    case PlyType::int16: case PlyType::uint16: return 2;
    case PlyType::int32: case PlyType::uint32: case PlyType::float32: return 4;
    case PlyType::float64: return 8;
  }
  return 0;
}

int PlyElement::find(const std::string& property_name) const {
  for (size_t i = 0; i < properties.size(); ++i)
    if (properties[i].name == property_name) return static_cast<int>(i);
  return -1;
}

int PlyHeader::find(const std::string& element_name) const {
  for (size_t i = 0; i < elements.size(); ++i)
    if (elements[i].name == element_name) return static_cast<int>(i);
  return -1;
}

Status parse_ply_header(const uint8_t* data, size_t size, const std::string& name, PlyHeader& out) {
  out = PlyHeader();
  auto err = [&](size_t line_no, const std::string& why) {
    return make_error(StatusCode::malformed, name, "PLY header line " + std::to_string(line_no) + ": " + why);
  };
  if (size == 0) return make_error(StatusCode::malformed, name, "empty file");
  if (size < 4 || std::memcmp(data, "ply", 3) != 0 || (data[3] != '\n' && data[3] != '\r'))
    return make_error(StatusCode::malformed, name, "not a PLY file (missing 'ply' magic)");

  size_t pos = 0, line_no = 0;
  bool have_format = false, ended = false;
  while (!ended) {
    if (pos >= size || pos >= kMaxHeaderBytes)
      return make_error(StatusCode::malformed, name,
                        pos >= size ? "PLY header has no 'end_header' line (file truncated?)"
                                    : "PLY header longer than 1 MiB");
    size_t end = pos;
    while (end < size && data[end] != '\n') ++end;
    if (end >= size) return make_error(StatusCode::malformed, name, "PLY header has no 'end_header' line (file truncated?)");
    size_t line_end = end;
    if (line_end > pos && data[line_end - 1] == '\r') --line_end;
    std::string line(reinterpret_cast<const char*>(data + pos), line_end - pos);
    pos = end + 1;
    ++line_no;
    if (line_no == 1) continue;  // "ply"
    std::vector<std::string> w = split_words(line);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format") {
      if (w.size() < 3) return err(line_no, "incomplete format line");
      if (w[1] == "binary_little_endian") out.format = PlyFormat::binary_little_endian;
      else if (w[1] == "ascii") out.format = PlyFormat::ascii;
      else if (w[1] == "binary_big_endian")
        return make_error(StatusCode::unsupported, name, "PLY format binary_big_endian is not supported");
      else return err(line_no, "unknown format '" + w[1] + "'");
      have_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) return err(line_no, "element line needs a name and a count");
      PlyElement e;
      e.name = w[1];
      errno = 0;
      char* endp = nullptr;
      const unsigned long long c = std::strtoull(w[2].c_str(), &endp, 10);
      if (w[2][0] == '-' || *endp != '\0' || errno == ERANGE)
        return err(line_no, "element '" + e.name + "' has an invalid count '" + w[2] + "'");
      e.count = c;
      out.elements.push_back(e);
    } else if (w[0] == "property") {
      if (out.elements.empty()) return err(line_no, "property before any element");
      PlyElement& e = out.elements.back();
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        if (!parse_type(w[2], p.list_count_type) || !parse_type(w[3], p.type))
          return err(line_no, "unknown type in list property '" + w[4] + "'");
        p.is_list = true;
        p.name = w[4];
        e.has_list = true;
      } else if (w.size() == 3) {
        if (!parse_type(w[1], p.type)) return err(line_no, "unknown type '" + w[1] + "' of property '" + w[2] + "'");
        p.name = w[2];
      } else {
        return err(line_no, "malformed property line");
      }
      if (e.find(p.name) >= 0) return err(line_no, "duplicate property '" + p.name + "' in element '" + e.name + "'");
      e.properties.push_back(p);
    } else if (w[0] == "end_header") {
      ended = true;
    } else {
      return err(line_no, "unknown keyword '" + w[0] + "'");
    }
  }
  if (!have_format) return make_error(StatusCode::malformed, name, "PLY header has no format line");
  for (PlyElement& e : out.elements) {
    size_t off = 0;
    for (PlyProperty& p : e.properties) {
      p.offset = off;
      off += ply_type_size(p.type);
    }
    e.row_size = e.has_list ? 0 : off;
  }
  out.body_offset = pos;
  return Status();
}

Status PlyElementValues::open(const PlyHeader& header, const uint8_t* data, size_t size, const std::string& name,
                              size_t element_index) {
  element_ = &header.elements[element_index];
  format_ = header.format;
  rows_ = element_->count;
  ascii_.clear();
  const PlyElement& el = *element_;
  if (el.has_list)
    return make_error(StatusCode::unsupported, name, "element '" + el.name + "' has list properties, which Gaussian files do not use");

  if (format_ == PlyFormat::binary_little_endian) {
    size_t offset = header.body_offset;
    for (size_t i = 0; i < element_index; ++i) {
      const PlyElement& prev = header.elements[i];
      if (prev.has_list)
        return make_error(StatusCode::unsupported, name,
                          "element '" + prev.name + "' (with list properties) precedes '" + el.name + "'");
      if (prev.row_size != 0 && prev.count > (size - offset) / prev.row_size)
        return make_error(StatusCode::malformed, name,
                          "element '" + prev.name + "' needs " + std::to_string(prev.count) + " rows of " +
                              std::to_string(prev.row_size) + " bytes, file has " + std::to_string(size - offset) +
                              " bytes left (truncated?)");
      offset += static_cast<size_t>(prev.count) * prev.row_size;
    }
    const size_t left = size - offset;
    if (el.row_size == 0) {
      if (el.count != 0) return make_error(StatusCode::malformed, name, "element '" + el.name + "' has no properties");
    } else if (el.count > left / el.row_size) {
      return make_error(StatusCode::malformed, name,
                        "element '" + el.name + "' declares " + std::to_string(el.count) + " rows of " +
                            std::to_string(el.row_size) + " bytes but only " + std::to_string(left) +
                            " bytes follow (truncated file or absurd count)");
    }
    base_ = data + offset;
    return Status();
  }

  // ASCII: tokenise from the body start, skipping the rows of earlier elements.
  const char* p = reinterpret_cast<const char*>(data) + header.body_offset;
  const char* end = reinterpret_cast<const char*>(data) + size;
  auto skip_ws = [&]() {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) ++p;
  };
  auto next_token = [&](double& v) -> bool {
    skip_ws();
    if (p >= end) return false;
    const char* start = p;
    while (p < end && !(*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) ++p;
    std::string tok(start, static_cast<size_t>(p - start));
    char* e = nullptr;
    v = std::strtod(tok.c_str(), &e);
    return e != tok.c_str() && *e == '\0';
  };
  for (size_t i = 0; i < element_index; ++i) {
    const PlyElement& prev = header.elements[i];
    // Every value needs at least two characters (digit + separator).
    if (prev.count > static_cast<uint64_t>(end - p))
      return make_error(StatusCode::malformed, name, "element '" + prev.name + "' count exceeds the file size");
    for (uint64_t r = 0; r < prev.count; ++r) {
      for (const PlyProperty& prop : prev.properties) {
        double v = 0;
        if (!next_token(v))
          return make_error(StatusCode::malformed, name, "element '" + prev.name + "' row " + std::to_string(r) + ": missing or bad value");
        if (prop.is_list) {
          if (v < 0 || v > 1e6) return make_error(StatusCode::malformed, name, "element '" + prev.name + "': bad list length");
          for (int k = 0; k < static_cast<int>(v); ++k) {
            double dummy;
            if (!next_token(dummy))
              return make_error(StatusCode::malformed, name, "element '" + prev.name + "' row " + std::to_string(r) + ": truncated list");
          }
        }
      }
    }
  }
  const size_t nprops = el.properties.size();
  if (nprops == 0 && el.count != 0) return make_error(StatusCode::malformed, name, "element '" + el.name + "' has no properties");
  if (nprops != 0 && el.count > static_cast<uint64_t>(end - p) / (2 * nprops) + 1)
    return make_error(StatusCode::malformed, name,
                      "element '" + el.name + "' declares " + std::to_string(el.count) +
                          " rows, more than the file's bytes can hold (truncated file or absurd count)");
  ascii_.resize(static_cast<size_t>(el.count) * nprops);
  for (uint64_t r = 0; r < el.count; ++r) {
    for (size_t k = 0; k < nprops; ++k) {
      double v = 0;
      if (!next_token(v))
        return make_error(StatusCode::malformed, name,
                          "element '" + el.name + "' row " + std::to_string(r) + ", property '" +
                              el.properties[k].name + "': missing or unparsable value");
      ascii_[r * nprops + k] = v;
    }
  }
  return Status();
}

double PlyElementValues::get(size_t row, size_t property) const {
  if (format_ == PlyFormat::ascii) return ascii_[row * element_->properties.size() + property];
  const PlyProperty& p = element_->properties[property];
  return read_binary(base_ + row * element_->row_size + p.offset, p.type);
}

float PlyElementValues::get_float(size_t row, size_t property) const {
  const PlyProperty& p = element_->properties[property];
  if (format_ == PlyFormat::binary_little_endian && p.type == PlyType::float32) {
    float v;
    std::memcpy(&v, base_ + row * element_->row_size + p.offset, 4);
    return v;
  }
  return static_cast<float>(get(row, property));
}

uint32_t PlyElementValues::get_uint(size_t row, size_t property) const {
  const PlyProperty& p = element_->properties[property];
  if (format_ == PlyFormat::binary_little_endian && p.type == PlyType::uint32) {
    uint32_t v;
    std::memcpy(&v, base_ + row * element_->row_size + p.offset, 4);
    return v;
  }
  const double v = get(row, property);
  if (!(v >= 0) || v > 4294967295.0) return 0;
  return static_cast<uint32_t>(v);
}

}  // namespace exg::io
