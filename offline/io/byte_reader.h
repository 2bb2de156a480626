// Bounds-checked little-endian reads over untrusted bytes. A read past the end
// sets a sticky failure flag and yields zeros, so parsers check once per record.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace exg::io {

class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  size_t offset() const { return pos_; }
  size_t remaining() const { return size_ - pos_; }
  bool failed() const { return failed_; }
  const uint8_t* cursor() const { return data_ + pos_; }

  bool skip(size_t n) {
    if (n > remaining()) return fail();
    pos_ += n;
    return true;
  }
  template <class T>
  T read() {
    T v{};
    if (sizeof(T) > remaining()) {
      fail();
      return v;
    }
    std::memcpy(&v, data_ + pos_, sizeof(T));  // host is little endian (checked at build)
    pos_ += sizeof(T);
    return v;
  }
  bool read_bytes(void* dst, size_t n) {
    if (n > remaining()) return fail();
    if (n) std::memcpy(dst, data_ + pos_, n);
    pos_ += n;
    return true;
  }

 private:
  bool fail() {
    failed_ = true;
    pos_ = size_;
    return false;
  }
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  bool failed_ = false;
};

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "excellgen assumes a little-endian host");

}  // namespace exg::io
