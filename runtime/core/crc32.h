// CRC-32 (IEEE 802.3, reflected, as zlib and PNG use), slice-by-8 so bundle
// verification stays a small part of load time.
#pragma once

#include <cstddef>
#include <cstdint>

namespace exg {

uint32_t crc32(const void* data, size_t size, uint32_t crc = 0);

}  // namespace exg
