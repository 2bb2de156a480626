// PLY container parsing shared by the Gaussian PLY and the PlayCanvas compressed
// PLY readers: the header (elements, properties, types) and typed access to the
// values of one element, for binary little endian and ASCII bodies alike.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"

namespace exg::io {

enum class PlyType : uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };
enum class PlyFormat : uint8_t { binary_little_endian, ascii };

const char* ply_type_name(PlyType t);
size_t ply_type_size(PlyType t);

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::float32;  // value type (list entries for a list)
  bool is_list = false;
  PlyType list_count_type = PlyType::uint8;
  size_t offset = 0;  // byte offset inside a binary row (fixed-size elements only)
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
  size_t row_size = 0;  // bytes per binary row; 0 when the element has list properties
  bool has_list = false;

  // Index of the property with this name, or -1.
  int find(const std::string& property_name) const;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::binary_little_endian;
  std::vector<PlyElement> elements;
  size_t body_offset = 0;  // first byte after "end_header\n"

  int find(const std::string& element_name) const;
};

Status parse_ply_header(const uint8_t* data, size_t size, const std::string& name, PlyHeader& out);

// Values of one element, read as numbers. Binary bodies are accessed in place (the
// caller keeps the bytes alive); ASCII bodies are tokenised once into doubles.
class PlyElementValues {
 public:
  // Locates element `element_index` in the body; checks that the bytes hold every row.
  Status open(const PlyHeader& header, const uint8_t* data, size_t size, const std::string& name,
              size_t element_index);

  uint64_t rows() const { return rows_; }
  double get(size_t row, size_t property) const;
  float get_float(size_t row, size_t property) const;
  uint32_t get_uint(size_t row, size_t property) const;

 private:
  const PlyElement* element_ = nullptr;
  PlyFormat format_ = PlyFormat::binary_little_endian;
  const uint8_t* base_ = nullptr;  // binary: first row
  std::vector<double> ascii_;      // ascii: rows * properties values (lists unsupported here)
  uint64_t rows_ = 0;
};

}  // namespace exg::io
