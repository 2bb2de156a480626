// Whole-file reads and atomic writes (temporary file in the same folder, then
// rename), so an interrupted run never leaves a half-written output behind.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"

namespace exg {

Status read_file_bytes(const std::string& path, std::vector<uint8_t>& out);
Status write_file_atomic(const std::string& path, const void* data, size_t size);

}  // namespace exg
