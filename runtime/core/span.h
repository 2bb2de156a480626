// A read-only view of contiguous elements (C++17 has no std::span): what the
// bundle exposes of its sections, pointing into the loaded bytes.
#pragma once

#include <cstddef>

namespace exg {

template <class T>
struct Span {
  const T* ptr = nullptr;
  size_t count = 0;

  const T* data() const { return ptr; }
  size_t size() const { return count; }
  bool empty() const { return count == 0; }
  const T& operator[](size_t i) const { return ptr[i]; }
  const T* begin() const { return ptr; }
  const T* end() const { return ptr + count; }
};

}  // namespace exg
