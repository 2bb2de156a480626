// The C API's versioned structs. Each starts with struct_size, the sizeof of the
// host's header; fields are only ever appended. A host compiled against an older
// header passes a smaller size: inputs it lacks read as zero (the documented
// default) and outputs past its size are not written. Sizes below a struct's
// first released layout, or above this library's, are refused.
#pragma once

#include <excellgen/excellgen.h>

#include <cstddef>
#include <cstring>
#include <string>

namespace exg::api {

// The size of each struct's first released layout (the oldest a host may pass).
template <class T>
struct OldestSize {
  static constexpr size_t value = sizeof(T);  // no field appended since its release
};
template <>
struct OldestSize<exg_generate_stats> {
  static constexpr size_t value = offsetof(exg_generate_stats, from_cache);  // API 0.2
};
template <>
struct OldestSize<exg_tiled_desc> {
  static constexpr size_t value = offsetof(exg_tiled_desc, mesh_fill);  // API 0.5
};
template <>
struct OldestSize<exg_bundle_info> {
  static constexpr size_t value = offsetof(exg_bundle_info, coarse_cell_metres);  // API 0.1
};

template <class T>
bool accepted_size(uint32_t size) {
  return size >= OldestSize<T>::value && size <= sizeof(T);
}

// "FN: NAME->struct_size N is not a size of TYPE this library accepts (OLDEST..CURRENT)".
template <class T>
std::string size_message(const char* fn, const char* name, const char* type, uint32_t size) {
  return std::string(fn) + ": " + name + "->struct_size " + std::to_string(size) + " is not a size of " + type +
         " this library accepts (" + std::to_string(OldestSize<T>::value) + ".." + std::to_string(sizeof(T)) +
         ", the sizes of its releases' layouts)";
}

// A host's input struct (its size already accepted) in this library's layout.
template <class T>
T widen(const T& host) {
  T out;
  std::memset(&out, 0, sizeof out);
  std::memcpy(&out, &host, host.struct_size);
  return out;
}

// Writes `value` into a host's output struct of its own (accepted) size.
template <class T>
void narrow_into(T* host, const T& value) {
  const uint32_t size = host->struct_size;
  std::memcpy(host, &value, size);
  host->struct_size = size;
}

}  // namespace exg::api
